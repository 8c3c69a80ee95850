"""What every planner sees and returns: the problem, one step's decision, the protocol."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from coopnav_mav.grid import Coord, GridMap, KnownMap
from coopnav_mav.planning.graph import Weights

GRAPH_MODES = ("known", "true-map")


@dataclass(frozen=True)
class Problem:
    """A navigation problem as the planner is allowed to see it.

    ``world`` is the true map. A planner reads the type of a cell only where the known map
    says it is discovered, except in ``graph="true-map"`` mode, where edge weights come
    from the true map as in the thesis's own simulations (points of interest still come
    from the known map only).
    """

    world: GridMap
    start: Coord
    target: Coord
    free_space_threshold: int = 4
    graph: str = "known"
    weights: Weights = field(default_factory=Weights)
    max_lead_cells: int = 0
    """How far (Chebyshev cells) a scouting planner may put the high vehicle from the low
    one; 0 keeps it over the low vehicle."""


@dataclass(frozen=True)
class Decision:
    """One planning step: where to go next and why.

    ``next_cell`` is None when no move is possible (``reason`` says why). ``pois`` are the
    points of interest in walk order, ``chosen`` the cell the trajectory leads to,
    ``chosen_cost`` its cost under the planner's cost function, ``trajectory`` the whole
    planned path from the current cell to ``chosen``. ``high_cell`` is where a scouting
    planner sends the high vehicle; None keeps it over ``next_cell``.
    """

    next_cell: Coord | None
    pois: tuple[Coord, ...] = ()
    chosen: Coord | None = None
    chosen_cost: float | None = None
    trajectory: tuple[Coord, ...] = ()
    reason: str = ""
    high_cell: Coord | None = None


class Planner(Protocol):
    """A planner holds per-mission state (if any) and decides one step at a time."""

    def plan(self, known: KnownMap, at: Coord) -> Decision:
        """Decide the next cell from ``at`` given what is known now."""
        ...
