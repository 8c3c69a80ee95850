"""``oracle``: the full-knowledge shortest path, the lower bound every planner is held to.

It plans on the true map as if r were infinite (in both graph modes): one Dijkstra from
the target over the true passable cells gives every cell's cost-to-go, and each step goes
to the neighbour minimising step cost + cost-to-go, ties to the lowest node number.
"""

from __future__ import annotations

from coopnav_mav.grid import Coord, KnownMap
from coopnav_mav.planning.base import Decision, Problem
from coopnav_mav.planning.support import cost_to_go, descend, passable_weights, weighted_graph


class OraclePlanner:
    """Descends the true cost-to-go field; ignores the known map."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self._weight = passable_weights(problem)
        self._target = problem.world.index(problem.target)
        self._field = cost_to_go(weighted_graph(problem, self._weight), self._target)

    def plan(self, known: KnownMap, at: Coord) -> Decision:
        """One step down the true cost-to-go field from ``at``."""
        world = self.problem.world
        path = [world.index(at)]
        while path[-1] != self._target:
            nxt = descend(world.width, world.height, self._weight, self._field, path[-1])
            if nxt is None:
                return Decision(None, reason="target unreachable on the true map")
            path.append(nxt)
        coords = tuple(world.coord(c) for c in path)
        return Decision(coords[1] if len(coords) > 1 else None, (), self.problem.target,
                        float(self._field[path[0]]), coords,
                        "" if len(coords) > 1 else "already at the target")
