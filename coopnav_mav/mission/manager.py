"""The step cycle for two vehicles: start-up, observe -> plan -> fly -> log, abort, landing."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from coopnav_mav.config import MissionConfig
from coopnav_mav.grid import Coord
from coopnav_mav.logs import MissionLog
from coopnav_mav.mavlink.types import Ned, Telemetry, VehicleError
from coopnav_mav.mavlink.vehicle import (
    Vehicle,
    arm_when_ready,
    describe,
    send_targets,
    wait_arrival,
    wait_landed,
    wait_until,
)
from coopnav_mav.mission.frames import (
    DEFAULT_LOW_ALTITUDE_M,
    MissionFrame,
    VehicleFrame,
    high_altitude,
)
from coopnav_mav.mission.sensor import TrueMapWindow, WindowSensor
from coopnav_mav.sim import GridMission

LANDING_TIMEOUT_S = 120.0


class MissionAborted(VehicleError):
    """The mission stopped before its end; whatever had taken off was brought down."""

    def __init__(self, reason: str, took_off: bool) -> None:
        super().__init__(reason)
        self.took_off = took_off


class LinkLost(VehicleError):
    """A vehicle's heartbeat stayed away longer than the grace period."""


@dataclass(frozen=True)
class Altitudes:
    """The two vehicles' flight altitudes, metres above the start cell's ground."""

    low: float
    high: float

    @classmethod
    def of(cls, config: MissionConfig) -> Altitudes:
        """Low: ``altitude_m`` or 2 m; high: ``altitude_m`` or r * s / tan(fov / 2), never
        below the low altitude plus ``separation_m``."""
        v, gs = config.vehicles, config.ground_station
        low = v.low.altitude_m or DEFAULT_LOW_ALTITUDE_M
        high = v.high.altitude_m or high_altitude(config.radius, config.world.cell_size_m,
                                                  v.high.fov_deg, low, gs.separation_m)
        return cls(low, max(high, low + gs.separation_m))


