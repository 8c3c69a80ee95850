"""What MAVLink 2 signing costs the ground station: the same mock mission flown with and
without a key, compared on the step cycle's ``setpoint_latency_ms`` (from ``mission.jsonl``)
and on the ground-station process's CPU time per wall second per vehicle; plus what signing
one outgoing frame and checking one incoming frame cost.

    python benchmarks/signing.py                       # complex_01, 3 rounds, speedup 50
    python benchmarks/signing.py --config simple_example --rounds 4 --speedup 10

The PX4 mocks run in their own process (``benchmarks/mission.py``'s ``fly_external``, keyed
with ``--signing-key`` in the signed rounds), so the CPU time is the ground station's alone.
Rounds alternate (off, on, off, ...) so drift on a shared machine hits both.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

from mission import fly_external  # benchmarks/mission.py
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.config import load_config
from coopnav_mav.mavlink.signing import Signing, passphrase_key

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"
PASSPHRASE = "benchmark passphrase"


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
    parser.add_argument("--config", default="complex_01")
    parser.add_argument("--rounds", type=int, default=3, help="missions per side")
    parser.add_argument("--speedup", type=float, default=50.0)
    args = parser.parse_args()
    config = load_config(CONFIGS / f"{args.config}.toml")
    figures: dict[bool, dict[str, list[float]]] = {False: {}, True: {}}
    with tempfile.TemporaryDirectory() as d:
        key_file = Path(d) / "bench.key"
        key_file.write_text(PASSPHRASE + "\n")
        for i in range(2 * args.rounds):
            signed = bool(i % 2)
            gs = dataclasses.replace(config.ground_station,
                                     signing_key=str(key_file) if signed else "")
            run = fly_external(config.replace(ground_station=gs), args.speedup, Path(d),
                               ["--signing-key", str(key_file)] if signed else [])
            side = figures[signed]
            side.setdefault("setpoint_latency_ms", []).extend(run["latency_ms"])
            side.setdefault("cpu_percent_per_vehicle", []).append(100 * run["cpu_per_vehicle"])
            side.setdefault("mission_wall_s", []).append(run["wall_s"])
    print(f"{args.config}, PX4 mocks at speedup {args.speedup:g}, {args.rounds} missions each")
    for signed in (False, True):
        print("signed (key on both sides)" if signed else "unsigned")
        for k, values in figures[signed].items():
            print(f"{k:>24}  median {statistics.median(values):8.3f}  "
                  f"max {max(values):8.3f}  n {len(values)}")
    sign_us, check_us = frame_costs_us()
    print(f"one frame: sign {sign_us:.1f} us, check {check_us:.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
