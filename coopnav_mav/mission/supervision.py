"""Flying under watch: each move streamed and waited for while both vehicles are looked at,
what their links report logged, a failsafe answered by re-engaging, a silent vehicle met by
holding the other one until it is back or the grace period ends."""

from __future__ import annotations

import threading
import time
from typing import Any

from coopnav_mav.clock import WALL, Clock
from coopnav_mav.config import MissionConfig
from coopnav_mav.geometry import Ned
from coopnav_mav.mavlink.types import Telemetry, VehicleError
from coopnav_mav.mavlink.vehicle import (
    Arrival,
    Vehicle,
    describe,
    send_targets,
    wait_arrival,
    wait_until,
)
from coopnav_mav.mission.landing import ModeWatch
from coopnav_mav.mission.placement import Placement
from coopnav_mav.mission.team import Team
from coopnav_mav.mission.timeline import Timeline

REPORT_PERIOD_S = 1.0
"""Seconds between two ``telemetry_rejected`` / ``stray_acks`` events of one vehicle."""


WALL_SLACK = 4.0
"""A flight wait measured on the vehicle's clock ends at the latest after this many times
its timeout of wall time (a vehicle whose clock stopped while it still talks)."""


class FlightTime:
    """Time as ``vehicle`` flies it: its own clock (``clock_s``) over its speedup, from
    the moment this was made, never slower than ``1 / WALL_SLACK`` of ``base``. A timeout of
    flight measured on it is not cut short when a simulator falls behind its speedup on a
    busy machine; without a vehicle clock yet, it is ``base``."""

    def __init__(self, vehicle: Vehicle, base: Clock) -> None:
        self.vehicle, self.base = vehicle, base
        self._wall0, self._own0 = base.now(), vehicle.clock_s()
        self._last = self._wall0

    def now(self) -> float:
        """Seconds since an arbitrary start (monotonic)."""
        wall = self.base.now()
        if self._own0 is None:
            return wall
        flown = (wall - self._wall0) / WALL_SLACK
        if (own := self.vehicle.clock_s()) is not None:
            flown = max(flown, (own - self._own0) / self.vehicle.time_scale)
        self._last = max(self._last, self._wall0 + flown)
        return self._last

    def sleep(self, seconds: float) -> None:
        """Sleep on the base clock."""
        self.base.sleep(seconds)


class LinkLost(VehicleError):
    """A vehicle's heartbeat (or believable telemetry) stayed away past the grace period."""


class LinkBug(VehicleError):
    """A bug in a link thread (logged there with its traceback): an abort, not a lost link."""


