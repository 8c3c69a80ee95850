"""The planner suites of docs/planners.md: build their maps, then tabulate and plot sweeps.

    python benchmarks/planners_suite.py build runs/planners_suite
    coopnav sweep ... --timing --out runs/planners_suite/<suite>.csv   (commands in the doc)
    python benchmarks/planners_suite.py report runs/planners_suite   (reads <suite>*.csv)

Suites: ``complex`` (the thesis's 10 complex maps, r = 3..16), ``simple`` (the thesis's 4
simple maps we have plus 9 drawn with its random rule, seeds 1..9, r = 3..9) and
``generated`` (100 each of random rectangles, mazes with dead ends and city blocks, sizes
16..128, r = 3, 5, 8). Generated runs are capped at CAP x the optimal number of moves so
a planner that loops cannot stall the suite; a capped run counts as not reached.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections import defaultdict
from pathlib import Path

import matplotlib.pyplot as plt

from coopnav_mav.config import load_config
from coopnav_mav.generate import generate
from coopnav_mav.planning import PLANNERS
from coopnav_mav.planning.base import Problem
from coopnav_mav.sim import reference

ROOT = Path(__file__).resolve().parent.parent
THESIS = ROOT / "mission_configs" / "thesis"
SIMPLE_SEEDS = range(1, 10)
GENERATED_KINDS = ("rects", "maze", "city")
GENERATED_PER_KIND = 100
SIZES = (16, 24, 32, 48, 64, 96, 128)
CAP = 5
ORDER = ("thesis", "poi-lookahead", "dstar-lite", "frontier", "oracle")
STYLE = {
    "thesis": ("o", "-"),
    "poi-lookahead": ("s", "-"),
    "dstar-lite": ("^", "--"),
    "frontier": ("v", ":"),
    "oracle": ("x", "-."),
}
SUITES = ("complex", "simple", "generated")


def build(out: Path) -> None:
    """Write the simple and generated suites' configs under ``out``."""
    simple = out / "simple"
    simple.mkdir(parents=True, exist_ok=True)
    for name in ("simple_example", "simple_ref_01", "simple_ref_02", "simple_ref_03"):
        (simple / f"{name}.toml").write_text((THESIS / f"{name}.toml").read_text())
    for seed in SIMPLE_SEEDS:
        (simple / f"simple_s{seed}.toml").write_text(generate("simple", seed, 10))
    gen = out / "generated"
    gen.mkdir(parents=True, exist_ok=True)
    for kind in GENERATED_KINDS:
        for seed in range(GENERATED_PER_KIND):
            size = SIZES[seed % len(SIZES)]
            path = gen / f"{kind}_{size}_s{seed}.toml"
            path.write_text(generate(kind, seed, size))
            config = load_config(path)
            ref = reference(
                config.grid,
                config.start,
                config.target,
                Problem(config.grid, config.start, config.target),
            )
            path.write_text(path.read_text() + f"max_steps = {CAP * len(ref.optimal_path)}\n")
    print(
        f"wrote {len(SIMPLE_SEEDS) + 4} simple and "
        f"{len(GENERATED_KINDS) * GENERATED_PER_KIND} generated configs under {out}"
    )


def p95(values: list[float]) -> float:
    """The 95th percentile, nearest-rank."""
    s = sorted(values)
    return s[max(0, math.ceil(0.95 * len(s)) - 1)]


def summarise(rows: list[dict[str, str]]) -> dict[tuple[str, str], dict[str, float]]:
    """Per (planner, graph): ratio mean / p95 / worst over every run (a capped run counts
    with the time it had flown, a lower bound), reach rate, oscillation, ms per step."""
    groups: dict[tuple[str, str], list[dict[str, str]]] = defaultdict(list)
    for r in rows:
        groups[(r["planner"], r["graph"])].append(r)
    out = {}
    for key, rs in groups.items():
        ratios = [float(r["ratio"]) for r in rs]
        out[key] = {
            "runs": len(rs),
            "mean": sum(ratios) / len(ratios),
            "p95": p95(ratios),
            "worst": max(ratios),
            "reach": 100.0 * sum(r["reached"] == "True" for r in rs) / len(rs),
            "bf": sum(int(r["back_and_forth"]) for r in rs) / len(rs),
            "osc_runs": 100.0 * sum(int(r["back_and_forth"]) > 0 for r in rs) / len(rs),
            "revisits": sum(int(r["revisits"]) for r in rs) / len(rs),
            "ms": sum(float(r["ms_per_step"]) for r in rs) / len(rs),
        }
    return out


