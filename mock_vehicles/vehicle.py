"""One mock multirotor: MAVLink in, first-order dynamics, MAVLink out, in simulated time."""

from __future__ import annotations

import math
import random
import struct
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.battery import Battery
from mock_vehicles.commands import COMMAND_HANDLERS, REPLY_AFTER_ACK, Command
from mock_vehicles.dynamics import Home, SpeedLimits, Vec3, Wander, add, integrate, wrap_pi
from mock_vehicles.faults import DelayLine, Faults, dropped
from mock_vehicles.mission import MISSION, MissionProtocol
from mock_vehicles.navigation import (
    MANUAL_TIMEOUT_S,
    Orbit,
    manual_velocity,
)
from mock_vehicles.params import ParamTable
from mock_vehicles.personality import Behaviour, Mode, Personality
from mock_vehicles.setpoints import (
    Setpoint,
    from_attitude_target,
    from_global_int,
    from_local_ned,
)
from mock_vehicles.telemetry import (
    BUILDERS,
    DATA_STREAMS,
    POSITION_MESSAGES,
    StreamSchedule,
    statustexts,
)

COMPONENT_ID = 1
RETRY_WINDOW_S = 1.5  # wall seconds in which a repeated command can be a retry
LANDED_EPS_M = 1e-6
REACHED_M = 1e-3
# How young the newest setpoint must be to count as a live stream where the autopilot has no
# offboard-loss parameter (ArduPilot); PX4 uses COM_OF_LOSS_T.
DEFAULT_SIGNAL_TIMEOUT_S = 1.0

COUNTER_NAMES = (
    "received",
    "bad_data",
    "unknown_message",
    "ignored_target",
    "denied",
    "unsupported",
    "retries",
    "rejected_setpoints",
    "ignored_setpoints",
    "dropped_in",
    "dropped_out",
    "unknown_params",
    "silenced",
    "mission_retries",
)


@dataclass(frozen=True)
class VehicleConfig:
    """Construction-time settings of one vehicle; speeds and altitude override parameters."""

    sysid: int
    personality: Personality
    home: Home
    max_speed_h: float | None = None
    max_speed_v: float | None = None
    takeoff_alt: float | None = None
    params: dict[str, float] = field(default_factory=dict)
    seed: int | None = None
    accel_m_s2: float | None = None  # None: first order, velocity changes at once
    position_noise_m: float = 0.0  # hover wander amplitude around a held position


Sender = Callable[[bytes, object], None]  # a frame, and the peer not to send it to (or None)


