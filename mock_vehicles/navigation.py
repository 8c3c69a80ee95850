"""Goto, speed changes and stick input: DO_REPOSITION, DO_CHANGE_SPEED and MANUAL_CONTROL
reduced to targets and velocities."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from mock_vehicles.dynamics import Home, Vec3, rotate_by_yaw
from mock_vehicles.setpoints import ABSURD_M, AMSL_FRAMES, RELATIVE_ALT_FRAMES

INT32_MAX = 2**31 - 1  # COMMAND_INT's "unset" x / y
MANUAL_TIMEOUT_S = 0.5  # stick input older than this (simulated s) no longer moves the vehicle
# DO_CHANGE_SPEED param1 (SPEED_TYPE): which limit param2 replaces.
SPEED_TYPES = {0: "speed_h", 1: "speed_h", 2: "speed_up", 3: "speed_down"}


def reposition_target(
    params: Sequence[float], frame: int | None, home: Home, pos: Vec3
) -> Vec3 | None:
    """Local NED target of a DO_REPOSITION from `pos`, or None if it is unusable.

    COMMAND_INT carries lat / lon in degE7 (INT32_MAX for "unset") and the altitude in its
    frame; COMMAND_LONG carries degrees in param5 / param6 and an AMSL altitude in param7 (as
    PX4 reads it). An unset or NaN latitude / longitude keeps the current horizontal position, a
    NaN altitude the current altitude.
    """
    lat_raw, lon_raw, alt = params[4], params[5], params[6]
    if frame is None:
        unset = not (math.isfinite(lat_raw) and math.isfinite(lon_raw))
        lat, lon, amsl = lat_raw, lon_raw, True
    else:
        if frame not in AMSL_FRAMES and frame not in RELATIVE_ALT_FRAMES:
            return None
        unset = INT32_MAX in (lat_raw, lon_raw)
        lat, lon, amsl = lat_raw / 1e7, lon_raw / 1e7, frame in AMSL_FRAMES
    if not unset and not (abs(lat) <= 90 and abs(lon) <= 180):
        return None
    current = home.to_global(pos)
    alt_amsl = (alt if amsl else home.alt + alt) if math.isfinite(alt) else current[2]
    target = home.to_local(*((current[0], current[1]) if unset else (lat, lon)), alt_amsl)
    if not all(abs(c) < ABSURD_M for c in target):
        return None
    return target[0], target[1], min(target[2], 0.0)


def requested_speed(value: float) -> float | None:
    """A DO_CHANGE_SPEED speed in m/s, or None for "back to the default" (-1, 0 or NaN)."""
    return value if math.isfinite(value) and value > 0 else None


def manual_velocity(msg: Any, yaw: float, horizontal: float, up: float, down: float) -> Vec3:
    """NED velocity a MANUAL_CONTROL asks for in a position-holding stick mode: x forward and y
    right (-1000..1000) scale `horizontal` in the body frame, z 0..1000 (500 = hold altitude)
    scales the climb or descent speed."""
    forward, right = (max(-1.0, min(1.0, c / 1000)) for c in (msg.x, msg.y))
    vn, ve = rotate_by_yaw(forward * horizontal, right * horizontal, yaw)
    throttle = max(-1.0, min(1.0, (msg.z - 500) / 500))
    return vn, ve, -throttle * (up if throttle > 0 else down)
