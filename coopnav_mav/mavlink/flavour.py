"""PX4 and ArduPilot differences on the ground-station side, all in one place: mode tables,
setpoint masks, take-off and landing params, extra telemetry, geofence and failsafe
parameters. The backends, the mission protocol and ``coopnav run`` ask a :class:`Flavour`
and never test the autopilot themselves."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum

from pymavlink import mavutil

mavlink = mavutil.mavlink


class Autopilot(StrEnum):
    """The autopilot family, detected from the vehicle's HEARTBEAT."""

    PX4 = "px4"
    ARDUPILOT = "ardupilot"

    @classmethod
    def from_heartbeat(cls, autopilot_id: int) -> Autopilot | None:
        """PX4 for MAV_AUTOPILOT_PX4, ArduPilot for MAV_AUTOPILOT_ARDUPILOTMEGA, else None."""
        return {
            mavlink.MAV_AUTOPILOT_PX4: cls.PX4,
            mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA: cls.ARDUPILOT,
        }.get(autopilot_id)


def _px4_custom_mode(main: int, sub: int) -> int:
    """PX4's HEARTBEAT custom_mode: main mode in byte 2, sub mode in byte 3."""
    return (main << 16) | (sub << 24)


PX4_MODES = {
    name: _px4_custom_mode(main, sub) for name, (_base, main, sub) in mavutil.px4_map.items()
}
"""PX4 mode name -> custom_mode, from pymavlink's ``px4_map`` (its names: Hold is LOITER)."""
ARDUCOPTER_MODES = {name: number for number, name in mavutil.mode_mapping_acm.items()}
"""ArduPilot Copter mode name -> custom_mode, from pymavlink's ``mode_mapping_acm``."""

_IGNORE_VELOCITY = (
    mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE
)
_IGNORE_ACCEL_AND_YAW_RATE = (
    mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
)
_IGNORE_YAW = mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE


