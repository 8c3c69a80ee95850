"""The step cycle, top to bottom: the high vehicle's camera reveals its window, the planner
picks the next cell, the batteries are asked whether they last, both vehicles fly one step
under watch, the grid mission advances to the cells they were seen over, and the step is
logged."""

from __future__ import annotations

import time
from collections.abc import Callable

from coopnav_mav.geometry import Ned
from coopnav_mav.grid import Coord
from coopnav_mav.logs import FlownStepRecord
from coopnav_mav.mavlink.vehicle import Vehicle
from coopnav_mav.mission.energy import EnergyWatch
from coopnav_mav.mission.flight import Flight
from coopnav_mav.mission.sensor import WindowSensor
from coopnav_mav.mission.timeline import triple
from coopnav_mav.sim import StepRecord


class StepCycle:
    """Observe -> plan -> fly -> log, one step per ``step`` call, until the planner stops."""

    def __init__(
        self,
        flight: Flight,
        sensor: WindowSensor,
        progress: Callable[[FlownStepRecord], None] | None = None,
    ) -> None:
        self.flight = flight
        self.sensor = sensor
        self.progress = progress
        self.high_cell: Coord | None = None
        """The cell the high vehicle was captured over in the last step."""
        self.energy = EnergyWatch(flight)

    def step(self) -> bool:
        """One cycle; False once the planner stops. The cells each vehicle is said to have
        reached are those of the positions it was captured at, so a vehicle flying on
        through does not change what the planner is told."""
        f = self.flight
        team, mission = f.team, f.mission
        observed = self.high_cell or f.place.cell_of(team.high)
        new_cells = self.sensor.observe(mission, observed)
        t0 = time.perf_counter()
        rec = mission.plan()
        plan_ms = (time.perf_counter() - t0) * 1e3
        if rec is None or rec.next_cell is None:
            return False
        f.timeline.mark("steps_start", again=False)
        self.energy.check(rec.cell)
        cells = {"low": rec.next_cell, "high": rec.high_next_cell or rec.next_cell}
        targets = f.place.over(cells)
        passing = f.config.ground_station.pass_through
        at, latency_ms = f.supervisor.fly(
            targets, f.step_reach_m, self._feed_forward(rec), horizontal=passing
        )
        # a vehicle seen past its cell's centre along its heading flew through that cell
        reached = {
            role: cell if at[role].passed else f.place.cell_of(team[role], at[role].position)
            for role, cell in cells.items()
        }
        self.high_cell = reached["high"]
        mission.advance(reached["low"], reached["high"])
        f.timeline.mark("steps")
        record = FlownStepRecord.of(
            rec,
            observed=observed,
            new_cells=new_cells,
            reached=reached["low"],
            plan_ms=round(plan_ms, 3),
            setpoint_latency_ms=round(latency_ms, 3),
            setpoints={team.role(v): triple(t) for v, t in targets.items()},
            arrival_s={role: a.seconds for role, a in at.items()},
        )
        f.timeline.log.write(record)
        if self.progress is not None:
            self.progress(record)
        return True

    def _feed_forward(self, rec: StepRecord) -> dict[Vehicle, Ned] | None:
        """Cruise velocity along the planned trajectory beyond the next cell, for each
        vehicle heading there (none at the trajectory's end: the vehicle stops)."""
        f = self.flight
        path = rec.trajectory
        if not f.config.ground_station.pass_through or len(path) < 3 or path[1] != rec.next_cell:
            return None
        v = f.place.grid_frame.velocity(path[1], path[2], f.config.world.speed_m_s)
        heading = (rec.high_next_cell or rec.next_cell) == rec.next_cell
        return {f.team.low: v, **({f.team.high: v} if heading else {})}
