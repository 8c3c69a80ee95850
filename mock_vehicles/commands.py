"""The MAV_CMDs a mock vehicle executes: one function each, taking the vehicle and the command
and returning the MAV_RESULT."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.calibration import CalibrationRun
from mock_vehicles.mission import MissionProtocol
from mock_vehicles.navigation import (
    INT32_MAX,
    SPEED_TYPES,
    Orbit,
    reposition_target,
    requested_speed,
)
from mock_vehicles.personality import Behaviour
from mock_vehicles.setpoints import ABSURD_M, AMSL_FRAMES, Setpoint
from mock_vehicles.telemetry import BUILDERS

if TYPE_CHECKING:
    from mock_vehicles.vehicle import MockVehicle

ARM_FORCE_MAGIC = (2989.0, 21196.0)  # ArduPilot and PX4 "force" values of ARM_DISARM param2


@dataclass(frozen=True)
class Command:
    """A COMMAND_LONG or COMMAND_INT reduced to what the handlers need."""

    command: int
    params: tuple[float, ...]
    frame: int | None


def _arm_disarm(v: MockVehicle, cmd: Command) -> int:
    arm, force = cmd.params[0] >= 0.5, cmd.params[1] in ARM_FORCE_MAGIC
    if arm == v._armed:
        return mavlink.MAV_RESULT_ACCEPTED
    if arm:
        mode = v._mode
        if not force and not mode.arming:
            return v._refuse("arm_in_mode")
        if not force and mode.needs_setpoints and not v.setpoints_streaming:
            return v._refuse("arm_without_setpoints")
        if not force and not v.position_known:  # a pre-arm check, as the autopilot answers
            return v._refuse("arm_without_position")
        v._armed, v._flown, v._ground_since = True, False, None
        v._arming_history.append((v._now, True))
        v._hold = v._pos
    else:
        if not v.landed and not force:
            return mavlink.MAV_RESULT_DENIED
        v._disarm()
    return mavlink.MAV_RESULT_ACCEPTED


def _takeoff(v: MockVehicle, cmd: Command) -> int:
    p = v.personality
    required = p.takeoff_requires_mode
    if not v._armed or (required and v._mode.name != required):
        return mavlink.MAV_RESULT_DENIED
    if not v.landed and not p.takeoff_in_air:
        return mavlink.MAV_RESULT_FAILED
    altitude = cmd.params[6]
    amsl = cmd.frame in AMSL_FRAMES if cmd.frame is not None else p.takeoff_alt_amsl
    if math.isfinite(altitude) and amsl:
        altitude -= v.home.alt
    if not math.isfinite(altitude) or altitude <= 0:
        altitude = v.params.get("takeoff_alt")
    if altitude > ABSURD_M:
        return mavlink.MAV_RESULT_DENIED
    if p.takeoff_mode is not None:
        v._takeoff_alt = altitude
        v._choose_mode(p.mode(p.takeoff_mode))
    else:
        above = (v._pos[0], v._pos[1], -altitude)
        v._setpoint = Setpoint(above, None, None, v._now)
        v._guided_takeoff = v._setpoint
    return mavlink.MAV_RESULT_ACCEPTED


def _land(v: MockVehicle, _cmd: Command) -> int:
    v._choose_mode(v.personality.mode("LAND"))
    return mavlink.MAV_RESULT_ACCEPTED


def _rtl(v: MockVehicle, _cmd: Command) -> int:
    v._choose_mode(v.personality.mode("RTL"))
    return mavlink.MAV_RESULT_ACCEPTED


def _do_set_mode(v: MockVehicle, cmd: Command) -> int:
    if not as_int(cmd.params[0]) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return mavlink.MAV_RESULT_DENIED
    custom = v.personality.custom_from_command(as_int(cmd.params[1]), as_int(cmd.params[2]))
    mode = v.personality.mode_for_custom(custom)
    if v._request_mode(mode):
        return mavlink.MAV_RESULT_ACCEPTED
    return v._refuse("mode_change", mode)


def _reposition(v: MockVehicle, cmd: Command) -> int:
    """Goto: fly to the point in the personality's reposition mode (PX4 Hold, ArduPilot
    GUIDED); without the CHANGE_MODE flag only if already in it."""
    mode = v.personality.mode(v.personality.reposition_mode)
    target = reposition_target(cmd.params, cmd.frame, v.home, v._pos)
    change = as_int(cmd.params[1]) & mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
    if target is None or (not change and v._mode != mode):
        return mavlink.MAV_RESULT_DENIED
    if v._mode != mode and not v._request_mode(mode):
        return v._refuse("mode_change", mode)
    speed = requested_speed(cmd.params[0])
    if speed is not None:
        v._change_speed("speed_h", speed)
    if mode.behaviour is Behaviour.SETPOINT:
        v._accept_setpoint(Setpoint(target, None, None, v._now))
    elif v._armed:  # PX4's navigator takes a reposition only armed
        v._hold = target
    return mavlink.MAV_RESULT_ACCEPTED


def _orbit(v: MockVehicle, cmd: Command) -> int:
    """PX4's DO_ORBIT: select Orbit (refused as any mode change would be) and fly the
    circle; the centre (lat / lon, AMSL altitude: PX4 ignores COMMAND_INT's frame) and
    each parameter left NaN / unset keep the orbit's, or the default orbit's on entry."""
    p = v.personality
    if p.orbit_mode is None:
        return mavlink.MAV_RESULT_UNSUPPORTED
    mode = p.mode(p.orbit_mode)
    lat, lon = cmd.params[4], cmd.params[5]
    unset = (
        INT32_MAX in (lat, lon)
        if cmd.frame is not None
        else not (math.isfinite(lat) and math.isfinite(lon))
    )
    frame = None if cmd.frame is None else mavlink.MAV_FRAME_GLOBAL_INT
    centre = reposition_target(cmd.params, frame, v.home, v._pos)
    if centre is None:
        return mavlink.MAV_RESULT_DENIED
    current = v._orbit if v._mode == mode else None
    if v._mode != mode and not v._request_mode(mode):
        return v._refuse("mode_change", mode)
    base = current or Orbit.default(v._pos, v._yaw)
    if unset and not math.isfinite(cmd.params[6]):
        centre = None
    elif unset:
        centre = (*base.centre, centre[2])
    v._orbit = base.commanded(cmd.params, centre, v.params.get("speed_h"), v._yaw)
    return mavlink.MAV_RESULT_ACCEPTED


def _inject_failure(v: MockVehicle, cmd: Command) -> int:
    """PX4 SITL's MAV_CMD_INJECT_FAILURE: DENIED unless SYS_FAILURE_EN is 1 (its MAVLink
    receiver); GPS off / ok (the simulator's GPS stops or resumes); any other failure
    UNSUPPORTED, as the simulator answers one it does not handle."""
    if not v.personality.injects_failures:
        return mavlink.MAV_RESULT_UNSUPPORTED
    if v.params.get("failure_injection") < 1:
        return mavlink.MAV_RESULT_DENIED
    unit, kind = as_int(cmd.params[0], -1), as_int(cmd.params[1], -1)
    gps = {mavlink.FAILURE_TYPE_OFF: True, mavlink.FAILURE_TYPE_OK: False}
    if unit != mavlink.FAILURE_UNIT_SENSOR_GPS or kind not in gps:
        return mavlink.MAV_RESULT_UNSUPPORTED
    v.gps_blocked = gps[kind]
    return mavlink.MAV_RESULT_ACCEPTED


def _fence_enable(v: MockVehicle, cmd: Command) -> int:
    """MAV_CMD_DO_FENCE_ENABLE (MAVProxy's `fence enable`): ArduPilot sets FENCE_ENABLE to
    param1 (0 off, 1 on, 2 all but the floor); PX4 has no such switch (UNSUPPORTED)."""
    if not v.params.has_role("fence_enable"):
        return mavlink.MAV_RESULT_UNSUPPORTED
    ok = as_int(cmd.params[0], -1) in (0, 1, 2)
    if ok:
        v.params.set_role("fence_enable", as_int(cmd.params[0]))
    return mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED


def _change_speed(v: MockVehicle, cmd: Command) -> int:
    role = SPEED_TYPES.get(as_int(cmd.params[0], -1))
    if role is None:
        return mavlink.MAV_RESULT_DENIED
    v._change_speed(role, requested_speed(cmd.params[1]))
    return mavlink.MAV_RESULT_ACCEPTED


def _get_message_interval(v: MockVehicle, cmd: Command) -> int:
    ok = 0 <= as_int(cmd.params[0], -1) < 2**24
    return mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED


def message_interval(v: MockVehicle, msg_id: int) -> mavlink.MAVLink_message:
    """MESSAGE_INTERVAL: microseconds between two, -1 if not streamed, 0 if unavailable."""
    interval = v._streams.interval_s(msg_id) if msg_id in BUILDERS else 0.0
    us = -1 if interval is None else round(interval * 1e6)
    return v.mav.message_interval_encode(msg_id, us)


def _set_message_interval(v: MockVehicle, cmd: Command) -> int:
    msg_id = as_int(cmd.params[0], -1)
    if msg_id not in BUILDERS or not math.isfinite(cmd.params[1]):
        return mavlink.MAV_RESULT_DENIED
    v._streams.set_interval_us(msg_id, cmd.params[1], v._now)
    return mavlink.MAV_RESULT_ACCEPTED


def _request_message(v: MockVehicle, cmd: Command) -> int:
    msg_id = as_int(cmd.params[0], -1)
    ok = msg_id in BUILDERS and not v._withheld(msg_id)
    return mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED


def _preflight_calibration(v: MockVehicle, cmd: Command) -> int:
    """MAV_CMD_PREFLIGHT_CALIBRATION as the personality's rules say: all zeros cancel a running
    one (PX4); refused armed or busy; else the kind asked for runs (UNSUPPORTED if none)."""
    rules, run, now = v.personality.calibration, v._calibration, v._now
    zero = all(as_int(p) == 0 for p in cmd.params[:6])
    if zero and run is not None and run.pending and rules.cancel_text is not None:
        run.cancel(now, mavlink.MAV_SEVERITY_CRITICAL, rules.cancel_text)
        return mavlink.MAV_RESULT_ACCEPTED
    kind = rules.armed if v._armed else rules.kind(cmd.params)
    if run is not None and run.busy(now):
        return rules.busy_result
    if kind is None:
        return rules.zero_result if zero and cmd.params[6] == 0 else mavlink.MAV_RESULT_UNSUPPORTED
    if kind.busy_s == 0:  # done at once: the texts go out before the ACK
        for _, severity, text in kind.texts:
            v._statustext(severity, text)
    else:
        v._calibration = CalibrationRun(kind, now)
    return kind.result


def _autopilot_capabilities(v: MockVehicle, _cmd: Command) -> int:
    return mavlink.MAV_RESULT_ACCEPTED


def as_int(value: float, default: int = 0) -> int:
    """An integer command parameter; NaN (MAVLink's "unset") and absurd values give `default`."""
    return int(value) if math.isfinite(value) and abs(value) < 2**32 else default


COMMAND_HANDLERS: dict[int, Callable[[Any, Command], int]] = {
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM: _arm_disarm,
    mavlink.MAV_CMD_NAV_TAKEOFF: _takeoff,
    mavlink.MAV_CMD_NAV_LAND: _land,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: _rtl,
    mavlink.MAV_CMD_DO_SET_MODE: _do_set_mode,
    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: _set_message_interval,
    mavlink.MAV_CMD_REQUEST_MESSAGE: _request_message,
    mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _autopilot_capabilities,
    mavlink.MAV_CMD_DO_REPOSITION: _reposition,
    mavlink.MAV_CMD_DO_CHANGE_SPEED: _change_speed,
    mavlink.MAV_CMD_DO_ORBIT: _orbit,
    mavlink.MAV_CMD_DO_FENCE_ENABLE: _fence_enable,
    mavlink.MAV_CMD_INJECT_FAILURE: _inject_failure,
    mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: _get_message_interval,
    mavlink.MAV_CMD_PREFLIGHT_CALIBRATION: _preflight_calibration,
    mavlink.MAV_CMD_MISSION_START: MissionProtocol._cmd_mission_start,
    mavlink.MAV_CMD_DO_SET_MISSION_CURRENT: MissionProtocol._cmd_set_mission_current,
}

# Commands that are answered by a message after their ACK: which message, given the command.
REPLY_AFTER_ACK: dict[int, Callable[[Any, Command], mavlink.MAVLink_message]] = {
    mavlink.MAV_CMD_REQUEST_MESSAGE: lambda v, cmd: BUILDERS[int(cmd.params[0])](v),
    mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: lambda v, _cmd: BUILDERS[
        mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
    ](v),
    mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: lambda v, cmd: message_interval(v, int(cmd.params[0])),
}
