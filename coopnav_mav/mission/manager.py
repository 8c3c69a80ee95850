"""The mission manager: one mission flown by a team of two vehicles, from the ground to the
ground. The phases live in their own modules (``takeoff``, ``steps``, ``descents``) over
shared parts (``flight``); this one runs them in order and guarantees the landing."""

from __future__ import annotations

import logging
import traceback
from collections.abc import Callable, Mapping
from typing import Any

from coopnav_mav.clock import WALL, Clock
from coopnav_mav.config import MissionConfig
from coopnav_mav.logs import FlownStepRecord, MissionLog, SummaryRecord, VehicleOutcome
from coopnav_mav.mavlink.types import VehicleError
from coopnav_mav.mavlink.vehicle import Vehicle
from coopnav_mav.mission.autopilot_setup import GeofenceInstaller, ParamInstaller
from coopnav_mav.mission.descents import land
from coopnav_mav.mission.flight import Flight
from coopnav_mav.mission.sensor import TrueMapWindow, WindowSensor
from coopnav_mav.mission.steps import StepCycle
from coopnav_mav.mission.takeoff import take_off
from coopnav_mav.mission.team import Team
from coopnav_mav.mission.timeline import summarise

logger = logging.getLogger(__name__)


class MissionAborted(VehicleError):
    """The mission stopped before its end; ``summary`` says where each vehicle ended up."""

    def __init__(self, reason: str, summary: SummaryRecord) -> None:
        super().__init__(reason)
        self.summary = summary

    @property
    def took_off(self) -> bool:
        """Whether any vehicle had been armed by the mission."""
        return (self.summary.flight_time_s or 0.0) > 0 or any(
            v.state != "down" for v in (self.summary.vehicles or {}).values()
        )


class MissionManager:
    """Flies one mission with a low and a high vehicle, logging every step and event.

    ``geofences`` and ``params`` are keyed by role: what puts a fence on that vehicle's
    autopilot (``[ground_station] autopilot_fence``) and what writes its failsafe
    parameters (``configure_failsafes``); without them the autopilots are left as they are.
    ``clock`` is what every wait runs on (a test's own clock flies fake vehicles in
    milliseconds)."""

    def __init__(
        self,
        config: MissionConfig,
        low: Vehicle,
        high: Vehicle,
        log: MissionLog,
        sensor: WindowSensor | None = None,
        progress: Callable[[FlownStepRecord], None] | None = None,
        geofences: Mapping[str, GeofenceInstaller] | None = None,
        params: Mapping[str, ParamInstaller] | None = None,
        clock: Clock = WALL,
    ) -> None:
        self.config = config
        self.team = Team(low, high)
        self.flight = Flight.build(config, self.team, log, geofences, params, clock)
        self.steps = StepCycle(self.flight, sensor or TrueMapWindow(), progress)

    @property
    def interrupt(self) -> Any:
        """Set it (from a signal handler, say) to abort the mission at the next safe point."""
        return self.flight.supervisor.interrupt

    def run(self) -> SummaryRecord:
        """Fly the whole mission; the summary (also logged). Any failure, Ctrl-C or
        unexpected error brings both vehicles down before ``MissionAborted`` is raised
        with the reason and the summary."""
        flight, gs = self.flight, self.config.ground_station
        reason: str | None = None
        trace: dict[str, Any] = {}
        try:
            take_off(flight)
            while self.steps.step():
                pass
        except (VehicleError, KeyboardInterrupt) as exc:
            reason = str(exc) if isinstance(exc, VehicleError) else "interrupted (Ctrl-C)"
        except Exception as exc:  # whatever broke, the vehicles come down first
            reason = f"internal error: {type(exc).__name__}: {exc}"
            trace["traceback"] = traceback.format_exc()
            logger.error("internal error in the mission manager\n%s", trace["traceback"])
        try:
            if reason is not None:
                flight.supervisor.event("abort", reason=reason, action=gs.abort_action, **trace)
        finally:  # a log that cannot be written must not keep the vehicles up
            land(flight, gs.abort_action if reason else self.config.end_action)
        flight.setup.restore_failsafes(flight.outcome)
        summary = self.summary(reason)
        flight.timeline.log.write(summary)
        if reason is not None or not flight.all_down:
            raise MissionAborted(reason or "a vehicle did not land", summary)
        return summary

    def summary(self, abort_reason: str | None) -> SummaryRecord:
        """The ``coopnav run --json`` summary (``timeline.summarise``) with this flight's
        altitudes, closest approach and where each vehicle ended up."""
        flight, place = self.flight, self.flight.place
        approach = place.approach.record()
        return summarise(
            flight.mission,
            flight.timeline,
            flight.outcome,
            abort_reason,
            altitudes=place.altitudes.by_role(),
            vehicles={r: flight.outcome.get(r, VehicleOutcome("unknown")) for r in self.team.roles},
            closest_approach_m=approach.closest_approach_m if approach else None,
            approach=approach,
            landed_apart_m=place.landed_apart() if flight.all_down else None,
        )

    def vehicle_states(self) -> dict[str, dict[str, Any]]:
        """Each vehicle's reported state for an observer (the live view), from any thread:
        mission-frame NED position (None before the frames are aligned), mode, armed, alive."""
        states = {}
        for role in self.team.roles:
            v = self.team[role]
            t, position = v.telemetry(), self.flight.place.mission_position(v)
            states[role] = {
                "position": position.to_list() if position is not None else None,
                "mode": t.mode,
                "armed": t.armed,
                "alive": t.alive,
            }
        return states
