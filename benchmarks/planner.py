"""Planner speed: per-step planning time by map size, and the thesis's 140-run batch.

Run: ``python benchmarks/planner.py`` (add ``--quick`` to skip the 1024 x 1024 map).
Prints median and p95 per-step time of the thesis planner (known-map graph) on 16 x 16
(r = 3, 8), a random 256 x 256 map (r = 8) and a random 1024 x 1024 map (r = 16), every
step of each run (the known map, and so the graph, grows as a run goes on), and the
whole-run time of the 10 complex environments x r = 3..16 on one core.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from coopnav_mav.config import ConfigError, MissionConfig, load_config, validated
from coopnav_mav.grid import GridMap, Obstacle
from coopnav_mav.sim import GridMission, simulate

THESIS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"
WHOLE_RUN = 100_000
"""More steps than any run here takes: time every step to the end."""


def random_map(size: int, density: float, seed: int) -> MissionConfig:
    """A size x size map of random rectangles covering about ``density`` of it, corner to
    corner; the first seed from ``seed`` on whose map has a feasible path."""
    rng = np.random.default_rng(seed)
    while True:
        obstacles: list[Obstacle] = []
        taken = np.zeros((size, size), dtype=bool)
        while taken.mean() < density:
            w, h = rng.integers(1, max(2, size // 16), size=2)
            x, y = rng.integers(1, size - int(w) + 2), rng.integers(1, size - int(h) + 2)
            if not taken[y - 1 : y - 1 + h, x - 1 : x - 1 + w].any():
                taken[y - 1 : y - 1 + h, x - 1 : x - 1 + w] = True
                obstacles.append(Obstacle((int(x), int(y)), int(w), int(h)))
        taken[0, 0] = taken[-1, -1] = False
        kept = [o for o in obstacles if (1, 1) not in o.cells() and (size, size) not in o.cells()]
        try:
            return validated(
                MissionConfig(
                    f"random{size}", GridMap.from_obstacles(size, size, kept), (1, 1), (size, size)
                )
            )
        except ConfigError:
            seed += 1
            rng = np.random.default_rng(seed)


def step_times(config: MissionConfig, max_steps: int) -> list[float]:
    """Wall time of each planning step of one run (at most ``max_steps`` steps)."""
    mission = GridMission(config)
    mission.observe(config.start)
    out = []
    while len(out) < max_steps:
        t0 = time.perf_counter()
        rec = mission.plan()
        if rec is None:  # at the target: no planning done
            break
        out.append(time.perf_counter() - t0)
        if rec.next_cell is None:
            break
        mission.advance(rec.next_cell)
        mission.observe(rec.next_cell)
    return out


def report(label: str, times: list[float]) -> None:
    """One line: median and p95 per-step time in ms."""
    ms = sorted(t * 1e3 for t in times)
    p95 = ms[min(len(ms) - 1, int(0.95 * len(ms)))]
    print(
        f"{label:32s} steps {len(ms):5d}   median {statistics.median(ms):8.3f} ms   "
        f"p95 {p95:8.3f} ms",
        flush=True,
    )


def main() -> None:
    """Print every figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 1024 x 1024 map")
    args = parser.parse_args()

    complex_ = [load_config(p) for p in sorted(THESIS.glob("complex_*.toml"))]
    for r in (3, 8):
        report(
            f"16 x 16 complex maps, r = {r}",
            [t for c in complex_ for t in step_times(c.replace(radius=r), 10_000)],
        )
    report(
        "256 x 256 random, r = 8", step_times(random_map(256, 0.2, 1).replace(radius=8), WHOLE_RUN)
    )
    if not args.quick:
        times = step_times(random_map(1024, 0.2, 1).replace(radius=16), WHOLE_RUN)
        report("1024 x 1024 random, r = 16", times)
        report("  its first 300 steps", times[:300])
        report("  the steps after", times[300:])

    t0 = time.process_time()
    runs = [simulate(c.replace(radius=r)) for c in complex_ for r in range(3, 17)]
    cpu = time.process_time() - t0
    print(
        f"10 complex maps x r = 3..16: {len(runs)} runs, {sum(r.steps for r in runs)} steps, "
        f"{cpu:.2f} s CPU on one core ({len(runs) / cpu:.0f} runs/s); all reached: "
        f"{all(r.reached for r in runs)}"
    )


if __name__ == "__main__":
    sys.exit(main())
