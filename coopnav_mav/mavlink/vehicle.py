"""The ``Vehicle`` interface both backends implement, and the operations built on it."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from coopnav_mav.clock import WALL, Clock
from coopnav_mav.mavlink.flavour import Flavour
from coopnav_mav.mavlink.guard import Fence
from coopnav_mav.mavlink.link import MavlinkLink, mavlink
from coopnav_mav.mavlink.types import (
    CommandError,
    CommandResult,
    LandedState,
    LinkReport,
    Ned,
    Telemetry,
    VehicleError,
)

TELEMETRY_HZ = {
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 50.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 5.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 2.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 1.0,
}
"""What the ground station asks each vehicle for (SET_MESSAGE_INTERVAL), Hz of vehicle time;
a flavour may add more (``Flavour.extra_telemetry_hz``)."""

MAX_WALL_HZ = 200.0
"""Cap on any one message's rate in wall-clock time, for vehicles running faster than real
time: the ground station's CPU stays flat whatever the speedup."""


class Vehicle(Protocol):
    """One multirotor behind a MAVLink link; positions are in its own local NED frame.
    Backends subclass it and inherit ``hold``."""

    name: str
    url: str
    sysid: int
    flavour: Flavour
    time_scale: float
    """How much faster than real time the vehicle runs (a SITL or mock speedup)."""

    def telemetry(self) -> Telemetry:
        """What the vehicle reported last."""

    def clock_s(self) -> float | None:
        """The vehicle's own clock: seconds since its boot in its latest LOCAL_POSITION_NED
        (None before one came)."""

    def link_report(self) -> LinkReport:
        """Dropped samples, blocked setpoints, stray ACKs and other GCSs around the vehicle."""

    def battery(self) -> float | None:
        """The charge left, 0 to 1, as the vehicle last reported it (None: not reported)."""

    def set_fence(self, fence: Fence) -> None:
        """Let setpoints leave only inside ``fence`` (this vehicle's local frame)."""

    def prepare_to_arm(self) -> None:
        """Put the vehicle in its flavour's arming mode if it is not there already."""

    def arm(self) -> CommandResult:
        """Send the arm command once; the result of its acknowledgement."""

    def takeoff(self, altitude_m: float) -> None:
        """Climb straight up to ``altitude_m`` above the current position (returns once
        commanded; wait for arrival with :func:`fly_to`)."""

    def set_target(self, target: Ned, velocity: Ned | None = None) -> None:
        """Fly to ``target``: stream it as the position setpoint from now on, with
        ``velocity`` (m/s, NED) as feed-forward if given (the vehicle flies through)."""

    def resume(self) -> None:
        """Re-enter the setpoint mode (OFFBOARD / GUIDED) after a failsafe left it."""

    def hold(self) -> None:
        """Stop and hover where the vehicle is: the setpoint becomes its position."""
        here = self.telemetry().position
        if here is not None:
            self.set_target(here)

    def land(self) -> None:
        """Land where the vehicle is."""

    def return_to_launch(self) -> None:
        """Fly home and land."""

    def disarm(self) -> None:
        """Stop the motors (refused by a vehicle in the air)."""

    def close(self) -> None:
        """Stop streaming and release the vehicle's resources."""


