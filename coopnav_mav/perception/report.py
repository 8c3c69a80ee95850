"""What a camera mission reports beside the path: collisions, map accuracy, frames."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from coopnav_mav.grid import Coord


@dataclass(frozen=True)
class PerceptionReport:
    """A camera mission's perception figures.

    ``collisions`` lists (move, cell) where the low vehicle's cell was a true obstacle;
    ``map_accuracy`` is the share of seen cells whose final belief (known obstacle, known
    free; an undecided cell counts as wrong) matches the true map at the end; ``holds``
    counts looks again for want of a safe move, ``blocked`` the planned moves the safety
    rule refused. ``footprints`` holds each frame's ground quadrilateral (cells).
    """

    collisions: tuple[tuple[int, Coord], ...]
    map_accuracy: float
    seen_cells: int
    frames: int
    holds: int
    blocked: int
    footprints: tuple[tuple[tuple[float, float], ...], ...] = field(default=(), repr=False)
    processing_s: float = field(default=0.0, compare=False)
    """Wall time classifying, projecting and fusing frames (rendering excluded)."""

    def to_json(self) -> dict[str, Any]:
        """The keys ``coopnav sim --json`` adds for a camera mission."""
        return {
            "collisions": [[step, list(cell)] for step, cell in self.collisions],
            "map_accuracy": self.map_accuracy,
            "seen_cells": self.seen_cells,
            "frames": self.frames,
            "holds": self.holds,
            "blocked": self.blocked,
        }
