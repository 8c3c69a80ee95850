"""PX4 and ArduPilot personalities: mode numbers, rules and parameter tables as data."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.calibration import ARDUPILOT_CALIBRATION, PX4_CALIBRATION, CalibrationRules
from mock_vehicles.dynamics import Home
from mock_vehicles.param_tables import ARDUPILOT_PARAMS, PX4_PARAMS, ParamSpec
from mock_vehicles.telemetry import ImuStyle


class Behaviour(Enum):
    """What the vehicle does in a mode, independent of the autopilot's name for it."""

    HOLD = "hold"
    TAKEOFF = "takeoff"
    LAND = "land"
    RTL = "rtl"
    SETPOINT = "setpoint"
    MISSION = "mission"
    ORBIT = "orbit"
    FOLLOW = "follow"


@dataclass(frozen=True)
class Mode:
    """One flight mode: its name, its heartbeat custom_mode, what it does and whether it arms."""

    name: str
    custom_mode: int
    behaviour: Behaviour
    arming: bool
    needs_setpoints: bool = False
    display: str | None = None  # the autopilot's own name in its texts, if not `name`

    @property
    def label(self) -> str:
        """The name the autopilot's STATUSTEXTs give the mode (PX4: "Hold" for LOITER)."""
        return self.display or self.name


@dataclass(frozen=True)
class Refusal:
    """How an autopilot refuses a request: the COMMAND_ACK result and the STATUSTEXT it sends."""

    result: int
    text: str | None = None
    severity: int = mavlink.MAV_SEVERITY_CRITICAL


# Why a request is refused; each personality answers every one of these in `refusals`.
REFUSAL_REASONS = ("arm_in_mode", "arm_without_setpoints", "arm_without_position", "mode_change")


