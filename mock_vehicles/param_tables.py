"""Each personality's parameter table: real names, MAVLink types and defaults.

Rows with a role feed the mock's behaviour (read in SI units via the role); the others are
stored, listed and settable but do not change what the mock does. PX4 declares every parameter
INT32 or FLOAT; ArduPilot Copter declares INT8, INT16, INT32 or FLOAT per parameter. Defaults
are the firmware's (PX4 main and ArduCopter 4.x parameter references, multicopter values;
the measured SITL values of mavlink-facts.md where they exist).
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

INT8 = mavlink.MAV_PARAM_TYPE_INT8
INT16 = mavlink.MAV_PARAM_TYPE_INT16
INT32 = mavlink.MAV_PARAM_TYPE_INT32
REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
_INT_RANGE = {INT8: 2**7 - 1, INT16: 2**15 - 1, INT32: 2**31 - 1}
_FLOAT_RANGE = 1e9


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: native name, default, the SI role it feeds, unit scale, accepted range,
    and its MAV_PARAM_TYPE (None: INT32 if `is_int`, else REAL32)."""

    name: str
    default: float
    role: str | None = None
    scale: float = 1.0
    is_int: bool = False
    low: float = 0.0
    high: float = 1e6
    ptype: int | None = None

    @property
    def param_type(self) -> int:
        """The MAV_PARAM_TYPE the firmware declares for it."""
        if self.ptype is not None:
            return self.ptype
        return INT32 if self.is_int else REAL32


def _f(name: str, default: float) -> ParamSpec:
    """A float parameter the mock stores but does not act on: any finite value in range."""
    return ParamSpec(name, default, low=-_FLOAT_RANGE, high=_FLOAT_RANGE)


def _i(name: str, default: int, ptype: int = INT32) -> ParamSpec:
    """An integer parameter the mock stores but does not act on: any value of its type."""
    most = _INT_RANGE[ptype]
    return ParamSpec(name, default, is_int=True, low=-most - 1, high=most, ptype=ptype)


