"""The pymavlink backend: a ``Vehicle`` driven through a :class:`MavlinkLink`."""

from __future__ import annotations

import threading
import time

from coopnav_mav.mavlink.flavour import Flavour
from coopnav_mav.mavlink.link import MavlinkLink, mavlink
from coopnav_mav.mavlink.systems import Message
from coopnav_mav.mavlink.types import (
    CommandResult,
    Geodetic,
    LandedState,
    Ned,
    Telemetry,
    origin_from,
)
from coopnav_mav.mavlink.vehicle import (
    MAX_WALL_HZ,
    TELEMETRY_HZ,
    LinkedVehicle,
    check,
    heartbeat_mode,
    took_off,
)


def request_telemetry(
    link: MavlinkLink, sysid: int, flavour: Flavour, time_scale: float = 1.0
) -> None:
    """Ask ``sysid`` for the telemetry the ground station uses, and what its flavour adds,
    at the rates its link carries (``MavlinkLink.telemetry_rates``: thinner on a serial
    radio); refusals are harmless."""
    wanted = {**TELEMETRY_HZ, **flavour.extra_telemetry_hz}
    for msg_id, hz in link.telemetry_rates(wanted).items():
        link.set_message_interval(sysid, msg_id, min(hz, MAX_WALL_HZ / time_scale))


def origin_of(link: MavlinkLink, sysid: int) -> Geodetic | None:
    """Geodetic position of the vehicle's local-frame origin, from GLOBAL_POSITION_INT and
    LOCAL_POSITION_NED."""
    glob = link.last(sysid, "GLOBAL_POSITION_INT")
    local = link.last(sysid, "LOCAL_POSITION_NED")
    if glob is None or local is None:
        return None
    return origin_from(
        Geodetic(glob.lat / 1e7, glob.lon / 1e7, glob.alt / 1000.0), Ned(local.x, local.y, local.z)
    )


def position_ok(link: MavlinkLink, sysid: int) -> bool:
    """Whether the autopilot reports a usable position: EKF_STATUS_REPORT if it sends one,
    else the SYS_STATUS GPS health bit if present, else any local position at all."""
    ekf = link.last(sysid, "EKF_STATUS_REPORT")
    if ekf is not None:
        return (
            bool(ekf.flags & mavlink.EKF_POS_HORIZ_ABS)
            and not ekf.flags & mavlink.EKF_UNINITIALIZED
        )
    status = link.last(sysid, "SYS_STATUS")
    gps = mavlink.MAV_SYS_STATUS_SENSOR_GPS
    if status is not None and status.onboard_control_sensors_present & gps:
        return bool(status.onboard_control_sensors_health & gps)
    return link.last(sysid, "LOCAL_POSITION_NED") is not None


def landed_state(ext: Message | None) -> LandedState:
    """EXTENDED_SYS_STATE's landed state (UNKNOWN without one, or for a value out of range)."""
    try:
        return LandedState(ext.landed_state) if ext is not None else LandedState.UNKNOWN
    except ValueError:
        return LandedState.UNKNOWN


