"""Pictures of simulated missions: a planning step's panels, flown paths, the animation."""

from __future__ import annotations

import io
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from PIL import Image

from coopnav_mav.config import MissionConfig
from coopnav_mav.errors import UserError
from coopnav_mav.grid import Coord, KnownMap
from coopnav_mav.outputs import writing
from coopnav_mav.planning import ThesisPlanner, path_time
from coopnav_mav.planning.graph import obstacle_free
from coopnav_mav.plotting.maps import draw_mission
from coopnav_mav.plotting.style import FRAME_MAP_BOX
from coopnav_mav.sim import SimResult, problem_of, simulate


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