PX4_PARAMS = (
    # modelled
    ParamSpec("MIS_TAKEOFF_ALT", 2.5, "takeoff_alt"),
    ParamSpec("MPC_XY_VEL_MAX", 12.0, "speed_h", low=0.01),
    ParamSpec("MPC_XY_CRUISE", 5.0, "cruise_speed", low=0.01),  # orbit approach
    ParamSpec("MPC_Z_VEL_MAX_UP", 3.0, "speed_up", low=0.01),
    ParamSpec("MPC_Z_VEL_MAX_DN", 1.5, "speed_down", low=0.01),
    ParamSpec("MPC_LAND_SPEED", 0.7, "land_speed", low=0.01),
    ParamSpec("MPC_XY_P", 0.95, "position_gain_h", low=0.01, high=2.0),
    ParamSpec("MPC_Z_P", 1.0, "position_gain_v", low=0.01, high=1.5),
    ParamSpec("RTL_RETURN_ALT", 60.0, "rtl_alt"),
    ParamSpec("COM_OF_LOSS_T", 1.0, "offboard_loss_timeout"),
    ParamSpec("COM_OBL_RC_ACT", 0, "offboard_loss_action", is_int=True, high=5),
    ParamSpec("COM_FAIL_ACT_T", 5.0, "failsafe_delay"),
    ParamSpec("NAV_DLL_ACT", 0, "gcs_action", is_int=True, high=6),  # data link loss
    ParamSpec("COM_DL_LOSS_T", 10, "gcs_timeout", is_int=True, low=1, high=300),
    ParamSpec("COM_DISARM_LAND", 2.0, "disarm_landed_s", low=-1.0, high=1e6),
    ParamSpec("COM_DISARM_PRFLT", 10.0, "disarm_preflight_s", low=-1.0, high=1e6),
    ParamSpec("MAV_SYS_ID", 1, "sysid", is_int=True, low=1, high=255),
    ParamSpec("SYS_FAILURE_EN", 0, "failure_injection", is_int=True, high=1),
    ParamSpec("MPC_VEL_MANUAL", 10.0, "manual_speed_h", low=0.01),
    ParamSpec("NAV_ACC_RAD", 10.0, "waypoint_radius", low=0.05, high=200.0),
    ParamSpec("GF_ACTION", 2, "fence_action", is_int=True, high=5),
    ParamSpec("GF_MAX_HOR_DIST", 0.0, "fence_radius", high=10000.0),
    ParamSpec("GF_MAX_VER_DIST", 0.0, "fence_alt_max", high=10000.0),
    ParamSpec("COM_LOW_BAT_ACT", 0, "battery_action", is_int=True, high=3),
    ParamSpec("BAT_LOW_THR", 0.15, "battery_low_fraction", low=0.12, high=0.5),
    # PX4 SITL's battery model, but lasting 20 min as a real pack (SITL: 60 s, then it holds
    # at SIM_BAT_MIN_PCT, a rate no pack has and the ground station's energy check refuses)
    ParamSpec("SIM_BAT_DRAIN", 1200.0, "battery_drain_s", low=1.0),
    ParamSpec("SIM_BAT_MIN_PCT", 50.0, "battery_floor_pct", high=100.0),
    # stored only
    _i("MAV_COMP_ID", 1),
    _i("MAV_TYPE", 2),
    _i("SYS_AUTOSTART", 10040),
    _f("MPC_ACC_HOR", 3.0),
    # follow-me (FlightTaskAutoFollowTarget): what MAVSDK's FollowMe.set_config writes
    ParamSpec("FLW_TGT_HT", 8.0, "follow_height", low=0.0, high=1000.0),
    ParamSpec("FLW_TGT_DST", 8.0, "follow_distance", low=1.0, high=1000.0),
    ParamSpec("FLW_TGT_FA", 180.0, "follow_angle_deg", low=-180.0, high=180.0),
    ParamSpec("FLW_TGT_MAX_VEL", 5.0, "follow_speed", low=0.01, high=20.0),
    _f("FLW_TGT_RS", 0.1),
    _i("FLW_TGT_ALT_M", 0),
    _f("MPC_ACC_HOR_MAX", 5.0),
    _f("MPC_ACC_UP_MAX", 4.0),
    _f("MPC_ACC_DOWN_MAX", 3.0),
    _f("MPC_JERK_AUTO", 4.0),
    _f("MPC_JERK_MAX", 8.0),
    _f("MPC_TKO_SPEED", 1.5),
    _f("MPC_TKO_RAMP_T", 3.0),
    _f("MPC_LAND_ALT1", 10.0),
    _f("MPC_LAND_ALT2", 5.0),
    _f("MPC_LAND_CRWL", 0.3),
    _f("MPC_XY_VEL_P_ACC", 1.8),
    _f("MPC_Z_VEL_P_ACC", 4.0),
    _f("MPC_XY_TRAJ_P", 0.5),
    _f("MPC_THR_HOVER", 0.5),
    _f("MPC_YAWRAUTO_MAX", 45.0),
    _f("MPC_MAN_Y_MAX", 150.0),
    _i("MPC_POS_MODE", 4),
    _i("NAV_RCL_ACT", 2),
    _f("MIS_YAW_TMT", -1.0),
    _f("MIS_YAW_ERR", 12.0),
    _f("RTL_DESCEND_ALT", 30.0),
    _f("RTL_LAND_DELAY", 0.0),
    _i("RTL_TYPE", 0),
    _i("RTL_CONE_ANG", 45),
    _i("COM_ARM_WO_GPS", 1),
    _f("COM_RC_LOSS_T", 0.5),
    _i("COM_RC_IN_MODE", 3),
    _i("COM_RCL_EXCEPT", 0),
    _i("COM_HLDL_LOSS_T", 120),
    _i("COM_TAKEOFF_ACT", 0),
    _i("COM_POSCTL_NAVL", 0),
    _f("BAT_CRIT_THR", 0.07),
    _f("BAT_EMERGEN_THR", 0.05),
    _f("LNDMC_ALT_MAX", -1.0),
    _f("LNDMC_Z_VEL_MAX", 0.25),
    _i("EKF2_HGT_REF", 1),
    _i("EKF2_GPS_CTRL", 7),
    _i("SDLOG_MODE", 0),
)