@dataclass(frozen=True)
class Flavour:
    """What differs between autopilots for the operations the ground station uses.

    Mode names are pymavlink's (``mavutil.px4_map``, ``mavutil.mode_mapping_acm``), the
    names the bundled mocks and MAVProxy use too: PX4's Hold mode (AUTO with sub mode
    LOITER; QGroundControl and MAVSDK say "Hold") is ``LOITER``.
    """

    autopilot: Autopilot
    modes: Mapping[str, int]
    """Mode name -> HEARTBEAT custom_mode (MAV_CMD_DO_SET_MODE takes it apart)."""
    setpoint_mode: str
    """The mode that follows SET_POSITION_TARGET_LOCAL_NED: OFFBOARD or GUIDED."""
    position_type_mask: int
    """SET_POSITION_TARGET_LOCAL_NED type_mask that uses position only (plus yaw on PX4)."""
    position_velocity_type_mask: int
    """The type_mask that uses position and velocity (feed-forward), as documented."""
    hold_tolerance_m: float
    """How far from a position setpoint the vehicle may hover (PX4 SIH wanders 0.3-0.9 m):
    an arrival tolerance it can always meet."""
    offboard_takeoff: bool
    """PX4 climbs on the streamed setpoint in OFFBOARD, so its take-off enters the setpoint
    mode; ArduPilot needs NAV_TAKEOFF (in GUIDED), and a backend that must start its own
    setpoint stream (MAVSDK's Offboard) does so on the first setpoint after it."""
    setpoint_lead_in_s: float
    """How long setpoints stream before the switch into ``setpoint_mode``: PX4's docs ask
    for a stream above 2 Hz (measured SITL takes one setpoint); 0.5 s at 20 Hz is ten."""
    arming_mode: str
    """The mode a vehicle is put in before arming: one that arms without a setpoint stream
    (PX4 returns to OFFBOARD after a landing and refuses to arm there until setpoints
    stream; ArduPilot takes off only from GUIDED)."""
    landing_modes: tuple[str, ...] = ("LAND", "RTL")
    """Modes in which the vehicle is coming down on its own."""
    extra_telemetry_hz: Mapping[int, float] = field(default_factory=dict)
    """Messages (id -> Hz of vehicle time) asked for besides the ones every vehicle is:
    ArduPilot's EKF_STATUS_REPORT, its own position check (PX4 SITL refuses it)."""
    bytewise_params: bool = False
    """Integer parameters travel bytewise in PARAM_SET's float (PX4), not as their value."""

    def mode_name(self, custom_mode: int) -> str:
        """The name of a HEARTBEAT custom_mode, or ``MODE_<n>`` if unknown."""
        if (
            self.autopilot is Autopilot.PX4
            and (custom_mode >> 16) & 0xFF != mavutil.PX4_CUSTOM_MAIN_MODE_AUTO
        ):
            custom_mode &= 0x00FF0000  # the sub mode only means something in AUTO
        for name, number in self.modes.items():
            if number == custom_mode:
                return name
        return f"MODE_{custom_mode}"

    def set_mode_params(self, mode: str) -> list[float]:
        """Params 1-3 of MAV_CMD_DO_SET_MODE for ``mode`` (PX4 splits main and sub mode)."""
        number = self.modes[mode]
        enabled = float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
        if self.autopilot is Autopilot.PX4:
            return [enabled, float(number >> 16 & 0xFF), float(number >> 24 & 0xFF)]
        return [enabled, float(number), 0.0]

    def takeoff_params(self, altitude_m: float) -> list[float]:
        """The seven params of MAV_CMD_NAV_TAKEOFF (PX4: NaN = its own defaults)."""
        if self.autopilot is Autopilot.PX4:
            return [math.nan] * 7
        return [0.0] * 6 + [altitude_m]

    def land_params(self) -> list[float]:
        """The seven params of MAV_CMD_NAV_LAND: land here."""
        if self.autopilot is Autopilot.PX4:
            return [0.0] * 3 + [math.nan] * 4
        return [0.0] * 7

    def fence_params(self, ceiling_m: float) -> list[tuple[str, float, int]]:
        """(name, value, MAV_PARAM_TYPE) that put an uploaded inclusion fence and
        ``ceiling_m`` (metres above home) in force, the enabling one last. The breach action
        stops the vehicle where it is (PX4 GF_ACTION 2 Hold, ArduPilot FENCE_ACTION 4
        Brake): two vehicles over one cell must not start climbing return-to-launch legs;
        the ground station then brings it back inside. ArduPilot's FENCE_TYPE 5 is the
        altitude ceiling (1) plus the polygon (4)."""
        real32, int8 = mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT8
        if self.autopilot is Autopilot.PX4:
            return [
                ("GF_MAX_VER_DIST", ceiling_m, real32),
                ("GF_ACTION", 2, mavlink.MAV_PARAM_TYPE_INT32),
            ]
        return [
            ("FENCE_TYPE", 5, int8),
            ("FENCE_ALT_MAX", ceiling_m, real32),
            ("FENCE_ACTION", 4, int8),
            ("FENCE_ENABLE", 1, int8),
        ]

    def separation_failsafes(
        self, role: str, return_alt_m: float, after_s: float
    ) -> list[tuple[str, float, int]]:
        """(name, value, MAV_PARAM_TYPE) that make the autopilot's own link-loss failsafes
        keep two stacked vehicles apart. The low vehicle lands where it is (PX4
        NAV_DLL_ACT 3 and COM_OBL_RC_ACT 4, ArduPilot FS_GCS_ENABLE 5): it is over a known
        free cell, and coming down only widens the gap to the vehicle above. The high one
        returns home (NAV_DLL_ACT 2, COM_OBL_RC_ACT 3; FS_GCS_ENABLE 1) at no less than
        its flight altitude, ``return_alt_m`` above its home, with no cone that would lower
        it (PX4 RTL_RETURN_ALT, RTL_DESCEND_ALT, RTL_CONE_ANG 0; ArduPilot RTL_ALT in cm,
        RTL_CLIMB_MIN 0, RTL_CONE_SLOPE 0): both autopilots climb to the return altitude
        unless higher already, and never descend before the return. They act only once the
        ground station has given up (``after_s`` of vehicle time without it: its link-loss
        timeout plus grace period), within each timeout's range and never sooner than the
        autopilot's default (PX4 COM_OF_LOSS_T 1-60 s, COM_DL_LOSS_T 10-300 s; ArduPilot
        FS_GCS_TIMEOUT 5-120 s)."""
        int32, real32 = mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_REAL32
        low = role == "low"

        def wait(default: float, longest: float) -> float:
            return float(round(min(max(after_s, default), longest)))

        if self.autopilot is Autopilot.PX4:
            timeouts = [
                ("COM_OF_LOSS_T", wait(1.0, 60.0), real32),
                ("COM_DL_LOSS_T", wait(10.0, 300.0), int32),
            ]
            if low:
                return [*timeouts, ("NAV_DLL_ACT", 3, int32), ("COM_OBL_RC_ACT", 4, int32)]
            return [
                *timeouts,
                ("NAV_DLL_ACT", 2, int32),
                ("COM_OBL_RC_ACT", 3, int32),
                ("RTL_RETURN_ALT", return_alt_m, real32),
                ("RTL_DESCEND_ALT", return_alt_m, real32),
                ("RTL_CONE_ANG", 0, int32),
            ]
        int8, int16 = mavlink.MAV_PARAM_TYPE_INT8, mavlink.MAV_PARAM_TYPE_INT16
        timeout = ("FS_GCS_TIMEOUT", wait(5.0, 120.0), real32)
        if low:
            return [timeout, ("FS_GCS_ENABLE", 5, int8)]
        return [
            timeout,
            ("FS_GCS_ENABLE", 1, int8),
            ("RTL_ALT", round(return_alt_m * 100), int32),
            ("RTL_CLIMB_MIN", 0, int16),
            ("RTL_CONE_SLOPE", 0.0, real32),
        ]

    def failsafe_params(self, link_loss_s: float, ground_disarm_s: float) -> dict[str, float]:
        """Parameters for how long the vehicle goes on without the ground station's
        setpoints (PX4 COM_OF_LOSS_T) or heartbeat (ArduPilot FS_GCS_TIMEOUT) before its
        failsafe acts, and how long it waits armed on the ground for a take-off (PX4
        COM_DISARM_PRFLT, ArduPilot DISARM_DELAY): never shorter than the autopilot's
        defaults (1 s / 5 s; 10 s), DISARM_DELAY whole seconds up to its INT8's 127."""
        ground = max(10.0, ground_disarm_s)
        if self.autopilot is Autopilot.PX4:
            return {"COM_OF_LOSS_T": max(1.0, link_loss_s), "COM_DISARM_PRFLT": ground}
        return {
            "FS_GCS_TIMEOUT": max(5.0, link_loss_s),
            "DISARM_DELAY": float(min(127, round(ground))),
        }


