"""MAVLink in: a mock vehicle's inbound dispatch, one handler per message (commands retried,
routed to `commands.COMMAND_HANDLERS` and ACKed; setpoints, sticks, parameters, streams).
A mixin of MockVehicle: the handlers act on its state."""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.commands import COMMAND_HANDLERS, REPLY_AFTER_ACK, Command
from mock_vehicles.dynamics import Vec3
from mock_vehicles.mission import MissionProtocol
from mock_vehicles.personality import Behaviour
from mock_vehicles.setpoints import (
    Setpoint,
    from_attitude_target,
    from_global_int,
    from_local_ned,
)
from mock_vehicles.telemetry import DATA_STREAMS

if TYPE_CHECKING:
    from mock_vehicles.state import VehicleState

COMPONENT_ID = 1
RETRY_WINDOW_S = 1.5  # wall seconds in which a repeated command can be a retry


class Protocol:
    """Inbound MAVLink handling of MockVehicle (a mixin)."""

    _setpoint: Setpoint | None
    _manual: tuple[float, Any] | None
    _follow_target: Vec3 | None
    _gcs_last: float | None
    first_setpoint_s: float | None

    def _handle(self: VehicleState, msg: mavlink.MAVLink_message, origin: object) -> None:
        self._origin = origin
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self._counters["bad_data"] += 1
            return
        if kind.startswith("UNKNOWN_"):  # an id outside the dialect: no CRC seed, not checkable
            self._counters["unknown_message"] += 1
            return
        self._counters["received"] += 1
        target = getattr(msg, "target_system", 0)
        component = getattr(msg, "target_component", 0)
        if target not in (0, self.sysid) or component not in (0, COMPONENT_ID):
            self._counters["ignored_target"] += 1
            return
        handler = _MESSAGE_HANDLERS.get(kind)
        if handler is not None:
            handler(self, msg)

    def _on_heartbeat(self: VehicleState, msg: Any) -> None:
        # Forwarded to the other peers, as ArduPilot's and PX4's MAVLink routers forward
        # heartbeats between links: a ground station can see another one.
        self._emit_frame(bytes(msg.get_msgbuf()), exclude=self._origin)
        if msg.type == mavlink.MAV_TYPE_GCS:
            self._peer = (msg.get_srcSystem(), msg.get_srcComponent())
        # ArduPilot takes heartbeats from SYSID_MYGCS only; PX4 any ground station's
        gcs = int(self._param_or("gcs_sysid", -1))
        if msg.get_srcSystem() == gcs if gcs >= 0 else msg.type == mavlink.MAV_TYPE_GCS:
            self._gcs_last = self._now
            self._gcs_failsafe = False

    def _on_command_long(self: VehicleState, msg: Any) -> None:
        params = (
            msg.param1,
            msg.param2,
            msg.param3,
            msg.param4,
            msg.param5,
            msg.param6,
            msg.param7,
        )
        self._on_command(msg, params, None)

    def _on_command_int(self: VehicleState, msg: Any) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        self._on_command(msg, params, msg.frame)

    def _on_command(
        self: VehicleState, msg: Any, params: tuple[float, ...], frame: int | None
    ) -> None:
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        self._peer = source
        if msg.command in self.faults.silent_commands:
            self._counters["silenced"] += 1
            return
        key = struct.pack("<H7d", msg.command, *params) + bytes([frame or 0])
        cmd = Command(msg.command, params, frame)
        previous = self._last_commands.get(source)
        # A retry repeats the last command: COMMAND_LONG marks it with confirmation > 0,
        # COMMAND_INT cannot, so there only the short window decides.
        retry = self.personality.answers_retries_from_memory and (
            frame is not None or msg.confirmation > 0
        )
        if retry and previous and previous[0] == key and self._wall - previous[1] < RETRY_WINDOW_S:
            self._counters["retries"] += 1
            self._ack(msg, cmd.command, previous[2])
            return
        if cmd.command in self.faults.deny_commands:
            result = mavlink.MAV_RESULT_DENIED
        else:
            handler = COMMAND_HANDLERS.get(cmd.command)
            result = handler(self, cmd) if handler else mavlink.MAV_RESULT_UNSUPPORTED
        if result == mavlink.MAV_RESULT_UNSUPPORTED:
            self._counters["unsupported"] += 1
        elif result != mavlink.MAV_RESULT_ACCEPTED:
            self._counters["denied"] += 1
        self._last_commands[source] = (key, self._wall, result)
        ack = self._ack(msg, cmd.command, result)
        if cmd.command == mavlink.MAV_CMD_DO_SET_MODE and result == mavlink.MAV_RESULT_ACCEPTED:
            self._repeat_acks.extend([ack] * (self.personality.set_mode_acks - 1))
        if result == mavlink.MAV_RESULT_ACCEPTED and cmd.command in REPLY_AFTER_ACK:
            self._emit(REPLY_AFTER_ACK[cmd.command](self, cmd))

    def _on_set_mode(self: VehicleState, msg: Any) -> None:
        mode = self.personality.mode_for_custom(msg.custom_mode)
        custom = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
        if custom and self._request_mode(mode):
            result = mavlink.MAV_RESULT_ACCEPTED
        else:
            result = self._refuse("mode_change", mode if custom else None)
        if self.personality.acks_set_mode:
            self._ack(msg, mavlink.MAVLINK_MSG_ID_SET_MODE, result)

    def _on_set_position_target_local_ned(self: VehicleState, msg: Any) -> None:
        self._accept_setpoint(from_local_ned(msg, self._pos, self._yaw, self._now))

    def _on_set_attitude_target(self: VehicleState, msg: Any) -> None:
        self._accept_setpoint(from_attitude_target(msg, self._now))

    def _on_set_position_target_global_int(self: VehicleState, msg: Any) -> None:
        self._accept_setpoint(from_global_int(msg, self.home, self._now))

    def _accept_setpoint(self: VehicleState, setpoint: Setpoint | None) -> None:
        if setpoint is None:
            self._counters["rejected_setpoints"] += 1
            return
        p = self.personality
        tracked_anywhere = p.mode(p.setpoint_mode).needs_setpoints
        if self._mode.behaviour is not Behaviour.SETPOINT and not tracked_anywhere:
            self._counters["ignored_setpoints"] += 1
            return
        self._setpoint = setpoint
        if self.first_setpoint_s is None:
            self.first_setpoint_s = self._now

    def _on_follow_target(self: VehicleState, msg: Any) -> None:
        lat, lon = msg.lat / 1e7, msg.lon / 1e7
        if abs(lat) <= 90 and abs(lon) <= 180 and math.isfinite(msg.alt):
            self._follow_target = self.home.to_local(lat, lon, msg.alt)

    def _on_manual_control(self: VehicleState, msg: Any) -> None:
        if msg.target in (0, self.sysid):
            self._manual = (self._now, msg)

    def _on_param_request_list(self: VehicleState, _msg: Any) -> None:
        for index in range(len(self.params)):
            self._emit(self.params.value_message(self.mav, index))

    def _on_param_request_read(self: VehicleState, msg: Any) -> None:
        index = self.params.lookup(_param_name(msg.param_id), msg.param_index)
        if index is None:
            self._counters["unknown_params"] += 1
        else:
            self._emit(self.params.value_message(self.mav, index))

    def _on_param_set(self: VehicleState, msg: Any) -> None:
        name = _param_name(msg.param_id)
        index = self.params.index_of(name)
        if index is None:
            self._counters["unknown_params"] += 1
            text = self.personality.unknown_param_set_text
            if text is not None:
                self._statustext(mavlink.MAV_SEVERITY_INFO, text.format(name=name))
            return
        self.params.set_native(name, self.params.decode_set(name, msg.param_value, msg.param_type))
        self._emit(self.params.value_message(self.mav, index))

    def _on_request_data_stream(self: VehicleState, msg: Any) -> None:
        hz = msg.req_message_rate if msg.start_stop else 0
        for msg_id in DATA_STREAMS.get(msg.req_stream_id, ()):
            self._streams.set_rate(msg_id, hz, self._now)