@dataclass(frozen=True)
class Personality:
    """Everything that differs between the PX4 and ArduPilot stand-ins."""

    name: str
    autopilot: int
    modes: tuple[Mode, ...]
    boot_mode: str
    setpoint_mode: str
    takeoff_mode: str | None
    after_takeoff_mode: str | None
    takeoff_requires_mode: str | None
    takeoff_alt_amsl: bool
    takeoff_in_air: bool
    setpoints_lift_off: bool
    param_bytewise: bool
    acks_set_mode: bool
    set_mode_acks: int  # COMMAND_ACKs sent for one accepted DO_SET_MODE (PX4 sends two)
    answers_retries_from_memory: bool  # a retried command is ACKed again, not executed again
    refusals: dict[str, Refusal]  # reason (REFUSAL_REASONS) -> answer
    mode_checks_disarmed: bool  # False: any mode may be selected while disarmed (PX4)
    disarm_on_touchdown: frozenset[Behaviour]  # behaviours whose touchdown disarms at once
    disarm_landed_role: str | None  # delay parameter: on the ground after a flight
    disarm_preflight_role: str | None  # delay parameter: armed on the ground, never flown
    returns_to_user_mode: bool  # on disarm, back to the last user-chosen mode that can arm
    unknown_param_set_text: str | None  # STATUSTEXT answering a PARAM_SET of an unknown {name}
    reposition_mode: str  # the mode DO_REPOSITION flies in (its CHANGE_MODE flag selects it)
    orbit_mode: str | None  # the mode DO_ORBIT selects (None: DO_ORBIT is UNSUPPORTED)
    injects_failures: bool  # MAV_CMD_INJECT_FAILURE (PX4 SITL, with SYS_FAILURE_EN)
    flight_sw_version: int  # AUTOPILOT_VERSION: major << 24 | minor << 16 | patch << 8 | type
    battery_cells: int
    low_battery_actions: dict[int, str]  # battery_action parameter value -> mode
    low_battery_text: str  # STATUSTEXT (warning) when the battery turns low; {volts}, {mah}
    manual_modes: frozenset[str]  # modes in which MANUAL_CONTROL sticks move the vehicle
    altitude_stick_modes: frozenset[str]  # ... in which only the throttle stick does (climb)
    mission_mode: str  # the mode that flies the stored mission
    mission_home_item: bool  # ArduPilot: mission item 0 is home, flown from item 1
    mission_end_mode: str | None  # the mode after the last item (None: hold in the mission mode)
    mission_needs_takeoff: str | None  # refusal text: armed on the ground, next item no take-off
    mission_reports_do_items: bool  # MISSION_ITEM_REACHED for DO_ items too (PX4 navigator)
    mission_retry_s: float  # upload: MISSION_REQUEST_INT again after this long without the item
    mission_timeout_s: float  # upload: given up after this long without an item
    mission_timeout_text: str | None  # STATUSTEXT (critical) when an upload is given up
    mission_timeout_ack: int | None  # MISSION_ACK result sent when an upload is given up
    mission_nan_params: dict[int, frozenset[int]] | None  # command -> params 1-4 that may be
    # NaN; any other NaN or an inf there refuses the item (ArduPilot); None: no check (PX4)
    fence_type_bits: dict[str, int] | None  # which fence_type bits enable "alt", "circle",
    # "zones"; None: each limit is on when its parameter is positive, the zones always
    fence_actions: dict[int, str]  # fence_action parameter value -> the mode a breach selects
    fence_names: dict[str, str] | None  # STATUSTEXT names of the breached fences (ArduPilot)
    fence_cleared_text: str | None  # STATUSTEXT (notice) when a breach clears in flight
    failsafe_text: str | None  # STATUSTEXT (critical) when a failsafe switches modes at once
    failsafe_hold_text: str | None  # ... when it holds for {seconds} first (PX4 COM_FAIL_ACT_T)
    gcs_failsafe_text: str | None  # STATUSTEXT (warning) of the GCS failsafe; in flight
    gcs_failsafe_disarm_text: str | None  # ... and on the ground, where it disarms
    default_home: Home
    params: tuple[ParamSpec, ...]
    offboard_loss_actions: dict[int, str]  # offboard_loss_action value -> mode after the hold
    failsafe_hold_mode: str | None  # where a failsafe waits out failsafe_delay (PX4 Hold)
    gcs_failsafe_actions: dict[int, str]
    gcs_failsafe_spares_landing: bool  # PX4: no data-link-loss action while in Land
    capabilities: int
    imu: ImuStyle  # how HIGHRES_IMU is filled
    calibration: CalibrationRules  # how PREFLIGHT_CALIBRATION is answered
    zero_global_before_fix: bool = False
    ekf_status_report: bool = False
    """EKF_STATUS_REPORT is sent when asked for (ArduPilot); PX4 answers such a request
    FAILED (seen on SITL): its estimator shows in SYS_STATUS."""
    """GLOBAL_POSITION_INT goes out with lat = lon = 0 before a position fix (ArduPilot
    SITL does so for its first seconds), instead of not at all (PX4)."""

    def __post_init__(self) -> None:
        """Every refusal reason has an answer."""
        missing = set(REFUSAL_REASONS) - set(self.refusals)
        if missing:
            raise ValueError(f"{self.name} has no refusal for {sorted(missing)}.")

    def mode(self, name: str) -> Mode:
        """The mode called `name` (KeyError if this autopilot has none)."""
        for mode in self.modes:
            if mode.name == name:
                return mode
        raise KeyError(f"{self.name} has no mode {name}")

    def mode_for_custom(self, custom_mode: int) -> Mode | None:
        """The mode a heartbeat/SET_MODE custom_mode denotes, or None if unknown."""
        return next((m for m in self.modes if m.custom_mode == custom_mode), None)

    def custom_from_command(self, main: int, sub: int) -> int:
        """custom_mode from DO_SET_MODE param2 (and param3 on PX4)."""
        if self.autopilot == mavlink.MAV_AUTOPILOT_PX4:
            return (main << 16) | (sub << 24)
        return main


def _px4_mode(main: str, sub: str | int = 0) -> int:
    """PX4's custom_mode of pymavlink's PX4_CUSTOM_MAIN_MODE_`main` and (an int, or the name
    in PX4_CUSTOM_SUB_MODE_`main`_`sub`) sub mode: main in byte 2, sub in byte 3."""
    number: int = getattr(mavutil, f"PX4_CUSTOM_MAIN_MODE_{main}")
    sub_number: int = (
        getattr(mavutil, f"PX4_CUSTOM_SUB_MODE_{main}_{sub}") if isinstance(sub, str) else sub
    )
    return (number << 16) | (sub_number << 24)


def _version(major: int, minor: int, patch: int) -> int:
    """AUTOPILOT_VERSION's flight_sw_version of an official release, as both firmwares encode
    it: major << 24 | minor << 16 | patch << 8 | FIRMWARE_VERSION_TYPE."""
    return major << 24 | minor << 16 | patch << 8 | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL


_SUB_POSCTL_ORBIT = 1  # PX4_CUSTOM_SUB_MODE_POSCTL_ORBIT (px4_custom_mode.h), not in pymavlink


_CAPS_COMMON = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
)

