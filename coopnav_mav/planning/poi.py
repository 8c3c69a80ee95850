"""Algorithm 2: points of interest from the node types along the discovered edge."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from coopnav_mav.grid import Cell, GridMap
from coopnav_mav.planning.edges import EdgeLoop

F, B = int(Cell.FREE), int(Cell.BOUNDARY)


def loop_points_of_interest(types: np.ndarray, loop: EdgeLoop, threshold: int) -> list[int]:
    """Algorithm 2 on one ring (as restated in thesis-facts.md), in walk order.

    For every transition N1 -> N2 (from the first cell on, the closing one last), with a
    free-space counter starting at 0: F -> B adds N2,
    B -> F adds N1; N2 free counts up and adds N2 once the count reaches ``threshold``
    (then resets); any other N2 resets the count. ``types`` holds cell types by flat index.
    """
    cells = loop.cells
    kinds = np.asarray(types)[list(cells)].tolist()
    out: list[int] = []
    count = 0
    n = len(cells)
    for i in range(1, n + 1):
        n1, n2 = cells[i - 1], cells[i % n]
        t1, t2 = kinds[i - 1], kinds[i % n]
        if t1 == F and t2 == B:
            out.append(n2)
        if t1 == B and t2 == F:
            out.append(n1)
        if t2 == F:
            count += 1
            if count >= threshold:
                out.append(n2)
                count = 0
        else:
            count = 0
    return out


def points_of_interest(
    grid: GridMap, loops: Iterable[EdgeLoop], threshold: int, target: int, target_known: bool
) -> list[int]:
    """The POIs P of a planning step as flat indices, in walk order, each once.

    Algorithm 2 runs on every loop; a cell on the map's own border is never a POI (it
    leads nowhere unknown); the target is added last when it is discovered.
    """
    w, h = grid.width, grid.height
    types = grid.flat
    seen: set[int] = set()
    out: list[int] = []
    for loop in loops:
        for c in loop_points_of_interest(types, loop, threshold):
            x, y = c % w, c // w
            if c in seen or x in (0, w - 1) or y in (0, h - 1):
                continue
            seen.add(c)
            out.append(c)
    if target_known and target not in seen:
        out.append(target)
    return out