class MissionManager:
    """Flies one mission with a low and a high vehicle, logging every step and event."""

    def __init__(self, config: MissionConfig, low: Vehicle, high: Vehicle, log: MissionLog,
                 sensor: WindowSensor | None = None,
                 progress: Callable[[dict[str, Any]], None] | None = None) -> None:
        self.config = config
        self.low, self.high = low, high
        self.vehicles = (high, low)  # take-off order: the high vehicle first
        self.log = log
        self.sensor = sensor or TrueMapWindow()
        self.progress = progress
        self.gs = config.ground_station
        self.altitudes = Altitudes.of(config)
        self.grid_frame = MissionFrame(config.start, config.world.cell_size_m)
        self.frames: dict[str, VehicleFrame] = {}
        self.mission = GridMission(config)
        self.events: list[dict[str, Any]] = []
        self.interrupt = threading.Event()
        """Set (by a signal handler, say) to abort the mission at the next safe point."""
        self._targets: dict[Vehicle, Ned] = {}
        self._seen: dict[str, Telemetry] = {}
        self._airborne = False
        self._reengaged: dict[str, int] = {}
        self._takeoff_time: float | None = None
        self._landed_time: float | None = None

    # -- events -----------------------------------------------------------------------
    def event(self, name: str, vehicle: Vehicle | None = None, **detail: Any) -> None:
        """Log an event (heartbeat lost / back, mode change, arm, failsafe, abort, ...)."""
        fields: dict[str, Any] = {"event": name, **detail}
        if vehicle is not None:
            fields["vehicle"] = vehicle.name
        record = self.log.write("event", **fields)
        self.events.append({k: v for k, v in record.items() if k != "type"})

    def _check_interrupt(self) -> None:
        """Raise KeyboardInterrupt here, at a safe point, once an interrupt was requested."""
        if self.interrupt.is_set():
            raise KeyboardInterrupt

    def _log_changes(self, vehicles: tuple[Vehicle, ...] | None = None
                     ) -> list[tuple[Vehicle, Telemetry, Telemetry]]:
        """Log every mode and arming change of ``vehicles`` (default: both) since the last
        look; (vehicle, before, now) for each vehicle seen before."""
        looked = []
        for v in vehicles or self.vehicles:
            t = v.telemetry()
            before = self._seen.get(v.name)
            self._seen[v.name] = t
            if before is None:
                continue
            if t.mode != before.mode:
                self.event("mode", v, mode=t.mode, previous=before.mode)
            if t.armed != before.armed:
                self.event("armed" if t.armed else "disarmed", v)
            looked.append((v, before, t))
        return looked

    def _poll(self) -> None:
        """Between commands on the ground: act on an interrupt request, log changes."""
        self._check_interrupt()
        self._log_changes()

    def _watch(self) -> None:
        """Log telemetry changes; on link loss pause (the other vehicle holds), resume if the
        link returns within the grace period, else raise ``LinkLost``; act on an interrupt
        request."""
        self._check_interrupt()
        for v, before, t in self._log_changes():
            if (t.mode != before.mode and self._airborne and t.alive
                    and before.mode == v.flavour.setpoint_mode):
                self._reengage(v, t.mode)
            if before.armed and not t.armed and self._airborne:
                raise VehicleError(f"{describe(v)} disarmed in flight")
            if not t.alive:
                self._pause_for(v)

    def _reengage(self, v: Vehicle, mode: str) -> None:
        """The autopilot left the setpoint mode on its own (a setpoint-loss failsafe): switch
        back, at most ``[ground_station] reengage_attempts`` times per vehicle, then give
        up."""
        self._reengaged[v.name] = self._reengaged.get(v.name, 0) + 1
        self.event("failsafe", v, mode=mode, reengage=self._reengaged[v.name])
        if self._reengaged[v.name] > self.config.ground_station.reengage_attempts:
            raise VehicleError(f"{describe(v)} left {v.flavour.setpoint_mode} for {mode} "
                               f"{self._reengaged[v.name]} times")
        v.resume()

    def _pause_for(self, lost: Vehicle) -> None:
        """Hold the other vehicle while ``lost`` is silent; resume or raise ``LinkLost``."""
        was_armed = self._seen[lost.name].armed
        self.event("heartbeat_lost", lost)
        others = [v for v in self.vehicles if v is not lost]
        for v in others:
            v.hold()
        if not wait_until(lambda: lost.telemetry().alive, self.gs.link_grace_s, 0.01,
                          on_poll=self._check_interrupt):
            raise LinkLost(f"lost the link to {describe(lost)} for longer than the "
                           f"{self.gs.link_grace_s:g} s grace period")
        self.event("heartbeat_back", lost)
        self._log_changes((lost,))
        t = self._seen[lost.name]
        if was_armed and not t.armed:
            raise VehicleError(f"{describe(lost)} came back landed and disarmed (its own "
                               f"failsafe, mode {t.mode}) after the link loss")
        if t.mode != lost.flavour.setpoint_mode and self._airborne:
            self.event("failsafe", lost, mode=t.mode)
            lost.resume()
        send_targets(self._targets)

    # -- flying -----------------------------------------------------------------------
    def _fly(self, targets: dict[Vehicle, Ned], send: bool = True
             ) -> tuple[dict[str, float], float]:
        """Stream the targets (unless ``send`` is False) and wait for every arrival; the
        arrival times and the milliseconds it took to put the setpoints on the wire."""
        t0 = time.perf_counter()
        self._targets = targets
        if send:
            send_targets(targets)
        latency_ms = (time.perf_counter() - t0) * 1e3
        arrivals = wait_arrival(targets, self.gs.acceptance_radius_m, self.gs.step_timeout_s,
                                self._watch)
        return arrivals, latency_ms

    def _position(self, v: Vehicle) -> Ned:
        position = v.telemetry().position
        if position is None:
            raise VehicleError(f"{describe(v)} sends no LOCAL_POSITION_NED")
        return position

    def _cell_of(self, v: Vehicle) -> Coord:
        """The cell under the vehicle's reported position, clamped to the map."""
        x, y = self.grid_frame.nearest_cell(self.frames[v.name].to_mission(self._position(v)))
        g = self.config.grid
        return (min(max(x, 1), g.width), min(max(y, 1), g.height))

    def _targets_for(self, cell: Coord) -> dict[Vehicle, Ned]:
        """Both vehicles over ``cell``: same north / east, each at its own altitude."""
        return {v: self.frames[v.name].to_local(
                    self.grid_frame.cell_center(cell, self.frames[v.name].altitude_m))
                for v in self.vehicles}

    def _align(self) -> None:
        """Frames of both vehicles from their ground positions and geodetic origins."""
        low_t, high_t = self.low.telemetry(), self.high.telemetry()
        takeoff = self._position(self.low)
        self.frames = {
            "low": self.grid_frame.align(takeoff, low_t.origin, low_t.origin,
                                         self.altitudes.low),
            "high": self.grid_frame.align(takeoff, low_t.origin, high_t.origin,
                                          self.altitudes.high),
        }
        self.event("frames", origins={n: f.origin_in_mission.to_list()
                                      for n, f in self.frames.items()},
                   altitudes={"low": self.altitudes.low, "high": self.altitudes.high})

    def _preflight(self) -> None:
        """Wait, up to ``[ground_station] preflight_timeout_s`` per vehicle, until each
        reports a usable position estimate (a booting autopilot's EKF has none yet)."""
        self._poll()
        for v in self.vehicles:
            def ready(v: Vehicle = v) -> bool:
                t = v.telemetry()
                return t.position_ok and t.position is not None and t.origin is not None
            if not wait_until(ready, self.gs.preflight_timeout_s, 0.01, on_poll=self._poll):
                raise VehicleError(f"{describe(v)} has no position estimate after the "
                                   f"pre-flight timeout of {self.gs.preflight_timeout_s:g} s")
            self.event("position_ok", v)

    def _take_off(self) -> None:
        """Arm and take off the high vehicle, then the low one; both go over the start cell."""
        self._preflight()
        self._align()
        for v in self.vehicles:
            arm_when_ready(v, self.gs.preflight_timeout_s,
                           on_poll=self._watch if self._airborne else self._poll)
            self._airborne = True
            self._takeoff_time = self._takeoff_time or time.monotonic()
            self._log_changes()  # the arming, unless a poll caught it already
            altitude = self.frames[v.name].altitude_m
            here = self._position(v)  # on the ground, before the climb starts
            v.takeoff(altitude)
            self.event("takeoff", v, altitude_m=altitude)
            self._fly({v: Ned(here.north, here.east, here.down - altitude)},
                      send=v.flavour.offboard_takeoff)
        self._fly(self._targets_for(self.config.start))

    def _step(self) -> bool:
        """One observe -> plan -> fly -> log cycle; False once the planner stops."""
        high_cell = self._cell_of(self.high)
        new_cells = self.sensor.observe(self.mission, high_cell)
        t0 = time.perf_counter()
        rec = self.mission.plan()
        plan_ms = (time.perf_counter() - t0) * 1e3
        if rec is None or rec.next_cell is None:
            return False
        targets = self._targets_for(rec.next_cell)
        arrivals, latency_ms = self._fly(targets)
        reached = self._cell_of(self.low)
        self.mission.advance(reached)
        record = self.log.write(
            "step", **rec.to_json(), observed=list(high_cell), new_cells=new_cells,
            reached=list(reached), plan_ms=round(plan_ms, 3),
            trajectory=[list(c) for c in rec.trajectory],
            setpoint_latency_ms=round(latency_ms, 3),
            setpoints={v.name: t.to_list() for v, t in targets.items()},
            arrival_s=arrivals)
        if self.progress is not None:
            self.progress(record)
        return True

    def _land(self, action: str = "land") -> None:
        """Bring both vehicles down (``land`` or ``rtl``) and disarm those still armed.
        Refusals are logged, never raised; a vehicle that did not take the command (its link
        is gone) is left to its own failsafe rather than waited for."""
        self._airborne = False
        commanded = []
        for v in self.vehicles:
            if not v.telemetry().armed:
                continue
            try:
                v.land() if action == "land" else v.return_to_launch()
            except VehicleError as exc:
                self.event("refused", v, action=action, reason=str(exc))
                continue
            self.event(action, v)
            commanded.append(v)
        for v in commanded:
            if wait_landed(v, LANDING_TIMEOUT_S, on_poll=self._log_changes):
                self.event("landed", v)
            if v.telemetry().armed:
                with contextlib.suppress(VehicleError):
                    v.disarm()
                    wait_until(lambda v=v: not v.telemetry().armed, 5.0)
        self._log_changes()
        self._landed_time = time.monotonic()

    # -- observers ----------------------------------------------------------------------
    def vehicle_states(self) -> dict[str, dict[str, Any]]:
        """Each vehicle's reported state for an observer (the live view), from any thread:
        mission-frame NED position (None before the frames are aligned), mode, armed, alive."""
        states = {}
        for v in self.vehicles:
            t, frame = v.telemetry(), self.frames.get(v.name)
            position = (frame.to_mission(t.position).to_list()
                        if frame is not None and t.position is not None else None)
            states[v.name] = {"position": position, "mode": t.mode, "armed": t.armed,
                              "alive": t.alive}
        return states

    # -- the mission ------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Fly the whole mission; the summary (also logged). Any failure or Ctrl-C brings
        both vehicles down before ``MissionAborted`` is raised with the reason."""
        reason: str | None = None
        try:
            self._take_off()
            while self._step():
                pass
            self._land()
        except (VehicleError, KeyboardInterrupt) as exc:
            reason = str(exc) if isinstance(exc, VehicleError) else "interrupted (Ctrl-C)"
            self.event("abort", reason=reason, action=self.gs.abort_action)
            self._land(self.gs.abort_action)
        summary = self.summary(reason)
        self.log.write("summary", **summary)
        if reason is not None:
            raise MissionAborted(reason, took_off=self._takeoff_time is not None)
        return summary

    def summary(self, abort_reason: str | None) -> dict[str, Any]:
        """The ``coopnav run --json`` summary: the sim result's keys plus flight figures."""
        out = self.mission.result().to_json()
        flight = (self._landed_time - self._takeoff_time
                  if self._takeoff_time and self._landed_time else 0.0)
        out.update(flight_time_s=round(flight, 3), events=self.events,
                   altitudes={"low": self.altitudes.low, "high": self.altitudes.high})
        if abort_reason is not None:
            out.update(status="aborted", reached=False, abort_reason=abort_reason)
        return out
