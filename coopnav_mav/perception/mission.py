"""A mission whose known map comes from the camera: render, classify, project, fuse, plan.

``CameraMission`` is ``GridMission`` with the window replaced by the pipeline. Each
``observe`` takes one frame of the synthetic world from where the high vehicle is (its
pose drawn with the noise level's wobble, latency and estimation error), classifies it,
projects it onto the cells and fuses it; the planners see the belief (``fusion.belief``)
as their world and known map, and are built afresh whenever the belief's cell types
change (``oracle`` keeps the true map: it is the bound, not a perceiving planner). A
planned move into a cell above ``max_step_probability`` is refused: the cell counts as an
obstacle until the next frame and the planner is asked again; with no safe move left the
pair look again, up to ``max_holds`` times, before the run ends as unreachable.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from coopnav_mav.config import MissionConfig
from coopnav_mav.grid import Cell, Coord, GridMap
from coopnav_mav.perception.camera import Pose, altitude_cells, footprint
from coopnav_mav.perception.classify import synthetic_classifier
from coopnav_mav.perception.fusion import belief, fuse_frame, logit, probability
from coopnav_mav.perception.render import NOISE, degrade, render, world_texture
from coopnav_mav.perception.report import PerceptionReport
from coopnav_mav.perception.settings import load_classifier
from coopnav_mav.perception.world import world_at
from coopnav_mav.planning import make_planner
from coopnav_mav.sim import GridMission, SimResult, StepRecord, problem_of


class CameraMission(GridMission):
    """One mission's state with the camera pipeline making the known map."""

    def __init__(self, config: MissionConfig) -> None:
        super().__init__(config)
        s = self.sensor = config.sensor
        self.noise = NOISE[s.noise]
        self.classifier = load_classifier(s.classifier) if s.classifier else synthetic_classifier
        self.altitude = altitude_cells(s, config.radius)
        shape = (config.grid.height, config.grid.width)
        self.log_odds = np.zeros(shape)
        self.seen = np.zeros(shape, dtype=bool)
        self.blocked = np.zeros(shape, dtype=bool)
        self.world = config.grid
        self._texture = world_texture(self.world.types == Cell.OBSTACLE, s.seed)
        self._belief: GridMap | None = None
        self.collisions: list[tuple[int, Coord]] = []
        self.footprints: list[np.ndarray] = []
        self.holds = self.blocked_moves = 0
        self.processing_s = 0.0
        self._refresh()

    def observe(self, cell: Coord) -> int:
        """Take one frame from over ``cell`` and fuse it; the number of newly known cells."""
        self._set_world(world_at(self.config.grid, self.config.changes, len(self.path) - 1))
        rng = np.random.default_rng([self.sensor.seed, len(self.footprints)])
        true_pose, told_pose = self._poses(cell, rng)
        image = degrade(render(self._texture, self.sensor, true_pose), self.noise, rng)
        self.footprints.append(footprint(self.sensor, told_pose))
        return self.process(image, told_pose)

    def process(self, image: np.ndarray, pose: Pose) -> int:
        """Fuse one frame taken at ``pose`` (as the vehicle reports it) into the belief; the
        number of newly known cells."""
        t0 = time.perf_counter()
        self.log_odds, seen = fuse_frame(
            self.log_odds, image, pose, self.sensor, self.classifier, self.config.radius
        )
        self.seen |= seen
        self.processing_s += time.perf_counter() - t0
        self.blocked[...] = False
        before = self.known.mask.copy()
        self._refresh()
        return int(np.count_nonzero(self.known.mask & ~before))

    def _poses(self, cell: Coord, rng: np.random.Generator) -> tuple[Pose, Pose]:
        """Where the camera really was at exposure, and the pose the frame is stamped with."""
        n = self.noise
        prev = self.high_path[-2] if len(self.high_path) > 1 else cell
        cx, cy = cell[0] - 0.5, cell[1] - 0.5
        ex = cx + n.latency * (prev[0] - cell[0])
        ey = cy + n.latency * (prev[1] - cell[1])
        roll, pitch = rng.normal(0.0, n.wobble_deg, 2)
        true = Pose(ex, ey, self.altitude, float(roll), float(pitch))
        dx, dy = rng.normal(0.0, n.position_sigma, 2)
        dr, dp, dyaw = rng.normal(0.0, n.attitude_sigma, 3)
        told = Pose(cx + dx, cy + dy, self.altitude, roll + dr, pitch + dp, float(dyaw))
        return true, told

    def _set_world(self, world: GridMap) -> None:
        """The true map now; the world's picture redrawn when it changed."""
        if world != self.world:
            self.world = world
            self._texture = world_texture(world.types == Cell.OBSTACLE, self.sensor.seed)

    def _refresh(self) -> None:
        """The known map and the planners' world from the belief; a fresh planner when a
        cell's type changed or a known cell became undecided."""
        types, known = belief(self.log_odds, self.seen, self.sensor, self.blocked)
        forgotten = bool(np.any(self.known.mask & ~known))
        self.known.mask[...] = known
        if self._belief is not None and types == self._belief and not forgotten:
            return
        self._belief = types
        if self.config.planner != "oracle":
            problem = dataclasses.replace(problem_of(self.config, self.position), world=types)
            self.planner = make_planner(self.config.planner, problem)

    def _safe(self, cell: Coord) -> bool:
        """Whether the low vehicle may enter ``cell``."""
        return bool(
            self.log_odds[cell[1] - 1, cell[0] - 1] <= logit(self.sensor.max_step_probability)
        )

    def plan(self) -> StepRecord | None:
        """Plan one step whose move is safe, refusing unsafe moves and looking again."""
        looks = 0
        while (rec := super().plan()) is not None:
            nxt = rec.next_cell
            if nxt is not None and self._safe(nxt):
                return rec
            self.records.pop()
            if nxt is not None and not self.blocked[nxt[1] - 1, nxt[0] - 1]:
                self.blocked_moves += 1
                self.blocked[nxt[1] - 1, nxt[0] - 1] = True
                self._refresh()
                continue
            if looks == self.sensor.max_holds:
                self.status = "unreachable"
                rec = dataclasses.replace(rec, next_cell=None, reason=rec.reason or "no safe move")
                self.records.append(rec)
                return rec
            looks += 1
            self.holds += 1
            self.status = "running"
            self.observe(self.high)
        return None

    def advance(self, cell: Coord, high_cell: Coord | None = None) -> None:
        """The low vehicle is now at ``cell``; a collision if that is a true obstacle."""
        super().advance(cell, high_cell)
        moves = len(self.path) - 1
        if world_at(self.config.grid, self.config.changes, moves)[cell] == Cell.OBSTACLE:
            self.collisions.append((moves, cell))

    def report(self) -> PerceptionReport:
        """The perception figures so far."""
        s, p = self.sensor, probability(self.log_odds)
        truth = self.world.types == Cell.OBSTACLE
        right = (p > s.obstacle_above) & truth | (p < s.free_below) & ~truth
        seen = int(np.count_nonzero(self.seen))
        return PerceptionReport(
            collisions=tuple(self.collisions),
            map_accuracy=int(np.count_nonzero(right & self.seen)) / seen if seen else 1.0,
            seen_cells=seen,
            frames=len(self.footprints),
            holds=self.holds,
            blocked=self.blocked_moves,
            footprints=tuple(tuple(map(tuple, f.round(6).tolist())) for f in self.footprints),
            processing_s=self.processing_s,
        )

    def result(self) -> SimResult:
        """The outcome so far, with the perception figures."""
        return dataclasses.replace(super().result(), perception=self.report())