def _param_name(raw: bytes | str) -> str:
    text = raw.decode("ascii", "replace") if isinstance(raw, bytes) else raw
    return text.split("\x00", 1)[0]


_MESSAGE_HANDLERS: dict[str, Callable[[Any, Any], None]] = {
    "HEARTBEAT": Protocol._on_heartbeat,
    "COMMAND_LONG": Protocol._on_command_long,
    "COMMAND_INT": Protocol._on_command_int,
    "SET_MODE": Protocol._on_set_mode,
    "SET_POSITION_TARGET_LOCAL_NED": Protocol._on_set_position_target_local_ned,
    "SET_POSITION_TARGET_GLOBAL_INT": Protocol._on_set_position_target_global_int,
    "SET_ATTITUDE_TARGET": Protocol._on_set_attitude_target,
    "MANUAL_CONTROL": Protocol._on_manual_control,
    "FOLLOW_TARGET": Protocol._on_follow_target,
    "PARAM_REQUEST_LIST": Protocol._on_param_request_list,
    "PARAM_REQUEST_READ": Protocol._on_param_request_read,
    "PARAM_SET": Protocol._on_param_set,
    "REQUEST_DATA_STREAM": Protocol._on_request_data_stream,
    "MISSION_REQUEST_LIST": MissionProtocol._on_mission_request_list,
    "MISSION_REQUEST_INT": MissionProtocol._on_mission_request,
    "MISSION_REQUEST": MissionProtocol._on_mission_request,
    "MISSION_CLEAR_ALL": MissionProtocol._on_mission_clear_all,
    "MISSION_COUNT": MissionProtocol._on_mission_count,
    "MISSION_ITEM_INT": MissionProtocol._on_mission_item,
    "MISSION_ITEM": MissionProtocol._on_mission_item,
    "MISSION_SET_CURRENT": MissionProtocol._on_mission_set_current,
}
