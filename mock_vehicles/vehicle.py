"""One mock multirotor: its state, snapshots, the step the fleet drives and MAVLink out, in
simulated time. The rest lives in rooms of its own (mixins of MockVehicle): `protocol` (MAVLink
in), `commands` (MAV_CMDs), `modes` (modes and failsafes), `flight` (the velocity law),
`mission` (missions and fences); autopilot differences in `personality`."""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.battery import Battery
from mock_vehicles.calibration import CalibrationRun
from mock_vehicles.dynamics import Home, Vec3, Wander
from mock_vehicles.faults import DelayLine, Faults, dropped
from mock_vehicles.fence_watch import FenceWatch
from mock_vehicles.flight import Flight
from mock_vehicles.mission import MissionProtocol
from mock_vehicles.mission_flight import MissionFlight
from mock_vehicles.modes import ModesAndFailsafes
from mock_vehicles.navigation import Orbit
from mock_vehicles.params import ParamRangeError, ParamTable
from mock_vehicles.personality import Behaviour, Mode, Personality
from mock_vehicles.protocol import COMPONENT_ID, Protocol
from mock_vehicles.setpoints import Setpoint
from mock_vehicles.telemetry import (
    BUILDERS,
    POSITION_MESSAGES,
    StreamSchedule,
    statustexts,
)

LANDED_EPS_M = 1e-6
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


class MockVehicle(Protocol, ModesAndFailsafes, Flight, MissionProtocol, MissionFlight, FenceWatch):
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
            spec = self.params.spec(name)
            if spec is not None and not self.params.set_native(name, value):
                raise ParamRangeError(spec, value)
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
        self._accel_ned: Vec3 = (0.0, 0.0, 0.0)  # of the last step (HIGHRES_IMU)
        self._yaw_rate = 0.0  # rad/s, of the last step (HIGHRES_IMU)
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
        self._follow_target: Vec3 | None = None  # the newest FOLLOW_TARGET, local NED
        self._calibration: CalibrationRun | None = None  # the last PREFLIGHT_CALIBRATION
        self.gps_blocked = False
        """Whether an injected failure (MAV_CMD_INJECT_FAILURE) turned the GPS off."""
        self._mission_init()
        self.battery = Battery(self.personality.battery_cells, self.faults.battery_remaining)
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
    def calibrating(self) -> bool:
        """Whether a PREFLIGHT_CALIBRATION keeps the autopilot busy (another is refused)."""
        return self._calibration is not None and self._calibration.busy(self._now)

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
        if self._calibration is not None:
            for severity, text in self._calibration.due(now):
                self._statustext(severity, text)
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
            self._emit(
                self.mav.command_ack_encode(stray, mavlink.MAV_RESULT_ACCEPTED, 0, 0, *self._peer)
            )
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
            self.personality.zero_global_before_fix
        ):
            return False  # sent, as (0, 0), before the fix
        if msg_id == mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT:
            return not self.personality.ekf_status_report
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

    def _param_or(self, role: str, default: float) -> float:
        return self.params.get(role) if self.params.has_role(role) else default
