"""Goto, speed changes, orbits and stick input: DO_REPOSITION, DO_CHANGE_SPEED, DO_ORBIT and
MANUAL_CONTROL reduced to targets and velocities."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from mock_vehicles.dynamics import Home, SpeedLimits, Vec3, rotate_by_yaw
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


def follow_point(target: Vec3, distance: float, angle_deg: float, height: float) -> Vec3:
    """Where PX4's follow-me holds the vehicle (FlightTaskAutoFollowTarget, FLW_TGT_ALT_M 0):
    `distance` m from the target's horizontal position at `angle_deg` (0 north, 180 south: the
    target's heading is not modelled), `height` m above home."""
    angle = math.radians(angle_deg)
    return (target[0] + distance * math.cos(angle), target[1] + distance * math.sin(angle), -height)


# PX4's FlightTaskOrbit: radius limits, the speed it starts with, and how close to the circle
# the straight approach ends.
ORBIT_RADIUS_M = (1.0, 1000.0)  # its radius_min and MC_ORBIT_RAD_MAX
ORBIT_START_SPEED = 1.0
ORBIT_ON_CIRCLE_M = 0.05
YAW_TO_CENTRE, YAW_INITIAL, YAW_UNCONTROLLED, YAW_TANGENT, YAW_RC = range(5)  # ORBIT_YAW_BEHAVIOUR


@dataclass(frozen=True)
class Orbit:
    """A circle to fly (PX4 Orbit): centre north / east (m, local), radius, tangential speed
    (m/s; > 0 clockwise seen from above), the altitude (down, m), the yaw behaviour and the
    heading when it was commanded; `approach` until the vehicle is on the circle."""

    centre: tuple[float, float]
    radius: float
    speed: float
    down: float
    yaw_behaviour: int = YAW_TO_CENTRE
    initial_yaw: float = 0.0
    approach: bool = True

    @classmethod
    def default(cls, pos: Vec3, yaw: float) -> Orbit:
        """The orbit PX4 starts when the mode is entered: 1 m radius, 1 m/s, its centre the
        radius south of the vehicle (so the vehicle is on it)."""
        radius = ORBIT_RADIUS_M[0]
        return cls((pos[0] - radius, pos[1]), radius, ORBIT_START_SPEED, pos[2], initial_yaw=yaw)

    def commanded(
        self, params: Sequence[float], centre: Vec3 | None, max_speed: float, yaw: float
    ) -> Orbit:
        """This orbit changed by a DO_ORBIT (param1 radius, its sign the direction; param2
        speed; param3 yaw behaviour; NaN keeps each) with `centre` (None: kept); a speed at or
        above `max_speed` is not taken, as PX4's setVelocity refuses it. The vehicle approaches
        the circle again."""
        radius, speed, behaviour = params[0], params[1], params[2]
        clockwise = self.speed > 0 if not math.isfinite(radius) else radius > 0
        if math.isfinite(radius):
            radius = min(max(abs(radius), ORBIT_RADIUS_M[0]), ORBIT_RADIUS_M[1])
        else:
            radius = self.radius
        size = abs(speed) if math.isfinite(speed) and abs(speed) < max_speed else abs(self.speed)
        return replace(
            self,
            centre=(centre[0], centre[1]) if centre is not None else self.centre,
            down=centre[2] if centre is not None else self.down,
            radius=radius,
            speed=size if clockwise else -size,
            yaw_behaviour=int(behaviour) if math.isfinite(behaviour) else self.yaw_behaviour,
            initial_yaw=yaw,
            approach=True,
        )

    def step(self, pos: Vec3, limits: SpeedLimits, cruise: float, dt: float) -> tuple[Orbit, Vec3]:
        """This orbit after one step from `pos` (the approach ends on the circle) and the
        velocity it asks for: straight to the nearest point of the circle at up to `cruise`,
        then along it at `speed` with a 1/s pull back onto the radius (FlightTaskOrbit's law)."""
        _, _, dist, un, ue = self._offset(pos)
        target = (self.centre[0] + un * self.radius, self.centre[1] + ue * self.radius, self.down)
        orbit = self
        if self.approach:
            if math.dist(pos, target) > ORBIT_ON_CIRCLE_M:
                approach = replace(limits, horizontal=min(cruise, limits.horizontal))
                return self, approach.toward(pos, target, dt)
            orbit = replace(self, approach=False)
        climb = limits.toward(pos, (pos[0], pos[1], self.down), dt)[2]
        pull = self.radius - dist
        vn = -ue * self.speed + un * pull
        ve = un * self.speed + ue * pull
        return orbit, limits.saturate((vn, ve, climb))

    def yaw(self, pos: Vec3, current: float) -> float:
        """The heading its yaw behaviour asks for at `pos` (the current one if uncontrolled)."""
        dn, de, _, un, ue = self._offset(pos)
        if self.approach or self.yaw_behaviour in (YAW_UNCONTROLLED, YAW_RC):
            return current
        if self.yaw_behaviour == YAW_INITIAL:
            return self.initial_yaw
        if self.yaw_behaviour == YAW_TANGENT:
            sign = 1.0 if self.speed > 0 else -1.0
            return math.atan2(sign * un, -sign * ue)
        return math.atan2(-de, -dn)  # front to the centre

    def _offset(self, pos: Vec3) -> tuple[float, float, float, float, float]:
        """North, east and distance from the centre, and the unit vector (north if on it)."""
        dn, de = pos[0] - self.centre[0], pos[1] - self.centre[1]
        dist = math.hypot(dn, de)
        un, ue = (dn / dist, de / dist) if dist > 1e-9 else (1.0, 0.0)
        return dn, de, dist, un, ue
