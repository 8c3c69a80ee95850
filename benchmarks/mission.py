"""Ground-station benchmark: wall time of a flown mission per speedup, ground-station CPU per
vehicle, and the latency from a plan decision to its setpoint on the wire.

The mock vehicles run in a separate ``coopnav-mock`` process, so the CPU figure is the
ground station's alone. Then every 16 x 16 thesis mission is flown with the bundled mocks
(the default ``coopnav run``) at speedup 50.

    python benchmarks/mission.py            # speedups 1, 10, 50 (about two minutes)
    python benchmarks/mission.py --quick    # speedups 10, 50
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.mavlink import Autopilot, flavour_of
from coopnav_mav.mission.flight import step_reach_m
from coopnav_mav.mission.mocks import mock_params
from coopnav_mav.mission.report import load_run
from coopnav_mav.mission.run import run_mission
from mock_vehicles import free_udp_port_block

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"


def with_urls(config: MissionConfig, urls: list[str]) -> MissionConfig:
    """``config`` flying the vehicles at ``urls`` (low, high)."""
    v = config.vehicles
    low, high = (dataclasses.replace(c, url=u) for c, u in zip((v.low, v.high), urls, strict=True))
    return config.replace(vehicles=dataclasses.replace(v, low=low, high=high))


def fly_external(config: MissionConfig, speedup: float, log_dir: Path) -> dict[str, Any]:
    """Fly against mocks in another process; wall time, CPU, latencies."""
    port = free_udp_port_block(2)
    mocks = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "mock_vehicles.cli",
            "--count",
            "2",
            "--speedup",
            str(speedup),
            "--out",
            f"udpout:127.0.0.1:{port}",
            "--param",
            f"MPC_XY_VEL_MAX={config.world.speed_m_s}",
            *(f"--param={k}={v}" for k, v in mock_params("px4", speedup).items()),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        cpu0, wall0 = time.process_time(), time.perf_counter()
        summary = run_mission(
            with_urls(config, [f"udpin:127.0.0.1:{port}", f"udpin:127.0.0.1:{port + 1}"]),
            log_dir=log_dir,
            speedup=speedup,
        )
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    finally:
        mocks.terminate()
        mocks.wait(timeout=10)
    steps = load_run(summary["run_dir"])[0].steps
    # the time the vehicles need to come within reach of the next cell, at cruise speed
    accept = step_reach_m(config, (flavour_of(Autopilot.PX4),))
    ideal = [
        (
            config.world.cell_size_m
            * (math.sqrt(2) if r.cell[0] != r.reached[0] and r.cell[1] != r.reached[1] else 1)
            - accept
        )
        / config.world.speed_m_s
        / speedup
        for r in steps
    ]
    arrival = [max(r.arrival_s.values()) for r in steps]
    return {
        "speedup": speedup,
        "reached": summary["reached"],
        "steps": summary["steps"],
        "wall_s": wall,
        "cpu_per_vehicle": cpu / wall / 2,
        "latency_ms": [r.setpoint_latency_ms for r in steps],
        "plan_ms": [r.plan_ms for r in steps],
        "step_overhead_ms": [(a - i) * 1e3 for a, i in zip(arrival, ideal, strict=True)],
    }


def fly_bundled(name: str, log_dir: Path) -> tuple[bool, float]:
    """Fly one config the default way (bundled mocks, speedup 50); reached, wall seconds."""
    t0 = time.perf_counter()
    summary = run_mission(load_config(CONFIGS / f"{name}.toml"), log_dir=log_dir)
    return summary["reached"], time.perf_counter() - t0


def main() -> None:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip speedup 1")
    args = parser.parse_args()
    log_dir = Path(tempfile.mkdtemp(prefix="coopnav-bench-"))
    try:
        config = load_config(CONFIGS / "complex_01.toml")
        print(f"complex_01 (r = {config.radius}), mocks in another process")
        print(
            f"{'speedup':>8} {'wall s':>8} {'steps':>6} {'GS CPU/vehicle':>15} "
            f"{'decision->wire ms (median/max)':>31} {'plan ms (median)':>17} "
            f"{'step overhead ms (median)':>26}"
        )
        for speedup in (10.0, 50.0) if args.quick else (1.0, 10.0, 50.0):
            r = fly_external(config, speedup, log_dir)
            print(
                f"{speedup:8.0f} {r['wall_s']:8.2f} {r['steps']:6d} "
                f"{100 * r['cpu_per_vehicle']:14.1f}% "
                f"{statistics.median(r['latency_ms']):19.3f} / {max(r['latency_ms']):.3f}"
                f"{statistics.median(r['plan_ms']):18.2f}"
                f"{statistics.median(r['step_overhead_ms']):27.1f}",
                flush=True,
            )
        print("\nevery 16 x 16 thesis mission, bundled mocks (coopnav run default, speedup 50)")
        walls = []
        for i in range(1, 11):
            reached, wall = fly_bundled(f"complex_{i:02d}", log_dir)
            walls.append(wall)
            print(
                f"  complex_{i:02d}: {'reached' if reached else 'NOT reached'} in {wall:.2f} s",
                flush=True,
            )
        print(f"  median {statistics.median(walls):.2f} s, max {max(walls):.2f} s")
    finally:
        shutil.rmtree(log_dir, ignore_errors=True)


if __name__ == "__main__":
    main()
