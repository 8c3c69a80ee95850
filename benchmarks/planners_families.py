"""The evaluation families of docs/planners.md: every planner on development and held-out
seeds, per family and radius: mean time / optimal, p95, reach rate.

    nice -n 19 python benchmarks/planners_families.py --out runs/families.csv
    python benchmarks/planners_families.py --report runs/families.csv   (tables + figures)
    nice -n 19 python benchmarks/planners_families.py --convergence   (complex maps)

One process, in-process simulation (no sweep workers). Each run is capped at CAP x the
optimal number of moves; a capped run counts as not reached and enters the ratio with the
time flown so far (a lower bound of its real ratio).
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
import tomllib
from collections import defaultdict
from pathlib import Path

import matplotlib.pyplot as plt

from coopnav_mav.config import MissionConfig, load_config, parse_config
from coopnav_mav.families import FAMILIES, SPLITS, family_map
from coopnav_mav.planning import PLANNERS, Problem
from coopnav_mav.sim import reference, simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planners_suite import p95

ROOT = Path(__file__).resolve().parent.parent
CAP = 5
DEFAULT_PLANNERS = (
    "thesis",
    "poi-lookahead",
    "dstar-lite",
    "optimistic",
    "learned",
    "scout-thesis",
    "scout-dstar-lite",
    "scout-optimistic",
    "scout-learned",
)
FIELDS = (
    "family",
    "split",
    "map",
    "planner",
    "radius",
    "reached",
    "ratio",
    "cost_ratio",
    "steps",
    "ms",
)


def run(families: list[str], planners: list[str], splits: list[str]) -> list[dict[str, str]]:
    """Fly every (family, split, seed, radius, planner); one row each."""
    rows = []
    for name in families:
        fam = FAMILIES[name]
        for split in splits:
            for seed in fam.seeds(split):
                stem, text = family_map(name, seed)
                base = parse_config(tomllib.loads(text))
                ref = reference(
                    base.grid, base.start, base.target, Problem(base.grid, base.start, base.target)
                )
                base = base.replace(max_steps=CAP * len(ref.optimal_path))
                for radius in fam.radii:
                    for planner in planners:
                        t0 = time.perf_counter()
                        res = simulate(base.replace(planner=planner, radius=radius))
                        rows.append(
                            {
                                "family": name,
                                "split": split,
                                "map": stem,
                                "planner": planner,
                                "radius": str(radius),
                                "reached": str(res.reached),
                                "ratio": f"{res.ratio:.6f}",
                                "cost_ratio": f"{res.cost / ref.optimal_cost:.6f}",
                                "steps": str(res.steps),
                                "ms": f"{1e3 * (time.perf_counter() - t0):.1f}",
                            }
                        )
    return rows


def tables(rows: list[dict[str, str]]) -> str:
    """Markdown: one table per family and split, a row per planner, columns per radius
    (mean / p95 / reach %), then all radii together."""
    groups: dict[tuple[str, str], dict[tuple[str, str], list[dict[str, str]]]] = defaultdict(
        lambda: defaultdict(list)
    )
    for r in rows:
        groups[(r["family"], r["split"])][(r["planner"], r["radius"])].append(r)
        groups[(r["family"], r["split"])][(r["planner"], "all")].append(r)
    out = []
    for (family, split), cells in sorted(
        groups.items(), key=lambda kv: (list(FAMILIES).index(kv[0][0]), SPLITS.index(kv[0][1]))
    ):
        radii = [*sorted({k[1] for k in cells if k[1] != "all"}, key=int), "all"]
        planners = [p for p in PLANNERS if any(k[0] == p for k in cells)]
        maps = len({r["map"] for rs in cells.values() for r in rs})
        out.append(f"#### {family}, {split} ({maps} maps)\n")
        out.append(
            "| planner | "
            + " | ".join(f"r = {r}" if r != "all" else "all r" for r in radii)
            + " | cost, all r |"
        )
        out.append("|---|" + "---|" * (len(radii) + 1))
        for p in planners:
            cols = []
            for radius in radii:
                rs = cells.get((p, radius), [])
                if not rs:
                    cols.append("")
                    continue
                ratios = [float(r["ratio"]) for r in rs]
                reach = 100 * sum(r["reached"] == "True" for r in rs) / len(rs)
                cols.append(f"{sum(ratios) / len(ratios):.3f} / {p95(ratios):.3f} / {reach:.0f} %")
            costs = [float(r["cost_ratio"]) for r in cells[(p, "all")]]
            out.append(f"| {p} | " + " | ".join(cols) + f" | {sum(costs) / len(costs):.3f} |")
        out.append("")
    return "\n".join(
        [
            "Each cell: mean time / optimal, p95, reached; last column: mean cost / "
            "optimal cost.\n",
            *out,
        ]
    )


def figure(rows: list[dict[str, str]], out: Path) -> None:
    """Mean time / optimal per family (x) and planner (bars), dev and held-out panels."""
    families = [f for f in FAMILIES if any(r["family"] == f for r in rows)]
    planners = [p for p in PLANNERS if any(r["planner"] == p for r in rows)]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4), sharey=True)
    width = 0.8 / max(1, len(planners))
    for ax, split in zip(axes, SPLITS, strict=True):
        for i, p in enumerate(planners):
            means = []
            for f in families:
                rs = [
                    float(r["ratio"])
                    for r in rows
                    if r["family"] == f and r["split"] == split and r["planner"] == p
                ]
                means.append(sum(rs) / len(rs) if rs else 0.0)
            ax.bar([k + i * width for k in range(len(families))], means, width, label=p)
        ax.set_xticks([k + 0.4 - width / 2 for k in range(len(families))], families)
        ax.set_ylim(1.0, None)
        ax.set_title(f"{split} seeds, all radii")
        ax.grid(alpha=0.3, axis="y")
    axes[0].set_ylabel("mean time / optimal time")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def paths_figure(base: MissionConfig, planners: tuple[str, ...], radius: int, out: Path) -> None:
    """The low (and, where it scouts, the high) vehicle's path of each planner on one map."""
    fig, axes = plt.subplots(1, len(planners), figsize=(5 * len(planners), 5))
    for ax, p in zip(axes, planners, strict=True):
        res = simulate(base.replace(planner=p, radius=radius))
        ax.imshow(
            base.grid.types,
            origin="lower",
            cmap="Greys",
            vmin=0,
            vmax=2,
            extent=(0.5, base.grid.width + 0.5, 0.5, base.grid.height + 0.5),
        )
        ax.plot([c[0] for c in res.path], [c[1] for c in res.path], "o-", ms=3, label="low vehicle")
        if res.high_path != res.path:
            ax.plot(
                [c[0] for c in res.high_path],
                [c[1] for c in res.high_path],
                "x--",
                ms=4,
                label="high vehicle",
            )
        ax.set_title(f"{base.name} {p}, r = {radius}: time / optimal {res.ratio:.3f}", fontsize=9)
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def convergence(planners: list[str]) -> str:
    """Markdown: per complex map and planner, the radius from which every larger radius
    up to 16 flies the minimum time (the thesis's convergence radius)."""
    paths = sorted((ROOT / "mission_configs" / "thesis").glob("complex_*.toml"))
    lines = ["| map | " + " | ".join(planners) + " |", "|---|" + "---|" * len(planners)]
    sums = dict.fromkeys(planners, 0)
    for path in paths:
        base = load_config(path)
        cols = []
        for p in planners:
            converged = 17
            for r in range(16, 2, -1):
                res = simulate(base.replace(planner=p, radius=r))
                if abs(res.time - res.optimal_time) > 1e-9:
                    break
                converged = r
            sums[p] += converged
            cols.append(str(converged) if converged <= 16 else "> 16")
        lines.append(f"| {path.stem} | " + " | ".join(cols) + " |")
    lines.append("| mean | " + " | ".join(f"{sums[p] / len(paths):.1f}" for p in planners) + " |")
    return "\n".join(lines)


