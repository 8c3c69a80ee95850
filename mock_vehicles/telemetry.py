"""Outgoing telemetry: one builder per message id and one scheduler of per-message intervals."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.dynamics import rotate_by_yaw, wrap_pi

if TYPE_CHECKING:
    from mock_vehicles.vehicle import MockVehicle

Builder = Callable[["MockVehicle"], mavlink.MAVLink_message]

# What a healthy multirotor reports present, enabled and healthy in SYS_STATUS.
HEALTHY_SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mavlink.MAV_SYS_STATUS_AHRS
    | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
    | mavlink.MAV_SYS_STATUS_PREARM_CHECK
)
# Present and enabled while a fence is in force; healthy unless breached (ArduPilot sets the
# health bit whenever its fence has not failed; MAVProxy reads a clear bit as "fence breach").
GEOFENCE = mavlink.MAV_SYS_STATUS_GEOFENCE
# Reported present and enabled but unhealthy while there is no position estimate: MAVSDK reads
# GPS as global and local position ok and PREARM_CHECK as armable; coopnav reads GPS.
NO_POSITION_UNHEALTHY = mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_PREARM_CHECK
EKF_HEALTHY = (
    mavlink.EKF_ATTITUDE
    | mavlink.EKF_VELOCITY_HORIZ
    | mavlink.EKF_VELOCITY_VERT
    | mavlink.EKF_POS_HORIZ_REL
    | mavlink.EKF_POS_HORIZ_ABS
    | mavlink.EKF_POS_VERT_ABS
    | mavlink.EKF_PRED_POS_HORIZ_REL
    | mavlink.EKF_PRED_POS_HORIZ_ABS
)
EKF_BOOTING = mavlink.EKF_ATTITUDE | mavlink.EKF_CONST_POS_MODE
# What an autopilot without a position estimate does not send.
STATUSTEXT_CHARS = 50
SCHEDULE_EPS_S = 1e-9
UINT16_MAX = 2**16 - 1  # BATTERY_STATUS: no such cell
INT16_MAX = 2**15 - 1  # BATTERY_STATUS: temperature unknown
# `Faults.garbage_global`: 150 deg latitude, 200 deg longitude, both out of range (degE7).
GARBAGE_LAT_LON_E7 = (1_500_000_000, 2_000_000_000)
POSITION_MESSAGES = frozenset(
    {
        mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
        mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
        mavlink.MAVLINK_MSG_ID_HOME_POSITION,
    }
)


# HIGHRES_IMU: gravity (PX4's CONSTANTS_ONE_G), a fixed Earth field in gauss (WMM at PX4
# SITL's home, NED) and the ISA barometer (sea-level pressure, lapse rate, exponent).
ONE_G = 9.80665
EARTH_FIELD_NED_GA = (0.216, 0.009, 0.424)
ISA_SEA_LEVEL_PA = 101325.0
ISA_LAPSE_K_M = 0.0065
ISA_SEA_LEVEL_C = 15.0
ISA_EXPONENT = 5.25588
ISA_T0_K = 288.15


@dataclass(frozen=True)
class ImuStyle:
    """How an autopilot fills HIGHRES_IMU: the pressure unit (Pa per unit sent), the
    fields_updated bits, and whether diff_pressure is the change since the ground."""

    pascal_per_unit: float
    fields_updated: int
    diff_from_ground: bool


def isa_pressure_pa(amsl_m: float) -> float:
    """Static pressure of the ISA standard atmosphere at an AMSL altitude (troposphere)."""
    return ISA_SEA_LEVEL_PA * (1 - ISA_LAPSE_K_M * amsl_m / ISA_T0_K) ** ISA_EXPONENT


def _ms(v: MockVehicle) -> int:
    return int(v.sim_time * 1000) & 0xFFFFFFFF


def _heartbeat(v: MockVehicle) -> mavlink.MAVLink_message:
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if v.armed:
        base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    status = mavlink.MAV_STATE_ACTIVE if v.armed else mavlink.MAV_STATE_STANDBY
    return v.mav.heartbeat_encode(
        mavlink.MAV_TYPE_QUADROTOR, v.personality.autopilot, base, v.mode.custom_mode, status
    )


def _sys_status(v: MockVehicle) -> mavlink.MAVLink_message:
    s = HEALTHY_SENSORS | (GEOFENCE if v.fence() is not None else 0)
    health = s if v.position_known else s & ~NO_POSITION_UNHEALTHY
    health = health & ~GEOFENCE if v.fence_breached else health | GEOFENCE
    b = v.battery
    return v.mav.sys_status_encode(
        s,
        s,
        health,
        200,
        int(b.voltage() * 1000),
        int(b.current_a(v.armed) * 100),
        _percent(b.remaining),
        0,
        0,
        0,
        0,
        0,
        0,
    )


def _battery_status(v: MockVehicle) -> mavlink.MAVLink_message:
    b = v.battery
    cell_mv = int(b.voltage() / b.cells * 1000)
    cells = [cell_mv] * b.cells + [UINT16_MAX] * (10 - b.cells)
    return v.mav.battery_status_encode(
        0,
        mavlink.MAV_BATTERY_FUNCTION_ALL,
        mavlink.MAV_BATTERY_TYPE_LIPO,
        INT16_MAX,  # temperature unknown
        cells,
        int(b.current_a(v.armed) * 100),
        int(b.consumed_mah),
        -1,  # energy consumed unknown
        _percent(b.remaining),
    )


def _vfr_hud(v: MockVehicle) -> mavlink.MAVLink_message:
    vn, ve, vd = v.velocity_ned
    speed = math.hypot(vn, ve)
    heading = round(math.degrees(v.yaw)) % 360
    throttle = 50 if v.armed and not v.landed else 0  # hover throttle, percent
    return v.mav.vfr_hud_encode(speed, speed, heading, throttle, v.global_position[2], -vd)


def _percent(fraction: float) -> int:
    return round(fraction * 100)


def _gps_raw_int(v: MockVehicle) -> mavlink.MAVLink_message:
    lat, lon, alt = v.home.to_global(v.faults.reported(v.position_ned))
    vn, ve, _ = v.velocity_ned
    cog = int(math.degrees(math.atan2(ve, vn)) * 100) % 36000
    blocked = v.gps_blocked or v.faults.no_gps_fix  # no fix, no satellites (estimator flies on)
    return v.mav.gps_raw_int_encode(
        int(v.sim_time * 1e6),
        mavlink.GPS_FIX_TYPE_NO_FIX if blocked else mavlink.GPS_FIX_TYPE_3D_FIX,
        int(lat * 1e7),
        int(lon * 1e7),
        int(alt * 1000),
        70,
        100,
        int(math.hypot(vn, ve) * 100),
        cog,
        0 if blocked else 14,
    )


def _attitude(v: MockVehicle) -> mavlink.MAVLink_message:
    return v.mav.attitude_encode(_ms(v), 0.0, 0.0, wrap_pi(v.yaw), 0.0, 0.0, 0.0)


def _highres_imu(v: MockVehicle) -> mavlink.MAVLink_message:
    """Level attitude: the specific force (the step's acceleration minus gravity), the heading
    change as the z rate, the Earth field, all turned into the body frame (FRD) by the
    heading; the ISA barometer at the AMSL altitude."""
    an, ae, ad = v._accel_ned
    fwd, right = rotate_by_yaw(an, ae, -v.yaw)
    mag_fwd, mag_right = rotate_by_yaw(*EARTH_FIELD_NED_GA[:2], -v.yaw)
    amsl = v.global_position[2]
    style = v.personality.imu
    pressure = isa_pressure_pa(amsl)
    ground = isa_pressure_pa(v.home.alt)
    diff = (pressure - ground) / style.pascal_per_unit if style.diff_from_ground else 0.0
    return v.mav.highres_imu_encode(
        int(v.sim_time * 1e6),
        fwd,
        right,
        ad - ONE_G,
        0.0,
        0.0,
        v._yaw_rate,
        mag_fwd,
        mag_right,
        EARTH_FIELD_NED_GA[2],
        pressure / style.pascal_per_unit,
        diff,
        amsl,
        ISA_SEA_LEVEL_C - ISA_LAPSE_K_M * amsl,
        style.fields_updated,
    )


def _local_position_ned(v: MockVehicle) -> mavlink.MAVLink_message:
    if v.faults.nan_position:
        return v.mav.local_position_ned_encode(_ms(v), *[math.nan] * 6)
    return v.mav.local_position_ned_encode(
        _ms(v), *v.faults.reported(v.position_ned), *v.velocity_ned
    )


def _global_position_int(v: MockVehicle) -> mavlink.MAVLink_message:
    reported = v.faults.reported(v.position_ned)
    lat, lon, alt = v.home.to_global(reported)
    lat_e7, lon_e7 = (
        GARBAGE_LAT_LON_E7
        if v.faults.garbage_global
        else (0, 0)
        if not v.position_known  # before the fix (zero_global_before_fix)
        else (int(lat * 1e7), int(lon * 1e7))
    )
    vn, ve, vd = v.velocity_ned
    hdg = int(math.degrees(v.yaw) * 100) % 36000
    return v.mav.global_position_int_encode(
        _ms(v),
        lat_e7,
        lon_e7,
        int(alt * 1000),
        int(-reported[2] * 1000),
        int(vn * 100),
        int(ve * 100),
        int(vd * 100),
        hdg,
    )


def _home_position(v: MockVehicle) -> mavlink.MAVLink_message:
    h = v.home
    return v.mav.home_position_encode(
        int(h.lat * 1e7),
        int(h.lon * 1e7),
        int(h.alt * 1000),
        0.0,
        0.0,
        0.0,
        (1.0, 0.0, 0.0, 0.0),
        0.0,
        0.0,
        0.0,
        int(v.sim_time * 1e6),
    )


def _ekf_status_report(v: MockVehicle) -> mavlink.MAVLink_message:
    """ArduPilot's EKF: attitude only, in constant position mode, before the position fix;
    then attitude, velocities and positions (relative and absolute) all good."""
    flags = EKF_HEALTHY if v.position_known else EKF_BOOTING
    return v.mav.ekf_status_report_encode(flags, 0.1, 0.1, 0.1, 0.1, 0.0, 0.0)


def _extended_sys_state(v: MockVehicle) -> mavlink.MAVLink_message:
    return v.mav.extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED, v.landed_state)


def _autopilot_version(v: MockVehicle) -> mavlink.MAVLink_message:
    zeros = (0,) * 8
    p = v.personality
    return v.mav.autopilot_version_encode(
        p.capabilities, p.flight_sw_version, 0, 0, 0, zeros, zeros, zeros, 0, 0, v.sysid
    )


def statustexts(
    mav: mavlink.MAVLink, severity: int, text: str, chunk_id: int
) -> list[mavlink.MAVLink_message]:
    """STATUSTEXT for `text`; longer than one message's 50 characters, chunks sharing the
    non-zero `chunk_id`, the last one shorter than 50 (MAVLink 2, as PX4 sends them)."""
    raw = text.encode()
    if len(raw) <= STATUSTEXT_CHARS:
        return [mav.statustext_encode(severity, raw)]
    starts = range(0, len(raw) + 1, STATUSTEXT_CHARS)
    return [
        mav.statustext_encode(severity, raw[start : start + STATUSTEXT_CHARS], chunk_id, seq)
        for seq, start in enumerate(starts)
    ]


BUILDERS: dict[int, Builder] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: _heartbeat,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: _sys_status,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: _gps_raw_int,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: _attitude,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: _local_position_ned,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: _global_position_int,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: _home_position,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: _extended_sys_state,
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: _ekf_status_report,
    mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION: _autopilot_version,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: _vfr_hud,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: _battery_status,
    mavlink.MAVLINK_MSG_ID_HIGHRES_IMU: _highres_imu,
}

# Rates in Hz of simulated time; messages absent here are sent only on request (HIGHRES_IMU:
# neither ArduCopter, which has it since 4.6.0, nor PX4's normal-mode link streams it unasked).
DEFAULT_RATES: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 5.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 5.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 10.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 10.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 5.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
}

# REQUEST_DATA_STREAM groups, as ArduPilot files these messages.
DATA_STREAMS: dict[int, tuple[int, ...]] = {
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: (
        mavlink.MAVLINK_MSG_ID_SYS_STATUS,
        mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
        mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
        mavlink.MAVLINK_MSG_ID_BATTERY_STATUS,
    ),
    mavlink.MAV_DATA_STREAM_POSITION: (
        mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
        mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    ),
    mavlink.MAV_DATA_STREAM_EXTRA1: (mavlink.MAVLINK_MSG_ID_ATTITUDE,),
    mavlink.MAV_DATA_STREAM_EXTRA2: (mavlink.MAVLINK_MSG_ID_VFR_HUD,),
}
DATA_STREAMS[mavlink.MAV_DATA_STREAM_ALL] = tuple(m for ms in DATA_STREAMS.values() for m in ms)


class StreamSchedule:
    """Per-message send intervals in simulated seconds, and which messages are due now."""

    def __init__(self) -> None:
        """Start at the default rates."""
        self._interval: dict[int, float] = {}
        self._due: dict[int, float] = {}
        for msg_id, hz in DEFAULT_RATES.items():
            self.set_rate(msg_id, hz, 0.0)

    def set_rate(self, msg_id: int, hz: float, now: float) -> None:
        """Send `msg_id` at `hz` from now on (0 or less stops it)."""
        if hz > 0:
            self._interval[msg_id] = 1.0 / hz
            self._due[msg_id] = now
        else:
            self._interval.pop(msg_id, None)
            self._due.pop(msg_id, None)

    def set_interval_us(self, msg_id: int, interval_us: float, now: float) -> None:
        """Apply a SET_MESSAGE_INTERVAL: -1 stops, 0 restores the default, else microseconds."""
        if interval_us == 0:
            self.set_rate(msg_id, DEFAULT_RATES.get(msg_id, 0.0), now)
        else:
            self.set_rate(msg_id, 1e6 / interval_us if interval_us > 0 else 0.0, now)

    def interval_s(self, msg_id: int) -> float | None:
        """Seconds between two `msg_id` sent unasked, or None if it is not streamed."""
        return self._interval.get(msg_id)

    def due(self, now: float) -> Iterator[int]:
        """Message ids to send at `now`; each is rescheduled one interval on, without bursts."""
        for msg_id, when in self._due.items():
            if when <= now + SCHEDULE_EPS_S:  # float sums of intervals must not skip a step
                interval = self._interval[msg_id]
                nxt = when + interval
                self._due[msg_id] = nxt if nxt > now else now + interval
                yield msg_id
