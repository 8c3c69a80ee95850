"""True maps: obstacle rectangles with their one-cell boundary ring, or ASCII rows."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from coopnav_mav.grid.cells import Cell, Coord


class MapError(ValueError):
    """A map that cannot be built as described (one sentence, says which part is wrong)."""


@dataclass(frozen=True)
class Obstacle:
    """An axis-aligned rectangle: bottom-left ``corner`` (x, y), extent ``length`` in x and
    ``height`` in y; it occupies x .. x+length-1, y .. y+height-1."""

    corner: Coord
    length: int
    height: int

    def cells(self) -> Iterable[Coord]:
        """Every cell the rectangle covers."""
        x0, y0 = self.corner
        for y in range(y0, y0 + self.height):
            for x in range(x0, x0 + self.length):
                yield (x, y)


class GridMap:
    """An immutable width x height map of cell types.

    ``types[y - 1, x - 1]`` is the type of cell (x, y); the flat index of a cell is
    ``(y - 1) * width + (x - 1)``, one less than the thesis's node number, so ordering by
    flat index is ordering by node number.
    """

    __slots__ = ("_flat", "height", "types", "width")

    def __init__(self, types: np.ndarray) -> None:
        if types.ndim != 2 or types.shape[0] < 1 or types.shape[1] < 1:
            raise MapError("a map needs at least one row and one column")
        self.types = np.array(types, dtype=np.int8)
        self.types.setflags(write=False)
        self.height, self.width = self.types.shape
        self._flat = self.types.ravel()

    @classmethod
    def from_obstacles(cls, width: int, height: int, obstacles: Sequence[Obstacle]) -> GridMap:
        """Build a map from rectangles; each gets a ring of boundary cells (8-neighbourhood),
        clipped at the border, that never overwrites an obstacle cell."""
        if width < 1 or height < 1:
            raise MapError(f"the map must be at least 1 x 1, not {width} x {height}")
        types = np.zeros((height, width), dtype=np.int8)
        owner: dict[Coord, int] = {}
        for i, ob in enumerate(obstacles):
            if ob.length < 1 or ob.height < 1:
                raise MapError(f"obstacle {i + 1} must have length and height >= 1")
            for x, y in ob.cells():
                if not (1 <= x <= width and 1 <= y <= height):
                    raise MapError(
                        f"obstacle {i + 1} at {list(ob.corner)} reaches cell ({x}, {y}), "
                        f"outside the {width} x {height} map"
                    )
                if (x, y) in owner:
                    raise MapError(
                        f"obstacle {i + 1} overlaps obstacle {owner[(x, y)] + 1} at cell ({x}, {y})"
                    )
                owner[(x, y)] = i
                types[y - 1, x - 1] = Cell.OBSTACLE
        return cls(_with_boundary_ring(types))

    @classmethod
    def from_rows(cls, rows: Sequence[str]) -> GridMap:
        """Build a map from ASCII rows, top row first: ``#`` obstacle, ``.`` free; the
        boundary ring is added as for rectangles."""
        if not rows:
            raise MapError("rows must hold at least one row")
        width = len(rows[0])
        types = np.zeros((len(rows), width), dtype=np.int8)
        for i, row in enumerate(rows):
            if len(row) != width:
                raise MapError(f"row {i + 1} has {len(row)} characters, row 1 has {width}")
            for j, ch in enumerate(row):
                if ch == "#":
                    types[len(rows) - 1 - i, j] = Cell.OBSTACLE
                elif ch != ".":
                    raise MapError(f"row {i + 1} has {ch!r}; use '.' for free and '#' for obstacle")
        return cls(_with_boundary_ring(types))

    @classmethod
    def from_mask(cls, obstacle: np.ndarray) -> GridMap:
        """Build a map from a boolean obstacle mask (``[y - 1, x - 1]``); the boundary ring
        is added as for rectangles."""
        types = np.where(obstacle, np.int8(Cell.OBSTACLE), np.int8(Cell.FREE)).astype(np.int8)
        return cls(_with_boundary_ring(types))

    def in_bounds(self, cell: Coord) -> bool:
        """Whether (x, y) lies on the map."""
        return 1 <= cell[0] <= self.width and 1 <= cell[1] <= self.height

    def __getitem__(self, cell: Coord) -> Cell:
        return Cell(int(self.types[cell[1] - 1, cell[0] - 1]))

    def index(self, cell: Coord) -> int:
        """Flat index of (x, y): node number minus one."""
        return (cell[1] - 1) * self.width + (cell[0] - 1)

    def coord(self, index: int) -> Coord:
        """The (x, y) of a flat index."""
        return (index % self.width + 1, index // self.width + 1)

    @property
    def flat(self) -> np.ndarray:
        """Cell types as a read-only flat array in flat-index order."""
        return self._flat

    def to_rows(self) -> list[str]:
        """ASCII picture, top row first: ``#`` obstacle, ``+`` boundary, ``.`` free."""
        return ["".join(".+#"[t] for t in row) for row in self.types[::-1]]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GridMap) and np.array_equal(self.types, other.types)

    def __hash__(self) -> int:
        return hash((self.width, self.height, self.types.tobytes()))

    def __repr__(self) -> str:
        return f"GridMap({self.width} x {self.height})"


def dilate(mask: np.ndarray, outside: bool = False) -> np.ndarray:
    """Cells whose 3 x 3 neighbourhood holds a True cell; off-map cells count as
    ``outside``."""
    padded = np.pad(mask, 1, constant_values=outside)
    h, w = mask.shape
    out = np.zeros_like(mask)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            out |= padded[dy : dy + h, dx : dx + w]
    return out


def _with_boundary_ring(types: np.ndarray) -> np.ndarray:
    """Mark every non-obstacle cell 8-adjacent to an obstacle as boundary."""
    obstacle = types == Cell.OBSTACLE
    out = types.copy()
    out[dilate(obstacle) & ~obstacle] = Cell.BOUNDARY
    return out