B = Behaviour
_TEMP = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
_FAILED = mavlink.MAV_RESULT_FAILED
_PX4_HEALTH_TEXT = "Arming denied: Resolve system health failures first"

PX4 = Personality(
    name="px4",
    autopilot=mavlink.MAV_AUTOPILOT_PX4,
    modes=(
        # pymavlink's names (mavutil.px4_map: LOITER is PX4's Hold); `display` is PX4's own
        # (commander's texts; ground stations and MAVSDK say HOLD).
        Mode("MANUAL", _px4_mode("MANUAL"), B.HOLD, True, display="Manual"),
        Mode("ALTCTL", _px4_mode("ALTCTL"), B.HOLD, True, display="Altitude"),
        Mode("POSCTL", _px4_mode("POSCTL"), B.HOLD, True, display="Position"),
        Mode("ORBIT", _px4_mode("POSCTL", _SUB_POSCTL_ORBIT), B.ORBIT, False, display="Orbit"),
        Mode("TAKEOFF", _px4_mode("AUTO", "TAKEOFF"), B.TAKEOFF, True, display="Takeoff"),
        Mode("LOITER", _px4_mode("AUTO", "LOITER"), B.HOLD, True, display="Hold"),
        Mode("MISSION", _px4_mode("AUTO", "MISSION"), B.MISSION, True, display="Mission"),
        Mode(
            "FOLLOW_TARGET",
            _px4_mode("AUTO", "FOLLOW_TARGET"),
            B.FOLLOW,
            False,
            display="Follow Target",
        ),
        Mode("RTL", _px4_mode("AUTO", "RTL"), B.RTL, False, display="Return"),
        Mode("LAND", _px4_mode("AUTO", "LAND"), B.LAND, False, display="Land"),
        Mode("ACRO", _px4_mode("ACRO"), B.HOLD, True, display="Acro"),
        Mode(
            "OFFBOARD",
            _px4_mode("OFFBOARD"),
            B.SETPOINT,
            True,
            needs_setpoints=True,
            display="Offboard",
        ),
        Mode("STABILIZED", _px4_mode("STABILIZED"), B.HOLD, True, display="Stabilized"),
    ),
    boot_mode="LOITER",
    setpoint_mode="OFFBOARD",
    takeoff_mode="TAKEOFF",
    after_takeoff_mode="LOITER",
    takeoff_requires_mode=None,
    takeoff_alt_amsl=True,
    takeoff_in_air=True,
    setpoints_lift_off=True,
    param_bytewise=True,
    acks_set_mode=False,
    set_mode_acks=2,  # measured on PX4 SITL: two ACCEPTED 1-9 ms apart
    answers_retries_from_memory=True,
    refusals={  # PX4 commander; the real reason is sent only through the events protocol
        "arm_in_mode": Refusal(mavlink.MAV_RESULT_DENIED),
        "arm_without_setpoints": Refusal(_TEMP, _PX4_HEALTH_TEXT),
        "arm_without_position": Refusal(_TEMP, _PX4_HEALTH_TEXT),
        # Commander::printRejectMode
        "mode_change": Refusal(_TEMP, "Switching to {mode} is currently not available"),
    },
    mode_checks_disarmed=False,  # UserModeIntention: any mode change is allowed disarmed
    disarm_on_touchdown=frozenset(),
    disarm_landed_role="disarm_landed_s",
    disarm_preflight_role="disarm_preflight_s",
    returns_to_user_mode=True,
    unknown_param_set_text="[pm] unknown param: {name}",  # PX4 mavlink_parameters, severity info
    reposition_mode="LOITER",  # PX4 commander: Hold, the navigator flies to the point
    orbit_mode="ORBIT",  # commander: NAVIGATION_STATE_ORBIT, FlightTaskOrbit flies it
    injects_failures=True,
    flight_sw_version=_version(1, 15, 0),  # 0x010F00FF
    battery_cells=3,
    low_battery_actions={2: "LAND", 3: "RTL"},  # COM_LOW_BAT_ACT: 0 warn, 2 land, 3 return
    low_battery_text="Low battery level! Return advised",
    manual_modes=frozenset({"POSCTL"}),
    altitude_stick_modes=frozenset({"ALTCTL"}),
    mission_mode="MISSION",
    mission_home_item=False,
    mission_end_mode="LOITER",  # PX4 holds (AUTO_LOITER) when a mission ends
    mission_needs_takeoff=None,  # PX4 takes off to the first item's altitude by itself
    mission_reports_do_items=True,
    mission_retry_s=0.25,  # MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT
    mission_timeout_s=5.0,  # MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
    mission_timeout_text="Operation timeout",
    mission_timeout_ack=None,
    mission_nan_params=None,
    fence_type_bits=None,  # GF_MAX_HOR_DIST / GF_MAX_VER_DIST 0 = off; fence items always
    fence_actions={2: "LOITER", 3: "RTL", 5: "LAND"},  # GF_ACTION: 0 none, 1 warn, 4 terminate
    fence_names=None,  # PX4's breach is a failsafe: failsafe_text
    fence_cleared_text=None,
    failsafe_text="Failsafe activated",  # failsafe framework's notifyUser
    failsafe_hold_text="Failsafe activated: entering Hold for {seconds} seconds",
    gcs_failsafe_text=None,
    gcs_failsafe_disarm_text=None,
    default_home=Home(47.397742, 8.545594, 488.0),
    params=PX4_PARAMS,
    offboard_loss_actions={0: "POSCTL", 1: "ALTCTL", 2: "MANUAL", 3: "RTL", 4: "LAND", 5: "LOITER"},
    failsafe_hold_mode="LOITER",
    # NAV_DLL_ACT: 0 disabled, 1 hold, 2 return, 3 land (5 terminate, 6 disarm not modelled)
    gcs_failsafe_actions={1: "LOITER", 2: "RTL", 3: "LAND"},
    gcs_failsafe_spares_landing=True,  # failsafe.cpp checkStateAndMode
    capabilities=_CAPS_COMMON | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
    # MavlinkStreamHighresIMU: pressure in Pa (not hPa), no airspeed sensor's bit 10
    imu=ImuStyle(pascal_per_unit=1.0, fields_updated=0x1BFF, diff_from_ground=False),
    calibration=PX4_CALIBRATION,
)

