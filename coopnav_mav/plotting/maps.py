"""A mission drawn on a map: cells, discovered edge, POIs, trajectories, the flown path."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from coopnav_mav.grid import Cell, Coord, GridMap
from coopnav_mav.planning import edge_loops
from coopnav_mav.plotting.style import (
    CELL_COLOURS,
    CELL_NAMES,
    CHOSEN_COLOUR,
    EDGE_STYLE,
    PATH_STYLE,
    POI_STYLE,
    START_STYLE,
    TARGET_STYLE,
    TRAJECTORY_COLOUR,
    UNKNOWN_SHADE,
    VEHICLE_STYLE,
    rgb,
)


def cell_image(grid: GridMap, known_mask: np.ndarray | None = None) -> np.ndarray:
    """RGB image (height x width x 3, row 0 = y 1) of the map, unknown cells darkened."""
    palette = np.array([rgb(CELL_COLOURS[c]) for c in Cell])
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
            Patch(color=tuple(rgb(CELL_COLOURS[c]) * shade), label=CELL_NAMES[c] + suffix)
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


def _xy(cells: Iterable[Coord]) -> tuple[list[int], list[int]]:
    cells = list(cells)
    return [c[0] for c in cells], [c[1] for c in cells]
