"""What MAVLink 2 signing costs the ground station: the same mock mission flown with and
without a key, compared on the step cycle's ``setpoint_latency_ms`` (from ``mission.jsonl``)
and on the ground-station process's CPU time per wall second of flight; plus what signing
one outgoing frame and checking one incoming frame cost.

    python benchmarks/signing.py                       # simple_example, 3 rounds, speedup 50
    python benchmarks/signing.py --config complex_01 --rounds 4 --autopilot ardupilot

The mocks run in their own process (``coopnav-mock``, keyed in the signed rounds), so the
CPU time measured is the ground station's alone. Rounds alternate (off, on, off, ...) so
drift on a shared machine hits both.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.logs import read_records
from coopnav_mav.mavlink.signing import Signing, passphrase_key
from coopnav_mav.mission.run import mock_params, run_mission
from mock_vehicles import free_udp_port_block

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"
PASSPHRASE = "benchmark passphrase"


def fly(config: MissionConfig, log_dir: Path, key_file: Path | None) -> dict[str, list[float]]:
    """One mission against a mock process; its step latencies and the CPU share it took."""
    gs = config.ground_station
    port = free_udp_port_block(2)
    params = [f"--param={k}={v}" for k, v in
              mock_params(config.vehicles.autopilot, gs.speedup).items()]
    mock = subprocess.Popen(
        [sys.executable, "-m", "mock_vehicles.cli", "--count", "2", "--autopilot",
         config.vehicles.autopilot, "--speedup", str(gs.speedup), "--out",
         f"udpout:127.0.0.1:{port}", "--home", ",".join(map(str, config.world.home)),
         *params, *(["--signing-key", str(key_file)] if key_file else [])],
        stdout=subprocess.DEVNULL)
    v = config.vehicles
    urls = (f"udpin:127.0.0.1:{port}", f"udpin:127.0.0.1:{port + 1}")
    config = config.replace(
        vehicles=dataclasses.replace(v, low=dataclasses.replace(v.low, url=urls[0]),
                                     high=dataclasses.replace(v.high, url=urls[1])),
        ground_station=dataclasses.replace(gs, signing_key=str(key_file or "")))
    try:
        cpu, wall = time.process_time(), time.monotonic()
        summary = run_mission(config, log_dir=log_dir, speedup=gs.speedup)
        cpu, wall = time.process_time() - cpu, time.monotonic() - wall
    finally:
        mock.terminate()
        mock.wait(timeout=10)
    records, _ = read_records(Path(summary["run_dir"]) / "mission.jsonl")
    steps = [r for r in records if r["type"] == "step"]
    return {"setpoint_latency_ms": [r["setpoint_latency_ms"] for r in steps],
            "cpu_percent": [100 * cpu / wall], "mission_wall_s": [wall]}


def frame_costs_us(n: int = 20000) -> tuple[float, float]:
    """Microseconds to sign one setpoint frame, and to check one signed frame."""
    signing = Signing(passphrase_key(PASSPHRASE))
    mav = mavlink2.MAVLink(None, 255, 190)
    frame = mav.set_position_target_local_ned_encode(
        0, 1, 1, 1, 0x0DF8, 1, 2, -3, 0, 0, 0, 0, 0, 0, 0, 0).pack(mav)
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
    parser.add_argument("--config", default="simple_example")
    parser.add_argument("--rounds", type=int, default=3, help="missions per side")
    parser.add_argument("--speedup", type=float, default=50.0)
    parser.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4")
    args = parser.parse_args()
    config = load_config(CONFIGS / f"{args.config}.toml")
    config = config.replace(
        vehicles=dataclasses.replace(config.vehicles, autopilot=args.autopilot),
        ground_station=dataclasses.replace(config.ground_station, speedup=args.speedup))
    figures: dict[bool, dict[str, list[float]]] = {False: {}, True: {}}
    with tempfile.TemporaryDirectory() as d:
        key_file = Path(d) / "bench.key"
        key_file.write_text(PASSPHRASE + "\n")
        for i in range(2 * args.rounds):
            signed = bool(i % 2)
            for k, v in fly(config, Path(d), key_file if signed else None).items():
                figures[signed].setdefault(k, []).extend(v)
    print(f"{args.config}, {args.autopilot} mocks at speedup {args.speedup:g}, "
          f"{args.rounds} missions each")
    for signed in (False, True):
        print("signed (key on both sides)" if signed else "unsigned")
        for k, values in figures[signed].items():
            print(f"{k:>20}  median {statistics.median(values):8.3f}  "
                  f"max {max(values):8.3f}  n {len(values)}")
    sign_us, check_us = frame_costs_us()
    print(f"one frame: sign {sign_us:.1f} us, check {check_us:.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
