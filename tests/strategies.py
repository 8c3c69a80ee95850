"""Hypothesis strategies shared by the planner tests: random grids, solvable missions and
missions whose target cannot be reached."""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from coopnav_mav.config import ConfigError, MissionConfig, validated
from coopnav_mav.grid import Cell, GridMap
from coopnav_mav.planning import Problem

MODES = ("known", "true-map")


@st.composite
def grids(draw: st.DrawFn, min_side: int = 2, max_side: int = 9, cells: str = "....#") -> GridMap:
    """A map of random size whose cells are drawn from ``cells`` ('#' an obstacle cell,
    which gets its boundary ring)."""
    w, h = draw(st.integers(min_side, max_side)), draw(st.integers(min_side, max_side))
    return GridMap.from_rows(
        ["".join(draw(st.sampled_from(cells)) for _ in range(w)) for _ in range(h)]
    )


@st.composite
def missions(draw: st.DrawFn, max_side: int = 12, max_radius: int = 4) -> MissionConfig:
    """A small solvable mission on a random grid of 4 to ``max_side`` cells a side, in either
    graph mode, with r and Algorithm 2's threshold up to ``max_radius``."""
    grid = draw(grids(4, max_side))
    free = [grid.coord(int(i)) for i in np.flatnonzero(grid.flat != Cell.OBSTACLE)]
    assume(len(free) >= 2)
    start, target = draw(st.sampled_from(free)), draw(st.sampled_from(free))
    assume(start != target)
    try:
        return validated(
            MissionConfig(
                "prop",
                grid,
                start,
                target,
                radius=draw(st.integers(1, max_radius)),
                free_space_threshold=draw(st.integers(1, max_radius)),
                graph=draw(st.sampled_from(MODES)),
            )
        )
    except ConfigError:
        assume(False)


@st.composite
def sealed_targets(draw: st.DrawFn) -> tuple[Problem, int]:
    """A problem whose target is walled in, and a radius of view.

    The target sits inside a rectangle whose rim is obstacle cells (the map's edge closes
    a side the rim would cross), on a random grid; the start is a non-obstacle cell
    outside. MissionConfig rejects such a map, so this is a ``Problem``.
    """
    obstacle = draw(grids(4, 10)).types == Cell.OBSTACLE
    h, w = obstacle.shape
    tx, ty = draw(st.integers(0, w - 1)), draw(st.integers(0, h - 1))
    x0, x1 = tx - draw(st.integers(1, 2)), tx + draw(st.integers(1, 2))
    y0, y1 = ty - draw(st.integers(1, 2)), ty + draw(st.integers(1, 2))
    inside = np.zeros_like(obstacle)
    inside[max(y0, 0) : y1 + 1, max(x0, 0) : x1 + 1] = True
    rim = inside.copy()
    rim[max(y0 + 1, 0) : y1, max(x0 + 1, 0) : x1] = False
    obstacle |= rim
    obstacle[ty, tx] = False
    outside = np.flatnonzero(~(inside | obstacle).ravel())
    assume(outside.size > 0)
    grid = GridMap.from_rows(["".join("#" if o else "." for o in row) for row in obstacle[::-1]])
    start = grid.coord(int(draw(st.sampled_from(outside.tolist()))))
    return (
        Problem(
            grid,
            start,
            grid.coord(ty * w + tx),
            draw(st.integers(1, 4)),
            draw(st.sampled_from(MODES)),
        ),
        draw(st.integers(1, 3)),
    )
