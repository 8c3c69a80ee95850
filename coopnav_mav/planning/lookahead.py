"""``poi-lookahead``: the thesis's points of interest, chosen by the whole trip's cost.

The thesis picks the POI p closest to the target, J = ||x* - p||, which ignores the cost of
getting to p and lets the choice flip between POIs on opposite sides of an obstacle (its
Future work 1). Here J(p) = d(at, p) + h(p): the cheapest known path to p plus the
cheapest cost from p to the target on the known map with every unknown cell assumed free
at lambda_F and known obstacles impassable (one Dijkstra from the target per step). h
never overestimates, and between two steps that reveal nothing J of the chosen POI falls
by exactly the step's cost while no other J falls faster, so the choice stays put; ties
keep the previous goal. The same h is the dead-end test: a POI whose only way on runs
back out of a known pocket carries that detour in h, and a POI from which no optimistic
path reaches the target has h = inf and is never chosen. POIs come from every
discovered-edge loop (Future work 3).
"""

from __future__ import annotations

import numpy as np

from coopnav_mav.grid import KnownMap
from coopnav_mav.planning.edges import edge_loops
from coopnav_mav.planning.poi import points_of_interest
from coopnav_mav.planning.support import (
    GoalPlanner,
    cost_to_go,
    passable_weights,
    weighted_graph,
)


class LookaheadPlanner(GoalPlanner):
    """The thesis's POIs with J = path cost to p + optimistic cost from p to the target."""

    def candidates(self, known: KnownMap) -> list[int]:
        """Algorithm 2's POIs on every edge loop, the target last once it is known."""
        p = self.problem
        return points_of_interest(p.world, edge_loops(known.mask), p.free_space_threshold,
                                  self.target, bool(known.mask.flat[self.target]))

    def estimate(self, known: KnownMap) -> np.ndarray:
        """Cost-to-go under the freespace assumption on what is known now."""
        weight = passable_weights(self.problem, known.mask)
        return cost_to_go(weighted_graph(self.problem, weight), self.target)

    def reported_pois(self, candidates: list[int]) -> list[int]:
        """The POIs themselves."""
        return candidates
