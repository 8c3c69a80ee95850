"""Offboard / GUIDED targets: decoding SET_POSITION_TARGET_* and the velocity a target asks for."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.dynamics import Home, SpeedLimits, Vec3, add, rotate_by_yaw, sub

ABSURD_M = 1.0e5  # setpoints further than this from home are rejected
ABSURD_M_S = 1.0e3


def _ignore_bits(*fields: str) -> int:
    """type_mask bits (POSITION_TARGET_TYPEMASK) that mark `fields` ignored."""
    return sum(getattr(mavlink, f"POSITION_TARGET_TYPEMASK_{name}_IGNORE") for name in fields)


POS_IGNORE = _ignore_bits("X", "Y", "Z")
VEL_IGNORE = _ignore_bits("VX", "VY", "VZ")
YAW_IGNORE = _ignore_bits("YAW")
YAW_RATE_IGNORE = _ignore_bits("YAW_RATE")
BODY_FRAMES = {mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED}
OFFSET_FRAMES = {mavlink.MAV_FRAME_LOCAL_OFFSET_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED}
LOCAL_FRAMES = {mavlink.MAV_FRAME_LOCAL_NED} | BODY_FRAMES | OFFSET_FRAMES
RELATIVE_ALT_FRAMES = {
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}
AMSL_FRAMES = {mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT}


@dataclass(frozen=True)
class Setpoint:
    """A target held by OFFBOARD/GUIDED: a local NED position, a NED velocity, or both (the
    velocity then is feed-forward), a yaw, its arrival time (simulated s), and a yaw rate
    (rad/s) used when there is no yaw."""

    position: Vec3 | None
    velocity: Vec3 | None
    yaw: float | None
    time: float
    yaw_rate: float | None = None

    def velocity_command(
        self, pos: Vec3, limits: SpeedLimits, dt: float, gains: tuple[float, float], wander: Vec3
    ) -> Vec3:
        """The velocity this target asks for at `pos`: to the position (moved by `wander`)
        without overshoot, the velocity, or the feed-forward plus a proportional pull
        (`gains` horizontal, vertical, 1/s) to the position; saturated by `limits`."""
        if self.position is None:
            assert self.velocity is not None
            return limits.saturate(self.velocity)
        target = add(self.position, wander)
        if self.velocity is None:
            return limits.toward(pos, target, dt)
        (kh, kv), (en, ee, ed) = gains, sub(target, pos)
        return limits.saturate(add(self.velocity, (kh * en, kh * ee, kv * ed)))


def from_local_ned(msg: Any, pos: Vec3, yaw: float, now: float) -> Setpoint | None:
    """The target a SET_POSITION_TARGET_LOCAL_NED sets for a vehicle at `pos` heading `yaw`,
    or None if the frame, the mask or a value is unusable."""
    mask, frame = msg.type_mask, msg.coordinate_frame
    if frame not in LOCAL_FRAMES:
        return None
    position = velocity = None
    if mask & POS_IGNORE == 0:
        x, y = msg.x, msg.y
        if frame == mavlink.MAV_FRAME_BODY_OFFSET_NED:
            x, y = rotate_by_yaw(x, y, yaw)
        base = pos if frame in OFFSET_FRAMES else (0.0, 0.0, 0.0)
        position = (base[0] + x, base[1] + y, base[2] + msg.z)
    if mask & VEL_IGNORE == 0:
        vn, ve = rotate_by_yaw(msg.vx, msg.vy, yaw) if frame in BODY_FRAMES else (msg.vx, msg.vy)
        velocity = (vn, ve, msg.vz)
    return _checked(position, velocity, mask, msg.yaw, now, msg.yaw_rate)


def from_global_int(msg: Any, home: Home, now: float) -> Setpoint | None:
    """The target a SET_POSITION_TARGET_GLOBAL_INT sets (position only), or None."""
    if msg.type_mask & POS_IGNORE:
        return None
    if msg.coordinate_frame in RELATIVE_ALT_FRAMES:
        alt = home.alt + msg.alt
    elif msg.coordinate_frame in AMSL_FRAMES:
        alt = msg.alt
    else:
        return None
    position = home.to_local(msg.lat_int / 1e7, msg.lon_int / 1e7, alt)
    return _checked(position, None, msg.type_mask, msg.yaw, now, msg.yaw_rate)


G = 9.81
TILT_RESPONSE_S = 1.0  # attitude targets: a tilt asks for the speed it gives in this long
HOVER_THRUST = 0.5
THRUST_CLIMB_M_S = 3.0  # attitude targets: full thrust asks for this climb (then saturated)
ATTITUDE_IGNORE = mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
THROTTLE_IGNORE = mavlink.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE


def from_attitude_target(msg: Any, now: float) -> Setpoint | None:
    """A SET_ATTITUDE_TARGET approximated as a velocity target (the mock has no attitude
    dynamics): roll / pitch ask for `g tan(tilt) * 1 s` to the side / forward, turned by the
    target's yaw; thrust above / below 0.5 (hover) a climb / descent of up to 3 m/s; body rates
    are ignored. None if the quaternion is not a rotation."""
    roll = pitch = 0.0
    yaw = None
    if not msg.type_mask & ATTITUDE_IGNORE:
        w, x, y, z = msg.q
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        if not (math.isfinite(norm) and 0.9 < norm < 1.1):
            return None
        w, x, y, z = (c / norm for c in (w, x, y, z))
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    thrust = HOVER_THRUST if msg.type_mask & THROTTLE_IGNORE else msg.thrust
    if not math.isfinite(thrust):
        return None
    forward = -math.tan(max(-1.4, min(1.4, pitch))) * G * TILT_RESPONSE_S
    right = math.tan(max(-1.4, min(1.4, roll))) * G * TILT_RESPONSE_S
    vn, ve = rotate_by_yaw(forward, right, yaw or 0.0)
    climb = (thrust - HOVER_THRUST) / HOVER_THRUST * THRUST_CLIMB_M_S
    return Setpoint(None, (vn, ve, -climb), yaw, now)


def _checked(
    position: Vec3 | None,
    velocity: Vec3 | None,
    mask: int,
    yaw: float,
    now: float,
    yaw_rate: float,
) -> Setpoint | None:
    """A Setpoint of finite, sane values (a position below ground is put on it), else None;
    the yaw rate counts only when the yaw is ignored (as PX4 reads the mask)."""
    use_yaw = not mask & YAW_IGNORE
    use_rate = not use_yaw and not mask & YAW_RATE_IGNORE
    if position is None and velocity is None:
        return None
    for vector, limit in ((position, ABSURD_M), (velocity, ABSURD_M_S)):
        if vector is not None and not all(math.isfinite(c) and abs(c) < limit for c in vector):
            return None
    if (use_yaw and not math.isfinite(yaw)) or (use_rate and not math.isfinite(yaw_rate)):
        return None
    if position is not None and position[2] > 0:
        position = (position[0], position[1], 0.0)
    return Setpoint(
        position, velocity, yaw if use_yaw else None, now, yaw_rate if use_rate else None
    )
