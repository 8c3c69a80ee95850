"""The time-vs-radius curves of a sweep (thesis Figs. 5.2, 6.4, 6.5)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from coopnav_mav.errors import UserError
from coopnav_mav.plotting.style import RADIUS_LABEL, line_colours


def sweep_figure(rows: Sequence[dict[str, str]]) -> Figure:
    """Time to reach the target vs radius of view, one line per environment and each
    environment's minimum time dashed in its colour (thesis Figs. 5.2, 6.4, 6.5); one
    panel per (planner, graph, threshold) combination, all on the same axes' scales so
    they compare at a glance, in ``_panel_order`` (the thesis planner last)."""
    groups: dict[tuple[str, str, str], dict[str, list[dict[str, str]]]] = {}
    for row in rows:
        key = (row["planner"], row["graph"], row["free_space_threshold"])
        groups.setdefault(key, {}).setdefault(row["config"], []).append(row)
    if not groups:
        raise UserError("nothing to plot: the sweep has no rows")
    n = len(groups)
    cols = min(n, 2)
    fig = Figure(figsize=(7.5 * cols, 5.2 * -(-n // cols) + 1.2), layout="constrained")
    axes = fig.subplots(-(-n // cols), cols, sharex=True, sharey=True, squeeze=False).ravel()
    names = sorted({r["config"] for r in rows})
    colours = line_colours(len(names))
    for ax, (planner, graph, threshold) in zip(
        axes, sorted(groups, key=_panel_order), strict=False
    ):
        by_config = groups[(planner, graph, threshold)]
        for name, runs in sorted(by_config.items()):
            colour = colours[names.index(name)]
            runs = sorted(runs, key=lambda r: int(r["radius"]))
            ok = [r for r in runs if r["reached"] == "True"]
            ax.plot(
                [int(r["radius"]) for r in ok],
                [float(r["time"]) for r in ok],
                marker="o",
                markersize=4,
                color=colour,
            )
            failed = [r for r in runs if r["reached"] != "True"]
            if failed:
                ax.plot(
                    [int(r["radius"]) for r in failed],
                    [float(r["time"]) for r in failed],
                    marker="x",
                    markersize=8,
                    color=colour,
                    linestyle="none",
                )
            ax.axhline(
                float(runs[0]["optimal_time"]),
                color=colour,
                linestyle="--",
                linewidth=1.1,
                alpha=0.9,
            )
        ax.set_xlabel(RADIUS_LABEL)
        ax.set_ylabel("time to reach the target (cells travelled)")
        ax.set_title(f"planner {planner}, graph {graph}, threshold {threshold}")
        ax.grid(alpha=0.3)
        ax.label_outer()
    axes[0].set_xticks(sorted({int(r["radius"]) for r in rows}))
    handles = {
        name: Line2D([], [], color=colours[i], marker="o", markersize=4, label=Path(name).stem)
        for i, name in enumerate(names)
    }
    extra = [Line2D([], [], color="grey", linestyle="--", label="minimum time")]
    if any(r["reached"] != "True" for r in rows):
        extra.append(
            Line2D(
                [],
                [],
                color="grey",
                marker="x",
                linestyle="none",
                label="not reached (time when stopped)",
            )
        )
    fig.legend(
        handles=[*handles.values(), *extra],
        loc="outside lower center",
        ncol=min(5, len(handles) + len(extra)),
        fontsize=9,
    )
    for i, ax in enumerate(axes[n:], start=n):
        ax.set_visible(False)
        above = axes[i - cols]  # the bottom panel of its column: it shows the x axis
        above.xaxis.set_tick_params(labelbottom=True)
        above.set_xlabel(RADIUS_LABEL)
    return fig


def _panel_order(key: tuple[str, str, str]) -> tuple[bool, str, str, int]:
    """Sweep panels by planner name, the thesis planner (the reference) last, then graph
    mode and threshold."""
    planner, graph, threshold = key
    return (planner == "thesis", planner, graph, int(threshold))
