"""The grid-only mission loop: config -> result, no network, no clock.

``GridMission`` is the step logic the simulator and the flying ground station share, one
cycle at a time: ``observe(high_cell)`` reveals the window around where the high vehicle
is; ``plan()`` returns a ``StepRecord`` whose ``next_cell`` is the low vehicle's next cell
and ``high_next_cell`` the high vehicle's (the same cell unless the planner scouts);
``advance(low_cell, high_cell)`` records where each vehicle got to (``high_cell``
omitted: over the low vehicle). Fed the same cells it makes the same decisions, so a
flown mission and a simulated one visit the same cells.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from coopnav_mav.config import MissionConfig
from coopnav_mav.grid import Coord, GridMap, KnownMap
from coopnav_mav.perception.report import PerceptionReport
from coopnav_mav.planning import Problem, make_planner, path_cost, path_time
from coopnav_mav.planning.graph import free_space_distances, true_map_graph
from coopnav_mav.planning.scout import ScoutPlanner


@dataclass(frozen=True)
class StepRecord:
    """One planning step: where the low vehicle was, what it saw and where it goes."""

    step: int
    cell: Coord
    next_cell: Coord | None
    pois: tuple[Coord, ...]
    chosen: Coord | None
    chosen_cost: float | None
    known_cells: int
    revisits: int = 0
    back_and_forth: int = 0
    reason: str = ""
    trajectory: tuple[Coord, ...] = ()
    """The planned path from ``cell`` to ``chosen`` (not in the JSON record)."""
    high_cell: Coord | None = None
    """Where the high vehicle was when the step was planned (None: over ``cell``)."""
    high_next_cell: Coord | None = None
    """Where the high vehicle goes this cycle (None: over ``next_cell``)."""

    def to_json(self) -> dict[str, Any]:
        """The record with lists for coordinates."""
        high = self.high_cell or self.cell
        high_next = self.high_next_cell or self.next_cell
        return {
            "step": self.step,
            "cell": list(self.cell),
            "next_cell": list(self.next_cell) if self.next_cell else None,
            "high_cell": list(high),
            "high_next_cell": list(high_next) if high_next else None,
            "pois": [list(p) for p in self.pois],
            "chosen": list(self.chosen) if self.chosen else None,
            "chosen_cost": self.chosen_cost,
            "known_cells": self.known_cells,
            "revisits": self.revisits,
            "back_and_forth": self.back_and_forth,
        }


@dataclass(frozen=True)
class Reference:
    """Full-knowledge figures of a mission: the thesis's minimum time and lower bounds."""

    optimal_time: float
    optimal_cost: float
    optimal_path: tuple[Coord, ...]
    shortest_time: float


@dataclass(frozen=True)
class SimResult:
    """The outcome of a mission on the grid."""

    reached: bool
    status: str
    steps: int
    time: float
    cost: float
    path: tuple[Coord, ...]
    first_pois: tuple[Coord, ...]
    reference: Reference
    records: tuple[StepRecord, ...]
    revisits: int = 0
    back_and_forth: int = 0
    high_path: tuple[Coord, ...] = ()
    """The high vehicle's cells, one per cycle (the low vehicle's path unless it scouts)."""
    planning_s: float = field(default=0.0, compare=False)
    """Wall time the planner took over the run (varies run to run, so not compared)."""
    perception: PerceptionReport | None = None
    """A camera mission's collisions, map accuracy and frames (None: the window)."""

    @property
    def optimal_time(self) -> float:
        """Geometric length of the full-knowledge minimum-weight path."""
        return self.reference.optimal_time

    @property
    def ratio(self) -> float:
        """Time over the full-knowledge minimum (1.0 when start is the target)."""
        return self.time / self.optimal_time if self.optimal_time else 1.0

    def to_json(self) -> dict[str, Any]:
        """The stable keys of ``coopnav sim --json``."""
        return {
            "reached": self.reached,
            "steps": self.steps,
            "time": self.time,
            "cost": self.cost,
            "path": [list(c) for c in self.path],
            "first_pois": [list(c) for c in self.first_pois],
            "optimal_time": self.reference.optimal_time,
            "optimal_cost": self.reference.optimal_cost,
            "shortest_time": self.reference.shortest_time,
            "status": self.status,
            "revisits": self.revisits,
            "back_and_forth": self.back_and_forth,
            "high_path": [list(c) for c in self.high_path],
            **(self.perception.to_json() if self.perception else {}),
        }


def problem_of(config: MissionConfig, start: Coord | None = None) -> Problem:
    """What a planner needs of a mission config, from its start or from ``start``; the scout
    leash is ``[vehicles.high] max_lead_cells``, by default r - 1."""
    lead = config.vehicles.high.max_lead_cells
    return Problem(
        config.grid,
        config.start if start is None else start,
        config.target,
        config.free_space_threshold,
        config.graph,
        config.weights,
        max_lead_cells=config.radius - 1 if lead is None else lead,
    )


