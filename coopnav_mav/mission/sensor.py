"""The window sensor: what the high vehicle's camera reveals of the true map."""

from __future__ import annotations

from typing import Protocol

from coopnav_mav.grid import Coord
from coopnav_mav.sim import GridMission


class WindowSensor(Protocol):
    """Grows the known map from where the high vehicle actually is; a camera pipeline can
    implement this instead of the true-map window."""

    def observe(self, mission: GridMission, high_cell: Coord) -> int:
        """Reveal what is seen from ``high_cell``; the number of newly known cells."""


class TrueMapWindow:
    """The square window of half-width r around the high vehicle's cell, cut from the
    mission's true map (what ``coopnav sim`` assumes the camera sees)."""

    def observe(self, mission: GridMission, high_cell: Coord) -> int:
        """Reveal the window around ``high_cell`` (clipped at the map border)."""
        return mission.observe(high_cell)