ARDUPILOT_PARAMS = (
    # modelled
    ParamSpec("PILOT_TKOFF_ALT", 250.0, "takeoff_alt", 0.01),
    ParamSpec("WPNAV_SPEED", 1000.0, "speed_h", 0.01, low=1),
    ParamSpec("WPNAV_SPEED_UP", 250.0, "speed_up", 0.01, low=1),
    ParamSpec("WPNAV_SPEED_DN", 150.0, "speed_down", 0.01, low=1),
    ParamSpec("LAND_SPEED", 50, "land_speed", 0.01, is_int=True, low=1, high=2000, ptype=INT16),
    ParamSpec("PSC_POSXY_P", 1.0, "position_gain_h", low=0.5, high=2.0),
    ParamSpec("PSC_POSZ_P", 1.0, "position_gain_v", low=1.0, high=3.0),
    ParamSpec("RTL_ALT", 1500, "rtl_alt", 0.01, is_int=True, high=300000),
    ParamSpec("FS_GCS_ENABLE", 1, "gcs_action", is_int=True, high=7, ptype=INT8),
    ParamSpec("FS_GCS_TIMEOUT", 5.0, "gcs_timeout"),
    ParamSpec("DISARM_DELAY", 10, "disarm_delay_s", is_int=True, high=127, ptype=INT8),
    ParamSpec("GUID_TIMEOUT", 3.0, "velocity_timeout_s", low=0.1, high=5.0),
    ParamSpec("SYSID_THISMAV", 1, "sysid", is_int=True, low=1, high=255, ptype=INT16),
    ParamSpec("SYSID_MYGCS", 255, "gcs_sysid", is_int=True, low=1, high=255, ptype=INT16),
    ParamSpec("LOIT_SPEED", 1250.0, "manual_speed_h", 0.01, low=20),
    ParamSpec("WPNAV_RADIUS", 200.0, "waypoint_radius", 0.01, low=5, high=1000),
    ParamSpec("FENCE_ENABLE", 0, "fence_enable", is_int=True, high=2, ptype=INT8),
    ParamSpec("FENCE_TYPE", 7, "fence_type", is_int=True, high=15, ptype=INT8),
    ParamSpec("FENCE_ACTION", 1, "fence_action", is_int=True, high=5, ptype=INT8),
    ParamSpec("FENCE_ALT_MAX", 100.0, "fence_alt_max", low=10.0, high=1000.0),
    ParamSpec("FENCE_RADIUS", 300.0, "fence_radius", low=30.0, high=10000.0),
    ParamSpec("BATT_CAPACITY", 3300, "battery_capacity_mah", is_int=True, low=1, high=1e6),
    ParamSpec("BATT_LOW_VOLT", 10.5, "battery_low_v", high=100.0),
    ParamSpec("BATT_FS_LOW_ACT", 0, "battery_action", is_int=True, high=5, ptype=INT8),
    # stored only
    _i("SYSID_ENFORCE", 0, INT8),
    _i("FRAME_CLASS", 1, INT8),
    _i("FRAME_TYPE", 1, INT8),
    _f("WPNAV_ACCEL", 250.0),
    _f("WPNAV_ACCEL_Z", 100.0),
    _f("WPNAV_JERK", 1.0),
    _i("WPNAV_RFND_USE", 1, INT8),
    _f("LOIT_ACC_MAX", 500.0),
    _f("LOIT_BRK_ACCEL", 250.0),
    _i("PILOT_SPEED_UP", 250, INT16),
    _i("PILOT_SPEED_DN", 0, INT16),
    _i("PILOT_ACCEL_Z", 250, INT16),
    _i("PILOT_THR_BHV", 0, INT16),
    _i("RTL_SPEED", 0, INT16),
    _f("RTL_CONE_SLOPE", 3.0),
    _i("RTL_LOIT_TIME", 5000),
    _i("RTL_ALT_FINAL", 0, INT16),
    _i("RTL_CLIMB_MIN", 0, INT16),
    _i("LAND_ALT_LOW", 1000, INT16),
    _i("LAND_REPOSITION", 1, INT8),
    _f("FENCE_MARGIN", 2.0),
    _i("ARMING_RUDDER", 2, INT8),
    _i("FS_THR_ENABLE", 1, INT8),
    _i("FS_THR_VALUE", 975, INT16),
    _i("FS_EKF_ACTION", 1, INT8),
    _f("FS_EKF_THRESH", 0.8),
    _i("FS_OPTIONS", 16),
    _i("FS_CRASH_CHECK", 1, INT8),
    _i("BATT_MONITOR", 4, INT8),
    _f("BATT_CRT_VOLT", 0.0),
    _i("BATT_FS_CRT_ACT", 0, INT8),
    _i("FLTMODE_CH", 5, INT8),
    _i("FLTMODE1", 0, INT8),
    _i("FLTMODE2", 0, INT8),
    _i("FLTMODE3", 0, INT8),
    _i("FLTMODE4", 0, INT8),
    _i("FLTMODE5", 0, INT8),
    _i("FLTMODE6", 0, INT8),
    _i("ANGLE_MAX", 3000, INT16),
    _i("WP_YAW_BEHAVIOR", 2, INT8),
    _i("GUID_OPTIONS", 0),
    _i("AUTO_OPTIONS", 0),
    _i("MIS_TOTAL", 0, INT16),
    _i("MIS_RESTART", 0, INT8),
    _i("MIS_OPTIONS", 0, INT16),
    _f("PSC_VELXY_P", 2.0),
    _f("PSC_VELZ_P", 5.0),
    _f("PSC_ACCZ_P", 0.5),
    _f("MOT_SPIN_ARM", 0.1),
    _f("MOT_SPIN_MIN", 0.15),
    _f("MOT_THST_HOVER", 0.35),
    _i("AHRS_EKF_TYPE", 3, INT8),
    _i("EK3_ENABLE", 1, INT8),
    _i("GPS_TYPE", 1, INT8),
    _i("LOG_BITMASK", 176126),
    _i("SERIAL0_PROTOCOL", 2, INT8),
    _i("SERIAL0_BAUD", 115),
    _i("SR0_POSITION", 0, INT16),
    _i("SR0_EXTRA1", 0, INT16),
    _i("SR0_EXT_STAT", 0, INT16),
)
