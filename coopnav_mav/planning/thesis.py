"""The thesis's planner (Chapters 3-4): POIs on the discovered edge, one Dijkstra, J = ||x* - p||.

Each step: trace every discovered-edge loop, pick points of interest with Algorithm 2,
run one single-source Dijkstra from the current cell on Algorithm 1's graph, and take
the first step of the trajectory to the POI closest to the target.

Tie rules (those of the reference simulations): among POIs of equal J the first in walk
order wins; among equal-cost paths, the path traced back by lowest-numbered predecessor.
A POI whose cheapest path crosses an obstacle is unreachable and skipped. With no
reachable POI, the planner heads for the reachable frontier cell (a known cell next to an
unknown cell on the map) of lowest J, ties to the lowest node number; with neither, the
target is unreachable.
"""

from __future__ import annotations

import numpy as np

from coopnav_mav.grid import Coord, KnownMap
from coopnav_mav.planning.base import Decision, Problem
from coopnav_mav.planning.edges import edge_loops, frontier
from coopnav_mav.planning.graph import GridGraph, cell_weights, obstacle_free, true_map_graph
from coopnav_mav.planning.poi import points_of_interest


class ThesisPlanner:
    """The faithful planner of the thesis (stateless between steps but for caches)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        world = problem.world
        self._weights = cell_weights(world, problem.weights)
        self._target = world.index(problem.target)
        self._true_graph = (
            true_map_graph(world, problem.weights) if problem.graph == "true-map" else None
        )

    def graph(self, known: KnownMap) -> GridGraph:
        """The digraph planned on: the known cells, or the whole true map."""
        if self._true_graph is not None:
            return self._true_graph
        w = self.problem.world
        return GridGraph(w.width, w.height, known.mask, self._weights)

    def pois(self, known: KnownMap) -> list[int]:
        """The step's points of interest (flat indices, walk order)."""
        p = self.problem
        return points_of_interest(
            p.world,
            edge_loops(known.mask),
            p.free_space_threshold,
            self._target,
            bool(known.mask.flat[self._target]),
        )

    def plan(self, known: KnownMap, at: Coord) -> Decision:
        """One planning step from ``at``."""
        world = self.problem.world
        src = world.index(at)
        pois = self.pois(known)
        graph = self.graph(known)
        dist = graph.distances(src)
        poi_coords = tuple(world.coord(c) for c in pois)

        ranked = sorted(range(len(pois)), key=lambda i: self._j2(pois[i]))
        for i in ranked:
            path = self._path(graph, dist, src, pois[i])
            if path is not None:
                return self._decide(path, poi_coords, pois[i])
        for c in sorted(frontier(known.mask).tolist(), key=lambda c: (self._j2(c), c)):
            path = self._path(graph, dist, src, c)
            if path is not None:
                return self._decide(path, poi_coords, c)
        return Decision(
            None,
            poi_coords,
            reason="target unreachable: no reachable point of interest or frontier cell",
        )

    def _j2(self, cell: int) -> int:
        """Squared J = ||x* - p||^2, exact in integers so equal J compare equal."""
        w = self.problem.world.width
        dx = cell % w - self._target % w
        dy = cell // w - self._target // w
        return dx * dx + dy * dy

    def _path(self, graph: GridGraph, dist: np.ndarray, src: int, cell: int) -> list[int] | None:
        if cell == src:
            return None
        path = graph.trace(dist, src, cell)
        if path is None or not obstacle_free(self.problem.world, path):
            return None
        return path

    def _decide(self, path: list[int], pois: tuple[Coord, ...], chosen: int) -> Decision:
        world = self.problem.world
        coords = tuple(world.coord(c) for c in path)
        return Decision(coords[1], pois, world.coord(chosen), self._j2(chosen) ** 0.5, coords)
