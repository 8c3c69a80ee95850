"""The true world as it changes: the config's map with ``[map] changes`` applied by step."""

from __future__ import annotations

from collections.abc import Sequence

from coopnav_mav.grid import Cell, GridMap
from coopnav_mav.perception.settings import MapChange


def world_at(base: GridMap, changes: Sequence[MapChange], step: int) -> GridMap:
    """The true map once the low vehicle has made ``step`` moves: every change of step at
    most ``step`` applied in the order listed (a later one wins where two overlap)."""
    due = [ch for ch in changes if ch.step <= step]
    if not due:
        return base
    obstacle = base.types == Cell.OBSTACLE
    for ch in due:
        x, y = ch.corner
        obstacle[y - 1 : y - 1 + ch.height, x - 1 : x - 1 + ch.length] = ch.becomes == "obstacle"
    return GridMap.from_mask(obstacle)