PX4 = Flavour(
    autopilot=Autopilot.PX4,
    modes=PX4_MODES,
    setpoint_mode="OFFBOARD",
    position_type_mask=_IGNORE_VELOCITY | _IGNORE_ACCEL_AND_YAW_RATE,
    position_velocity_type_mask=_IGNORE_ACCEL_AND_YAW_RATE,
    hold_tolerance_m=1.0,
    offboard_takeoff=True,
    setpoint_lead_in_s=0.5,
    arming_mode="LOITER",
    bytewise_params=True,
)

ARDUPILOT = Flavour(
    autopilot=Autopilot.ARDUPILOT,
    modes=ARDUCOPTER_MODES,
    setpoint_mode="GUIDED",
    position_type_mask=_IGNORE_VELOCITY | _IGNORE_ACCEL_AND_YAW_RATE | _IGNORE_YAW,
    position_velocity_type_mask=_IGNORE_ACCEL_AND_YAW_RATE | _IGNORE_YAW,
    hold_tolerance_m=0.5,
    offboard_takeoff=False,
    setpoint_lead_in_s=0.0,
    arming_mode="GUIDED",
    landing_modes=("LAND", "RTL", "SMART_RTL"),
    extra_telemetry_hz={mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 2.0},
)


def flavour_of(autopilot: Autopilot) -> Flavour:
    """The flavour table of an autopilot family."""
    return PX4 if autopilot is Autopilot.PX4 else ARDUPILOT
