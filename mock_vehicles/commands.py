"""The MAV_CMDs a mock vehicle executes: one handler each, returning the MAV_RESULT."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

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

ARM_FORCE_MAGIC = (2989.0, 21196.0)  # ArduPilot and PX4 "force" values of ARM_DISARM param2


@dataclass(frozen=True)
class Command:
    """A COMMAND_LONG or COMMAND_INT reduced to what the handlers need."""

    command: int
    params: tuple[float, ...]
    frame: int | None



class CommandHandlers:
    """Command handlers of MockVehicle (a mixin: they act on the vehicle's state)."""

    def _cmd_arm_disarm(self, cmd: Command) -> int:
        arm, force = cmd.params[0] >= 0.5, cmd.params[1] in ARM_FORCE_MAGIC
        if arm == self._armed:
            return mavlink.MAV_RESULT_ACCEPTED
        if arm:
            mode = self._mode
            if not force and not mode.arming:
                return self._refuse("arm_in_mode")
            if not force and mode.needs_setpoints and not self.setpoints_streaming:
                return self._refuse("arm_without_setpoints")
            if not force and not self.position_known:  # a pre-arm check, as the autopilot answers
                return self._refuse("arm_without_position")
            self._armed, self._flown, self._ground_since = True, False, None
            self._arming_history.append((self._now, True))
            self._hold = self._pos
        else:
            if not self.landed and not force:
                return mavlink.MAV_RESULT_DENIED
            self._disarm()
        return mavlink.MAV_RESULT_ACCEPTED

    def _cmd_takeoff(self, cmd: Command) -> int:
        p = self.personality
        required = p.takeoff_requires_mode
        if not self._armed or (required and self._mode.name != required):
            return mavlink.MAV_RESULT_DENIED
        if not self.landed and not p.takeoff_in_air:
            return mavlink.MAV_RESULT_FAILED
        altitude = cmd.params[6]
        amsl = cmd.frame in AMSL_FRAMES if cmd.frame is not None else p.takeoff_alt_amsl
        if math.isfinite(altitude) and amsl:
            altitude -= self.home.alt
        if not math.isfinite(altitude) or altitude <= 0:
            altitude = self.params.get("takeoff_alt")
        if altitude > ABSURD_M:
            return mavlink.MAV_RESULT_DENIED
        if p.takeoff_mode is not None:
            self._takeoff_alt = altitude
            self._choose_mode(p.mode(p.takeoff_mode))
        else:
            above = (self._pos[0], self._pos[1], -altitude)
            self._setpoint = Setpoint(above, None, None, self._now)
            self._guided_takeoff = self._setpoint
        return mavlink.MAV_RESULT_ACCEPTED

    def _cmd_land(self, _cmd: Command) -> int:
        self._choose_mode(self.personality.mode("LAND"))
        return mavlink.MAV_RESULT_ACCEPTED

    def _cmd_rtl(self, _cmd: Command) -> int:
        self._choose_mode(self.personality.mode("RTL"))
        return mavlink.MAV_RESULT_ACCEPTED

    def _cmd_do_set_mode(self, cmd: Command) -> int:
        if not as_int(cmd.params[0]) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return mavlink.MAV_RESULT_DENIED
        custom = self.personality.custom_from_command(
            as_int(cmd.params[1]), as_int(cmd.params[2])
        )
        mode = self.personality.mode_for_custom(custom)
        if self._request_mode(mode):
            return mavlink.MAV_RESULT_ACCEPTED
        return self._refuse("mode_change", mode)

    def _cmd_reposition(self, cmd: Command) -> int:
        """Goto: fly to the point in the personality's reposition mode (PX4 Hold, ArduPilot
        GUIDED); without the CHANGE_MODE flag only if already in it."""
        mode = self.personality.mode(self.personality.reposition_mode)
        target = reposition_target(cmd.params, cmd.frame, self.home, self._pos)
        change = as_int(cmd.params[1]) & mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
        if target is None or (not change and self._mode != mode):
            return mavlink.MAV_RESULT_DENIED
        if self._mode != mode and not self._request_mode(mode):
            return self._refuse("mode_change", mode)
        speed = requested_speed(cmd.params[0])
        if speed is not None:
            self._speed_overrides["speed_h"] = speed
        if mode.behaviour is Behaviour.SETPOINT:
            self._accept_setpoint(Setpoint(target, None, None, self._now))
        elif self._armed:  # PX4's navigator takes a reposition only armed
            self._hold = target
        return mavlink.MAV_RESULT_ACCEPTED

    def _cmd_orbit(self, cmd: Command) -> int:
        """PX4's DO_ORBIT: select Orbit (refused as any mode change would be) and fly the
        circle; the centre (lat / lon, AMSL altitude: PX4 ignores COMMAND_INT's frame) and
        each parameter left NaN / unset keep the orbit's, or the default orbit's on entry."""
        p = self.personality
        if p.orbit_mode is None:
            return mavlink.MAV_RESULT_UNSUPPORTED
        mode = p.mode(p.orbit_mode)
        lat, lon = cmd.params[4], cmd.params[5]
        unset = INT32_MAX in (lat, lon) if cmd.frame is not None else not (
            math.isfinite(lat) and math.isfinite(lon)
        )
        frame = None if cmd.frame is None else mavlink.MAV_FRAME_GLOBAL_INT
        centre = reposition_target(cmd.params, frame, self.home, self._pos)
        if centre is None:
            return mavlink.MAV_RESULT_DENIED
        current = self._orbit if self._mode == mode else None
        if self._mode != mode and not self._request_mode(mode):
            return self._refuse("mode_change", mode)
        base = current or Orbit.default(self._pos, self._yaw)
        if unset and not math.isfinite(cmd.params[6]):
            centre = None
        elif unset:
            centre = (*base.centre, centre[2])
        self._orbit = base.commanded(cmd.params, centre, self.params.get("speed_h"), self._yaw)
        return mavlink.MAV_RESULT_ACCEPTED

    def _cmd_change_speed(self, cmd: Command) -> int:
        role = SPEED_TYPES.get(as_int(cmd.params[0], -1))
        if role is None:
            return mavlink.MAV_RESULT_DENIED
        speed = requested_speed(cmd.params[1])
        if speed is None:
            self._speed_overrides.pop(role, None)
        else:
            self._speed_overrides[role] = speed
        return mavlink.MAV_RESULT_ACCEPTED

    def _cmd_get_message_interval(self, cmd: Command) -> int:
        ok = 0 <= as_int(cmd.params[0], -1) < 2**24
        return mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED

    def _message_interval(self, msg_id: int) -> mavlink.MAVLink_message:
        """MESSAGE_INTERVAL: microseconds between two, -1 if not streamed, 0 if unavailable."""
        interval = self._streams.interval_s(msg_id) if msg_id in BUILDERS else 0.0
        us = -1 if interval is None else round(interval * 1e6)
        return self.mav.message_interval_encode(msg_id, us)

    def _cmd_set_message_interval(self, cmd: Command) -> int:
        msg_id = as_int(cmd.params[0], -1)
        if msg_id not in BUILDERS or not math.isfinite(cmd.params[1]):
            return mavlink.MAV_RESULT_DENIED
        self._streams.set_interval_us(msg_id, cmd.params[1], self._now)
        return mavlink.MAV_RESULT_ACCEPTED

    def _cmd_request_message(self, cmd: Command) -> int:
        msg_id = as_int(cmd.params[0], -1)
        ok = msg_id in BUILDERS and not self._withheld(msg_id)
        return mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED

    def _cmd_autopilot_capabilities(self, _cmd: Command) -> int:
        return mavlink.MAV_RESULT_ACCEPTED


def as_int(value: float, default: int = 0) -> int:
    """An integer command parameter; NaN (MAVLink's "unset") and absurd values give `default`."""
    return int(value) if math.isfinite(value) and abs(value) < 2**32 else default


COMMAND_HANDLERS: dict[int, Callable[[Any, Command], int]] = {
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM: CommandHandlers._cmd_arm_disarm,
    mavlink.MAV_CMD_NAV_TAKEOFF: CommandHandlers._cmd_takeoff,
    mavlink.MAV_CMD_NAV_LAND: CommandHandlers._cmd_land,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: CommandHandlers._cmd_rtl,
    mavlink.MAV_CMD_DO_SET_MODE: CommandHandlers._cmd_do_set_mode,
    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: CommandHandlers._cmd_set_message_interval,
    mavlink.MAV_CMD_REQUEST_MESSAGE: CommandHandlers._cmd_request_message,
    mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: CommandHandlers._cmd_autopilot_capabilities,
    mavlink.MAV_CMD_DO_REPOSITION: CommandHandlers._cmd_reposition,
    mavlink.MAV_CMD_DO_CHANGE_SPEED: CommandHandlers._cmd_change_speed,
    mavlink.MAV_CMD_DO_ORBIT: CommandHandlers._cmd_orbit,
    mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: CommandHandlers._cmd_get_message_interval,
    mavlink.MAV_CMD_MISSION_START: MissionProtocol._cmd_mission_start,
    mavlink.MAV_CMD_DO_SET_MISSION_CURRENT: MissionProtocol._cmd_set_mission_current,
}

# Commands that are answered by a message after their ACK: which message, given the command.
REPLY_AFTER_ACK: dict[int, Callable[[Any, Command], mavlink.MAVLink_message]] = {
    mavlink.MAV_CMD_REQUEST_MESSAGE: lambda v, cmd: BUILDERS[int(cmd.params[0])](v),
    mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: lambda v, _cmd: BUILDERS[
        mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
    ](v),
    mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: lambda v, cmd: v._message_interval(int(cmd.params[0])),
}
