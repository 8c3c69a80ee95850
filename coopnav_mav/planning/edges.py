"""The discovered edge: every closed loop of known cells that touch the unknown.

A known cell is on the discovered edge when one of its 8 neighbours is unknown or off the
map. The thesis keeps the edge as one circular doubly linked list; a known map can have
several such loops (an undiscovered pocket inside the known region, or separate known
regions), so ``edge_loops`` returns all of them.

Walk order (documented, deterministic): each loop starts at its cell with the lowest y,
then the lowest x, and runs with the known region on the walker's right — clockwise
around the outside of a known region (from the start, first up its left side) and
counter-clockwise around a pocket. Consecutive cells of a loop are 4-adjacent. Loops are
ordered by their start cell's node number.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from coopnav_mav.grid import dilate


@dataclass(frozen=True)
class EdgeNode:
    """One node of a discovered-edge ring: a cell (flat index) and its ring neighbours."""

    cell: int
    next: int
    prev: int


@dataclass(frozen=True)
class EdgeLoop:
    """A circular doubly linked ring of edge cells (flat indices), in walk order."""

    cells: tuple[int, ...]

    def __len__(self) -> int:
        return len(self.cells)

    def __iter__(self) -> Iterator[int]:
        return iter(self.cells)

    def node(self, i: int) -> EdgeNode:
        """The i-th node of the ring with its next and previous cells."""
        n = len(self.cells)
        return EdgeNode(self.cells[i % n], self.cells[(i + 1) % n], self.cells[(i - 1) % n])


# Walking directions N, E, S, W; the unknown side of a crack is on the walker's left.
_LEFT = (3, 0, 1, 2)
_RIGHT = (1, 2, 3, 0)


def edge_loops(known: np.ndarray) -> list[EdgeLoop]:
    """All discovered-edge loops of a known mask (bool, indexed [y - 1, x - 1]).

    The walk follows the cracks between known and unknown cells keeping the known side on
    the right; at a concave corner it also passes the corner cell, which touches the
    unknown only diagonally, so every edge cell is visited and steps stay 4-adjacent.
    Known cells that meet only at a corner are not joined through it.
    """
    width = known.shape[1]
    rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
    if rows.size == 0:
        return []
    y0, x0 = int(rows[0]), int(cols[0])
    crop = known[y0 : rows[-1] + 1, x0 : cols[-1] + 1]
    p = crop.shape[1] + 2
    padded = np.zeros((crop.shape[0] + 2, p), dtype=np.uint8)
    padded[1:-1, 1:-1] = crop
    flat = padded.tobytes()
    step = (p, 1, -p, -1)

    cracks: list[tuple[int, int]] = []
    for d in range(4):
        off = step[_LEFT[d]]
        core = padded.ravel()
        idx = np.flatnonzero(core[p:-p] & (core[p + off : core.size - p + off] == 0)) + p
        cracks.extend((int(c), d) for c in idx)
    cracks.sort()

    seen: set[tuple[int, int]] = set()
    loops: list[list[int]] = []
    for start in cracks:
        if start in seen:
            continue
        c, d = start
        cells = [c]
        while True:
            seen.add((c, d))
            a = c + step[d]
            if flat[a]:
                b = a + step[_LEFT[d]]
                cells.append(a)
                if flat[b]:
                    cells.append(b)
                    c, d = b, _LEFT[d]
                else:
                    c = a
            else:
                d = _RIGHT[d]
            if (c, d) == start:
                break
        if len(cells) > 1 and cells[-1] == cells[0]:
            cells.pop()
        loops.append(cells)

    out = []
    for cells in loops:
        unpadded = [(c // p - 1 + y0) * width + (c % p - 1 + x0) for c in cells]
        first = unpadded.index(min(unpadded))
        out.append(EdgeLoop(tuple(unpadded[first:] + unpadded[:first])))
    out.sort(key=lambda loop: loop.cells[0])
    return out


def edge_mask(known: np.ndarray) -> np.ndarray:
    """Known cells with an unknown or off-map 8-neighbour (the discovered edge as a mask)."""
    return known & dilate(~known, outside=True)


def frontier(known: np.ndarray) -> np.ndarray:
    """Known cells with an unknown 8-neighbour on the map (off-map does not count): the
    cells from which exploring can go on, as flat indices in order."""
    return np.flatnonzero(known & dilate(~known))
