"""The known map: what the high vehicle has revealed so far."""

from __future__ import annotations

import numpy as np

from coopnav_mav.grid.cells import Coord


class KnownMap:
    """Cells revealed so far on a width x height map; revealed cells stay known.

    ``mask[y - 1, x - 1]`` is True once cell (x, y) has been seen.
    """

    __slots__ = ("height", "mask", "width")

    def __init__(self, width: int, height: int) -> None:
        self.width = width
        self.height = height
        self.mask = np.zeros((height, width), dtype=bool)

    def reveal(self, center: Coord, radius: int) -> int:
        """Reveal the square window of half-width ``radius`` (Chebyshev distance) around
        ``center``, clipped at the border; return how many cells were new."""
        x, y = center
        y0, y1 = max(y - 1 - radius, 0), min(y + radius, self.height)
        x0, x1 = max(x - 1 - radius, 0), min(x + radius, self.width)
        window = self.mask[y0:y1, x0:x1]
        new = int(window.size - np.count_nonzero(window))
        window[...] = True
        return new

    def __contains__(self, cell: Coord) -> bool:
        return bool(self.mask[cell[1] - 1, cell[0] - 1])

    @property
    def count(self) -> int:
        """Number of known cells."""
        return int(np.count_nonzero(self.mask))

    def copy(self) -> KnownMap:
        """An independent copy."""
        other = KnownMap(self.width, self.height)
        other.mask[...] = self.mask
        return other
