"""``frontier``: Yamauchi's frontier-based exploration with a bias toward the target.

A frontier cell is a known cell with an unknown neighbour on the map. Each step the
planner heads for the frontier cell (or the target, once known) of least
J = d(at, f) + lambda_min * octile(f, target): the cheapest known path to f plus the
straight-line 8-connected distance on. Unlike ``poi-lookahead`` the estimate ignores
known obstacles between f and the target, which isolates what the POIs and the
cost-to-go estimate contribute.
"""

from __future__ import annotations

import numpy as np

from coopnav_mav.grid import KnownMap
from coopnav_mav.planning.base import Problem
from coopnav_mav.planning.edges import frontier
from coopnav_mav.planning.support import GoalPlanner, lowest_weight, octile


class FrontierPlanner(GoalPlanner):
    """Frontier cells (flat order) then the target, by path cost + octile distance."""

    def __init__(self, problem: Problem) -> None:
        super().__init__(problem)
        w, h = problem.world.width, problem.world.height
        tx, ty = problem.target[0] - 1, problem.target[1] - 1
        dx = np.abs(np.arange(w)[None, :] - tx)
        dy = np.abs(np.arange(h)[:, None] - ty)
        self._estimate = np.append(lowest_weight(problem) * octile(dx, dy).ravel(), np.inf)

    def candidates(self, known: KnownMap) -> list[int]:
        """The frontier, then the target once it is known."""
        cells = frontier(known.mask).tolist()
        if known.mask.flat[self.target]:
            cells.append(self.target)
        return cells

    def estimate(self, known: KnownMap) -> np.ndarray:
        """The octile distance to the target, scaled by the cheapest weight."""
        return self._estimate
