"""Hypothesis strategies shared by the planner tests: random grids and solvable missions."""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from coopnav_mav.config import ConfigError, MissionConfig
from coopnav_mav.grid import Cell, GridMap

MODES = ("known", "true-map")


@st.composite
def grids(draw: st.DrawFn, min_side: int = 2, max_side: int = 9, cells: str = "....#"
          ) -> GridMap:
    """A map of random size whose cells are drawn from ``cells`` ('#' an obstacle cell,
    which gets its boundary ring)."""
    w, h = draw(st.integers(min_side, max_side)), draw(st.integers(min_side, max_side))
    return GridMap.from_rows(["".join(draw(st.sampled_from(cells)) for _ in range(w))
                              for _ in range(h)])


@st.composite
def missions(draw: st.DrawFn) -> MissionConfig:
    """A small solvable mission on a random grid, in either graph mode."""
    grid = draw(grids(4, 12))
    free = [grid.coord(int(i)) for i in np.flatnonzero(grid.flat != Cell.OBSTACLE)]
    assume(len(free) >= 2)
    start, target = draw(st.sampled_from(free)), draw(st.sampled_from(free))
    assume(start != target)
    try:
        return MissionConfig("prop", grid, start, target, radius=draw(st.integers(1, 4)),
                             free_space_threshold=draw(st.integers(1, 4)),
                             graph=draw(st.sampled_from(MODES)))
    except ConfigError:
        assume(False)
