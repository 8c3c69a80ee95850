"""Benchmark of mock_vehicles: CPU share of N vehicles at default rates, and the top speedup.

Run: .venv/bin/python benchmarks/mock_fleet.py [--seconds S]
"""

from __future__ import annotations

import argparse
import os
import socket
import time
from contextlib import ExitStack

from mock_vehicles import Fleet, free_udp_port_block

FLEET_SIZES = (2, 8, 32)
SPEEDUPS = (25, 50, 100, 200, 400, 800, 1600)
ON_SCHEDULE = 0.98  # simulated time must keep up to this share of speedup x wall time


def _run(count: int, speedup: float, seconds: float) -> tuple[float, float]:
    """(CPU share of one core, simulated/scheduled time ratio) of a fleet sending to sinks."""
    base = free_udp_port_block(count)
    with ExitStack() as stack:
        for i in range(count):  # a bound, never-read socket per vehicle: datagrams are real
            sink = stack.enter_context(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))
            sink.bind(("127.0.0.1", base + i))
        fleet = stack.enter_context(Fleet(count=count, speedup=speedup, base_port=base))
        time.sleep(0.3)  # past start-up
        wall0, cpu0, sim0 = time.monotonic(), time.process_time(), fleet.sim_time
        time.sleep(seconds)
        wall, cpu, sim = time.monotonic() - wall0, time.process_time() - cpu0, fleet.sim_time - sim0
    return cpu / wall, sim / (speedup * wall)


def main() -> None:
    """Print CPU share per fleet size and the highest on-schedule speedup for two vehicles."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="wall seconds per run")
    args = parser.parse_args()
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"{os.cpu_count()} CPUs, load average {load} (a busy machine lowers the speedup figure)")
    print(f"CPU share at speedup 1, default telemetry rates ({args.seconds:g} s each):")
    for count in FLEET_SIZES:
        cpu, _ = _run(count, 1.0, args.seconds)
        print(f"  {count:3d} vehicles: {100 * cpu:5.1f} % of one core")
    print("Speedup for 2 vehicles (simulated / scheduled time):")
    best = None
    for speedup in SPEEDUPS:
        cpu, ratio = _run(2, speedup, min(args.seconds, 2.0))
        print(f"  speedup {speedup:5d}: {ratio:5.3f} on schedule, {100 * cpu:5.1f} % CPU")
        if ratio < ON_SCHEDULE:
            break
        best = speedup
    print(f"Highest speedup on schedule for 2 vehicles: {best}")


if __name__ == "__main__":
    main()
