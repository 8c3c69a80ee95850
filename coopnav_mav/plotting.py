"""Pictures in the thesis's style: maps, POIs, trajectories, flown paths, time-vs-radius curves.

Cell colours follow the thesis: free space green, obstacle boundary blue, obstacle red,
undiscovered cells darkened; the discovered edge is a closed black line, dashed so that it
stays apart from the flown path (solid black with a white halo). Everything is
drawn on ``matplotlib.figure.Figure`` objects rendered by Agg, so no screen is needed and
pyplot's global state is never touched.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, TypedDict

import numpy as np
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.patheffects import AbstractPathEffect
from PIL import Image

from coopnav_mav.config import MissionConfig
from coopnav_mav.errors import UserError
from coopnav_mav.grid import Cell, Coord, GridMap, KnownMap
from coopnav_mav.outputs import output_file, writing
from coopnav_mav.planning import ThesisPlanner, edge_loops, path_time
from coopnav_mav.planning.graph import obstacle_free
from coopnav_mav.sim import SimResult, problem_of, simulate


class LineStyle(TypedDict, total=False):
    """Keyword arguments that style a line (``Axes.plot``, ``Line2D``)."""

    color: str
    linewidth: float
    linestyle: Literal["-", "none"] | tuple[float, tuple[float, ...]]
    dash_joinstyle: Literal["miter", "round", "bevel"]
    path_effects: list[AbstractPathEffect]
    marker: str
    markersize: float
    markerfacecolor: str
    markeredgecolor: str


CELL_COLOURS = {Cell.FREE: "#4caf50", Cell.BOUNDARY: "#2f6fd6", Cell.OBSTACLE: "#d83a34"}
CELL_NAMES = {Cell.FREE: "free", Cell.BOUNDARY: "boundary", Cell.OBSTACLE: "obstacle"}
UNKNOWN_SHADE = 0.35
EDGE_STYLE: LineStyle = {
    "color": "black",
    "linewidth": 2.0,
    "linestyle": (0, (4, 2)),
    "dash_joinstyle": "miter",
}
PATH_STYLE: LineStyle = {
    "color": "black",
    "linewidth": 2.4,
    "path_effects": [patheffects.withStroke(linewidth=5, foreground="white")],
}
TRAJECTORY_COLOUR = "#ffb300"
CHOSEN_COLOUR = "#ff00d4"
FIGURE_FORMATS = frozenset(FigureCanvasBase.get_supported_filetypes()) - {"pgf"}
"""File suffixes a figure can be saved as (pgf would need a LaTeX installation)."""
ANIMATION_FORMATS = frozenset({"gif", "png", "apng", "webp"})
"""File suffixes an animation can be saved as (Pillow's multi-frame writers)."""
POI_STYLE: LineStyle = {
    "marker": "o",
    "markersize": 7,
    "markerfacecolor": "white",
    "markeredgecolor": "black",
    "linestyle": "none",
}
START_STYLE: LineStyle = {
    "marker": "s",
    "markersize": 9,
    "color": "white",
    "markeredgecolor": "black",
    "linestyle": "none",
}
VEHICLE_STYLE: LineStyle = {"marker": "o", "markersize": 10, "color": "black", "linestyle": "none"}
TARGET_STYLE: LineStyle = {
    "marker": "*",
    "markersize": 16,
    "color": "gold",
    "markeredgecolor": "black",
    "linestyle": "none",
}
RADIUS_LABEL = "radius of view r (cells)"
FRAME_MAP_BOX = (0.07, 0.08, 0.62, 0.82)
"""Where an animation frame's map sits (left, bottom, width, height; figure fractions):
the same in every frame, whatever its title and legend hold."""


def cell_image(grid: GridMap, known_mask: np.ndarray | None = None) -> np.ndarray:
    """RGB image (height x width x 3, row 0 = y 1) of the map, unknown cells darkened."""
    palette = np.array([_rgb(CELL_COLOURS[c]) for c in Cell])
    img = palette[grid.types]
    if known_mask is not None:
        img[~known_mask] *= UNKNOWN_SHADE
    return img


def cell_legend(grid: GridMap, known_mask: np.ndarray | None = None) -> list[Patch]:
    """One legend swatch per colour ``cell_image`` draws: each kind of cell present in the
    known part, then each present in the undiscovered part (darkened)."""
    known = np.ones(grid.types.shape, bool) if known_mask is None else known_mask
    swatches = []
    for part, shade, suffix in ((known, 1.0, ""), (~known, UNKNOWN_SHADE, ", undiscovered")):
        present = set(np.unique(grid.types[part]).tolist())
        swatches += [
            Patch(color=tuple(_rgb(CELL_COLOURS[c]) * shade), label=CELL_NAMES[c] + suffix)
            for c in Cell
            if c in present
        ]
    return swatches


def draw_mission(
    ax: Axes,
    grid: GridMap,
    known_mask: np.ndarray | None,
    pois: Iterable[Coord] = (),
    path: Sequence[Coord] = (),
    target: Coord | None = None,
    *,
    start: Coord | None = None,
    trajectories: Iterable[Sequence[Coord]] = (),
    chosen: Sequence[Coord] = (),
    edge: bool = True,
    title: str | None = None,
    legend: bool = False,
    pois_label: str | None = None,
) -> list[Line2D | Patch]:
    """Draw the true map (known part bright, unknown darkened), the discovered edge, the
    POIs, trajectories to them, the chosen one and the flown path, like thesis Fig. 6.2.

    ``known_mask`` is indexed [y - 1, x - 1] (None: everything known); ``pois_label``
    names the POIs in the legend (default "point of interest"). Returns the legend handles
    of what was drawn, so a multi-panel figure can show one shared legend.
    """
    w, h = grid.width, grid.height
    ax.imshow(
        cell_image(grid, known_mask),
        origin="lower",
        interpolation="nearest",
        extent=(0.5, w + 0.5, 0.5, h + 0.5),
    )
    handles: list[Line2D | Patch] = [*cell_legend(grid, known_mask)]
    if edge and known_mask is not None:
        for loop in edge_loops(known_mask):
            xs, ys = _xy([grid.coord(c) for c in (*loop.cells, loop.cells[0])])
            ax.plot(xs, ys, **EDGE_STYLE)
        handles.append(Line2D([], [], label="discovered edge", **EDGE_STYLE))
    drawn = False
    for t in trajectories:
        ax.plot(*_xy(t), color=TRAJECTORY_COLOUR, linewidth=1.6, alpha=0.9)
        drawn = True
    if drawn:
        handles.append(
            Line2D([], [], color=TRAJECTORY_COLOUR, linewidth=1.6, label="trajectories to POIs")
        )
    if chosen:
        ax.plot(*_xy(chosen), color=CHOSEN_COLOUR, linewidth=2.6)
        handles.append(
            Line2D([], [], color=CHOSEN_COLOUR, linewidth=2.6, label="chosen trajectory")
        )
    if len(path) > 1:
        ax.plot(*_xy(path), **PATH_STYLE)
        handles.append(Line2D([], [], label="flown path", **PATH_STYLE))
    pois = list(pois)
    if pois:
        ax.plot(*_xy(pois), **POI_STYLE)
        handles.append(Line2D([], [], label=pois_label or "point of interest", **POI_STYLE))
    here = path[-1] if path else start
    marks = (
        (start, START_STYLE, "start"),
        (here if here not in (start, target) else None, VEHICLE_STYLE, "vehicles"),
        (target, TARGET_STYLE, "target"),
    )
    for cell, style, label in marks:
        if cell is not None:
            ax.plot(*cell, **style)
            handles.append(Line2D([], [], label=label, **style))
    ax.set_xlim(0.5, w + 0.5)
    ax.set_ylim(0.5, h + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cell)")
    ax.set_ylabel("y (cell)")
    step = max(1, round(max(w, h) / 8))
    ax.set_xticks(range(1, w + 1, step))
    ax.set_yticks(range(1, h + 1, step))
    if title:
        ax.set_title(title)
    if legend:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    return handles


@dataclass(frozen=True)
class StepView:
    """What one planning step of a mission looked like: the basis of Figs. 3.1-4.2."""

    step: int
    known: np.ndarray
    pois: tuple[Coord, ...]
    trajectories: tuple[tuple[Coord, ...], ...]
    chosen: tuple[Coord, ...]
    path: tuple[Coord, ...]


def step_view(config: MissionConfig, result: SimResult, step: int) -> StepView:
    """Rebuild step ``step`` of a simulated mission: the known map the planner saw, its
    POIs, the shortest trajectories to them (Dijkstra on the config's graph, the thesis's
    tie rule) and the trajectory the mission's planner chose."""
    if not 0 <= step < len(result.records):
        raise UserError(
            f"--step {step} is out of range: the mission at r = {config.radius} "
            f"has planning steps 0 .. {len(result.records) - 1}"
        )
    rec = result.records[step]
    known = KnownMap(config.grid.width, config.grid.height)
    known.mask[...] = _seen(config, result.path[: step + 1])
    planner = ThesisPlanner(problem_of(config))
    graph = planner.graph(known)
    src = config.grid.index(rec.cell)
    dist = graph.distances(src)
    trajectories = {}
    for p in rec.pois:
        cells = graph.trace(dist, src, config.grid.index(p))
        if cells is not None and len(cells) > 1 and obstacle_free(config.grid, cells):
            trajectories[p] = tuple(config.grid.coord(c) for c in cells)
    return StepView(
        step,
        known.mask,
        rec.pois,
        tuple(trajectories.values()),
        rec.trajectory,
        result.path[: step + 1],
    )


def step_figure(config: MissionConfig, step: int = 0) -> Figure:
    """Four panels for one radius: the known map with its discovered edge (Fig. 3.1), the
    POIs (Fig. 3.2), the trajectories to them (Fig. 4.1) at planning step ``step``, and
    the whole flown path (Fig. 6.2)."""
    result = simulate(config)
    view = step_view(config, result, step)
    g = config.grid
    fig = Figure(figsize=(13, 12), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    at = view.path[-1]
    draw_mission(
        axes[0],
        g,
        view.known,
        path=view.path,
        start=config.start,
        target=config.target,
        title=f"Known map and discovered edge, step {step}",
    )
    draw_mission(
        axes[1],
        g,
        view.known,
        view.pois,
        view.path,
        config.target,
        start=config.start,
        title=f"Points of interest at {at}: {len(view.pois)}",
    )
    handles = draw_mission(
        axes[2],
        g,
        view.known,
        view.pois,
        view.path,
        config.target,
        start=config.start,
        trajectories=view.trajectories,
        chosen=view.chosen,
        title="Trajectories to the POIs",
    )
    handles += draw_mission(
        axes[3],
        g,
        _seen(config, result.path),
        (),
        result.path,
        config.target,
        start=config.start,
        edge=False,
        title=f"Flown path: {_outcome(result)}",
    )
    fig.suptitle(
        f"{config.name}: r = {config.radius}, threshold "
        f"{config.free_space_threshold}, graph {config.graph}, "
        f"planner {config.planner}",
        fontsize=14,
    )
    _figure_legend(fig, handles)
    return fig


def paths_figure(configs: Sequence[MissionConfig]) -> Figure:
    """One flown-path panel per config side by side (thesis Figs. 6.2 and 6.3)."""
    n = len(configs)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig = Figure(figsize=(4.6 * cols, 4.6 * rows + 1.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    handles: list[Line2D | Patch] = []
    for ax, c in zip(axes, configs, strict=False):
        result = simulate(c)
        handles += draw_mission(
            ax,
            c.grid,
            _seen(c, result.path),
            (),
            result.path,
            c.target,
            start=c.start,
            edge=False,
            title=f"r = {c.radius}: {_outcome(result)}",
        )
    for ax in axes[n:]:
        ax.set_visible(False)
    c = configs[0]
    fig.suptitle(
        f"{c.name}: threshold {c.free_space_threshold}, graph {c.graph}, planner {c.planner}",
        fontsize=13,
    )
    _figure_legend(fig, handles)
    return fig


def mission_frames(config: MissionConfig) -> Iterator[Figure]:
    """The frames of a mission's animation: one per planning step, then the arrival; the
    map has the same place and size in every frame (``FRAME_MAP_BOX``)."""
    result = simulate(config)
    for k in range(len(result.records)):
        view = step_view(config, result, k)
        yield _frame(
            config,
            view.known,
            view.pois,
            view.path,
            view.chosen,
            f"step {k}: {len(view.pois)} POIs, time {path_time(list(view.path)):.2f}",
        )
    yield _frame(
        config, _seen(config, result.path), (), result.path, (), _outcome(result), edge=False
    )


def animate(config: MissionConfig, out: Path, frame_ms: int = 400) -> int:
    """Write a GIF of the whole mission (``mission_frames``); the number of frames."""
    frames = [_image(fig) for fig in mission_frames(config)]
    out.parent.mkdir(parents=True, exist_ok=True)
    with writing(out):
        frames[0].save(
            out, save_all=True, append_images=frames[1:], duration=frame_ms, loop=0, optimize=False
        )
    return len(frames)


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
    colours = _colours(len(names))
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


def figure_file(out: str | Path, flag: str) -> Path:
    """An output file for a figure, checked up front (see ``output_file``): its suffix
    must name one of ``FIGURE_FORMATS``."""
    return output_file(out, flag, FIGURE_FORMATS)


def save(fig: Figure, out: Path) -> None:
    """Write a figure in the format its suffix names, creating the folder; a PNG carries
    no matplotlib version, so equal figures give equal bytes."""
    fmt = out.suffix.lower().lstrip(".")
    out.parent.mkdir(parents=True, exist_ok=True)
    with writing(out):
        fig.savefig(out, dpi=110, format=fmt, metadata={"Software": None} if fmt == "png" else None)


def _frame(
    config: MissionConfig,
    known: np.ndarray,
    pois: Sequence[Coord],
    path: Sequence[Coord],
    chosen: Sequence[Coord],
    title: str,
    edge: bool = True,
) -> Figure:
    """One animation frame, its map in ``FRAME_MAP_BOX`` (no layout engine moves it)."""
    fig = Figure(figsize=(7.8, 5.6))
    draw_mission(
        fig.add_axes(FRAME_MAP_BOX),
        config.grid,
        known,
        pois,
        path,
        config.target,
        start=config.start,
        chosen=chosen,
        edge=edge,
        title=f"{config.name}, r = {config.radius}: {title}",
        legend=True,
    )
    return fig


def _image(fig: Figure) -> Image.Image:
    """A figure as a palette image (animation frames)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    buf.seek(0)
    return Image.open(buf).convert("RGB").convert("P", palette=Image.Palette.ADAPTIVE)


def _figure_legend(fig: Figure, handles: Sequence[Line2D | Patch]) -> None:
    """One legend below the panels, each label once."""
    unique = {h.get_label(): h for h in handles}
    fig.legend(
        handles=list(unique.values()),
        loc="outside lower center",
        ncol=min(len(unique), 6),
        fontsize=10,
    )


def _seen(config: MissionConfig, path: Sequence[Coord]) -> np.ndarray:
    """The known mask after flying ``path``."""
    known = KnownMap(config.grid.width, config.grid.height)
    for cell in path:
        known.reveal(cell, config.radius)
    return known.mask


def outcome_text(status: str, time: float, optimal_time: float | None, ratio: float | None) -> str:
    """How a mission ended, its time and, where known, the minimum time and the ratio."""
    minimum = "" if optimal_time is None else f"min {optimal_time:.2f}"
    versus = "" if ratio is None else f"x{ratio:.2f}"
    extra = ", ".join(t for t in (minimum, versus) if t)
    return f"{status}, time {time:.2f}" + (f" ({extra})" if extra else "")


def _outcome(result: SimResult) -> str:
    text = outcome_text(result.status, result.time, result.optimal_time, result.ratio)
    if result.revisits:
        text += f"\n{result.revisits} revisits, {result.back_and_forth} back-and-forth moves"
    return text


def _xy(cells: Iterable[Coord]) -> tuple[list[int], list[int]]:
    cells = list(cells)
    return [c[0] for c in cells], [c[1] for c in cells]


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i : i + 2], 16) / 255 for i in (1, 3, 5)])


def _colours(n: int) -> list[tuple[float, float, float, float]]:
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(n)]