def table(rows: list[dict[str, str]]) -> str:
    """The doc's markdown table for one suite's rows."""
    stats = summarise(rows)
    lines = [
        "| planner | graph | runs | mean | p95 | worst | reached | A-B-A / run | "
        "runs with A-B-A | revisits / run | ms / step |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for graph in ("known", "true-map"):
        for planner in ORDER:
            s = stats.get((planner, graph))
            if s is None:
                continue
            lines.append(
                f"| {planner} | {graph} | {s['runs']:.0f} | {s['mean']:.4f} | "
                f"{s['p95']:.3f} | {s['worst']:.3f} | {s['reach']:.1f} % | "
                f"{s['bf']:.2f} | {s['osc_runs']:.1f} % | {s['revisits']:.1f} | "
                f"{s['ms']:.2f} |"
            )
    return "\n".join(lines)


def common_runs(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    """The rows whose (config, radius, graph) every planner of that graph mode has."""
    planners: dict[str, set[str]] = defaultdict(set)
    have: dict[tuple[str, str, str], set[str]] = defaultdict(set)
    for r in rows:
        planners[r["graph"]].add(r["planner"])
        have[(r["config"], r["radius"], r["graph"])].add(r["planner"])
    return [r for r in rows if have[(r["config"], r["radius"], r["graph"])] == planners[r["graph"]]]


def figure(rows: list[dict[str, str]], title: str, out: Path) -> None:
    """Mean time / optimal against r, one line per planner, one panel per graph mode (fed
    the runs every planner has, so the curves compare like with like)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, graph in zip(axes, ("known", "true-map"), strict=True):
        for planner in ORDER:
            by_r: dict[int, list[float]] = defaultdict(list)
            for r in rows:
                if r["planner"] == planner and r["graph"] == graph:
                    by_r[int(r["radius"])].append(float(r["ratio"]))
            if by_r:
                radii = sorted(by_r)
                marker, line = STYLE[planner]
                ax.plot(
                    radii,
                    [sum(by_r[k]) / len(by_r[k]) for k in radii],
                    marker=marker,
                    linestyle=line,
                    label=planner,
                    alpha=0.85,
                )
        ax.set_title(f"{title}, graph = {graph}")
        ax.set_xlabel("radius of view r")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("mean time / optimal time")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def report(folder: Path, figures: Path) -> None:
    """Print every suite's table and write its figure."""
    figures.mkdir(parents=True, exist_ok=True)
    for suite in SUITES:
        paths = sorted(folder.glob(f"{suite}*.csv"))
        if not paths:
            print(f"## {suite}: no {folder}/{suite}*.csv", file=sys.stderr)
            continue
        rows = []
        for path in paths:
            with path.open(newline="") as f:
                rows += [r for r in csv.DictReader(f) if r["planner"] in PLANNERS]
        print(f"## {suite}\n\n{table(rows)}\n")
        common = common_runs(rows)
        if len(common) < len(rows):
            print(
                f"### {suite}: only the runs every planner has ({len(common)} rows)\n\n"
                f"{table(common)}\n"
            )
        if suite == "generated":
            for kind in GENERATED_KINDS:
                sub = [r for r in rows if Path(r["config"]).name.startswith(kind + "_")]
                print(f"### {suite}: {kind}\n\n{table(sub)}\n")
        figure(common_runs(rows), suite, figures / f"planners_{suite}.png")


def main() -> int:
    """``build OUT`` or ``report FOLDER``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("build", help="write the simple and generated suites' configs")
    p.add_argument("out", type=Path)
    p = sub.add_parser("report", help="tables (markdown, stdout) and figures of the sweeps")
    p.add_argument("folder", type=Path)
    p.add_argument("--figures", type=Path, default=ROOT / "docs" / "figures")
    args = parser.parse_args()
    if args.command == "build":
        build(args.out)
    else:
        report(args.folder, args.figures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