class LinkedVehicle(Vehicle):
    """What both backends share: the vehicle's identity on its link, liveness (heartbeat
    age and believable-position age), the fence, mode switches through the link's command
    protocol, and the setpoint lead-in before the mode switch (scaled to wall time)."""

    def __init__(
        self,
        name: str,
        link: MavlinkLink,
        sysid: int,
        flavour: Flavour,
        link_loss_timeout_s: float,
        time_scale: float,
        telemetry_timeout_s: float = 2.0,
    ) -> None:
        self.name = name
        self.url = link.url
        self.sysid = sysid
        self.flavour = flavour
        self._link = link
        self._loss = link_loss_timeout_s
        self._stale = telemetry_timeout_s
        self.time_scale = time_scale
        self._lead_in = flavour.setpoint_lead_in_s / time_scale

    def _liveness(self) -> dict[str, Any]:
        """``alive``, ``heartbeat_ok`` and ``stale_reason`` of a telemetry snapshot."""
        state = self._link.state(self.sysid)
        if state.heartbeat_age() >= self._loss:
            return {
                "alive": False,
                "heartbeat_ok": False,
                "stale_reason": f"no heartbeat for {self._loss:g} s",
            }
        now = time.monotonic()
        if state.last_position_at >= 0 and now - state.last_position_at >= self._stale:
            why = self._link.guard.state(self.sysid).last_reason or "none sent"
            return {
                "alive": False,
                "heartbeat_ok": True,
                "stale_reason": (
                    f"no believable position for {self._stale:g} s (last rejected: {why})"
                ),
            }
        return {"alive": True, "heartbeat_ok": True, "stale_reason": None}

    def clock_s(self) -> float | None:
        """The vehicle's own clock: seconds since its boot in its latest LOCAL_POSITION_NED
        (None before one came)."""
        local = self._link.state(self.sysid).messages.get("LOCAL_POSITION_NED")
        return None if local is None else local.time_boot_ms / 1000.0

    def battery(self) -> float | None:
        """BATTERY_STATUS's ``battery_remaining`` (else SYS_STATUS's) over 100; None while
        neither came or the vehicle says -1 (unknown)."""
        messages = self._link.state(self.sysid).messages
        for kind in ("BATTERY_STATUS", "SYS_STATUS"):
            if (msg := messages.get(kind)) is not None and msg.battery_remaining >= 0:
                return float(msg.battery_remaining) / 100.0
        return None

    def link_report(self) -> LinkReport:
        """Dropped samples, blocked setpoints, stray ACKs and other GCSs around the vehicle."""
        state, guard = self._link.state(self.sysid), self._link.guard.state(self.sysid)
        return LinkReport(
            guard.rejected,
            guard.last_reason,
            state.blocked,
            state.blocked_reason,
            state.stray_acks,
            frozenset(state.other_gcs | self._link.other_gcs_heartbeats),
            state.unsigned,
            state.badly_signed,
            state.signing_reason,
            internal_error=self._link.internal_error(self.sysid),
        )

    def set_fence(self, fence: Fence) -> None:
        """Let setpoints leave only inside ``fence`` (this vehicle's local frame)."""
        self._link.set_fence(self.sysid, fence)

    def set_mode(self, mode: str) -> None:
        """Switch to ``mode`` with MAV_CMD_DO_SET_MODE (retried while TEMPORARILY_REJECTED)."""
        params = self.flavour.set_mode_params(mode)
        result = retry_rejected(
            lambda: self._link.command_long(self.sysid, mavlink.MAV_CMD_DO_SET_MODE, params)
        )
        check(self, f"switch to {mode}", result)

    def prepare_to_arm(self, timeout_s: float = 5.0) -> None:
        """Put the vehicle in its flavour's arming mode if it is not there already, and wait
        (up to ``timeout_s``) until two heartbeats in a row show it: MAVSDK reads the mode
        from the heartbeat, and arms ArduPilot out of what it last saw (BRAKE after a LAND)."""
        mode = self.flavour.arming_mode
        if heartbeat_mode(self._link, self.sysid, self.flavour) == mode:
            return
        state = self._link.state(self.sysid)
        self.set_mode(mode)
        shown: list[int] = []  # counts of the heartbeats after the switch that showed it

        def shown_twice() -> bool:
            if heartbeat_mode(self._link, self.sysid, self.flavour) != mode:
                shown.clear()
            elif not shown or state.heartbeats > shown[-1]:
                shown.append(state.heartbeats)
            return len(shown) >= 2

        self._link.wait_for(shown_twice, timeout_s)


def heartbeat_mode(link: MavlinkLink, sysid: int, flavour: Flavour) -> str:
    """The mode of ``sysid``'s last heartbeat in the flavour's names (UNKNOWN before one)."""
    hb = link.state(sysid).heartbeat
    return flavour.mode_name(hb.custom_mode) if hb is not None else "UNKNOWN"


