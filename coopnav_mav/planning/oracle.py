"""``oracle``: the full-knowledge shortest path, the lower bound every planner is held to.

It plans on the true map as if r were infinite (in both graph modes): one Dijkstra from
the target over the true passable cells gives every cell's cost-to-go, and the path
descends it, each cell going to the neighbour minimising step cost + cost-to-go, ties to
the lowest node number. The path is traced once and reused while the vehicle stays on it.
"""

from __future__ import annotations

from coopnav_mav.grid import Coord, KnownMap
from coopnav_mav.planning.base import Decision, Problem
from coopnav_mav.planning.support import descend, passable_weights, weighted_graph


class OraclePlanner:
    """Descends the true cost-to-go field; ignores the known map."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self._weight = passable_weights(problem)
        self._target = problem.world.index(problem.target)
        self._field = weighted_graph(problem, self._weight).distances_to(self._target)
        self._path: tuple[Coord, ...] = ()
        self._where: dict[Coord, int] = {}

    def plan(self, known: KnownMap, at: Coord) -> Decision:
        """The next step of the true shortest path from ``at``."""
        if at not in self._where and not self._trace(at):
            return Decision(None, reason="target unreachable on the true map")
        i = self._where[at]
        rest = self._path[i:]
        if len(rest) < 2:
            return Decision(None, reason="already at the target")
        return Decision(
            rest[1], (), self.problem.target, float(self._field[self.problem.world.index(at)]), rest
        )

    def _trace(self, at: Coord) -> bool:
        """Trace the path from ``at`` down the field; False if the target is unreachable."""
        world = self.problem.world
        path = [world.index(at)]
        while path[-1] != self._target:
            nxt = descend(world.width, world.height, self._weight, self._field, path[-1])
            if nxt is None:
                return False
            path.append(nxt)
        self._path = tuple(world.coord(c) for c in path)
        self._where = {c: i for i, c in enumerate(self._path)}
        return True
