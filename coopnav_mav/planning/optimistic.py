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
"""

from __future__ import annotations

import itertools

import numpy as np

from coopnav_mav.grid import Coord, KnownMap
from coopnav_mav.planning.base import Decision, Problem
from coopnav_mav.planning.lookahead import ring_weights
from coopnav_mav.planning.support import cost_to_go, descend, passable_weights, weighted_graph


class OptimisticPlanner:
    """Descends the optimistic cost-to-go field, recomputed whenever knowledge changes."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        world = problem.world
        self._target = world.index(problem.target)
        self._true = passable_weights(problem) if problem.graph == "true-map" else None
        self._weight: np.ndarray | None = None
        self._field = np.empty(0)

    def field(self, known: KnownMap) -> tuple[np.ndarray, np.ndarray]:
        """The assumed weights and the optimistic cost-to-go (flat, N + 1 long), recomputed
        only when the assumed weights changed."""
        weight = self._true if self._true is not None else ring_weights(self.problem,
                                                                         known.mask)
        if self._weight is None or not np.array_equal(weight, self._weight):
            self._weight = weight
            self._field = cost_to_go(weighted_graph(self.problem, weight), self._target)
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
        chosen = next((a for a, b in itertools.pairwise(path) if b not in known),
                      path[-1])
        _, g = self.field(known)
        return Decision(path[1], (), chosen, float(g[self.problem.world.index(at)]), path)
