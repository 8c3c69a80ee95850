"""D* Lite's per-step time against a search from scratch, on a large maze.

    python benchmarks/dstar_lite.py [--size 1024] [--steps 2000] [--every 100] [--radius 5]

Flies D* Lite through a seeded maze with dead ends (``coopnav generate maze``) and times
each step's incremental update (new cells applied, ComputeShortestPath). Every
``--every`` steps it also times, on the same knowledge and from the same cell, (a) a
fresh D* Lite search, i.e. a backward A* from scratch with the same heuristic and code,
and (b) scipy's C Dijkstra on a freshly built graph (the thesis planner's search), and
prints the ratios of the means. Allocation of the fresh search's arrays is not timed.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import tomllib

from coopnav_mav.config import parse_config
from coopnav_mav.generate import generate
from coopnav_mav.grid import KnownMap
from coopnav_mav.planning.base import Problem
from coopnav_mav.planning.dstar_lite import DStarLitePlanner
from coopnav_mav.planning.support import passable_weights, weighted_graph


def main() -> int:
    """Run the benchmark and print one line per measurement."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--every", type=int, default=100)
    parser.add_argument("--radius", type=int, default=5)
    args = parser.parse_args()

    t0 = time.perf_counter()
    config = parse_config(tomllib.loads(generate("maze", args.seed, args.size)))
    grid = config.grid
    print(
        f"maze {grid.width} x {grid.height} (seed {args.seed}), r = {args.radius}, "
        f"built in {time.perf_counter() - t0:.1f} s"
    )
    problem = Problem(grid, config.start, config.target)
    planner = DStarLitePlanner(problem)
    known = KnownMap(grid.width, grid.height)
    at = config.start
    steps: list[float] = []
    sampled: list[float] = []
    fresh: list[float] = []
    scipy_fresh: list[float] = []
    expanded_step: list[int] = []
    expanded_fresh: list[int] = []
    for step in range(args.steps):
        known.reveal(at, args.radius)
        before = planner.search.expanded
        t = time.perf_counter()
        planner.observe(known, at)
        nxt = planner.search.next_cell()
        steps.append(time.perf_counter() - t)
        if step and step % args.every == 0:
            sampled.append(steps[-1])
            expanded_step.append(planner.search.expanded - before)
            again = DStarLitePlanner(problem)
            t = time.perf_counter()
            again.observe(known, at)
            fresh.append(time.perf_counter() - t)
            expanded_fresh.append(again.search.expanded)
            assert abs(again.search.cost() - planner.search.cost()) <= 1e-6 * planner.search.cost()
            t = time.perf_counter()
            graph = weighted_graph(problem, passable_weights(problem, known.mask))
            graph.distances(grid.index(at))
            scipy_fresh.append(time.perf_counter() - t)
        if nxt is None or at == config.target:
            break
        at = grid.coord(nxt)
    ms = 1000.0
    inc_all = statistics.mean(steps[1:])
    inc = statistics.mean(sampled)
    print(f"{len(steps)} steps; first (full) search {steps[0] * ms:.0f} ms")
    print(
        f"incremental step: mean {inc_all * ms:.2f} ms over all steps after the first, "
        f"{inc * ms:.2f} ms at the {len(sampled)} sampled steps "
        f"(median {statistics.median(sampled) * ms:.2f} ms, "
        f"{statistics.mean(expanded_step):.0f} vertices expanded)"
    )
    print(
        f"fresh D* Lite / A* at the sampled steps: mean {statistics.mean(fresh) * ms:.1f} ms "
        f"({statistics.mean(expanded_fresh):.0f} vertices expanded)"
    )
    print(
        f"scipy Dijkstra from scratch at the sampled steps: "
        f"mean {statistics.mean(scipy_fresh) * ms:.1f} ms"
    )
    print(f"ratio fresh A* / incremental (sampled steps): {statistics.mean(fresh) / inc:.1f}x")
    print(
        f"ratio scipy Dijkstra / incremental (sampled steps): "
        f"{statistics.mean(scipy_fresh) / inc:.1f}x"
    )
    print(f"ratio fresh A* / incremental (all steps): {statistics.mean(fresh) / inc_all:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
