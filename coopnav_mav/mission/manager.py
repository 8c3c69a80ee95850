"""The step cycle for two vehicles: start-up, observe -> plan -> fly -> log, abort, landing."""

from __future__ import annotations

import logging
import math
import threading
import time
import traceback
from collections.abc import Callable, Mapping
from typing import Any

from coopnav_mav.config import MissionConfig
from coopnav_mav.grid import Coord
from coopnav_mav.logs import (
    AutopilotFenceEvent,
    EventRecord,
    FenceEvent,
    FlownStepRecord,
    FramesEvent,
    MissionLog,
    Phases,
    SummaryRecord,
    VehicleOutcome,
)
from coopnav_mav.logs.fields import Triple
from coopnav_mav.mavlink.flavour import Flavour
from coopnav_mav.mavlink.types import LandedState, Ned, Telemetry, VehicleError, origin_from
from coopnav_mav.mavlink.vehicle import (
    Arrival,
    Vehicle,
    arm_when_ready,
    describe,
    is_down,
    send_targets,
    wait_arrival,
    wait_until,
)
from coopnav_mav.mission.frames import Altitudes, MissionFrame, VehicleFrame
from coopnav_mav.mission.geo import GeoGrid
from coopnav_mav.mission.landing import Descent, Landing, ModeWatch, aside_cell, retrace
from coopnav_mav.mission.sensor import TrueMapWindow, WindowSensor
from coopnav_mav.mission.separation import ClosestApproach, Leg, Separation
from coopnav_mav.sim import GridMission, StepRecord

logger = logging.getLogger(__name__)

REPORT_PERIOD_S = 1.0
"""Wall seconds between two ``telemetry_rejected`` / ``stray_acks`` events of one vehicle."""
ON_GROUND_BELOW_M = 0.5
"""A vehicle lower than this above the ground is not flown anywhere on its way down."""
CAPTURE_CELLS = 0.4
"""Default capture distance of a pass-through step, in cells: well inside the next cell
(whose nearest centre it is), so the vehicle is seen there before it starts braking."""


GeofenceInstaller = Callable[[list[tuple[float, float]], float], None]
"""Puts an inclusion polygon of (lat, lon) vertices and a ceiling (metres above the
vehicle's home) on one vehicle's autopilot, verified; raises ``VehicleError``."""
ParamInstaller = Callable[[list[tuple[str, float, int]]], dict[str, float]]
"""Writes (name, value, MAV_PARAM_TYPE) parameters to one vehicle, each echo compared; the
values they had before. Raises ``VehicleError``."""


def step_reach_m(config: MissionConfig, flavours: tuple[Flavour, ...]) -> float:
    """How close to its next cell's centre a vehicle must come for a step to end: the
    capture distance; for stop-and-go steps the acceptance radius (by default what the
    autopilots hold) if that is smaller. Never half a cell or more, so the cell the vehicle
    is seen over is its next cell."""
    gs = config.ground_station
    capture = gs.capture_distance_m or CAPTURE_CELLS * config.world.cell_size_m
    return capture if gs.pass_through else min(capture, acceptance_m(config, flavours))


def acceptance_m(config: MissionConfig, flavours: tuple[Flavour, ...]) -> float:
    """Where a vehicle counts as having stopped at a setpoint: ``acceptance_radius_m``, or
    the largest hold tolerance of the autopilots flying."""
    return config.ground_station.acceptance_radius_m or max(f.hold_tolerance_m for f in flavours)


def _triple(p: Ned) -> Triple:
    """A point as the log writes it: (north, east, down) rounded to the millimetre."""
    north, east, down = p.to_list()
    return (north, east, down)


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


class LinkLost(VehicleError):
    """A vehicle's heartbeat (or believable telemetry) stayed away past the grace period."""


class LinkBug(VehicleError):
    """A bug in a link thread (logged there with its traceback): an abort, not a lost link."""


class TooClose(VehicleError):
    """A move would bring the two vehicles closer than the separation rule allows."""