ARDUPILOT = Personality(
    name="ardupilot",
    autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
    modes=(
        Mode("STABILIZE", mavlink.COPTER_MODE_STABILIZE, B.HOLD, True),
        Mode("ACRO", mavlink.COPTER_MODE_ACRO, B.HOLD, True),
        Mode("ALT_HOLD", mavlink.COPTER_MODE_ALT_HOLD, B.HOLD, True),
        Mode("AUTO", mavlink.COPTER_MODE_AUTO, B.MISSION, False),  # arming: AUTO_OPTIONS bit 0
        Mode("GUIDED", mavlink.COPTER_MODE_GUIDED, B.SETPOINT, True),
        Mode("LOITER", mavlink.COPTER_MODE_LOITER, B.HOLD, True),
        Mode("RTL", mavlink.COPTER_MODE_RTL, B.RTL, False),
        Mode("CIRCLE", mavlink.COPTER_MODE_CIRCLE, B.HOLD, False),
        Mode("LAND", mavlink.COPTER_MODE_LAND, B.LAND, False),
        Mode("DRIFT", mavlink.COPTER_MODE_DRIFT, B.HOLD, True),
        Mode("SPORT", mavlink.COPTER_MODE_SPORT, B.HOLD, True),
        Mode("POSHOLD", mavlink.COPTER_MODE_POSHOLD, B.HOLD, True),
        Mode("BRAKE", mavlink.COPTER_MODE_BRAKE, B.HOLD, False),
        # as ModeSmartRTL::name()
        Mode("SMART_RTL", mavlink.COPTER_MODE_SMART_RTL, B.RTL, False, display="SMARTRTL"),
    ),
    boot_mode="STABILIZE",
    setpoint_mode="GUIDED",
    takeoff_mode=None,
    after_takeoff_mode=None,
    takeoff_requires_mode="GUIDED",
    takeoff_alt_amsl=False,
    takeoff_in_air=False,
    setpoints_lift_off=False,
    param_bytewise=False,
    acks_set_mode=True,
    set_mode_acks=1,
    # ArduCopter runs every COMMAND_LONG afresh: a retried NAV_TAKEOFF whose first try got
    # through is refused (FAILED) because the vehicle is already flying
    answers_retries_from_memory=False,
    refusals={  # ArduPilot GCS_MAVLINK answers a failed check FAILED
        "arm_in_mode": Refusal(mavlink.MAV_RESULT_DENIED),
        "arm_without_setpoints": Refusal(mavlink.MAV_RESULT_DENIED),
        "arm_without_position": Refusal(_FAILED, "PreArm: Need Position Estimate"),
        # Copter::mode_change_failed after the mode's init() refused (AUTO: no mission to fly)
        "mode_change": Refusal(
            _FAILED, "Mode change to {mode} failed: init failed", mavlink.MAV_SEVERITY_WARNING
        ),
    },
    mode_checks_disarmed=True,
    # ModeLand and an AUTO land disarm when they detect the landing
    disarm_on_touchdown=frozenset({Behaviour.LAND, Behaviour.RTL, Behaviour.MISSION}),
    disarm_landed_role="disarm_delay_s",
    disarm_preflight_role="disarm_delay_s",
    returns_to_user_mode=False,
    unknown_param_set_text=None,  # ArduPilot ignores it
    reposition_mode="GUIDED",
    orbit_mode=None,  # ArduCopter has no DO_ORBIT handler (its CIRCLE mode is set by mode)
    injects_failures=False,  # ArduPilot SITL fails sensors by SIM_ parameters instead
    flight_sw_version=_version(4, 6, 2),  # Copter 4.6.2: 0x040602FF (HIGHRES_IMU since 4.6)
    battery_cells=3,
    low_battery_actions={1: "LAND", 2: "RTL", 3: "RTL", 4: "LAND"},  # BATT_FS_LOW_ACT
    low_battery_text="Battery 1 is low {volts:.2f}V used {mah:.0f} mAh",
    manual_modes=frozenset({"LOITER", "POSHOLD"}),  # POSHOLD's braking is not modelled
    altitude_stick_modes=frozenset({"ALT_HOLD"}),
    mission_mode="AUTO",
    mission_home_item=True,
    mission_end_mode=None,  # ArduCopter hovers in AUTO at the end of a mission
    mission_needs_takeoff="Auto: Missing Takeoff Cmd",
    mission_reports_do_items=False,
    mission_retry_s=1.0,  # MissionItemProtocol: 1 s (+ stream slowdown) between requests
    mission_timeout_s=8.0,  # MissionItemProtocol upload_timeout_ms
    mission_timeout_text=None,
    mission_timeout_ack=mavlink.MAV_MISSION_OPERATION_CANCELLED,
    mission_nan_params={  # AP_Mission::sanity_check_params; other commands: none
        mavlink.MAV_CMD_NAV_WAYPOINT: frozenset({4}),
        mavlink.MAV_CMD_NAV_LOITER_UNLIM: frozenset({4}),
        mavlink.MAV_CMD_NAV_LAND: frozenset({4}),
        mavlink.MAV_CMD_NAV_TAKEOFF: frozenset({4}),
        mavlink.MAV_CMD_NAV_VTOL_TAKEOFF: frozenset({4}),
        mavlink.MAV_CMD_NAV_VTOL_LAND: frozenset({3, 4}),
    },
    fence_type_bits={"alt": 1, "circle": 2, "zones": 4},  # FENCE_TYPE, with FENCE_ENABLE
    fence_actions={1: "RTL", 2: "LAND", 3: "RTL", 4: "BRAKE", 5: "RTL"},  # FENCE_ACTION
    fence_names={"alt": "Max Alt", "distance": "Circle", "zones": "Polygon"},  # AC_Fence
    fence_cleared_text="Fence breach cleared",
    failsafe_text=None,
    failsafe_hold_text=None,
    gcs_failsafe_text="GCS Failsafe",  # Copter::announce_failsafe
    gcs_failsafe_disarm_text="GCS Failsafe - Disarming",
    default_home=Home(-35.363261, 149.165230, 584.0),
    params=ARDUPILOT_PARAMS,
    offboard_loss_actions={},
    failsafe_hold_mode=None,
    gcs_failsafe_actions={1: "RTL", 2: "RTL", 3: "RTL", 4: "LAND", 5: "LAND", 6: "RTL", 7: "LAND"},
    gcs_failsafe_spares_landing=False,  # unless FS_OPTIONS bit 3 (not modelled)
    capabilities=_CAPS_COMMON | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST,
    # GCS_MAVLINK::send_highres_imu: hPa, diff_pressure = the change since the ground
    imu=ImuStyle(pascal_per_unit=100.0, fields_updated=0x1FFF, diff_from_ground=True),
    calibration=ARDUPILOT_CALIBRATION,
    zero_global_before_fix=True,
    ekf_status_report=True,
)

PERSONALITIES: dict[str, Personality] = {p.name: p for p in (PX4, ARDUPILOT)}


def personality(name: str) -> Personality:
    """The personality called `name` ("px4" or "ardupilot"), as a one-sentence error otherwise."""
    try:
        return PERSONALITIES[name]
    except KeyError:
        raise ValueError(f"Unknown autopilot {name!r}: choose px4 or ardupilot.") from None
