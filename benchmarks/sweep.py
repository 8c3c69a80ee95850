"""The scale-out benchmark: 1,000 generated maps (10 x 10 up to 128 x 128) x 4 radii.

Run: ``.venv/bin/python benchmarks/sweep.py [--jobs 2] [--work runs/bench]``. Generates
the maps (seeded), runs the sweep with timing columns, and prints wall time, throughput
and a per-(kind, size) summary as a Markdown table for docs/thesis-reproduction.md.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections import defaultdict
from pathlib import Path

from coopnav_mav.cli.common import save_maps
from coopnav_mav.families import generate_maps
from coopnav_mav.sweep import make_tasks, run_sweep

MIX = (
    ("simple", 10, 200),
    ("maze", 17, 100),
    ("maze", 33, 100),
    ("rects", 32, 150),
    ("rects", 64, 100),
    ("rects", 128, 60),
    ("city", 32, 150),
    ("city", 64, 100),
    ("city", 128, 40),
)
RADII = (3, 4, 6, 8)
MAX_STEPS = 4000


def main() -> None:
    """Generate, sweep, report."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--work", type=Path, default=Path("runs/bench"))
    args = p.parse_args()
    t0 = time.perf_counter()
    paths = [
        path
        for kind, size, count in MIX
        for path in save_maps(generate_maps(kind, 1, count, size), args.work / "maps")
    ]
    t1 = time.perf_counter()
    tasks = make_tasks(paths, RADII, [None], [None], [None], MAX_STEPS)
    out = args.work / "results.csv"
    out.unlink(missing_ok=True)
    rows = run_sweep(tasks, out, jobs=args.jobs, timing=True, progress=True)
    t2 = time.perf_counter()
    print(
        f"{len(paths)} maps generated in {t1 - t0:.1f} s; {len(rows)} runs with "
        f"--jobs {args.jobs} in {t2 - t1:.1f} s = {len(rows) / (t2 - t1):.2f} runs/s "
        f"({os.cpu_count()} CPUs)"
    )
    groups: dict[tuple[str, int], list[dict[str, str]]] = defaultdict(list)
    for r in rows:
        groups[(Path(r["config"]).name.split("_")[0], int(r["width"]))].append(r)
    print(
        "\n| kind | size | runs | reached | median ratio | max ratio | median steps "
        "| mean ms/step | mean s/run |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for (kind, size), rs in sorted(groups.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        ok = [r for r in rs if r["reached"] == "True"]
        ratios = [float(r["ratio"]) for r in ok]
        print(
            f"| {kind} | {size} | {len(rs)} | {len(ok)} | "
            f"{statistics.median(ratios):.3f} | {max(ratios):.2f} | "
            f"{statistics.median(int(r['steps']) for r in rs):.0f} | "
            f"{statistics.mean(float(r['ms_per_step']) for r in rs):.2f} | "
            f"{statistics.mean(float(r['wall_ms']) for r in rs) / 1000:.2f} |"
        )


if __name__ == "__main__":
    main()
