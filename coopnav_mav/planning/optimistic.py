"""``optimistic``: fly the first step of the cheapest path on the most optimistic map the
knowledge allows.

Known cells cost their true weight (known obstacles are impassable); an unknown cell costs
the cheapest type it can have: lambda_B when 8-adjacent to a known obstacle (every obstacle
wears a boundary ring, so such a cell is B or O), lambda_F elsewhere. One Dijkstra from
the target over that map gives every cell's optimistic cost-to-go g, and the vehicle steps
to the neighbour minimising step cost + g. Ties go to the move whose direction is
closest to the straight line to the target (largest cosine), then to the lowest node
number: in open space this flies the straight line (a Bresenham-like mix of straight and
diagonal moves) rather than a wall or the map's border, where the lowest-number rule
puts equal-cost grid paths.

It is what ``poi-lookahead`` becomes when every frontier cell is a candidate (J = d + h
minimised over all of them is g at the vehicle's cell), without its candidate
restriction, which is what made ``poi-lookahead`` wander (docs/planners.md).

``learned`` is the same descent on an expected rather than a best-case map: an unknown
cell that the ring does not already price at lambda_B costs lambda_F / (1 - q), at most
lambda_B, where q is learned from the known map: among straight runs of two known free
cells (along x or y, either way) whose next cell is known, the share where that next cell
is not free. 1 / (1 - q) is the expected number of cells entered per cell of progress if
each cell ahead stops the run with probability q. With no run seen, q = 0: ``optimistic``.
"""

from __future__ import annotations

import itertools

import numpy as np

from coopnav_mav.grid import Cell, Coord, KnownMap
from coopnav_mav.planning.base import Decision, Problem
from coopnav_mav.planning.lookahead import ring_weights
from coopnav_mav.planning.support import descend, passable_weights, weighted_graph


class OptimisticPlanner:
    """Descends the optimistic cost-to-go field, recomputed whenever knowledge changes."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        world = problem.world
        self._target = world.index(problem.target)
        self._true = passable_weights(problem) if problem.graph == "true-map" else None
        self._weight: np.ndarray | None = None
        self._field = np.empty(0)

    def assumed_weights(self, known: KnownMap) -> np.ndarray:
        """Each cell's assumed multiplier (flat, N + 1 long): the ring-priced optimistic map."""
        return ring_weights(self.problem, known.mask)

    def field(self, known: KnownMap) -> tuple[np.ndarray, np.ndarray]:
        """The assumed weights and the cost-to-go over them (flat, N + 1 long), recomputed
        only when the assumed weights changed."""
        weight = self._true if self._true is not None else self.assumed_weights(known)
        if self._weight is None or not np.array_equal(weight, self._weight):
            self._weight = weight
            self._field = weighted_graph(self.problem, weight).distances_to(self._target)
        return self._weight, self._field

    def path(self, known: KnownMap, at: Coord) -> tuple[Coord, ...]:
        """The optimistic path from ``at`` to the target; () when there is none."""
        world = self.problem.world
        weight, g = self.field(known)
        path = [world.index(at)]
        if not np.isfinite(g[path[0]]):
            return ()
        while path[-1] != self._target:
            nxt = descend(world.width, world.height, weight, g, path[-1], self._target)
            if nxt is None:
                return ()
            path.append(nxt)
        return tuple(world.coord(c) for c in path)

    def plan(self, known: KnownMap, at: Coord) -> Decision:
        """The first step of the optimistic path; ``chosen`` is the last known cell on it
        (where the path leaves the known map), or the target when all of it is known."""
        path = self.path(known, at)
        if len(path) < 2:
            return Decision(None, reason="target unreachable: no optimistic path")
        chosen = next((a for a, b in itertools.pairwise(path) if b not in known), path[-1])
        _, g = self.field(known)
        return Decision(path[1], (), chosen, float(g[self.problem.world.index(at)]), path)


def stop_share(free: np.ndarray, non_free: np.ndarray) -> float:
    """Among known straight runs of two free cells (rows and columns, both ways) followed by a
    known cell, the share where that cell is not free; 0 when there is no such run."""
    stops = goes = 0
    for f, n in ((free, non_free), (free.T, non_free.T)):
        pair_fwd, pair_back = f[:, :-2] & f[:, 1:-1], f[:, 1:-1] & f[:, 2:]
        stops += int(np.count_nonzero(pair_fwd & n[:, 2:]))
        stops += int(np.count_nonzero(pair_back & n[:, :-2]))
        goes += 2 * int(np.count_nonzero(pair_fwd & f[:, 2:]))
    return stops / (stops + goes) if stops + goes else 0.0


class LearnedPlanner(OptimisticPlanner):
    """``optimistic`` with unknown free-looking cells at the learned expected weight."""

    def assumed_weights(self, known: KnownMap) -> np.ndarray:
        """The ring-priced map with each unknown cell still at lambda_F raised to
        lambda_F / (1 - q), at most lambda_B (module docstring)."""
        weight = ring_weights(self.problem, known.mask)
        lam, mask, types = self.problem.weights, known.mask, self.problem.world.types
        q = stop_share(mask & (types == Cell.FREE), mask & (types != Cell.FREE))
        cap = max(lam.free, lam.boundary)
        expected = cap if q == 1 else min(cap, lam.free / (1 - q))
        on_map = weight[:-1]
        on_map[(~mask).ravel() & (on_map == lam.free)] = expected
        return weight
