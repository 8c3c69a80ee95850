"""What MAVLink 2 signing costs the ground station: the same mock mission flown with and
without a key, compared on the step cycle's ``setpoint_latency_ms`` (from ``mission.jsonl``)
and on the ground-station process's CPU time per wall second per vehicle; plus what signing
one outgoing frame and checking one incoming frame cost.

    python benchmarks/signing.py                       # complex_01, 3 rounds, speedup 50
    python benchmarks/signing.py --config simple_example --rounds 4 --speedup 10

The PX4 mocks run in their own process (``coopnav-mock``, keyed with ``--signing-key`` in the
signed rounds), so the CPU time is the ground station's alone.
Rounds alternate (off, on, off, ...) so drift on a shared machine hits both.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.mavlink.signing import Signing, passphrase_key
from coopnav_mav.mission.mocks import mock_params
from coopnav_mav.mission.report import load_run
from coopnav_mav.mission.run import run_mission
from mock_vehicles import free_udp_port_block

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"
PASSPHRASE = "benchmark passphrase"


@contextlib.contextmanager
def mock_process(speedup: float, key_file: Path | None) -> Iterator[list[str]]:
    """Two PX4 mocks in a ``coopnav-mock`` process (keyed with ``key_file``); their URLs."""
    port = free_udp_port_block(2)
    args = [f"--param={k}={v}" for k, v in mock_params("px4", speedup).items()]
    if key_file is not None:
        args += ["--signing-key", str(key_file)]
    with subprocess.Popen(
        [
            sys.executable,
            "-m",
            "mock_vehicles.cli",
            "--speedup",
            str(speedup),
            "--out",
            f"udpout:127.0.0.1:{port}",
            *args,
        ],
        stdout=subprocess.DEVNULL,
    ) as mock:
        try:
            yield [f"udpin:127.0.0.1:{port + i}" for i in range(2)]
        finally:
            mock.terminate()


def fly(
    config: MissionConfig, speedup: float, log_dir: Path, key_file: Path | None
) -> dict[str, list[float]]:
    """One mission, signed if ``key_file``: step latencies, CPU per vehicle, wall time."""
    v = config.vehicles
    gs = dataclasses.replace(config.ground_station, signing_key=str(key_file or ""))
    with mock_process(speedup, key_file) as (low, high):
        config = config.replace(
            ground_station=gs,
            vehicles=dataclasses.replace(
                v,
                low=dataclasses.replace(v.low, url=low),
                high=dataclasses.replace(v.high, url=high),
            ),
        )
        cpu, wall = time.process_time(), time.perf_counter()
        summary = run_mission(config, log_dir=log_dir, speedup=speedup)
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    steps = load_run(summary["run_dir"])[0].steps
    return {
        "setpoint_latency_ms": [r.setpoint_latency_ms for r in steps],
        "cpu_percent_per_vehicle": [100 * cpu / wall / 2],
        "mission_wall_s": [wall],
    }


def frame_costs_us(n: int = 20000) -> tuple[float, float]:
    """Microseconds to sign one setpoint frame, and to check one signed frame."""
    signing = Signing(passphrase_key(PASSPHRASE))
    mav = mavlink2.MAVLink(None, 255, 190)
    frame = mav.set_position_target_local_ned_encode(
        0, 1, 1, 1, 0x0DF8, 1, 2, -3, 0, 0, 0, 0, 0, 0, 0, 0
    ).pack(mav)
    t0 = time.perf_counter()
    signed = [signing.sign(frame) for _ in range(n)]
    sign_us = (time.perf_counter() - t0) / n * 1e6
    checker = Signing(signing.key)
    t0 = time.perf_counter()
    for f in signed:
        checker.check(f)
    return sign_us, (time.perf_counter() - t0) / n * 1e6


def main() -> int:
    """Fly the rounds and print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="complex_01", help="a bundled thesis config")
    parser.add_argument("--speedup", type=float, default=50.0, help="the mocks' speedup")
    parser.add_argument("--rounds", type=int, default=3, help="missions per side")
    args = parser.parse_args()
    figures: dict[bool, dict[str, list[float]]] = {False: {}, True: {}}
    with tempfile.TemporaryDirectory() as d:
        key_file = Path(d) / "bench.key"
        key_file.write_text(PASSPHRASE + "\n")
        config = load_config(CONFIGS / f"{args.config}.toml")
        for signed in [False, True] * args.rounds:
            run = fly(config, args.speedup, Path(d), key_file if signed else None)
            for k, values in run.items():
                figures[signed].setdefault(k, []).extend(values)
    print(f"{args.config}, PX4 mocks at speedup {args.speedup:g}, {args.rounds} missions each")
    for signed in (False, True):
        print("signed (key on both sides)" if signed else "unsigned")
        for k, values in figures[signed].items():
            print(
                f"{k:>24}  median {statistics.median(values):8.3f}  "
                f"max {max(values):8.3f}  n {len(values)}"
            )
    sign_us, check_us = frame_costs_us()
    print(f"one frame: sign {sign_us:.1f} us, check {check_us:.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