def describe(vehicle: Vehicle) -> str:
    """``low vehicle (sysid 1, udpin:127.0.0.1:14540)``, for messages."""
    return f"{vehicle.name} vehicle (sysid {vehicle.sysid}, {vehicle.url})"


def check(vehicle: Vehicle, what: str, result: CommandResult) -> None:
    """Raise ``CommandError`` (one sentence) unless ``result`` is ACCEPTED."""
    if result is not CommandResult.ACCEPTED:
        reason = "no acknowledgement" if result is CommandResult.TIMEOUT else result.name
        raise CommandError(f"{describe(vehicle)} refused to {what}: {reason}", result)


def took_off(vehicle: Vehicle, result: CommandResult, timeout_s: float = 2.0) -> CommandResult:
    """``result`` of NAV_TAKEOFF, or ACCEPTED if the vehicle is leaving the ground anyway: a
    retry whose first try got through (its ACK lost) is answered FAILED by ArduPilot, which
    refuses a take-off while flying. Waits up to ``timeout_s`` to see it airborne."""
    if result is not CommandResult.FAILED:
        return result
    flying = (LandedState.TAKEOFF, LandedState.IN_AIR)
    if wait_until(lambda: vehicle.telemetry().landed in flying, timeout_s):
        return CommandResult.ACCEPTED
    return result


def retry_rejected(
    request: Callable[[], CommandResult], timeout_s: float = 2.0, period_s: float = 0.05
) -> CommandResult:
    """Repeat ``request`` while the vehicle answers TEMPORARILY_REJECTED (PX4 refuses OFFBOARD
    until it sees the setpoint stream), up to ``timeout_s``; the last result."""
    deadline = time.monotonic() + timeout_s
    while (result := request()) is CommandResult.TEMPORARILY_REJECTED:
        if time.monotonic() + period_s > deadline:
            break
        time.sleep(period_s)
    return result


def wait_until(
    condition: Callable[[], bool],
    timeout_s: float,
    period_s: float = 0.005,
    on_poll: Callable[[], object] | None = None,
    clock: Clock = WALL,
) -> bool:
    """Poll ``condition`` until it holds or ``timeout_s`` passes on ``clock``; whether it
    held. ``on_poll`` runs before every check and may raise to interrupt."""
    deadline = clock.now() + timeout_s
    while True:
        if on_poll is not None:
            on_poll()
        if condition():
            return True
        if clock.now() >= deadline:
            return False
        clock.sleep(period_s)


def arm_when_ready(
    vehicle: Vehicle,
    timeout_s: float,
    backoff_s: float = 0.5,
    on_poll: Callable[[], None] | None = None,
    clock: Clock = WALL,
) -> None:
    """Put the vehicle in its arming mode, then arm, retrying TEMPORARILY_REJECTED / FAILED /
    TIMEOUT (a vehicle not ready yet) with exponential back-off until ``timeout_s``; DENIED
    and UNSUPPORTED raise. ``on_poll`` runs while waiting and may raise to interrupt."""
    deadline = clock.now() + timeout_s
    while True:
        vehicle.prepare_to_arm()
        result = vehicle.arm()
        if result is CommandResult.ACCEPTED:
            armed = wait_until(
                lambda: vehicle.telemetry().armed, max(deadline - clock.now(), 2), clock=clock
            )
            if armed:
                return
            result = CommandResult.FAILED
        if result in (CommandResult.DENIED, CommandResult.UNSUPPORTED):
            check(vehicle, "arm", result)
        if clock.now() + backoff_s > deadline:
            check(vehicle, f"arm within the pre-flight timeout of {timeout_s:g} s", result)
        wait_until(lambda: False, backoff_s, on_poll=on_poll, clock=clock)
        backoff_s = min(backoff_s * 2, 5.0)


