"""Check the thesis's claims against our runs: prints the measured column of
docs/thesis-reproduction.md as Markdown.

Run: ``.venv/bin/python benchmarks/thesis_claims.py [--work runs/repro]``. It sweeps the
thesis's simple and complex environments and our ten generated simple maps in both graph
modes at free-space thresholds 1 and 4 (the CSVs land in ``--work``), then evaluates each
claim per mode. "Optimal" means time at most the minimum time (to 1e-9); "converged at
r" means optimal at r and at every larger radius tested.
"""

from __future__ import annotations

import argparse
import itertools
from collections import defaultdict
from pathlib import Path

from coopnav_mav.cli.common import save_maps
from coopnav_mav.config import load_config
from coopnav_mav.families import generate_maps
from coopnav_mav.grid import KnownMap
from coopnav_mav.planning import Problem, ThesisPlanner
from coopnav_mav.sim import simulate
from coopnav_mav.sweep import make_tasks, run_sweep

ROOT = Path(__file__).resolve().parents[1]
THESIS = ROOT / "mission_configs" / "thesis"
GENERATED = sorted((ROOT / "mission_configs" / "generated" / "simple").glob("*.toml"))
THESIS_SIMPLE = [
    THESIS / f"{n}.toml"
    for n in ("simple_example", "simple_ref_01", "simple_ref_02", "simple_ref_03")
]
COMPLEX = [THESIS / f"complex_{i:02d}.toml" for i in range(1, 11)]
MODES = [(g, t) for g in ("known", "true-map") for t in (1, 4)]
FIG3_2 = {(3, 6), (4, 11), (7, 11), (9, 11), (9, 9), (9, 5), (5, 5)}

Curves = dict[tuple[str, int], dict[str, list[tuple[int, float, float]]]]


def curves(paths: list[Path], radii: range, out: Path) -> Curves:
    """(graph, threshold) -> config stem -> [(r, time, optimal_time)] from a sweep."""
    tasks = make_tasks(paths, list(radii), [None], ["known", "true-map"], [1, 4])
    result: Curves = defaultdict(lambda: defaultdict(list))
    for row in run_sweep(tasks, out, jobs=2):
        key = (row["graph"], int(row["free_space_threshold"]))
        result[key][Path(row["config"]).stem].append(
            (int(row["radius"]), float(row["time"]), float(row["optimal_time"]))
        )
    return result


def optimal(point: tuple[int, float, float]) -> bool:
    """Whether a run took the minimum time (or less: see the doc on boundary cells)."""
    return point[1] <= point[2] + 1e-9


def converged_at(curve: list[tuple[int, float, float]]) -> int | None:
    """The smallest radius from which every run is optimal."""
    for i, point in enumerate(curve):
        if all(optimal(p) for p in curve[i:]):
            return point[0]
    return None


def increases(curve: list[tuple[int, float, float]]) -> int:
    """How often the time rises from one radius to the next."""
    return sum(b[1] > a[1] + 1e-9 for a, b in itertools.pairwise(curve))


def dead_end_depth(graph: str, threshold: int, radius: int) -> int:
    """How many cells environment 1's vehicle flies into its dead end (rows y = 6..8,
    entered from the x = 1 corridor)."""
    c = load_config(THESIS / "complex_01.toml").replace(
        radius=radius, graph=graph, free_space_threshold=threshold
    )
    return max((x - 1 for x, y in simulate(c).path if 6 <= y <= 8), default=0)


def simple_summary(name: str, data: dict[str, list[tuple[int, float, float]]]) -> str:
    """One line on a set of simple environments."""
    n = len(data)
    at6 = sum(optimal(next(p for p in c if p[0] == 6)) for c in data.values())
    by6 = sum((converged_at(c) or 99) <= 6 for c in data.values())
    every = sum(all(optimal(p) for p in c) for c in data.values())
    bumps = sum(increases(c) > 0 for c in data.values())
    return (
        f"{name}: optimal at r = 6 in {at6}/{n}, converged by r = 6 in {by6}/{n}, "
        f"optimal at every r in {every}/{n}, a temporary increase in {bumps}/{n}"
    )


def main() -> None:
    """Run the sweeps and print the measured results per mode."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--work", type=Path, default=Path("runs/repro"))
    work = p.parse_args().work
    c = load_config(THESIS / "fig3_1.toml")
    for t in (4, 1):
        known = KnownMap(c.grid.width, c.grid.height)
        known.reveal(c.start, c.radius)
        planner = ThesisPlanner(Problem(c.grid, c.start, c.target, t))
        pois = {c.grid.coord(i) for i in planner.pois(known)}
        print(
            f"Fig. 3.2, threshold {t}: {len(pois)} POIs, equal to the thesis's set: "
            f"{pois == FIG3_2}; extra {sorted(pois - FIG3_2)}, missing "
            f"{sorted(FIG3_2 - pois)}"
        )
    simple = curves(THESIS_SIMPLE + GENERATED, range(3, 11), work / "simple.csv")
    simple200 = save_maps(generate_maps("simple", 1, 200, 10), work / "simple200")
    batch = curves(simple200, range(3, 11), work / "simple200.csv")
    complex_ = curves([*COMPLEX, THESIS / "dead_end_2.toml"], range(3, 17), work / "complex.csv")
    for graph, t in MODES:
        s = simple[(graph, t)]
        print(f"\n### graph {graph}, threshold {t}")
        print(
            "- "
            + simple_summary(
                "thesis simple maps", {k: v for k, v in s.items() if not k.startswith("simple_10")}
            )
        )
        print(
            "- "
            + simple_summary(
                "generated simple maps", {k: v for k, v in s.items() if k.startswith("simple_10")}
            )
        )
        print("- " + simple_summary("200 generated simple maps (seeds 1-200)", batch[(graph, t)]))
        cx = complex_[(graph, t)]
        conv = {k: converged_at(v) for k, v in sorted(cx.items())}
        print(
            "- complex converged at r: "
            + ", ".join(f"{k.removeprefix('complex_')}: {v}" for k, v in conv.items())
        )
        print(
            "- env 1 dead-end depth at r = 5, 7, 8, 16: "
            + ", ".join(str(dead_end_depth(graph, t, r)) for r in (5, 7, 8, 16))
        )


if __name__ == "__main__":
    main()