class PymavlinkVehicle(LinkedVehicle):
    """A vehicle over pymavlink: COMMAND_LONG with retries, setpoints streamed by the link."""

    def __init__(
        self,
        name: str,
        link: MavlinkLink,
        sysid: int,
        flavour: Flavour,
        *,
        link_loss_timeout_s: float = 2.0,
        time_scale: float = 1.0,
        telemetry_timeout_s: float = 2.0,
        command_timeout_s: float = 0.5,
        command_retries: int = 5,
    ) -> None:
        super().__init__(
            name, link, sysid, flavour, link_loss_timeout_s, time_scale, telemetry_timeout_s
        )
        self._command_timeout_s, self._command_retries = command_timeout_s, command_retries
        self._lock = threading.Lock()
        self._target: Ned | None = None
        self._velocity: Ned | None = None
        self._streaming_since = 0.0
        self._boot = time.monotonic()
        request_telemetry(link, sysid, flavour, time_scale)

    # -- telemetry --------------------------------------------------------------------
    def telemetry(self) -> Telemetry:
        """What the vehicle reported last (positions only as far as the guard believed)."""
        link, sysid = self._link, self.sysid
        state = link.state(sysid)
        hb = state.heartbeat
        local = state.messages.get("LOCAL_POSITION_NED")
        return Telemetry(
            position=Ned(local.x, local.y, local.z) if local is not None else None,
            origin=origin_of(link, sysid),
            armed=bool(hb and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED),
            mode=heartbeat_mode(link, sysid, self.flavour),
            landed=landed_state(state.messages.get("EXTENDED_SYS_STATE")),
            position_ok=position_ok(link, sysid),
            heartbeats=state.heartbeats,
            **self._liveness(),
        )

    # -- commands ---------------------------------------------------------------------
    def _command(self, command: int, params: list[float]) -> CommandResult:
        return self._link.command_long(
            self.sysid,
            command,
            params,
            timeout_s=self._command_timeout_s,
            retries=self._command_retries,
        )

    def arm(self) -> CommandResult:
        """Send the arm command once (with the link's retries); the acknowledgement."""
        return self._command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1])

    def takeoff(self, altitude_m: float) -> None:
        """PX4: switch to OFFBOARD on the streamed hover setpoint; ArduPilot: NAV_TAKEOFF."""
        if self.flavour.offboard_takeoff:
            here = self.telemetry().position or Ned(0.0, 0.0, 0.0)
            self.set_target(Ned(here.north, here.east, here.down - altitude_m))
            self.resume()
        else:
            result = self._command(
                mavlink.MAV_CMD_NAV_TAKEOFF, self.flavour.takeoff_params(altitude_m)
            )
            check(self, "take off", took_off(self, result))

    def resume(self) -> None:
        """Enter the setpoint mode, after streaming setpoints for the lead-in time."""
        with self._lock:
            streaming_since = self._streaming_since
        time.sleep(max(0.0, streaming_since + self._lead_in - time.monotonic()))
        self.set_mode(self.flavour.setpoint_mode)

    def set_target(self, target: Ned, velocity: Ned | None = None) -> None:
        """Stream ``target`` (with ``velocity`` as feed-forward, if given) as
        SET_POSITION_TARGET_LOCAL_NED from now on (sent at once)."""
        with self._lock:
            if self._target is None:
                self._streaming_since = time.monotonic()
            self._target, self._velocity = target, velocity
        self._link.stream(self.sysid, self._setpoint)
        self._link.send(self._setpoint())

    def _setpoint(self) -> Message | None:
        with self._lock:
            t, v = self._target, self._velocity
        if t is None:
            return None
        mask = (
            self.flavour.position_type_mask
            if v is None
            else self.flavour.position_velocity_type_mask
        )
        v = v or Ned(0.0, 0.0, 0.0)
        return self._link.encoder().set_position_target_local_ned_encode(
            int((time.monotonic() - self._boot) * 1000) & 0xFFFFFFFF,
            self.sysid,
            1,
            mavlink.MAV_FRAME_LOCAL_NED,
            mask,
            t.north,
            t.east,
            t.down,
            v.north,
            v.east,
            v.down,
            0,
            0,
            0,
            0,
            0,
        )

    def _stop_stream(self) -> None:
        with self._lock:
            self._target = None
        self._link.stream(self.sysid, None)

    def land(self) -> None:
        """MAV_CMD_NAV_LAND where the vehicle is."""
        self._stop_stream()
        check(self, "land", self._command(mavlink.MAV_CMD_NAV_LAND, self.flavour.land_params()))

    def return_to_launch(self) -> None:
        """MAV_CMD_NAV_RETURN_TO_LAUNCH."""
        self._stop_stream()
        check(self, "return to launch", self._command(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, []))

    def disarm(self) -> None:
        """MAV_CMD_COMPONENT_ARM_DISARM with param 1 = 0."""
        self._stop_stream()
        check(self, "disarm", self._command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [0]))

    def close(self) -> None:
        """Stop streaming setpoints (the link is closed by its owner)."""
        self._stop_stream()