class MockVehicle(MissionProtocol):
    """A PX4- or ArduPilot-like multirotor driven by a Fleet; public properties are snapshots."""

    def __init__(self, config: VehicleConfig, faults: Faults | None = None) -> None:
        """Vehicle on the ground, disarmed, in its autopilot's boot mode, at its home."""
        self.config = config
        self.personality = config.personality
        self.home = config.home
        self.mav = mavlink.MAVLink(None, config.sysid, COMPONENT_ID)
        self.params = ParamTable(self.personality.params, self.personality.param_bytewise)
        self.params.set_role("sysid", config.sysid)
        for role, value in (
            ("speed_h", config.max_speed_h),
            ("speed_up", config.max_speed_v),
            ("speed_down", config.max_speed_v),
            ("takeoff_alt", config.takeoff_alt),
        ):
            if value is not None:
                self.params.set_role(role, value)
        for name, value in config.params.items():
            if self.params.index_of(name) is None:
                raise ValueError(f"{self.personality.name} has no parameter {name}.")
            if not self.params.set_native(name, value):
                raise ValueError(f"{name} = {value:g} is out of its range.")
        self.faults = replace(faults) if faults is not None else Faults()
        self.faults.deny_commands = set(self.faults.deny_commands)
        self.faults.silent_commands = set(self.faults.silent_commands)
        self._now = 0.0
        self.faults.attach_clock(lambda: self._now)
        self._rng = random.Random(config.seed)
        seed = None if config.seed is None else f"wander-{config.seed}"
        self._wander = Wander(config.position_noise_m, random.Random(seed))
        self._send: Sender = lambda _buf, _exclude: None
        self._inbox: DelayLine[tuple[mavlink.MAVLink_message, object]] = DelayLine()
        self._outbox: DelayLine[tuple[bytes, object]] = DelayLine()
        self._origin: object = None  # the peer the message being handled came from
        self._peer: tuple[int, int] = (0, 0)  # sysid, compid of the last GCS that spoke
        self._streams = StreamSchedule()
        self._counters = dict.fromkeys(COUNTER_NAMES, 0)
        self._wall = 0.0
        self._pos: Vec3 = (0.0, 0.0, 0.0)
        self._vel: Vec3 = (0.0, 0.0, 0.0)
        self._yaw = 0.0
        self._armed = False
        self._mode = self.personality.mode(self.personality.boot_mode)
        self._mode_history: list[tuple[float, str]] = [(0.0, self._mode.name)]
        self._arming_history: list[tuple[float, bool]] = []
        self._hold: Vec3 = self._pos
        self._takeoff_alt = 0.0
        self._guided_takeoff: Setpoint | None = None  # the GUIDED target NAV_TAKEOFF set
        self._rtl_alt = 0.0
        self._setpoint: Setpoint | None = None
        self._user_mode = self._mode  # PX4 returns here on disarm
        self._flown = False  # whether it left the ground since arming
        self._ground_since: float | None = None  # armed on the ground since (simulated s)
        self._repeat_acks: list[mavlink.MAVLink_message] = []  # sent again next step
        self._speed_overrides: dict[str, float] = {}  # DO_CHANGE_SPEED / DO_REPOSITION, by role
        self._manual: tuple[float, Any] | None = None  # the last MANUAL_CONTROL and its time
        self._orbit: Orbit | None = None  # the circle PX4's Orbit flies
        self._mission_init()
        self.battery = Battery(self.personality.battery_cells)
        """The battery (charge, voltage, current); drains while armed."""
        self._battery_low = False
        self._statustext_id = 0
        self.first_setpoint_s: float | None = None
        """Simulated time of the first setpoint taken (None before one)."""
        self._failsafe_action: tuple[float, str] | None = None
        self._gcs_last: float | None = None
        self._gcs_failsafe = False
        self._last_commands: dict[tuple[int, int], tuple[bytes, float, int]] = {}

    # ---- snapshots for tests and callers (safe from any thread) ----

    @property
    def sysid(self) -> int:
        """MAVLink system id."""
        return self.config.sysid

    @property
    def position_ned(self) -> Vec3:
        """Local NED position (m) relative to this vehicle's home."""
        return self._pos

    @property
    def velocity_ned(self) -> Vec3:
        """Local NED velocity (m/s)."""
        return self._vel

    @property
    def global_position(self) -> Vec3:
        """Latitude, longitude (deg) and AMSL altitude (m)."""
        return self.home.to_global(self._pos)

    @property
    def yaw(self) -> float:
        """Heading in radians from north."""
        return self._yaw

    @property
    def armed(self) -> bool:
        """Whether the motors are armed."""
        return self._armed

    @property
    def mode(self) -> Mode:
        """Current flight mode."""
        return self._mode

    @property
    def mode_name(self) -> str:
        """Current flight mode's name, e.g. OFFBOARD, LOITER, GUIDED, LAND."""
        return self._mode.name

    @property
    def mode_history(self) -> tuple[tuple[float, str], ...]:
        """Every mode entered, with the simulated time it was entered."""
        return tuple(self._mode_history)

    @property
    def arming_history(self) -> tuple[tuple[float, bool], ...]:
        """Every arming (True) and disarming (False), with the simulated time it happened."""
        return tuple(self._arming_history)

    @property
    def landed(self) -> bool:
        """Whether the vehicle is on the ground."""
        return self._pos[2] >= -LANDED_EPS_M

    @property
    def landed_state(self) -> int:
        """MAV_LANDED_STATE as EXTENDED_SYS_STATE reports it."""
        taking_off = self._guided_takeoff is not None or self._mode.behaviour is Behaviour.TAKEOFF
        if self.landed and not (self._armed and taking_off):
            return mavlink.MAV_LANDED_STATE_ON_GROUND
        if taking_off:
            return mavlink.MAV_LANDED_STATE_TAKEOFF
        if self._mode.behaviour is Behaviour.LAND:
            return mavlink.MAV_LANDED_STATE_LANDING
        return mavlink.MAV_LANDED_STATE_IN_AIR

    @property
    def setpoints_streaming(self) -> bool:
        """Whether there is an offboard signal: the newest setpoint is younger than COM_OF_LOSS_T
        (PX4's rule for entering OFFBOARD armed and for arming in it; 1 s on ArduPilot)."""
        if self._setpoint is None:
            return False
        timeout = self._param_or("offboard_loss_timeout", DEFAULT_SIGNAL_TIMEOUT_S)
        return self._now - self._setpoint.time < timeout

    @property
    def sim_time(self) -> float:
        """Simulated seconds since the fleet started."""
        return self._now

    @property
    def position_known(self) -> bool:
        """Whether the vehicle has a position estimate (not during `Faults.position_delay_s`)."""
        return self._now >= self.faults.position_delay_s

    @property
    def counters(self) -> dict[str, int]:
        """Counts of received, malformed, ignored, denied ... messages."""
        return dict(self._counters)

    # ---- driven by the fleet loop ----

    def attach(self, send: Sender) -> None:
        """Route this vehicle's outgoing frames to `send`."""
        self._send = send

    def receive(self, messages: list[mavlink.MAVLink_message], origin: object = None) -> None:
        """Take decoded frames from the link peer `origin`, applying inbound loss, blackout and
        latency."""
        faults = self.faults
        for msg in messages:
            if faults.in_blackout(self._now) or dropped(faults.loss_in, self._rng):
                self._counters["dropped_in"] += 1
            elif faults.latency_s > 0:
                self._inbox.push(self._now + faults.latency_s, (msg, origin))
            else:
                self._handle(msg, origin)

    def step(self, now: float, dt: float, wall: float) -> None:
        """Advance to simulated time `now`: delayed input, failsafes, motion, telemetry, output."""
        self._now, self._wall = now, wall
        for msg, origin in self._inbox.pop_due(now):
            self._handle(msg, origin)
        self._mission_transfer_step()
        self._battery_step(dt)
        self._check_failsafes()
        self._fly(dt)
        self._check_fence()
        self._check_ground_disarm()
        for msg in self._repeat_acks:
            self._emit(msg)
        self._repeat_acks.clear()
        stray = self.faults.stray_ack_due(now)
        if stray is not None:
            self._emit(self.mav.command_ack_encode(stray, mavlink.MAV_RESULT_ACCEPTED, 0, 0,
                                                   *self._peer))
        for msg_id in self._streams.due(now):
            if not self._withheld(msg_id):
                self._emit(BUILDERS[msg_id](self))
        for buf, exclude in self._outbox.pop_due(now):
            self._send(buf, exclude)

    def _withheld(self, msg_id: int) -> bool:
        """Whether a fault keeps `msg_id` from going out now (streamed or requested)."""
        if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            return self.faults.no_heartbeat
        if msg_id == mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT and (
                self.personality.zero_global_before_fix):
            return False  # sent, as (0, 0), before the fix
        return msg_id in POSITION_MESSAGES and not self.position_known

    def _emit(self, msg: mavlink.MAVLink_message) -> None:
        self._emit_frame(msg.pack(self.mav))

    def _emit_frame(self, buf: bytes, exclude: object = None) -> None:
        """Send one frame to every peer but `exclude`, through the outbound faults."""
        faults = self.faults
        if faults.in_blackout(self._now) or dropped(faults.loss_out, self._rng):
            self._counters["dropped_out"] += 1
        elif faults.latency_s > 0:
            self._outbox.push(self._now + faults.latency_s, (buf, exclude))
        else:
            self._send(buf, exclude)

    # ---- inbound dispatch ----

    def _handle(self, msg: mavlink.MAVLink_message, origin: object) -> None:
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

    def _on_heartbeat(self, msg: Any) -> None:
        # Forwarded to the other peers, as ArduPilot's and PX4's MAVLink routers forward
        # heartbeats between links: a ground station can see another one.
        self._emit_frame(bytes(msg.get_msgbuf()), exclude=self._origin)
        if msg.type == mavlink.MAV_TYPE_GCS:
            self._peer = (msg.get_srcSystem(), msg.get_srcComponent())
        if msg.get_srcSystem() == int(self._param_or("gcs_sysid", -1)):
            self._gcs_last = self._now
            self._gcs_failsafe = False

    def _on_command_long(self, msg: Any) -> None:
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

    def _on_command_int(self, msg: Any) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        self._on_command(msg, params, msg.frame)

    def _on_command(self, msg: Any, params: tuple[float, ...], frame: int | None) -> None:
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
        retry = frame is not None or msg.confirmation > 0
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

    def _ack(self, msg: Any, command: int, result: int) -> mavlink.MAVLink_message:
        """Send a COMMAND_ACK addressed to the sender of `msg`; the ACK."""
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        ack = self.mav.command_ack_encode(command, result, 0, 0, *source)
        self._emit(ack)
        return ack

    def _refuse(self, reason: str, mode: Mode | None = None) -> int:
        """The personality's answer to a refused request: its STATUSTEXT now (naming `mode`,
        the mode asked for; none for a mode it does not know), its MAV_RESULT."""
        refusal = self.personality.refusals[reason]
        if refusal.text is not None and (mode is not None or "{mode}" not in refusal.text):
            self._statustext(refusal.severity, refusal.text.format(mode=mode and mode.label))
        return refusal.result

    def _statustext(self, severity: int, text: str) -> None:
        self._statustext_id = self._statustext_id % 0xFFFF + 1
        for msg in statustexts(self.mav, severity, text, self._statustext_id):
            self._emit(msg)

    def _on_set_mode(self, msg: Any) -> None:
        mode = self.personality.mode_for_custom(msg.custom_mode)
        custom = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
        if custom and self._request_mode(mode):
            result = mavlink.MAV_RESULT_ACCEPTED
        else:
            result = self._refuse("mode_change", mode if custom else None)
        if self.personality.acks_set_mode:
            self._ack(msg, mavlink.MAVLINK_MSG_ID_SET_MODE, result)

    def _on_set_position_target_local_ned(self, msg: Any) -> None:
        self._accept_setpoint(from_local_ned(msg, self._pos, self._yaw, self._now))

    def _on_set_attitude_target(self, msg: Any) -> None:
        self._accept_setpoint(from_attitude_target(msg, self._now))

    def _on_set_position_target_global_int(self, msg: Any) -> None:
        self._accept_setpoint(from_global_int(msg, self.home, self._now))

    def _accept_setpoint(self, setpoint: Setpoint | None) -> None:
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

    def _on_manual_control(self, msg: Any) -> None:
        if msg.target in (0, self.sysid):
            self._manual = (self._now, msg)

    def _on_param_request_list(self, _msg: Any) -> None:
        for index in range(len(self.params)):
            self._emit(self.params.value_message(self.mav, index))

    def _on_param_request_read(self, msg: Any) -> None:
        index = self.params.lookup(_param_name(msg.param_id), msg.param_index)
        if index is None:
            self._counters["unknown_params"] += 1
        else:
            self._emit(self.params.value_message(self.mav, index))

    def _on_param_set(self, msg: Any) -> None:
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

    def _on_request_data_stream(self, msg: Any) -> None:
        hz = msg.req_message_rate if msg.start_stop else 0
        for msg_id in DATA_STREAMS.get(msg.req_stream_id, ()):
            self._streams.set_rate(msg_id, hz, self._now)

    # ---- modes, failsafes, motion ----

    def _request_mode(self, mode: Mode | None) -> bool:
        """Switch to `mode` if the autopilot would allow it now (PX4: anything while disarmed)."""
        if mode is None:
            return False
        checked = self._armed or self.personality.mode_checks_disarmed
        if checked and mode.needs_setpoints and not self.setpoints_streaming:
            return False
        if mode.behaviour is Behaviour.MISSION and mode != self._mode:
            if checked and not self.has_mission():
                return False
            if self._run.seq >= len(self._stored(MISSION)):  # finished: fly it again
                self._set_current(self._first_seq())
            if not self._mission_startable():
                return False
        self._choose_mode(mode)
        return True

    def _choose_mode(self, mode: Mode) -> None:
        """A mode change the user asked for (not a failsafe); PX4 remembers the last one that
        can arm, other than take-off, to return to on disarm (its UserModeIntention)."""
        self._set_mode(mode)
        if mode.arming and mode.behaviour is not Behaviour.TAKEOFF:
            self._user_mode = mode

    def _disarm(self) -> None:
        self._armed, self._ground_since = False, None
        self._arming_history.append((self._now, False))
        if self.personality.returns_to_user_mode:
            self._set_mode(self._user_mode)

    def _set_mode(self, mode: Mode) -> None:
        if mode != self._mode:
            self._mode_history.append((self._now, mode.name))
            self.faults.entering(mode.name)
        self._mode = mode
        self._hold = self._pos
        self._speed_overrides.clear()
        self._failsafe_action = None
        self._guided_takeoff = None
        self._orbit = None
        if mode.behaviour is Behaviour.RTL:
            self._rtl_alt = max(-self._pos[2], self.params.get("rtl_alt"))
        if mode.behaviour is Behaviour.SETPOINT and not mode.needs_setpoints:
            self._setpoint = None

    def _param_or(self, role: str, default: float) -> float:
        return self.params.get(role) if self.params.has_role(role) else default

    def _check_failsafes(self) -> None:
        p = self.personality
        if self._armed and self._mode.needs_setpoints and p.failsafe_hold_mode is not None:
            last = self._setpoint.time if self._setpoint else -math.inf
            if self._now - last > self.params.get("offboard_loss_timeout"):
                action = p.offboard_loss_actions.get(int(self.params.get("offboard_loss_action")))
                later = action is not None and action != p.failsafe_hold_mode
                delay = self.params.get("failsafe_delay")
                self._failsafe_text(delay if later else 0.0)
                self._set_mode(p.mode(p.failsafe_hold_mode))
                if action is not None and later:
                    self._failsafe_action = (self._now + delay, action)
        if self._failsafe_action and self._now >= self._failsafe_action[0]:
            self._set_mode(p.mode(self._failsafe_action[1]))
        if (
            p.gcs_failsafe_actions
            and self._armed
            and self._gcs_last is not None
            and not self._gcs_failsafe
            and self._now - self._gcs_last > self.params.get("gcs_timeout")
        ):
            action = p.gcs_failsafe_actions.get(int(self.params.get("gcs_action")))
            if action:
                self._gcs_failsafe = True
                text = p.gcs_failsafe_disarm_text if self.landed else p.gcs_failsafe_text
                if text is not None:
                    self._statustext(mavlink.MAV_SEVERITY_WARNING, text)
                if self.landed:
                    self._disarm()
                else:
                    self._set_mode(p.mode(action))

    def _failsafe_text(self, hold_s: float = 0.0) -> None:
        """The autopilot's words for a failsafe taking over (PX4: holding `hold_s` first)."""
        p = self.personality
        text = p.failsafe_hold_text if hold_s > 0 else p.failsafe_text
        if text is not None:
            self._statustext(mavlink.MAV_SEVERITY_CRITICAL, text.format(seconds=round(hold_s)))

    def _battery_step(self, dt: float) -> None:
        """Drain the battery; once it turns low, warn and take the low-battery action
        (PX4 COM_LOW_BAT_ACT at BAT_LOW_THR, ArduPilot BATT_FS_LOW_ACT at BATT_LOW_VOLT)."""
        p, b = self.personality, self.battery
        if self.params.has_role("battery_drain_s"):  # PX4 SITL's simulated battery
            drain = 1 / self.params.get("battery_drain_s")
            floor = self.params.get("battery_floor_pct") / 100
        else:
            drain = b.current_a(True) / 3.6 / self.params.get("battery_capacity_mah")
            floor = 0.0
        b.step(dt, self._armed, drain, floor)
        if self.params.has_role("battery_low_fraction"):
            low = b.remaining <= self.params.get("battery_low_fraction")
        else:
            low = b.voltage() <= self.params.get("battery_low_v")
        if not low or self._battery_low:
            return
        self._battery_low = True
        text = p.low_battery_text.format(volts=b.voltage(), mah=b.consumed_mah)
        self._statustext(mavlink.MAV_SEVERITY_WARNING, text)
        action = p.low_battery_actions.get(int(self.params.get("battery_action")))
        if action and self._armed and not self.landed:
            self._set_mode(p.mode(action))

    def _limits(self) -> SpeedLimits:
        get = self.params.get
        h, up, down = (
            min(get(role), self._speed_overrides.get(role, math.inf))
            for role in ("speed_h", "speed_up", "speed_down")
        )
        return SpeedLimits(h, up, down, self.config.accel_m_s2)

    def _fly(self, dt: float) -> None:
        limits = self._limits()
        vel, lift = self._command_velocity(limits, dt)
        if not self._armed:
            vel = (0.0, 0.0, limits.down if not self.landed else 0.0)
        elif self.landed and not (lift and vel[2] < 0):
            vel = (0.0, 0.0, 0.0)
        if not (self.landed and vel == (0.0, 0.0, 0.0)):  # the ground stops it at once
            vn, ve, vd = self._vel
            vel = limits.accelerate((vn, ve, min(vd, 0.0) if self.landed else vd), vel, dt)
        was_airborne = not self.landed
        self._pos = integrate(self._pos, vel, dt)
        self._vel = vel
        sp = self._setpoint if self._mode.behaviour is Behaviour.SETPOINT else None
        if sp and sp.yaw is not None:
            self._yaw = sp.yaw
        elif sp and sp.yaw_rate is not None and self._armed and not self.landed:
            self._yaw = wrap_pi(self._yaw + sp.yaw_rate * dt)
        if self._armed and not self.landed:
            self._flown = True
        elif was_airborne and self._mode.behaviour in self.personality.disarm_on_touchdown:
            self._disarm()

    def _check_ground_disarm(self) -> None:
        """Disarm an armed vehicle that sat on the ground for the autopilot's delay: after a
        flight PX4 COM_DISARM_LAND, never flown COM_DISARM_PRFLT, ArduPilot DISARM_DELAY
        (a delay <= 0 disables it, as on the real autopilots)."""
        p = self.personality
        role = p.disarm_landed_role if self._flown else p.disarm_preflight_role
        if not self._armed or self.landed_state != mavlink.MAV_LANDED_STATE_ON_GROUND or not role:
            self._ground_since = None
            return
        if self._ground_since is None:
            self._ground_since = self._now
        delay = self.params.get(role)
        if delay > 0 and self._now - self._ground_since >= delay:
            self._disarm()

    def _command_velocity(self, limits: SpeedLimits, dt: float) -> tuple[Vec3, bool]:
        """Velocity the current mode asks for, and whether it may lift the vehicle off."""
        behaviour, pos = self._mode.behaviour, self._pos
        if behaviour is Behaviour.TAKEOFF:
            target = (self._hold[0], self._hold[1], -self._takeoff_alt)
            if abs(pos[2] - target[2]) < REACHED_M and self.personality.after_takeoff_mode:
                self._choose_mode(self.personality.mode(self.personality.after_takeoff_mode))
            return limits.toward(pos, target, dt), True
        if behaviour is Behaviour.LAND:
            return self._descend(self._hold, limits, dt), False
        if behaviour is Behaviour.RTL:
            if math.hypot(pos[0], pos[1]) < REACHED_M:
                return self._descend((0.0, 0.0, 0.0), limits, dt), False
            if -pos[2] < self._rtl_alt - REACHED_M:
                return limits.toward(pos, (pos[0], pos[1], -self._rtl_alt), dt), False
            return limits.toward(pos, (0.0, 0.0, -self._rtl_alt), dt), False
        if behaviour is Behaviour.MISSION:
            return self._mission_velocity(limits, dt)
        if behaviour is Behaviour.ORBIT:
            if self._orbit is None:  # entered by mode: PX4's default orbit
                self._orbit = Orbit.default(pos, self._yaw)
            cruise = self.params.get("cruise_speed")
            self._orbit, vel = self._orbit.step(pos, limits, cruise, dt)
            self._yaw = self._orbit.yaw(pos, self._yaw)
            return vel, False
        manual = self._manual_velocity(limits)
        if manual is not None:
            self._hold = pos  # centred sticks hold where the vehicle is
            return manual, True
        sp = self._setpoint if behaviour is Behaviour.SETPOINT else None
        wander = self._wander.offset(self._now)
        if sp is None:
            return limits.toward(pos, add(self._hold, wander), dt), False
        takeoff = self._guided_takeoff
        lift = self.personality.setpoints_lift_off or takeoff is not None or not self.landed
        # A GUIDED take-off ends at its altitude, or once airborne if a new target replaced it.
        if takeoff and not self.landed and (sp is not takeoff or sp.position is None
                                            or pos[2] <= sp.position[2]):
            self._guided_takeoff = None
        timeout = self._param_or("velocity_timeout_s", math.inf)  # ArduPilot GUID_TIMEOUT
        if sp.position is None and self._now - sp.time > timeout:
            return (0.0, 0.0, 0.0), lift
        gains = (self.params.get("position_gain_h"), self.params.get("position_gain_v"))
        return sp.velocity_command(pos, limits, dt, gains, wander), lift

    def _manual_velocity(self, limits: SpeedLimits) -> Vec3 | None:
        """Velocity from fresh stick input in a stick mode (PX4 POSCTL, ArduPilot LOITER)."""
        if self._manual is None or self._mode.name not in self.personality.manual_modes:
            return None
        since, msg = self._manual
        if self._now - since > MANUAL_TIMEOUT_S:
            return None
        speed = self.params.get("manual_speed_h")  # MPC_VEL_MANUAL / LOIT_SPEED
        return manual_velocity(msg, self._yaw, speed, limits.up, limits.down)

    def _descend(self, above: Vec3, limits: SpeedLimits, dt: float) -> Vec3:
        vn, ve, _ = limits.toward(self._pos, (above[0], above[1], self._pos[2]), dt)
        return vn, ve, self.params.get("land_speed")


