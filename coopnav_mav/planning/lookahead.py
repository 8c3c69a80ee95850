"""``poi-lookahead``: the thesis's points of interest, chosen by the whole trip's cost.

The thesis picks the POI p closest to the target, J = ||x* - p||, which ignores the cost of
getting to p and lets the choice flip between POIs on opposite sides of an obstacle (its
Future work 1). Here J(p) = d(at, p) + h(p): the cheapest known path to p plus an
optimistic cost from p to the target, the cheapest path on the known map with known
obstacles impassable and each unknown cell at the cheapest type it can have (lambda_B
next to a known obstacle, since every obstacle wears a boundary ring; lambda_F elsewhere).
h never overestimates, and between two steps that reveal nothing J of the chosen POI
falls by exactly the step's cost while no other J falls faster, so the choice stays put;
ties keep the previous goal. The same h is the dead-end test: a POI whose only way on
runs back out of a known pocket carries that detour in h, and a POI from which no
optimistic path reaches the target has h = inf and is never chosen.

Candidates are Algorithm 2's POIs on every discovered-edge loop (Future work 3), then two
kinds of edge cell it cannot see: passage ends made of boundary cells only (Algorithm 2
marks a passage where the edge walk crosses F <-> B; a passage at most two cells wide has
no free cell, so here the walk's O <-> B crossings mark it the same way: O -> B adds N2,
B -> O adds N1), and the frontier cells on the map's own border, which the thesis never
makes POIs (its premise, that they lead nowhere unknown, fails for a border cell beside
unknown cells on the map). Only cells with an unknown neighbour on the map are added.
"""

from __future__ import annotations

import numpy as np

from coopnav_mav.grid import Cell, KnownMap, dilate
from coopnav_mav.planning.base import Problem
from coopnav_mav.planning.edges import edge_loops, frontier
from coopnav_mav.planning.poi import points_of_interest
from coopnav_mav.planning.support import (
    GoalPlanner,
    passable_weights,
    weighted_graph,
)


def ring_weights(problem: Problem, known: np.ndarray) -> np.ndarray:
    """Passable weights with each unknown cell at the cheapest type it can have: lambda_B
    next to a known obstacle (such a cell is B or O), lambda_F elsewhere."""
    weight = passable_weights(problem, known)
    ring = dilate(known & (problem.world.types == Cell.OBSTACLE)) & ~known
    weight[:-1][ring.ravel()] = problem.weights.boundary
    return weight


def passage_ends(types: np.ndarray, cells: tuple[int, ...]) -> list[int]:
    """Where an edge ring's walk crosses between obstacle and boundary: O -> B gives N2,
    B -> O gives N1 (Algorithm 2's F <-> B rule, one type down)."""
    out = []
    for n1, n2 in zip(cells, cells[1:] + cells[:1], strict=True):
        t1, t2 = types[n1], types[n2]
        if t1 == Cell.OBSTACLE and t2 == Cell.BOUNDARY:
            out.append(n2)
        elif t1 == Cell.BOUNDARY and t2 == Cell.OBSTACLE:
            out.append(n1)
    return out


class LookaheadPlanner(GoalPlanner):
    """The thesis's POIs with J = path cost to p + optimistic cost from p to the target."""

    def __init__(self, problem: Problem) -> None:
        super().__init__(problem)
        w, h = problem.world.width, problem.world.height
        border = np.zeros((h, w), dtype=bool)
        border[[0, -1], :] = border[:, [0, -1]] = True
        self._border = border.ravel()
        self._weight: np.ndarray | None = None
        self._h = np.empty(0)

    def candidates(self, known: KnownMap) -> list[int]:
        """Algorithm 2's POIs in walk order and the target once known, then the passage
        ends in walk order, then the border's frontier cells in node order."""
        p = self.problem
        loops = edge_loops(known.mask)
        pois = points_of_interest(
            p.world, loops, p.free_space_threshold, self.target, bool(known.mask.flat[self.target])
        )
        edge = frontier(known.mask)
        on_edge = np.zeros(self._border.size, dtype=bool)
        on_edge[edge] = True
        out, seen = list(pois), set(pois)
        extra = [c for loop in loops for c in passage_ends(p.world.flat, loop.cells)]
        for c in [*extra, *edge[self._border[edge]].tolist()]:
            if on_edge[c] and c not in seen:
                seen.add(c)
                out.append(c)
        return out

    def estimate(self, known: KnownMap) -> np.ndarray:
        """The optimistic cost-to-go, recomputed only when the assumed weights changed."""
        weight = ring_weights(self.problem, known.mask)
        if self._weight is None or not np.array_equal(weight, self._weight):
            self._weight = weight
            self._h = weighted_graph(self.problem, weight).distances_to(self.target)
        return self._h

    def reported_pois(self, candidates: list[int]) -> list[int]:
        """Every candidate: the thesis's POIs, passage ends and border frontier cells."""
        return candidates