class MissionManager:
    """Flies one mission with a low and a high vehicle, logging every step and event."""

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
    ) -> None:
        self.config = config
        self.low, self.high = low, high
        self.vehicles = (high, low)  # take-off order: the high vehicle first
        self.log = log
        self.sensor = sensor or TrueMapWindow()
        self.progress = progress
        self.geofences = geofences or {}
        """Vehicle name -> what puts a fence on its autopilot (``[ground_station]
        autopilot_fence``; none: the ground station's own fence only)."""
        self.params = params or {}
        """Vehicle name -> what writes parameters to its autopilot (the failsafes that keep
        the vehicles apart, ``[ground_station] configure_failsafes``)."""
        self.gs = config.ground_station
        self.separation = Separation(self.gs.separation_m, self.gs.horizontal_separation_m)
        self.legs: dict[str, Leg] = {}
        """Vehicle name -> what it was last commanded to do (mission frame): every new leg
        must be apart from the other vehicle's (``separation.py``)."""
        self.approach = ClosestApproach()
        self._phase = "takeoff"
        self._failsafes_before: dict[str, dict[str, float]] = {}
        self.altitudes = Altitudes.of(config)
        self.grid_frame = MissionFrame(
            config.start,
            config.world.cell_size_m,
            GeoGrid(config.geo.origin, config.geo.heading_deg, config.world.cell_size_m)
            if config.geo is not None
            else None,
        )
        self.fence = self.grid_frame.fence(
            config.grid.width, config.grid.height, self.gs.fence_margin_m, self.gs.max_altitude_m
        )
        self.frames: dict[str, VehicleFrame] = {}
        self.launch: dict[str, Ned] = {}
        """Where each vehicle stood at take-off, in the mission frame (logged in the frames
        event on a geo-referenced map, where it is off the start cell)."""
        self.mission = GridMission(config)
        self.events: list[EventRecord] = []
        self.interrupt = threading.Event()
        """Set (by a signal handler, say) to abort the mission at the next safe point."""
        self._targets: dict[Vehicle, Ned] = {}
        self._velocities: dict[Vehicle, Ned] | None = None
        self._seen: dict[str, Telemetry] = {}
        self._airborne = False
        self._reengaged: dict[str, int] = {}
        self._engaged: set[str] = set()
        """Vehicles put in their setpoint mode (so a steady other mode is a failsafe)."""
        self.modes = {
            v.name: ModeWatch(self.gs.mode_confirm_s / v.time_scale) for v in self.vehicles
        }
        """Vehicle name -> fresh evidence of its mode since its last command's ACK."""
        self._reported: dict[str, tuple[float, dict[str, int]]] = {}
        """Vehicle name -> time of its last link event and the counts it reported."""
        self._takeoff_time: float | None = None
        self._landed_time: float | None = None
        self._marks: dict[str, tuple[float, float | None]] = {}
        """When the mission's phases began or ended: wall (monotonic) time and the low
        vehicle's own clock (None before it sent a position)."""
        self._mark("start")
        self._high_cell: Coord | None = None
        """The cell the high vehicle was captured over in the last step."""
        flavours = tuple(v.flavour for v in self.vehicles)
        self.acceptance_m = acceptance_m(config, flavours)
        self.step_reach_m = step_reach_m(config, flavours)
        self.outcome: dict[str, VehicleOutcome] = {}

    # -- events -----------------------------------------------------------------------
    def event(self, name: str, vehicle: Vehicle | None = None, **detail: Any) -> None:
        """Log an event (heartbeat lost / back, mode change, arm, failsafe, abort, ...)."""
        self._log_event(
            EventRecord(event=name, vehicle=vehicle.name if vehicle else None, detail=detail)
        )

    def _log_event(self, record: EventRecord) -> None:
        """Write an event and keep it for the summary."""
        self.log.write(record)
        self.events.append(record)

    def _check_interrupt(self) -> None:
        """Raise KeyboardInterrupt here, at a safe point, once an interrupt was requested."""
        if self.interrupt.is_set():
            raise KeyboardInterrupt

    def _log_changes(
        self, vehicles: tuple[Vehicle, ...] | None = None
    ) -> list[tuple[Vehicle, Telemetry, Telemetry]]:
        """Log every mode and arming change of ``vehicles`` (default: both) since the last
        look, and what the link dropped (rate-limited); (vehicle, before, now) for each
        vehicle seen before."""
        looked = []
        for v in vehicles or self.vehicles:
            t = v.telemetry()
            self._report_link(v)
            before = self._seen.get(v.name)
            self._seen[v.name] = t
            self.modes[v.name].observe(t.mode, t.heartbeats)
            if before is None:
                continue
            if t.mode != before.mode:
                self.event("mode", v, mode=t.mode, previous=before.mode)
            if t.armed != before.armed:
                self.event("armed" if t.armed else "disarmed", v)
            looked.append((v, before, t))
        self._measure()
        return looked

    def observe_vehicles(self) -> None:
        """Log changes of both vehicles and measure how close they are (the landing's poll)."""
        self._log_changes()

    def _measure(self) -> None:
        """Take one look at how close the two vehicles are, while either is armed."""
        if not any(t.armed for t in self._seen.values()):
            return
        positions = {v.name: self.mission_position(v) for v in self.vehicles}
        if all(p is not None for p in positions.values()):
            self.approach.update({n: p for n, p in positions.items() if p is not None}, self._phase)

    def mission_position(self, v: Vehicle) -> Ned | None:
        """Where ``v`` is in the mission frame (None before the frames or a position)."""
        frame, p = self.frames.get(v.name), v.telemetry().position
        return None if frame is None or p is None else frame.to_mission(p)

    def to_local(self, v: Vehicle, point: Ned) -> Ned:
        """A mission-frame point in ``v``'s local frame."""
        return self.frames[v.name].to_local(point)

    def _report_link(self, v: Vehicle) -> None:
        """Log samples the guard dropped, stray ACKs and frames without a valid signature,
        each as the count since the last such event, at most once a ``REPORT_PERIOD_S``."""
        r = v.link_report()
        counts = {
            "telemetry_rejected": (r.rejected, r.rejection),
            "stray_acks": (r.stray_acks, None),
            "signature_rejected": (r.unsigned + r.badly_signed, r.signing_reason),
        }
        at, before = self._reported.get(v.name, (0.0, dict.fromkeys(counts, 0)))
        now = time.monotonic()
        if all(counts[k][0] == before[k] for k in counts) or now - at < REPORT_PERIOD_S:
            return
        self._reported[v.name] = (now, {k: total for k, (total, _) in counts.items()})
        for name, (total, reason) in counts.items():
            if total > before[name]:
                extra = {"reason": reason} if reason is not None else {}
                self.event(name, v, count=total - before[name], total=total, **extra)

    def _check_link(self, v: Vehicle) -> None:
        """Raise if a link thread around ``v`` hit a bug, a setpoint to ``v`` was kept back by
        the fence, or another ground station commands it (unless ``allow_other_gcs``)."""
        r = v.link_report()
        if r.internal_error is not None:
            raise LinkBug(f"internal error in the link of the {describe(v)}: {r.internal_error}")
        if r.blocked:
            raise VehicleError(f"a setpoint for the {describe(v)} was not sent: {r.blocked_reason}")
        if r.other_gcs and not self.gs.allow_other_gcs:
            ids = ", ".join(str(i) for i in sorted(r.other_gcs))
            raise VehicleError(
                f"another ground station (sysid {ids}) is on the link of the "
                f"{describe(v)}; stop it, or set [ground_station] "
                "allow_other_gcs = true to fly beside it"
            )

    def _poll(self) -> None:
        """Between commands on the ground: act on an interrupt request, log changes, check
        the links."""
        self._check_interrupt()
        self._log_changes()
        for v in self.vehicles:
            self._check_link(v)

    def _watch(self) -> None:
        """In flight: what ``_poll`` does; a vehicle that disarmed raises; one out of the
        setpoint mode is switched back (``_reengage``); on link loss (or telemetry that
        stayed unbelievable) pause, resume if it returns within the grace period, else
        raise ``LinkLost``."""
        self._check_interrupt()
        for v, before, t in self._log_changes():
            self._check_link(v)
            if before.armed and not t.armed and self._airborne:
                raise VehicleError(f"{describe(v)} disarmed in flight")
            if not t.alive:
                self._pause_for(v, t.stale_reason)
            elif mode := self._out_of_setpoint_mode(v):
                self._reengage(v, mode)

    def _engage(self, v: Vehicle) -> None:
        """Note that ``v`` was just put in its setpoint mode (its command answered)."""
        self._engaged.add(v.name)
        self.modes[v.name].commanded(v.telemetry().heartbeats)

    def _out_of_setpoint_mode(self, v: Vehicle) -> str | None:
        """The other mode an engaged vehicle's heartbeats show steadily since the mode
        command (a failsafe, a pilot, or a change we never saw happen); else None."""
        steady = self.modes[v.name].steady()
        if (
            self._airborne
            and v.name in self._engaged
            and steady not in (None, v.flavour.setpoint_mode)
        ):
            return steady
        return None

    def _reengage(self, v: Vehicle, mode: str) -> None:
        """The vehicle left the setpoint mode on its own: switch back, at most
        ``[ground_station] reengage_attempts`` times per vehicle, then give up."""
        self._reengaged[v.name] = self._reengaged.get(v.name, 0) + 1
        self.event("failsafe", v, mode=mode, reengage=self._reengaged[v.name])
        if self._reengaged[v.name] > self.gs.reengage_attempts:
            raise VehicleError(
                f"{describe(v)} left {v.flavour.setpoint_mode} for {mode} "
                f"{self._reengaged[v.name]} times"
            )
        if v.name in self.legs:  # its failsafe took it off its leg: back from where it is
            self._claim({v: self.legs[v.name].end}, from_here=True)
        v.resume()
        self._engage(v)
        self.event("reengaged", v, mode=v.flavour.setpoint_mode)

    def _pause_for(self, lost: Vehicle, why: str | None) -> None:
        """Hold the other vehicle while ``lost`` is silent (or its telemetry unbelievable);
        resume or raise ``LinkLost``."""
        was_armed = self._seen[lost.name].armed
        self.event("heartbeat_lost", lost, reason=why)
        for v in self.vehicles:
            if v is not lost and v.telemetry().position is not None:
                v.hold()
        if not wait_until(
            lambda: lost.telemetry().alive,
            self.gs.link_grace_s,
            0.01,
            on_poll=self._check_interrupt,
        ):
            why = lost.telemetry().stale_reason or why
            raise LinkLost(
                f"lost the {describe(lost)} for longer than the "
                f"{self.gs.link_grace_s:g} s grace period ({why})"
            )
        self.event("heartbeat_back", lost)
        self._log_changes((lost,))
        t = self._seen[lost.name]
        if was_armed and not t.armed:
            raise VehicleError(
                f"{describe(lost)} came back landed and disarmed (its own "
                f"failsafe, mode {t.mode}) after the link loss"
            )
        send_targets(self._targets, self._velocities)

    # -- flying -----------------------------------------------------------------------
    def _fly(
        self,
        targets: dict[Vehicle, Ned],
        velocities: dict[Vehicle, Ned] | None = None,
        send: bool = True,
        step: bool = False,
        extra_s: float = 0.0,
    ) -> tuple[dict[str, Arrival], float]:
        """Stream the targets (unless ``send`` is False), with feed-forward ``velocities``,
        and wait for every arrival (up to ``step_timeout_s`` plus ``extra_s``): for a
        ``step``, within ``step_reach_m`` (horizontally, or past the target, when passing
        through), so the vehicle is seen inside its next cell; else within the acceptance
        radius. When and where each vehicle arrived, and the milliseconds it took to put
        the setpoints on the wire."""
        passing = step and self.gs.pass_through
        t0 = time.perf_counter()
        if send:
            self._claim({v: self.frames[v.name].to_mission(p) for v, p in targets.items()})
            self._targets, self._velocities = targets, velocities
            send_targets(targets, velocities)
            for v in targets:
                self._check_link(v)
        latency_ms = (time.perf_counter() - t0) * 1e3
        radius = self.step_reach_m if step else self.acceptance_m
        arrivals = wait_arrival(
            targets,
            radius,
            self.gs.step_timeout_s + extra_s,
            self._watch,
            horizontal=passing,
            headings=velocities,
        )
        for v in targets:
            self.legs[v.name] = Leg.at(self.legs[v.name].end)
        return arrivals, latency_ms

    def _claim(self, ends: Mapping[Vehicle, Ned], from_here: bool = False) -> None:
        """Give each vehicle in ``ends`` its new leg (from its last leg's end, or with
        ``from_here`` from where it is now, to its end; mission frame) if every pair of
        current legs stays apart; else raise ``TooClose`` and nothing is sent: separation
        is checked here for every move in flight."""
        legs = dict(self.legs)
        for v, end in ends.items():
            here = self.mission_position(v) if from_here else None
            legs[v.name] = Leg(here, end) if here is not None else legs[v.name].then(end)
        moved, names = {v.name for v in ends}, list(legs)
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                if (a in moved or b in moved) and not self.separation.apart(legs[a], legs[b]):
                    raise TooClose(
                        f"the {a} and {b} vehicles would come within the separation: their "
                        f"next moves are {self.separation.why_not(legs[a], legs[b])}"
                    )
        self.legs = legs

    def _feed_forward(self, rec: StepRecord) -> dict[Vehicle, Ned] | None:
        """Cruise velocity along the planned trajectory beyond the next cell, for each
        vehicle heading there (none at the trajectory's end: the vehicle stops)."""
        path = rec.trajectory
        if not self.gs.pass_through or len(path) < 3 or path[1] != rec.next_cell:
            return None
        v = self.grid_frame.velocity(path[1], path[2], self.config.world.speed_m_s)
        heading = (rec.high_next_cell or rec.next_cell) == rec.next_cell
        return {self.low: v, **({self.high: v} if heading else {})}

    def _position(self, v: Vehicle) -> Ned:
        position = v.telemetry().position
        if position is None:
            raise VehicleError(f"{describe(v)} sends no LOCAL_POSITION_NED")
        return position

    def _cell_of(self, v: Vehicle, position: Ned | None = None) -> Coord:
        """The cell under the vehicle's reported position (or ``position`` of its frame),
        clamped to the map."""
        local = position or self._position(v)
        x, y = self.grid_frame.nearest_cell(self.frames[v.name].to_mission(local))
        g = self.config.grid
        return (min(max(x, 1), g.width), min(max(y, 1), g.height))

    def _targets_for(self, low_cell: Coord, high_cell: Coord) -> dict[Vehicle, Ned]:
        """Each vehicle over its cell (the same one unless the high vehicle scouts), at its
        own altitude."""
        cells = {"low": low_cell, "high": high_cell}
        return {
            v: self.frames[v.name].to_local(
                self.grid_frame.cell_center(cells[v.name], self.frames[v.name].altitude_m)
            )
            for v in self.vehicles
        }

    def _align(self) -> None:
        """Frames of both vehicles from their ground positions and geodetic origins; the
        mission fence spans the map and both launch points (each within ``max_transit_m``
        of the start cell), and bounds every setpoint."""
        low_t, high_t = self.low.telemetry(), self.high.telemetry()
        takeoff = self._position(self.low)
        self.frames = {
            "low": self.grid_frame.align(takeoff, low_t.origin, low_t.origin, self.altitudes.low),
            "high": self.grid_frame.align(
                takeoff, low_t.origin, high_t.origin, self.altitudes.high
            ),
        }
        self.launch = {
            v.name: self.frames[v.name].to_mission(self._position(v)) for v in self.vehicles
        }
        for v in self.vehicles:
            away = math.hypot(self.launch[v.name].north, self.launch[v.name].east)
            if away > self.gs.max_transit_m:
                check = (
                    "check [map] origin and heading_deg"
                    if self.grid_frame.geo is not None
                    else "fly it closer first"
                )
                raise VehicleError(
                    f"{describe(v)} stands {away:.0f} m from the start cell, farther than "
                    f"[ground_station] max_transit_m {self.gs.max_transit_m:g} m: {check}"
                )
        g = self.config.grid
        self.fence = self.grid_frame.fence(
            g.width, g.height, self.gs.fence_margin_m, self.gs.max_altitude_m, self.launch.values()
        )
        fences = {}
        for v in self.vehicles:
            frame = self.frames[v.name]
            here = frame.to_mission(self._position(v))
            self.legs[v.name] = Leg.at(here)
            if not self.fence.contains(here):
                raise VehicleError(
                    f"{describe(v)} stands {abs(here.north):.0f} m north / "
                    f"{abs(here.east):.0f} m east of the start cell, outside the mission "
                    f"fence ({self.gs.fence_margin_m:g} m around the map)"
                )
            fences[v.name] = frame.local_fence(self.fence)
            v.set_fence(fences[v.name])
        self._log_event(
            FramesEvent(
                origins={n: _triple(f.origin_in_mission) for n, f in self.frames.items()},
                altitudes=self._altitudes(),
                launch={n: _triple(p) for n, p in self.launch.items()}
                if self.grid_frame.geo is not None
                else None,
            )
        )
        self._log_event(FenceEvent(mission=self.fence, local=fences))
        self._install_geofences()
        self._install_failsafes()

    def _install_failsafes(self) -> None:
        """Before arming, set each autopilot's own link-loss failsafe so that it keeps the
        vehicles apart (``Flavour.separation_failsafes``: the low one lands in place, the
        high one returns at its own altitude), each written and read back; logged as a
        ``failsafes`` event with the values they had."""
        if not (self.params and self.gs.configure_failsafes):
            return
        for v in self.vehicles:
            above_home = self.frames[v.name].altitude_m + self.frames[v.name].origin_in_mission.down
            after_s = (self.gs.link_loss_timeout_s + self.gs.link_grace_s) * v.time_scale
            wanted = v.flavour.separation_failsafes(v.name, round(above_home, 2), after_s)
            try:
                self._failsafes_before[v.name] = self.params[v.name](wanted)
            except VehicleError as exc:
                raise VehicleError(f"{describe(v)} did not take its failsafes: {exc}") from None
            self.event(
                "failsafes",
                v,
                params={n: value for n, value, _ in wanted},
                before=self._failsafes_before[v.name],
            )
            self._poll()

    def _restore_failsafes(self) -> None:
        """Put back the failsafe parameters of every vehicle that is down (``[ground_station]
        restore_failsafes``); a vehicle that does not take them is an event, not an error."""
        if not self.gs.restore_failsafes:
            return
        for v in self.vehicles:
            before = self._failsafes_before.get(v.name)
            if not before or self.outcome.get(v.name, VehicleOutcome("unknown")).state != "down":
                continue
            kinds = {n: kind for n, _, kind in v.flavour.separation_failsafes(v.name, 0.0, 0.0)}
            try:
                self.params[v.name]([(n, value, kinds[n]) for n, value in before.items()])
            except VehicleError as exc:
                self.event("refused", v, action="restore_failsafes", reason=str(exc))
                continue
            self.event("failsafes_restored", v, params=before)

    def _install_geofences(self) -> None:
        """Before arming, put the mission area (the map plus ``fence_margin_m``, and the
        launch points on a geo-referenced map) and the ceiling on each autopilot as its own
        geofence, read back to verify; logged as ``autopilot_fence`` events."""
        if not self.geofences:
            return
        g = self.config.grid
        ring = self.grid_frame.fence_ring(
            g.width, g.height, self.gs.fence_margin_m, self.launch.values()
        )
        polygon = [self._wgs84(Ned(n, e, 0.0)) for n, e in ring]
        for v in self.vehicles:
            ceiling = self.gs.max_altitude_m + self.frames[v.name].origin_in_mission.down
            try:
                self.geofences[v.name](polygon, ceiling)
            except VehicleError as exc:
                raise VehicleError(f"{describe(v)} did not take the geofence: {exc}") from None
            self._log_event(
                AutopilotFenceEvent(
                    vehicle=v.name,
                    polygon=tuple((round(a, 8), round(b, 8)) for a, b in polygon),
                    ceiling_m=round(ceiling, 3),
                )
            )
            self._poll()

    def _wgs84(self, point: Ned) -> tuple[float, float]:
        """Latitude / longitude of a mission-frame point: from the map's geo-reference, or
        (without one) from the low vehicle's geodetic origin, flat-earth as the link's."""
        if self.grid_frame.geo is not None:
            return self.grid_frame.to_wgs84(point)
        origin = self.low.telemetry().origin
        if origin is None:
            raise VehicleError(f"{describe(self.low)} reports no geodetic origin")
        local = self.frames["low"].to_local(point)
        at = origin_from(origin, Ned(-local.north, -local.east, 0.0))  # origin + local
        return (at.lat, at.lon)

    def _preflight(self) -> None:
        """Wait, up to ``[ground_station] preflight_timeout_s`` per vehicle, until each
        reports a usable position estimate (a booting autopilot's EKF has none yet)."""
        self._poll()
        for v in self.vehicles:

            def ready(v: Vehicle = v) -> bool:
                t = v.telemetry()
                return t.position_ok and t.position is not None and t.origin is not None

            if not wait_until(ready, self.gs.preflight_timeout_s, 0.01, on_poll=self._poll):
                raise VehicleError(
                    f"{describe(v)} has no position estimate after the "
                    f"pre-flight timeout of {self.gs.preflight_timeout_s:g} s"
                )
            self.event("position_ok", v)

    def _take_off(self) -> None:
        """Arm and take off the high vehicle, then, once it is safely above the low one's
        altitude (plus the separation), the low one; both go over the start cell."""
        self._preflight()
        self._align()
        self._mark("preflight")
        for v in self.vehicles:
            altitude, ground = self.frames[v.name].altitude_m, self.launch[v.name]
            try:
                self._claim({v: Ned(ground.north, ground.east, ground.down - altitude)})
            except TooClose:
                low, high = self.launch["low"], self.launch["high"]
                apart = math.hypot(low.north - high.north, low.east - high.east)
                raise TooClose(
                    f"the high vehicle stands {apart:.1f} m from the low one, closer than "
                    f"[ground_station] horizontal_separation_m "
                    f"{self.gs.horizontal_separation_m:g} m: it would climb out over it; "
                    "park them farther apart"
                ) from None
            arm_when_ready(
                v,
                self.gs.preflight_timeout_s,
                on_poll=self._watch if self._airborne else self._poll,
            )
            self._airborne = True
            self._takeoff_time = self._takeoff_time or time.monotonic()
            self._log_changes()  # the arming, unless a poll caught it already
            here = self._position(v)  # on the ground, before the climb starts
            v.takeoff(altitude)
            self._engage(v)
            self.event("takeoff", v, altitude_m=altitude)
            clear = (
                altitude
                if v is self.low
                else min(altitude, self.altitudes.low + self.gs.separation_m)
            )
            # the high vehicle must be seen above the low one's band before that one lifts
            self._climb(v, here.down - clear, 0.0 if clear < altitude else self.acceptance_m)
            if v is self.high:
                leg = self.legs[v.name]
                self.legs[v.name] = Leg(
                    Ned(ground.north, ground.east, ground.down - clear), leg.end
                )
        self._fly(
            self._targets_for(self.config.start, self.config.start), extra_s=self._transit_s()
        )
        self._mark("takeoff")
        self._phase = "steps"

    def _transit_s(self) -> float:
        """Wall seconds the flight from the farthest launch point to the start cell takes at
        cruise speed."""
        farthest = max((math.hypot(p.north, p.east) for p in self.launch.values()), default=0.0)
        return farthest / self.config.world.speed_m_s / self.low.time_scale

    def _climb(self, v: Vehicle, down: float, tolerance_m: float) -> None:
        """Wait, watching both vehicles, until ``v`` climbed to ``down`` of its local frame
        (within ``tolerance_m`` below it)."""

        def high_enough() -> bool:
            p = v.telemetry().position
            return p is not None and p.down <= down + tolerance_m

        if not wait_until(high_enough, self.gs.step_timeout_s, 0.002, on_poll=self._watch):
            raise VehicleError(
                f"{describe(v)} did not climb to its altitude within {self.gs.step_timeout_s:g} s"
            )

    def _step(self) -> bool:
        """One observe -> plan -> fly -> log cycle; False once the planner stops. The cells
        each vehicle is said to have reached are those of the positions it was captured at,
        so a vehicle flying on through does not change what the planner is told."""
        high_cell = self._high_cell or self._cell_of(self.high)
        new_cells = self.sensor.observe(self.mission, high_cell)
        t0 = time.perf_counter()
        rec = self.mission.plan()
        plan_ms = (time.perf_counter() - t0) * 1e3
        if rec is None or rec.next_cell is None:
            return False
        self._mark("steps_start", again=False)
        targets = self._targets_for(rec.next_cell, rec.high_next_cell or rec.next_cell)
        at, latency_ms = self._fly(targets, self._feed_forward(rec), step=True)
        arrivals = {name: a.seconds for name, a in at.items()}
        # a vehicle seen past its cell's centre along its heading flew through that cell
        reached, self._high_cell = (
            cell if at[v.name].passed else self._cell_of(v, at[v.name].position)
            for v, cell in (
                (self.low, rec.next_cell),
                (self.high, rec.high_next_cell or rec.next_cell),
            )
        )
        self.mission.advance(reached, self._high_cell)
        self._mark("steps")
        record = FlownStepRecord.of(
            rec,
            observed=high_cell,
            new_cells=new_cells,
            reached=reached,
            plan_ms=round(plan_ms, 3),
            setpoint_latency_ms=round(latency_ms, 3),
            setpoints={v.name: _triple(t) for v, t in targets.items()},
            arrival_s=arrivals,
        )
        self.log.write(record)
        if self.progress is not None:
            self.progress(record)
        return True

    # -- landing ----------------------------------------------------------------------
    def altitude_of(self, v: Vehicle, t: Telemetry) -> float | None:
        """Metres above the start cell's ground, from the last believable position."""
        frame = self.frames.get(v.name)
        if t.position is None or frame is None:
            return None
        return round(-frame.to_mission(t.position).down, 2)

    def _land(self, action: str = "land") -> None:
        """Bring both vehicles down apart and see them there (``landing.py``): the low one
        where it is (``land``) or back over its flown cells at the start cell (``rtl``); the
        high one at its own altitude to a landing point ``horizontal_separation_m`` from
        the low one's, down there once the low one is. Waits up to ``landing_timeout_s``;
        where each vehicle ended up is in ``self.outcome``."""
        self._airborne = False
        self._phase = "landing"
        self._mark("landing_start", again=False)
        for v in self.vehicles:  # each is commanded from where it is now
            if (here := self.mission_position(v)) is not None and v.name in self.legs:
                self.legs[v.name] = Leg.at(here)
        start = time.monotonic()
        try:
            aligned = all(v.name in self.legs for v in self.vehicles)
            plans = self._descents(action) if aligned else {}
            Landing(self, plans, self.acceptance_m, self.gs.landing_timeout_s / 2).run(
                self.gs.landing_timeout_s
            )
        except Exception as exc:  # a bug in the landing must not leave a vehicle up
            logger.exception("internal error in the landing")
            self.event("landing_failed", reason=f"internal error: {exc!r}")
            left = self.gs.landing_timeout_s - (time.monotonic() - start)
            wait_until(self._land_in_place, max(left, 0.0), 0.01)
        self._mark("landing")
        for v in self.vehicles:
            t = v.telemetry()
            if v.name not in self.outcome:
                state = "airborne" if t.heartbeats and t.alive else "unknown"
                self.outcome[v.name] = VehicleOutcome(
                    state, t.armed, t.mode, self.altitude_of(v, t)
                )
                self.event("not_landed", v, **self.outcome[v.name].to_json())
        self._landed_time = time.monotonic()

    def _land_in_place(self) -> bool:
        """The landing's last resort: LAND for each vehicle not down whose descent where it
        is stays apart from the other one (the low one always is: the other is above or
        beside it); one that is not flies home at its own altitude first, and lands there
        once that is apart. Whether both are down."""
        self._log_changes()
        down = 0
        for v in self.vehicles:
            t = v.telemetry()
            if is_down(t):
                self.outcome.setdefault(v.name, VehicleOutcome("down"))
                down += 1
                continue
            here = self.mission_position(v)
            if here is None or not t.heartbeat_ok or t.mode in v.flavour.landing_modes:
                continue
            others = [self.mission_position(o) for o in self.vehicles if o is not v]
            leg = Leg(here, Ned(here.north, here.east, 0.0))
            if all(o is None or self.separation.apart(leg, Leg.at(o)) for o in others):
                self.command(v, "land" if t.landed is not LandedState.ON_GROUND else "disarm")
            elif v.name in self.launch:  # over the other one: home first, at its altitude
                home = Ned(self.launch[v.name].north, self.launch[v.name].east, here.down)
                if self.legs.get(v.name) != Leg.at(home) and self.command(v, "goto", home):
                    self.legs[v.name] = Leg.at(home)
        return down == len(self.vehicles)

    def _descents(self, action: str) -> dict[str, Descent]:
        """Each vehicle's way down for ``action``, mission frame: ``land`` where the low one
        is, the high one aside; ``rtl`` both back to where they took off, the low one over
        its flown cells and the straight transit it came by. A vehicle not up in the air
        (armed on the ground, say) only comes down where it is."""
        (low, low_at), (high, high_at) = (
            (self.mission_position(v) or self.legs[v.name].end, self.frames[v.name].altitude_m)
            for v in (self.low, self.high)
        )
        if action == "rtl" and -low.down > ON_GROUND_BELOW_M:
            back = [self.grid_frame.cell_center(c, low_at) for c in retrace(self.mission.path)]
            launch = self.launch["low"]  # and on the line it came by from where it stood
            back.append(Ned(launch.north, launch.east, -low_at))
            low_way = Descent(back, launch)
        else:
            low_way = Descent([], Ned(low.north, low.east, 0.0))
        if -high.down <= ON_GROUND_BELOW_M:
            return {"low": low_way, "high": Descent([], high, after="low")}
        spot = self._high_landing_spot(low_way.touchdown, action)
        return {
            "low": low_way,
            "high": Descent([Ned(spot.north, spot.east, -high_at)], spot, after="low"),
        }

    def _high_landing_spot(self, low_touchdown: Ned, action: str) -> Ned:
        """Where the high vehicle comes down: its launch point (``rtl``, or ``high_landing
        = "launch"``) if that is ``horizontal_separation_m`` plus the acceptance radius
        (what a landing may drift) from where the low one lands,
        else the nearest known free cell that is (``landing.aside_cell``), else its launch
        point all the same (the separation rule then holds it until the low one is down)."""
        launch = self.launch["high"]
        far = self.separation.horizontal_m + self.acceptance_m  # apart however each lands

        def apart(p: Ned) -> bool:
            return math.hypot(p.north - low_touchdown.north, p.east - low_touchdown.east) >= far

        if (action == "rtl" or self.gs.high_landing == "launch") and apart(launch):
            return launch
        cell = aside_cell(
            self.config.grid,
            self.mission.known,
            lambda c: self.grid_frame.cell_center(c, 0.0),
            low_touchdown,
            self.legs["high"].end,
            far,
        )
        return self.grid_frame.cell_center(cell, 0.0) if cell is not None else launch

    def command(self, v: Vehicle, action: str, target: Ned | None = None) -> bool:
        """Send one landing-phase command (``goto`` or ``descend``: the setpoint ``target``,
        in the setpoint mode; ``land``; ``disarm``); a refusal is logged, never raised;
        whether the vehicle took it."""
        try:
            if target is not None:
                v.set_target(self.to_local(v, target))
                if v.telemetry().mode != v.flavour.setpoint_mode:
                    v.resume()
            else:
                {"land": v.land, "disarm": v.disarm}[action]()
        except VehicleError as exc:
            self.event("refused", v, action=action, reason=str(exc))
            return False
        except Exception as exc:  # a bug must not end the landing: the next try may get through
            logger.exception("internal error commanding the %s vehicle to %s", v.name, action)
            self.event("refused", v, action=action, reason=f"internal error: {exc!r}")
            return False
        self.modes[v.name].commanded(v.telemetry().heartbeats)
        self.event(action, v, **({"to": _triple(target)} if target is not None else {}))
        return True

    # -- observers ----------------------------------------------------------------------
    def vehicle_states(self) -> dict[str, dict[str, Any]]:
        """Each vehicle's reported state for an observer (the live view), from any thread:
        mission-frame NED position (None before the frames are aligned), mode, armed, alive."""
        states = {}
        for v in self.vehicles:
            t, frame = v.telemetry(), self.frames.get(v.name)
            position = (
                frame.to_mission(t.position).to_list()
                if frame is not None and t.position is not None
                else None
            )
            states[v.name] = {
                "position": position,
                "mode": t.mode,
                "armed": t.armed,
                "alive": t.alive,
            }
        return states

    # -- the mission ------------------------------------------------------------------
    def run(self) -> SummaryRecord:
        """Fly the whole mission; the summary (also logged). Any failure, Ctrl-C or
        unexpected error brings both vehicles down before ``MissionAborted`` is raised
        with the reason and the summary."""
        reason: str | None = None
        trace: dict[str, Any] = {}
        try:
            self._take_off()
            while self._step():
                pass
        except (VehicleError, KeyboardInterrupt) as exc:
            reason = str(exc) if isinstance(exc, VehicleError) else "interrupted (Ctrl-C)"
        except Exception as exc:  # whatever broke, the vehicles come down first
            reason = f"internal error: {type(exc).__name__}: {exc}"
            trace["traceback"] = traceback.format_exc()
            logger.error("internal error in the mission manager\n%s", trace["traceback"])
        try:
            if reason is not None:
                self.event("abort", reason=reason, action=self.gs.abort_action, **trace)
        finally:  # a log that cannot be written must not keep the vehicles up
            self._land(self.gs.abort_action if reason else self.config.end_action)
        self._restore_failsafes()
        summary = self.summary(reason)
        self.log.write(summary)
        if reason is not None or not self.all_down:
            raise MissionAborted(reason or "a vehicle did not land", summary)
        return summary

    def _mark(self, name: str, again: bool = True) -> None:
        """Note that phase mark ``name`` is now (unless it was noted already and not
        ``again``)."""
        if again or name not in self._marks:
            self._marks[name] = (time.monotonic(), self.low.clock_s())

    def phases(self) -> Phases:
        """Seconds of vehicle time each phase took; a phase that never ran is 0. Read off the
        low vehicle's own clock where it sent one at both ends (a mock or SITL that fell
        behind and caught up ran faster than wall time x speedup), else scaled wall time."""
        m, scale = self._marks, self.low.time_scale

        def span(begin: str, end: str) -> float:
            if begin not in m or end not in m:
                return 0.0
            (wall0, clock0), (wall1, clock1) = m[begin], m[end]
            if clock0 is not None and clock1 is not None and clock1 >= clock0:
                return round(clock1 - clock0, 3)
            return round((wall1 - wall0) * scale, 3)

        return Phases(
            preflight_s=span("start", "preflight"),
            takeoff_s=span("preflight", "takeoff"),
            steps_s=span("steps_start", "steps"),
            landing_s=span("landing_start", "landing"),
        )

    @property
    def all_down(self) -> bool:
        """Whether both vehicles were seen on the ground and disarmed at the end."""
        return all(o.state == "down" for o in self.outcome.values()) and bool(self.outcome)

    def _landed_apart(self) -> float | None:
        """How far apart (horizontally) the two vehicles stand once both are down."""
        if not self.all_down:
            return None
        low, high = (self.mission_position(v) for v in (self.low, self.high))
        if low is None or high is None:
            return None
        return round(math.hypot(low.north - high.north, low.east - high.east), 2)

    def _altitudes(self) -> dict[str, float]:
        return {"low": self.altitudes.low, "high": self.altitudes.high}

    def summary(self, abort_reason: str | None) -> SummaryRecord:
        """The ``coopnav run --json`` summary: the sim result's fields plus flight figures,
        where each vehicle ended up, and ``status`` / ``reason`` of an abort."""
        result = self.mission.result()
        flight = (
            self._landed_time - self._takeoff_time
            if self._takeoff_time and self._landed_time
            else 0.0
        )
        status, reached, reason = result.status, result.reached, None
        if abort_reason is not None:
            status, reached, reason = "aborted", False, abort_reason
        elif not self.all_down:
            status, reason = "not_landed", "a vehicle did not land"
        ref = result.reference
        approach = self.approach.record()
        return SummaryRecord(
            status=status,
            reached=reached,
            steps=result.steps,
            time=result.time,
            cost=result.cost,
            path=result.path,
            first_pois=result.first_pois,
            optimal_time=ref.optimal_time,
            optimal_cost=ref.optimal_cost,
            shortest_time=ref.shortest_time,
            revisits=result.revisits,
            back_and_forth=result.back_and_forth,
            high_path=result.high_path,
            flight_time_s=round(flight, 3),
            phases=self.phases(),
            path_length_m=round(result.time * self.config.world.cell_size_m, 3),
            events=tuple(self.events),
            altitudes=self._altitudes(),
            vehicles={
                v.name: self.outcome.get(v.name, VehicleOutcome("unknown")) for v in self.vehicles
            },
            closest_approach_m=approach.closest_approach_m if approach else None,
            approach=approach,
            landed_apart_m=self._landed_apart(),
            abort_reason=abort_reason,
            reason=reason,
        )
