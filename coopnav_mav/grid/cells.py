"""Cell types of the thesis's cell-decomposed map and the grid coordinate type."""

from enum import IntEnum

Coord = tuple[int, int]
"""A cell as 1-based ``(x, y)``: x = column 1..width left to right, y = row 1..height
bottom to top (the thesis's convention)."""


class Cell(IntEnum):
    """Node type N^T of a cell: free space F, obstacle boundary B, obstacle O."""

    FREE = 0
    BOUNDARY = 1
    OBSTACLE = 2
