"""Algorithm 1: the weighted digraph over 8-adjacent cells (eq. 2.5), and its CSR form.

Every pair of 8-adjacent cells gets two directed edges; the weight of the edge entering
cell v is ``d * lambda(type of v)``, d = 1 for a straight step and sqrt(2) for a diagonal
one. ``to_networkx`` gives the graph for inspection; ``GridGraph`` is the fast form the
planners use (a CSR matrix over a subset of cells, searched with scipy's Dijkstra).
"""

from __future__ import annotations

import heapq
import itertools
import math
import sys
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import numpy as np

from coopnav_mav.grid import Cell, GridMap

if TYPE_CHECKING:
    import networkx as nx

SQRT2 = math.sqrt(2.0)

# The 8 moves (dx, dy) in a fixed order; straight moves first.
MOVES: tuple[tuple[int, int], ...] = (
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
)
MOVE_LENGTH = np.array([1.0 if dx == 0 or dy == 0 else SQRT2 for dx, dy in MOVES])

SMALL_GRAPH = 1024
"""Graphs of at most this many nodes are searched in Python unless scipy is already loaded:
importing scipy's Dijkstra costs about 0.23 s, more than a 16 x 16 run's searches in Python
(about 3 ms more than scipy's per run)."""


def load_compiled_search() -> None:
    """Import scipy's Dijkstra now, so that every later search in this process uses it: worth
    its import for a batch of more than about 80 small runs."""
    import scipy.sparse.csgraph  # noqa: F401


@dataclass(frozen=True)
class Weights:
    """The multipliers lambda_F, lambda_B, lambda_O of eq. 2.5 (all must be > 0)."""

    free: float = 1.0
    boundary: float = 10.0
    obstacle: float = 10000.0

    def by_type(self) -> np.ndarray:
        """Multipliers indexed by ``Cell`` value."""
        return np.array([self.free, self.boundary, self.obstacle])


def step_length(a: tuple[int, int], b: tuple[int, int]) -> float:
    """Geometric length of one move between 8-adjacent cells: 1 or sqrt(2)."""
    return SQRT2 if a[0] != b[0] and a[1] != b[1] else 1.0


def path_time(path: list[tuple[int, int]]) -> float:
    """The thesis's time of a path: 1 per straight step, sqrt(2) per diagonal step."""
    return math.fsum(step_length(a, b) for a, b in itertools.pairwise(path))


def path_cost(grid: GridMap, path: list[tuple[int, int]], weights: Weights) -> float:
    """Weighted cost of a path: the sum of its edge weights in Algorithm 1's graph."""
    lam = weights.by_type()
    return math.fsum(step_length(a, b) * lam[grid[b]] for a, b in itertools.pairwise(path))


def to_networkx(
    grid: GridMap, weights: Weights = Weights(), mask: np.ndarray | None = None
) -> nx.DiGraph:
    """Algorithm 1 as a networkx ``DiGraph`` over the cells of ``grid`` (only those where
    ``mask[y-1, x-1]`` is True, if given); nodes are (x, y) with attribute ``type``
    (``Cell``), edges carry ``weight``."""
    import networkx as nx  # only here: it is slow to import and the planners never need it

    lam = weights.by_type()
    g = nx.DiGraph()
    for y in range(1, grid.height + 1):
        for x in range(1, grid.width + 1):
            if mask is None or mask[y - 1, x - 1]:
                g.add_node((x, y), type=grid[(x, y)])
    for x, y in list(g.nodes):
        for dx, dy in MOVES:
            v = (x + dx, y + dy)
            if v in g:
                g.add_edge((x, y), v, weight=step_length((x, y), v) * lam[g.nodes[v]["type"]])
    return g


@cache
def _neighbours(width: int, height: int) -> np.ndarray:
    """(N + 1, 8) flat indices of each cell's neighbour per move; N (a sentinel) off-map."""
    n = width * height
    grid_x, grid_y = np.meshgrid(np.arange(width), np.arange(height))
    xs, ys = grid_x.ravel(), grid_y.ravel()
    out = np.full((n + 1, 8), n, dtype=np.int64)
    for k, (dx, dy) in enumerate(MOVES):
        nx_, ny_ = xs + dx, ys + dy
        ok = (nx_ >= 0) & (nx_ < width) & (ny_ >= 0) & (ny_ < height)
        out[:n, k] = np.where(ok, ny_ * width + nx_, n)
    out.setflags(write=False)
    return out


def dijkstra(
    indptr: np.ndarray,
    indices: np.ndarray,
    data: np.ndarray,
    source: int,
    compiled: bool | None = None,
) -> np.ndarray:
    """Single-source path costs over the CSR graph (``indptr``, ``indices``, ``data``, weights
    > 0), inf where unreachable.

    ``compiled`` picks scipy's search (True) or a heap search in Python (False); None picks
    the heap for graphs of up to ``SMALL_GRAPH`` nodes while scipy is not loaded. Both give
    the same floats: each cost is the least d(u) + w(u, v) over the settled predecessors.
    """
    n = indptr.size - 1
    if compiled is None:
        compiled = n > SMALL_GRAPH or "scipy.sparse.csgraph" in sys.modules
    if compiled:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra as search

        return search(csr_matrix((data, indices, indptr), shape=(n, n)), indices=source)
    first, head, weight = indptr.tolist(), indices.tolist(), data.tolist()
    dist = [math.inf] * n
    dist[source] = 0.0
    settled = [False] * n
    heap = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if settled[u]:
            continue
        settled[u] = True
        for k in range(first[u], first[u + 1]):
            v, dv = head[k], d + weight[k]
            if dv < dist[v]:
                dist[v] = dv
                heapq.heappush(heap, (dv, v))
    return np.array(dist)