class Supervisor:
    """Looks at both vehicles between commands and while they fly; raises what ends the
    mission (``LinkLost``, ``LinkBug``, ``VehicleError``, ``KeyboardInterrupt`` on an
    interrupt request)."""

    def __init__(
        self,
        config: MissionConfig,
        team: Team,
        timeline: Timeline,
        place: Placement,
        clock: Clock = WALL,
    ) -> None:
        self.config, self.gs = config, config.ground_station
        self.team, self.timeline, self.place, self.clock = team, timeline, place, clock
        self.interrupt = threading.Event()
        """Set (by a signal handler, say) to abort the mission at the next safe point."""
        self.airborne = False
        """Whether the mission is flying (a disarm or a mode change is then a fault)."""
        self.modes = {
            team.role(v): ModeWatch(self.gs.mode_confirm_s / v.time_scale, clock) for v in team
        }
        """Fresh evidence of each vehicle's mode since its last command's ACK."""
        self._streaming: tuple[dict[Vehicle, Ned], dict[Vehicle, Ned] | None] = ({}, None)
        self._seen: dict[str, Telemetry] = {}
        self._engaged: set[str] = set()
        self._reengaged: dict[str, int] = {}
        self._reported: dict[str, tuple[float, dict[str, int]]] = {}

    def event(self, name: str, v: Vehicle | None = None, **detail: Any) -> None:
        """Log an event of ``v`` (None: of the mission)."""
        self.timeline.event(name, self.team.role(v) if v is not None else None, **detail)

    def check_interrupt(self) -> None:
        """Raise KeyboardInterrupt here, at a safe point, once an interrupt was requested."""
        if self.interrupt.is_set():
            raise KeyboardInterrupt

    def look(self, vehicles: list[Vehicle] | None = None) -> list[tuple[Vehicle, Telemetry]]:
        """Log every mode and arming change of ``vehicles`` (default: all) since the last
        look and what their links dropped, and measure how close the vehicles are;
        (vehicle, telemetry before) for each one seen before."""
        looked = []
        for v in vehicles or list(self.team):
            role, t = self.team.role(v), v.telemetry()
            self._report_link(v)
            before = self._seen.get(role)
            self._seen[role] = t
            self.modes[role].observe(t.mode, t.heartbeats)
            if before is None:
                continue
            if t.mode != before.mode:
                self.event("mode", v, mode=t.mode, previous=before.mode)
            if t.armed != before.armed:
                self.event("armed" if t.armed else "disarmed", v)
            looked.append((v, before))
        if any(t.armed for t in self._seen.values()):
            self.place.measure(self.timeline.phase)
        return looked

    def _report_link(self, v: Vehicle) -> None:
        """Log samples the guard dropped, stray ACKs and frames without a valid signature,
        each as the count since the last such event, at most once a ``REPORT_PERIOD_S``."""
        r, role = v.link_report(), self.team.role(v)
        counts = {
            "telemetry_rejected": (r.rejected, r.rejection),
            "stray_acks": (r.stray_acks, None),
            "signature_rejected": (r.unsigned + r.badly_signed, r.signing_reason),
        }
        at, before = self._reported.get(role, (-REPORT_PERIOD_S, dict.fromkeys(counts, 0)))
        now = time.monotonic()  # rate limiting the log is a wall-time matter
        if all(counts[k][0] == before[k] for k in counts) or now - at < REPORT_PERIOD_S:
            return
        self._reported[role] = (now, {k: total for k, (total, _) in counts.items()})
        for name, (total, reason) in counts.items():
            if total > before[name]:
                extra = {"reason": reason} if reason is not None else {}
                self.event(name, v, count=total - before[name], total=total, **extra)

    def check_link(self, v: Vehicle) -> None:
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

    def poll(self) -> None:
        """Between commands on the ground: act on an interrupt request, look at both
        vehicles, check their links."""
        self.check_interrupt()
        self.look()
        for v in self.team:
            self.check_link(v)

    def watch(self) -> None:
        """In flight: what ``poll`` does; a vehicle that disarmed raises; one out of the
        setpoint mode is switched back (``reengage``); on link loss (or telemetry that
        stayed unbelievable) pause, resume if it returns within the grace period, else
        raise ``LinkLost``."""
        self.check_interrupt()
        for v, before in self.look():
            t = self._seen[self.team.role(v)]
            self.check_link(v)
            if before.armed and not t.armed and self.airborne:
                raise VehicleError(f"{describe(v)} disarmed in flight")
            if not t.alive:
                self.pause_for(v, t.stale_reason)
            elif mode := self._out_of_setpoint_mode(v):
                self.reengage(v, mode)

    def engaged(self, v: Vehicle) -> None:
        """``v`` was just put in its setpoint mode (its command answered)."""
        role = self.team.role(v)
        self._engaged.add(role)
        self.modes[role].commanded(v.telemetry().heartbeats)

    def _out_of_setpoint_mode(self, v: Vehicle) -> str | None:
        """The other mode an engaged vehicle's heartbeats show steadily since the mode
        command (a failsafe, a pilot, or a change we never saw happen); else None."""
        role = self.team.role(v)
        steady = self.modes[role].steady()
        engaged = self.airborne and role in self._engaged
        return steady if engaged and steady not in (None, v.flavour.setpoint_mode) else None

    def reengage(self, v: Vehicle, mode: str) -> None:
        """The vehicle left the setpoint mode on its own: switch back, from where it is now
        (if that leg stays apart), at most ``reengage_attempts`` times, then give up."""
        role = self.team.role(v)
        self._reengaged[role] = self._reengaged.get(role, 0) + 1
        self.event("failsafe", v, mode=mode, reengage=self._reengaged[role])
        if self._reengaged[role] > self.gs.reengage_attempts:
            raise VehicleError(
                f"{describe(v)} left {v.flavour.setpoint_mode} for {mode} "
                f"{self._reengaged[role]} times"
            )
        if role in self.place.legs:  # its failsafe took it off its leg: back from where it is
            self.place.claim({v: self.place.legs[role].end}, from_here=True)
        v.resume()
        self.engaged(v)
        self.event("reengaged", v, mode=v.flavour.setpoint_mode)

    def pause_for(self, lost: Vehicle, why: str | None) -> None:
        """Hold the other vehicles while ``lost`` is silent (or its telemetry unbelievable);
        resume, or raise ``LinkLost`` once ``link_grace_s`` passed on the clock."""
        was_armed = self._seen[self.team.role(lost)].armed
        self.event("heartbeat_lost", lost, reason=why)
        for v in self.team.others(lost):
            if v.telemetry().position is not None:
                v.hold()
        back = wait_until(
            lambda: lost.telemetry().alive,
            self.gs.link_grace_s,
            0.01,
            on_poll=self.check_interrupt,
            clock=self.clock,
        )
        if not back:
            why = lost.telemetry().stale_reason or why
            raise LinkLost(
                f"lost the {describe(lost)} for longer than the "
                f"{self.gs.link_grace_s:g} s grace period ({why})"
            )
        self.event("heartbeat_back", lost)
        self.look([lost])
        t = self._seen[self.team.role(lost)]
        if was_armed and not t.armed:
            raise VehicleError(
                f"{describe(lost)} came back landed and disarmed (its own "
                f"failsafe, mode {t.mode}) after the link loss"
            )
        send_targets(*self._streaming)

    def fly(
        self,
        targets: dict[Vehicle, Ned],
        radius_m: float,
        velocities: dict[Vehicle, Ned] | None = None,
        horizontal: bool = False,
        extra_s: float = 0.0,
    ) -> tuple[dict[str, Arrival], float]:
        """Claim the legs to the (local) ``targets``, stream them with feed-forward
        ``velocities`` and watch until every vehicle arrived within ``radius_m`` (only
        horizontally if ``horizontal``, or past it along its velocity), up to
        ``step_timeout_s`` plus ``extra_s``. When and where each arrived (by role) and the
        milliseconds it took to put the setpoints on the wire."""
        t0 = time.perf_counter()
        frames = self.place.frames
        self.place.claim({v: frames[self.team.role(v)].to_mission(p) for v, p in targets.items()})
        self._streaming = (targets, velocities)
        send_targets(targets, velocities)
        for v in targets:
            self.check_link(v)
        latency_ms = (time.perf_counter() - t0) * 1e3
        arrivals = wait_arrival(
            targets,
            radius_m,
            self.gs.step_timeout_s + extra_s,
            self.watch,
            horizontal=horizontal,
            headings=velocities,
            clock=FlightTime(self.team.anchor, self.clock),
        )
        for v in targets:
            self.place.arrived(v)
        by_role = {self.team.role(v): arrivals[v.name] for v in targets}
        return by_role, latency_ms

    def climb(self, v: Vehicle, down: float, tolerance_m: float) -> None:
        """Watch both vehicles until ``v`` climbed to ``down`` of its local frame (within
        ``tolerance_m`` below it), up to ``step_timeout_s``."""

        def high_enough() -> bool:
            p = v.telemetry().position
            return p is not None and p.down <= down + tolerance_m

        flight_time = FlightTime(v, self.clock)
        if not wait_until(
            high_enough, self.gs.step_timeout_s, 0.002, on_poll=self.watch, clock=flight_time
        ):
            raise VehicleError(
                f"{describe(v)} did not climb to its altitude within {self.gs.step_timeout_s:g} s"
            )
