"""Serial links' setpoint and telemetry rates: two vehicles share one 57600-baud radio.

See docs/ground_station.md, serial links.
"""

from __future__ import annotations

from collections.abc import Mapping

from pymavlink import mavutil

mavlink = mavutil.mavlink

SERIAL_SETPOINT_HZ = 5.0
"""Setpoint stream rate on a serial link, Hz of vehicle time: above the 2 Hz PX4's OFFBOARD
needs, a quarter of the 20 Hz a network link streams (docs/ground_station.md, serial links)."""
SERIAL_TELEMETRY_HZ: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 10.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 2.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 2.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 0.0,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 0.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 0.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.0,
}
"""The most of each message a serial link asks for, Hz of vehicle time (0: stopped, as
nothing of ours reads it), so that two vehicles fit a 57600-baud telemetry radio; a
message not listed is asked for at most 1 Hz."""
SERIAL_OTHER_HZ = 1.0


def serial_telemetry_rates(wanted: Mapping[int, float]) -> dict[int, float]:
    """The rates (message id -> Hz of vehicle time; 0 stops it) to ask a vehicle on a
    serial link for, given the ones ``wanted``: each capped at its ``SERIAL_TELEMETRY_HZ``
    entry (``SERIAL_OTHER_HZ`` if it has none), and every other stream of that table too
    (an autopilot sends them unasked, at its own rates, or a backend reads them without
    asking), the ones nothing reads stopped."""
    return {
        **SERIAL_TELEMETRY_HZ,
        **{m: min(hz, SERIAL_TELEMETRY_HZ.get(m, SERIAL_OTHER_HZ)) for m, hz in wanted.items()},
    }