def _param_name(raw: bytes | str) -> str:
    text = raw.decode("ascii", "replace") if isinstance(raw, bytes) else raw
    return text.split("\x00", 1)[0]


_MESSAGE_HANDLERS: dict[str, Callable[[MockVehicle, Any], None]] = {
    "HEARTBEAT": MockVehicle._on_heartbeat,
    "COMMAND_LONG": MockVehicle._on_command_long,
    "COMMAND_INT": MockVehicle._on_command_int,
    "SET_MODE": MockVehicle._on_set_mode,
    "SET_POSITION_TARGET_LOCAL_NED": MockVehicle._on_set_position_target_local_ned,
    "SET_POSITION_TARGET_GLOBAL_INT": MockVehicle._on_set_position_target_global_int,
    "SET_ATTITUDE_TARGET": MockVehicle._on_set_attitude_target,
    "MANUAL_CONTROL": MockVehicle._on_manual_control,
    "PARAM_REQUEST_LIST": MockVehicle._on_param_request_list,
    "PARAM_REQUEST_READ": MockVehicle._on_param_request_read,
    "PARAM_SET": MockVehicle._on_param_set,
    "REQUEST_DATA_STREAM": MockVehicle._on_request_data_stream,
    "MISSION_REQUEST_LIST": MockVehicle._on_mission_request_list,
    "MISSION_REQUEST_INT": MockVehicle._on_mission_request,
    "MISSION_REQUEST": MockVehicle._on_mission_request,
    "MISSION_CLEAR_ALL": MockVehicle._on_mission_clear_all,
    "MISSION_COUNT": MockVehicle._on_mission_count,
    "MISSION_ITEM_INT": MockVehicle._on_mission_item,
    "MISSION_ITEM": MockVehicle._on_mission_item,
    "MISSION_SET_CURRENT": MockVehicle._on_mission_set_current,
}
