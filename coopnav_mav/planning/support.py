"""What the planners beyond the thesis share: passable weights, cost-to-go fields, and the
goal-selecting planner that ``poi-lookahead`` and ``frontier`` are both made of.

Conventions shared by every planner here: a known obstacle is never a node (it cannot be
entered at any cost, unlike Algorithm 1's lambda_O = 10000); an unknown cell is assumed
free (the freespace assumption) wherever a planner looks beyond the known map; equal costs
are ties within a relative 1e-9, broken by the lowest flat index (node number) unless a
planner documents otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from coopnav_mav.grid import Cell, Coord, KnownMap
from coopnav_mav.planning.base import Decision, Problem
from coopnav_mav.planning.edges import frontier
from coopnav_mav.planning.graph import SQRT2, GridGraph, cell_weights

TIE = 1e-9


def passable_weights(problem: Problem, known: np.ndarray | None = None) -> np.ndarray:
    """Multiplier of entering each cell (flat order, then inf for the off-map sentinel):
    the true weight, inf for obstacles; where ``known`` is given and False, lambda_F (the
    freespace assumption)."""
    w = cell_weights(problem.world, problem.weights)
    on_map = w[:-1]
    on_map[problem.world.flat == Cell.OBSTACLE] = np.inf
    if known is not None:
        on_map[~known.ravel()] = problem.weights.free
    return w


def weighted_graph(
    problem: Problem, weight: np.ndarray, nodes: np.ndarray | None = None
) -> GridGraph:
    """Algorithm 1's graph over the cells of finite ``weight`` (and ``nodes``, if given)."""
    ok = np.isfinite(weight[:-1])
    if nodes is not None:
        ok &= nodes.ravel()
    return GridGraph(problem.world.width, problem.world.height, ok, weight)


def octile(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """The 8-connected distance of moves by (dx, dy) >= 0 cells at weight 1, element-wise."""
    return np.maximum(dx, dy) + (SQRT2 - 1.0) * np.minimum(dx, dy)


def lowest_weight(problem: Problem) -> float:
    """The cheapest multiplier of a passable cell, so weight x octile never overestimates."""
    return min(problem.weights.free, problem.weights.boundary)


def descend(
    width: int,
    height: int,
    weight: np.ndarray,
    field: np.ndarray,
    at: int,
    toward: int | None = None,
) -> int | None:
    """The neighbour of ``at`` minimising step cost + ``field``; ties to the move whose
    direction is closest to that of the cell ``toward`` (if given; the largest cosine),
    then to the lowest index; None if every neighbour is impassable or has no finite
    ``field``."""
    x, y = at % width, at // width
    tx, ty = (x, y) if toward is None else (toward % width, toward // width)
    best, best_cost, best_pref = None, math.inf, math.inf
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            nx, ny = x + dx, y + dy
            if (dx or dy) and 0 <= nx < width and 0 <= ny < height:
                v = ny * width + nx
                c = (SQRT2 if dx and dy else 1.0) * weight[v] + field[v]
                if c == math.inf:
                    continue
                pref = -(dx * (tx - x) + dy * (ty - y)) / math.hypot(dx, dy)
                tol = TIE * max(1.0, best_cost)
                if (
                    best is None
                    or c < best_cost - tol
                    or (c <= best_cost + tol and pref < best_pref - TIE)
                ):
                    best, best_cost, best_pref = v, c, pref
    return best


class GoalPlanner:
    """Each step: among candidate cells, go to the one of least J = d(at, c) + h(c).

    d is the cheapest path cost on the planning graph (the known passable cells, or the
    whole true map in ``true-map`` mode); h is the subclass's optimistic estimate of the
    cost from c to the target. Equal J (within the tie tolerance) keeps the goal of the
    previous step, then the first candidate in order, so a choice only changes when what
    is known changes. When no candidate has finite J, the reachable frontier cells are the
    candidates; with none of those either, the target is unreachable.
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        world = problem.world
        self.target = world.index(problem.target)
        self.true_weight = passable_weights(problem)
        self._true_graph = (
            weighted_graph(problem, self.true_weight) if problem.graph == "true-map" else None
        )
        self._goal: int | None = None

    def candidates(self, known: KnownMap) -> list[int]:
        """Cells the planner may head for this step (flat, in tie order)."""
        raise NotImplementedError

    def estimate(self, known: KnownMap) -> np.ndarray:
        """Optimistic cost from each cell to the target (flat, N + 1 long)."""
        raise NotImplementedError

    def reported_pois(self, candidates: list[int]) -> list[int]:
        """The candidates worth reporting as the step's points of interest."""
        return []

    def plan(self, known: KnownMap, at: Coord) -> Decision:
        """One planning step from ``at``."""
        world = self.problem.world
        src = world.index(at)
        graph = self._true_graph or weighted_graph(self.problem, self.true_weight, known.mask)
        dist = graph.distances(src)
        h = self.estimate(known)
        cands = self.candidates(known)
        pois = tuple(world.coord(c) for c in self.reported_pois(cands))
        goal = self._select(cands, dist, h, src)
        if goal is None:
            goal = self._select(frontier(known.mask).tolist(), dist, h, src)
        if goal is None:
            return Decision(
                None,
                pois,
                reason="target unreachable: no candidate cell with a finite path and estimate",
            )
        self._goal = goal
        path = graph.trace(dist, src, goal)
        assert path is not None
        coords = tuple(world.coord(c) for c in path)
        return Decision(coords[1], pois, world.coord(goal), float(dist[goal] + h[goal]), coords)

    def _select(self, cands: list[int], dist: np.ndarray, h: np.ndarray, src: int) -> int | None:
        """The candidate of least finite J (tie rule in the class docstring)."""
        cells = np.array([c for c in cands if c != src], dtype=np.int64)
        if cells.size == 0:
            return None
        j = dist[cells] + h[cells]
        best = float(j.min())
        if not math.isfinite(best):
            return None
        tied = cells[j <= best + TIE * max(1.0, best)]
        if self._goal is not None and self._goal in tied:
            return self._goal
        return int(tied[0])
