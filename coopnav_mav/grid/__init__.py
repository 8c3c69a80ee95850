"""The world: cell types, true maps built from obstacles or ASCII rows, the known map."""

from coopnav_mav.grid.cells import Cell, Coord
from coopnav_mav.grid.known import KnownMap
from coopnav_mav.grid.maps import GridMap, MapError, Obstacle, dilate

__all__ = ["Cell", "Coord", "GridMap", "KnownMap", "MapError", "Obstacle", "dilate"]