def main() -> int:
    """Fly the families into a CSV, or report a CSV as tables and a figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--planners", default=",".join(DEFAULT_PLANNERS))
    parser.add_argument("--splits", default=",".join(SPLITS))
    parser.add_argument("--out", type=Path, help="CSV to write the runs to")
    parser.add_argument("--report", type=Path, help="CSV to tabulate instead of flying")
    parser.add_argument(
        "--convergence", action="store_true", help="the complex maps' convergence radii instead"
    )
    parser.add_argument(
        "--figure", type=Path, default=ROOT / "docs" / "figures" / "planners_families.png"
    )
    args = parser.parse_args()
    if args.convergence:
        print(convergence(args.planners.split(",")))
        return 0
    if args.report:
        with args.report.open(newline="") as f:
            rows = list(csv.DictReader(f))
        figure(rows, args.figure)
        for family, seed, pair in (
            ("boxes", 7, ("poi-lookahead", "optimistic")),
            ("uniform", 15, ("optimistic", "learned")),
        ):
            stem, text = family_map(family, seed)
            paths_figure(
                parse_config(tomllib.loads(text), name=stem),
                pair,
                3,
                args.figure.with_name(f"planners_{family}_s{seed:04d}.png"),
            )
        paths_figure(
            load_config(ROOT / "mission_configs" / "thesis" / "complex_01.toml"),
            ("optimistic", "scout-optimistic"),
            5,
            args.figure.with_name("planners_scout_complex_01.png"),
        )
    else:
        t0 = time.perf_counter()
        rows = run(args.families.split(","), args.planners.split(","), args.splits.split(","))
        print(f"{len(rows)} runs in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        if args.out:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            with args.out.open("w", newline="") as f:
                w = csv.DictWriter(f, FIELDS)
                w.writeheader()
                w.writerows(rows)
    print(tables(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