class GridGraph:
    """Algorithm 1's digraph restricted to the cells where ``nodes`` is True, in CSR form.

    ``cell_weight[i]`` is the multiplier of entering cell i (flat index), so an edge u -> v
    weighs ``d(u, v) * cell_weight[v]``; it holds one more entry, inf, for the off-map
    sentinel (``cell_weights`` builds it so).
    """

    def __init__(self, width: int, height: int, nodes: np.ndarray, cell_weight: np.ndarray) -> None:
        self.width, self.height = width, height
        n = width * height
        self.ids = np.flatnonzero(nodes.ravel())
        self.local = np.full(n + 1, -1, dtype=np.int64)
        self.local[self.ids] = np.arange(self.ids.size)
        self.cell_weight = cell_weight
        nbr = _neighbours(width, height)[self.ids]
        nbr_local = self.local[nbr]
        ok = nbr_local >= 0
        self.data = (MOVE_LENGTH[None, :] * self.cell_weight[nbr])[ok]
        self.indices = nbr_local[ok]
        self.indptr = np.concatenate(([0], np.cumsum(ok.sum(axis=1))))

    def distances(self, source: int) -> np.ndarray:
        """Single-source Dijkstra from flat index ``source``: a flat (N + 1) array of path
        costs, inf for cells outside the graph or unreachable."""
        return self._flat(source, self.indptr, self.indices, self.data)

    def distances_to(self, target: int) -> np.ndarray:
        """Cheapest cost from every cell to flat index ``target`` (flat, N + 1 long, inf where
        there is none): one Dijkstra from the target over the reversed edges."""
        tails = np.repeat(np.arange(self.ids.size), np.diff(self.indptr))
        order = np.argsort(self.indices, kind="stable")
        counts = np.bincount(self.indices, minlength=self.ids.size)
        indptr = np.concatenate(([0], np.cumsum(counts)))
        return self._flat(target, indptr, tails[order], self.data[order])

    def _flat(
        self, cell: int, indptr: np.ndarray, indices: np.ndarray, data: np.ndarray
    ) -> np.ndarray:
        """``dijkstra`` from flat index ``cell`` spread onto the flat (N + 1) cell array."""
        out = np.full(self.width * self.height + 1, np.inf)
        if self.local[cell] >= 0:
            out[self.ids] = dijkstra(indptr, indices, data, int(self.local[cell]))
        return out

    def trace(self, dist: np.ndarray, source: int, target: int) -> list[int] | None:
        """The shortest path source -> target as flat indices, or None if unreachable.

        Ties between equal-cost paths follow the reference simulations: walking back from
        the target, each node takes the lowest-numbered predecessor u with
        d(u) + w(u, v) = d(v).
        """
        if not math.isfinite(dist[target]):
            return None
        nbr = _neighbours(self.width, self.height)
        path = [target]
        v = target
        while v != source:
            dv = float(dist[v])
            wv = self.cell_weight[v]
            tol = 1e-9 * max(1.0, dv)
            best = -1
            for k in range(8):
                u = int(nbr[v, k])
                if (best < 0 or u < best) and abs(dist[u] + MOVE_LENGTH[k] * wv - dv) <= tol:
                    best = u
            v = best
            path.append(v)
        path.reverse()
        return path


def cell_weights(grid: GridMap, weights: Weights) -> np.ndarray:
    """Multiplier of entering each cell of ``grid`` in flat-index order, then inf for the
    off-map sentinel."""
    return np.append(weights.by_type()[grid.flat], np.inf)


def obstacle_free(grid: GridMap, path: list[int]) -> bool:
    """Whether no cell of a flat-index path is an obstacle."""
    return not np.any(grid.flat[path] == Cell.OBSTACLE)


def true_map_graph(grid: GridMap, weights: Weights) -> GridGraph:
    """Algorithm 1's digraph over every cell of the true map (full knowledge)."""
    n = grid.width * grid.height
    return GridGraph(grid.width, grid.height, np.ones(n, dtype=bool), cell_weights(grid, weights))


def free_space_distances(grid: GridMap, source: int) -> np.ndarray:
    """Geometric path lengths from ``source`` over non-obstacle cells (1 per straight step,
    sqrt(2) per diagonal): the lower bound on any run's time, inf where unreachable."""
    n = grid.width * grid.height
    free = grid.flat != Cell.OBSTACLE
    return GridGraph(grid.width, grid.height, free, np.append(np.ones(n), np.inf)).distances(source)
