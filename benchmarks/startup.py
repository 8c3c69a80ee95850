"""How long ``coopnav`` takes to start: ``coopnav --help`` and ``coopnav sim`` of a 16 x 16
thesis map, each the median wall time of several fresh processes minus the median of a bare
``python -c pass`` (the interpreter and site start-up every command pays).

    nice -n 19 python benchmarks/startup.py              # 15 runs each, complex_01
    python benchmarks/startup.py --runs 31 --config dead_end_2

Goals (issue 14, on the 2-core machine): --help within 0.15 s, sim within 0.3 s. Runs of the
three commands interleave, so drift on a shared machine hits all three alike. The commands
run as an installed ``coopnav`` does after its first run: with bytecode caches (written by
the warm-up run even where ``PYTHONDONTWRITEBYTECODE`` is set). It also lists which of the
heavy libraries each command imported (none for --help; numpy alone for sim: the planner
searches graphs this small without scipy, see ``SMALL_GRAPH`` in planning/graph.py).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
THESIS = ROOT / "mission_configs" / "thesis"
HEAVY = ("numpy", "scipy", "matplotlib", "networkx", "pymavlink", "mavsdk", "PIL", "tqdm")
GOALS = {"--help": 0.15, "sim": 0.3}
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def wall(argv: list[str]) -> float:
    """Seconds from spawning ``argv`` to its exit (output discarded; it must succeed)."""
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, env=ENV)
    return time.perf_counter() - t0


def imported(argv: list[str]) -> list[str]:
    """The heavy libraries the ``coopnav`` command ``argv`` (after ``-m coopnav_mav.cli``)
    imports, from ``python -X importtime``."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "coopnav_mav.cli", *argv],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    names = {line.rsplit("|", 1)[-1].strip().split(".")[0] for line in proc.stderr.splitlines()}
    return [h for h in HEAVY if h in names]


def main() -> None:
    """Time the commands and print one line each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="processes per command")
    parser.add_argument("--config", default="complex_01", help="a 16 x 16 thesis map")
    args = parser.parse_args()
    coopnav = [sys.executable, "-m", "coopnav_mav.cli"]
    commands = {
        "bare": [sys.executable, "-c", "pass"],
        "--help": [*coopnav, "--help"],
        "sim": [*coopnav, "sim", str(THESIS / f"{args.config}.toml")],
        "numpy": [sys.executable, "-c", "import numpy"],
    }
    for argv in commands.values():
        wall(argv)  # warm the file cache and write the bytecode caches
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(args.runs):
        for name, argv in commands.items():
            times[name].append(wall(argv))
    bare = statistics.median(times["bare"])
    print(f"bare python -c pass: {bare * 1000:.0f} ms (median of {args.runs})")
    for name in GOALS:
        extra = statistics.median(times[name]) - bare
        verdict = "within" if extra <= GOALS[name] else "ABOVE"
        heavy = imported(commands[name][3:]) or ["none"]
        print(
            f"coopnav {name}: {extra * 1000:.0f} ms over bare python ({verdict} the "
            f"{GOALS[name] * 1000:.0f} ms goal; imports {', '.join(heavy)})"
        )
    floor = statistics.median(times["numpy"]) - bare
    print(f"of which import numpy alone: {floor * 1000:.0f} ms")


if __name__ == "__main__":
    main()