def reference(grid: GridMap, start: Coord, target: Coord, problem: Problem) -> Reference:
    """Minimum-weight path on the full true map (the r = max(m, n) run) and the geometric
    shortest path over non-obstacle cells."""
    full = true_map_graph(grid, problem.weights)
    s, t = grid.index(start), grid.index(target)
    dist = full.distances(s)
    path = tuple(grid.coord(c) for c in full.trace(dist, s, t) or [s])
    return Reference(
        path_time(list(path)), float(dist[t]), path, float(free_space_distances(grid, s)[t])
    )


class GridMission:
    """One mission's state on the grid: the known map, both vehicles' cells, the paths.

    A scouting planner's leash is ``[vehicles.high] max_lead_cells``, by default (and at
    most) r - 1: the farthest the high vehicle can be while the low vehicle and all eight
    cells it may step into stay in its window, so the low vehicle never plans a move into a
    cell nobody has seen.
    """

    def __init__(self, config: MissionConfig) -> None:
        self.config = config
        self.problem = problem_of(config)
        self.planner = make_planner(config.planner, self.problem)
        self.known = KnownMap(config.grid.width, config.grid.height)
        self.position: Coord = config.start
        self.high: Coord = config.start
        self.path: list[Coord] = [config.start]
        self.high_path: list[Coord] = [config.start]
        self.records: list[StepRecord] = []
        self.status = "running"
        self._visited = {config.start}
        self.revisits = 0
        self.back_and_forth = 0
        self.planning_s = 0.0
        """Wall time spent in the planner so far (not in the simulator)."""

    @property
    def done(self) -> bool:
        """Whether the mission has ended (reached, unreachable or step cap)."""
        return self.status != "running"

    def observe(self, cell: Coord) -> int:
        """Reveal the window of half-width r around ``cell``; return the new-cell count."""
        return self.known.reveal(cell, self.config.radius)

    def plan(self) -> StepRecord | None:
        """Plan one step from the current cell; None once the mission is over."""
        if self.done:
            return None
        if self.position == self.config.target:
            self.status = "reached"
            return None
        if len(self.path) - 1 >= self.config.step_cap:
            self.status = "step-cap"
            return None
        t0 = time.perf_counter()
        if isinstance(self.planner, ScoutPlanner):
            d = self.planner.plan_pair(self.known, self.position, self.high)
        else:
            d = self.planner.plan(self.known, self.position)
        self.planning_s += time.perf_counter() - t0
        rec = StepRecord(
            step=len(self.records),
            cell=self.position,
            next_cell=d.next_cell,
            pois=d.pois,
            chosen=d.chosen,
            chosen_cost=d.chosen_cost,
            known_cells=self.known.count,
            revisits=self.revisits,
            back_and_forth=self.back_and_forth,
            reason=d.reason,
            trajectory=d.trajectory,
            high_cell=self.high,
            high_next_cell=d.high_cell or d.next_cell,
        )
        self.records.append(rec)
        if d.next_cell is None:
            self.status = "unreachable"
        return rec

    def advance(self, cell: Coord, high_cell: Coord | None = None) -> None:
        """Record that the low vehicle is now at ``cell`` and the high one at ``high_cell``
        (None: over the low one), counting oscillation: a revisit enters a cell already
        visited, a back-and-forth returns to the cell of two moves ago (A-B-A)."""
        self.revisits += cell in self._visited
        self.back_and_forth += len(self.path) >= 2 and self.path[-2] == cell
        self._visited.add(cell)
        self.position = cell
        self.path.append(cell)
        self.high = high_cell or cell
        self.high_path.append(self.high)

    def result(self) -> SimResult:
        """The outcome so far (final once ``done``)."""
        c = self.config
        return SimResult(
            reached=self.status == "reached",
            status=self.status,
            steps=len(self.path) - 1,
            time=path_time(self.path),
            cost=path_cost(c.grid, self.path, c.weights),
            path=tuple(self.path),
            first_pois=self.records[0].pois if self.records else (),
            reference=reference(c.grid, c.start, c.target, self.problem),
            records=tuple(self.records),
            revisits=self.revisits,
            back_and_forth=self.back_and_forth,
            high_path=tuple(self.high_path),
            planning_s=self.planning_s,
        )


def simulate(config: MissionConfig) -> SimResult:
    """Run a whole mission on the grid, each vehicle reaching the cell it was sent to
    (the high vehicle over the low one unless the planner scouts)."""
    return run_grid(mission_for(config)).result()


def run_grid(mission: GridMission) -> GridMission:
    """Step ``mission`` to its end, each vehicle reaching the cell it was sent to; the
    mission itself, for its final state."""
    mission.observe(mission.config.start)
    while (rec := mission.plan()) is not None and rec.next_cell is not None:
        mission.advance(rec.next_cell, rec.high_next_cell)
        mission.observe(mission.high)
    return mission


def mission_for(config: MissionConfig) -> GridMission:
    """The mission stepper for the config's ``[sensor]``: the true-map window, or the
    camera pipeline (imported only then: it loads OpenCV)."""
    if config.sensor.kind == "camera":
        from coopnav_mav.perception.mission import CameraMission

        return CameraMission(config)
    return GridMission(config)