@dataclass(frozen=True)
class Arrival:
    """When (seconds after the wait began) and where a vehicle was first seen within reach
    of its target; ``passed`` if it was seen beyond it along its heading instead."""

    seconds: float
    position: Ned
    passed: bool = False


def arrived(
    vehicle: Vehicle,
    target: Ned,
    radius_m: float,
    horizontal: bool = False,
    heading: Ned | None = None,
) -> Arrival | None:
    """Where the vehicle is if it lies within ``radius_m`` of ``target`` (only north / east
    counted when ``horizontal``) or, flying along ``heading``, has passed it with at most
    ``radius_m`` to the side; else None (``seconds`` is left 0 for the caller)."""
    p = vehicle.telemetry().position
    if p is None:
        return None
    reach = Ned(p.north, p.east, target.down) if horizontal else p
    if reach.distance(target) <= radius_m:
        return Arrival(0.0, p)
    if heading is None or not (speed := math.hypot(heading.north, heading.east)):
        return None
    dn, de = p.north - target.north, p.east - target.east
    ahead = (dn * heading.north + de * heading.east) / speed
    aside = abs(dn * heading.east - de * heading.north) / speed
    return Arrival(0.0, p, passed=True) if ahead >= 0 and aside <= radius_m else None


def send_targets(
    targets: Mapping[Vehicle, Ned], velocities: Mapping[Vehicle, Ned] | None = None
) -> None:
    """Start streaming each vehicle's target setpoint, with its feed-forward velocity if
    given (the first one goes out at once)."""
    for vehicle, target in targets.items():
        vehicle.set_target(target, (velocities or {}).get(vehicle))


def wait_arrival(
    targets: Mapping[Vehicle, Ned],
    radius_m: float,
    timeout_s: float,
    on_poll: Callable[[], None] | None = None,
    horizontal: bool = False,
    headings: Mapping[Vehicle, Ned] | None = None,
    clock: Clock = WALL,
) -> dict[str, Arrival]:
    """Wait until every vehicle was seen within ``radius_m`` of its target (horizontally
    only if ``horizontal``), or past it along its ``headings`` entry; when and where each
    was first seen so, by vehicle name. ``on_poll`` runs on every poll and may raise to
    interrupt; a timeout raises ``VehicleError``."""
    start = clock.now()
    seen: dict[str, Arrival] = {}
    while len(seen) < len(targets):
        if on_poll is not None:
            on_poll()
        for vehicle, target in targets.items():
            if vehicle.name in seen:
                continue
            at = arrived(vehicle, target, radius_m, horizontal, (headings or {}).get(vehicle))
            if at is not None:
                seen[vehicle.name] = Arrival(round(clock.now() - start, 4), at.position, at.passed)
        if len(seen) < len(targets) and clock.now() - start > timeout_s:
            late = [describe(v) for v in targets if v.name not in seen]
            raise VehicleError(
                f"{' and '.join(late)} did not reach its setpoint within {timeout_s:g} s"
            )
        clock.sleep(0.002)
    return seen


def goto(vehicle: Vehicle, target: Ned, radius_m: float, timeout_s: float) -> float:
    """Stream ``target`` until the vehicle is within ``radius_m``; seconds it took."""
    send_targets({vehicle: target})
    return wait_arrival({vehicle: target}, radius_m, timeout_s)[vehicle.name].seconds


def is_down(t: Telemetry) -> bool:
    """Whether a vehicle is on the ground and disarmed, as its own heartbeat and
    EXTENDED_SYS_STATE say (a vehicle that sends no landed state: disarmed is enough)."""
    return not t.armed and t.landed in (LandedState.ON_GROUND, LandedState.UNKNOWN)


def wait_landed(
    vehicle: Vehicle, timeout_s: float, on_poll: Callable[[], object] | None = None
) -> bool:
    """Wait until the vehicle reports being on the ground and disarmed; ``on_poll`` runs
    while waiting."""
    return wait_until(lambda: is_down(vehicle.telemetry()), timeout_s, 0.01, on_poll=on_poll)
