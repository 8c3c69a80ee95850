"""What MockVehicle's mixins (protocol, modes, flight, mission) may use of the vehicle they
are mixed into: its state, its output and each other's methods, typed.

Each mixin method takes ``self: VehicleState``, so mypy checks its body against these
declarations, and checks MockVehicle against them wherever it calls a mixin method. A
member a mixin starts to use must be declared here (mypy says so); its type is the one
MockVehicle gives it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any
from typing import Protocol as TypingProtocol

if TYPE_CHECKING:
    from mock_vehicles.battery import Battery
    from mock_vehicles.dynamics import Home, SpeedLimits, Vec3, Wander
    from mock_vehicles.faults import Faults
    from mock_vehicles.fence import Limits
    from mock_vehicles.mission import Item, Run, Upload
    from mock_vehicles.navigation import Orbit
    from mock_vehicles.params import ParamTable
    from mock_vehicles.personality import Mode, Personality
    from mock_vehicles.setpoints import Setpoint
    from mock_vehicles.telemetry import StreamSchedule
    from mock_vehicles.vehicle import VehicleConfig


class VehicleState(TypingProtocol):
    """The vehicle as its mixins see it (MockVehicle is the one implementation)."""

    # -- identity, configuration, parameters, faults
    config: VehicleConfig
    personality: Personality
    home: Home
    params: ParamTable
    faults: Faults
    battery: Battery
    mav: Any  # pymavlink's MAVLink encoder

    @property
    def sysid(self) -> int: ...

    # -- time, motion
    _now: float
    _wall: float
    _pos: Vec3
    _vel: Vec3
    _yaw: float
    _yaw_rate: float
    _accel_ned: Vec3
    _hold: Vec3
    _takeoff_alt: float
    _rtl_alt: float
    _flown: bool
    _wander: Wander
    _speed_overrides: dict[str, float]
    _orbit: Orbit | None
    _follow_target: Vec3 | None
    _manual: tuple[float, Any] | None

    @property
    def landed(self) -> bool: ...

    @property
    def landed_state(self) -> int: ...

    # -- arming, modes, failsafes
    _armed: bool
    _mode: Mode
    _user_mode: Mode
    _mode_history: list[tuple[float, str]]
    _arming_history: list[tuple[float, bool]]
    _ground_since: float | None
    _failsafe_action: tuple[float, str] | None
    _battery_low: bool
    _gcs_last: float | None
    _gcs_failsafe: bool
    _setpoint: Setpoint | None
    _guided_takeoff: Setpoint | None
    first_setpoint_s: float | None

    @property
    def setpoints_streaming(self) -> bool: ...

    # -- the link: peers, streams, counters, commands
    _origin: object
    _peer: tuple[int, int]
    _streams: StreamSchedule
    _counters: dict[str, int]
    _repeat_acks: list[Any]
    _last_commands: dict[tuple[int, int], tuple[bytes, float, int]]

    # -- the mission protocol's state
    _run: Run
    _upload: Upload | None
    _lists: dict[int, list[Item]]
    _fence_kinds: frozenset[str]
    fence_breached: bool

    # -- MockVehicle's own methods
    def _emit(self, msg: Any) -> None: ...
    def _emit_frame(self, buf: bytes, exclude: object = None) -> None: ...
    def _ack(self, msg: Any, command: int, result: int) -> Any: ...
    def _refuse(self, reason: str, mode: Mode | None = None) -> int: ...
    def _statustext(self, severity: int, text: str) -> None: ...
    def _param_or(self, role: str, default: float) -> float: ...

    # -- protocol.py
    def _accept_setpoint(self, setpoint: Setpoint | None) -> None: ...
    def _on_command(self, msg: Any, params: tuple[float, ...], frame: int | None) -> None: ...

    # -- modes.py
    def _request_mode(self, mode: Mode | None) -> bool: ...
    def _set_mode(self, mode: Mode) -> None: ...
    def _choose_mode(self, mode: Mode) -> None: ...
    def _disarm(self) -> None: ...
    def _failsafe_text(self, hold_s: float = 0.0) -> None: ...

    # -- flight.py
    def _change_speed(self, role: str, speed: float | None) -> None: ...
    def _limits(self) -> SpeedLimits: ...
    def _command_velocity(self, limits: SpeedLimits, dt: float) -> tuple[Vec3, bool]: ...
    def _manual_velocity(self, limits: SpeedLimits) -> Vec3 | None: ...
    def _descend(self, above: Vec3, limits: SpeedLimits, dt: float) -> Vec3: ...

    # -- mission.py
    def has_mission(self) -> bool: ...
    def fence(self) -> tuple[Limits, bool] | None: ...
    def _stored(self, kind: int) -> list[Item]: ...
    def _store(self, kind: int, items: list[Item]) -> None: ...
    def _first_seq(self) -> int: ...
    def _set_current(self, seq: int) -> bool: ...
    def _mission_startable(self) -> bool: ...
    def _mission_velocity(self, limits: SpeedLimits, dt: float) -> tuple[Vec3, bool]: ...
    def _fly_item(self, item: Item, limits: SpeedLimits, dt: float) -> tuple[Vec3, bool] | None: ...
    def _advance(self, run: Run) -> None: ...
    def _item_refusal(self, kind: int, item: Item) -> int | None: ...
    def _mission_ack(self, msg: Any, result: int, kind: int | None = None) -> None: ...
    def _request_item(self, seq: int) -> None: ...
    def _send_mission_current(self) -> None: ...
    def _to(self, msg: Any) -> tuple[int, int]: ...
