"""Integrator dynamics in local NED (first order, or with an acceleration limit), hover wander,
and the flat-earth map between NED and WGS84."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

Vec3 = tuple[float, float, float]

EARTH_RADIUS_M = 6378137.0


@dataclass(frozen=True)
class Home:
    """A vehicle's home: the WGS84 point (deg, deg, m AMSL) where its local NED origin sits."""

    lat: float
    lon: float
    alt: float

    def to_global(self, ned: Vec3) -> Vec3:
        """Latitude, longitude and AMSL altitude of a local NED point (equirectangular)."""
        n, e, d = ned
        lat = self.lat + math.degrees(n / EARTH_RADIUS_M)
        lon = self.lon + math.degrees(e / (EARTH_RADIUS_M * math.cos(math.radians(self.lat))))
        return lat, _wrap_lon(lon), self.alt - d

    def to_local(self, lat: float, lon: float, alt: float) -> Vec3:
        """Local NED point of a global position; the inverse of `to_global`."""
        n = math.radians(lat - self.lat) * EARTH_RADIUS_M
        e = (
            math.radians(_wrap_lon(lon - self.lon))
            * EARTH_RADIUS_M
            * math.cos(math.radians(self.lat))
        )
        return n, e, self.alt - alt

    def offset(self, north_m: float, east_m: float) -> Home:
        """The home `north_m`, `east_m` metres away, at the same altitude (for a second vehicle)."""
        lat, lon, _ = self.to_global((north_m, east_m, 0.0))
        return Home(lat, lon, self.alt)


def _wrap_lon(lon: float) -> float:
    """A longitude (or a difference of two) in [-180, 180): east of 180 is -180 onwards, as
    an autopilot reports it across the antimeridian."""
    return (lon + 180.0) % 360.0 - 180.0


@dataclass(frozen=True)
class SpeedLimits:
    """Saturation of the commanded velocity, m/s: horizontal, climb and descent; and the
    acceleration limit, m/s^2 (None: the velocity follows the command at once)."""

    horizontal: float
    up: float
    down: float
    accel: float | None = None

    def saturate(self, vel: Vec3) -> Vec3:
        """Velocity scaled into the horizontal disc and clipped vertically."""
        vn, ve, vd = vel
        speed = math.hypot(vn, ve)
        scale = self.horizontal / speed if speed > self.horizontal else 1.0
        return vn * scale, ve * scale, min(max(vd, -self.up), self.down)

    def toward(self, pos: Vec3, target: Vec3, dt: float) -> Vec3:
        """Saturated velocity that brings `pos` to `target`, landing on it without overshoot;
        with an acceleration limit, no faster than it can still brake to stop there."""
        error = sub(target, pos)
        if self.accel is not None:
            distance = math.sqrt(sum(c * c for c in error))
            if distance > 0:
                # The speed from which braking at `accel` in steps of dt stops at the target.
                a = self.accel
                brake = math.sqrt((a * dt / 2) ** 2 + 2 * a * distance) - a * dt / 2
                return self.saturate(scale(error, min(brake, distance / dt) / distance))
        return self.saturate(scale(error, 1 / dt))

    def accelerate(self, current: Vec3, wanted: Vec3, dt: float) -> Vec3:
        """The velocity after one step from `current` toward `wanted` under the acceleration
        limit (a change of at most accel * dt); `wanted` itself without a limit."""
        if self.accel is None:
            return wanted
        change = sub(wanted, current)
        size = math.sqrt(sum(c * c for c in change))
        most = self.accel * dt
        if size <= most:
            return wanted
        return add(current, scale(change, most / size))


class Wander:
    """Hover wander: a smooth horizontal offset of at most `amplitude` metres, each axis a sine
    of period 8-12 s (simulated) and random phase drawn from `rng` (deterministic per seed)."""

    def __init__(self, amplitude: float, rng: random.Random) -> None:
        """Draw the periods and phases now; amplitude 0 is no wander."""
        self.amplitude = amplitude
        self._axes = [(rng.uniform(8.0, 12.0), rng.uniform(0.0, 2 * math.pi)) for _ in range(2)]

    def offset(self, t: float) -> Vec3:
        """The offset (north, east, 0) at simulated time `t`."""
        if self.amplitude == 0:
            return (0.0, 0.0, 0.0)
        each = self.amplitude / math.sqrt(2)
        n, e = (each * math.sin(2 * math.pi * t / period + phase) for period, phase in self._axes)
        return n, e, 0.0


def add(a: Vec3, b: Vec3) -> Vec3:
    """The sum of two vectors."""
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


def sub(a: Vec3, b: Vec3) -> Vec3:
    """The difference a - b."""
    return a[0] - b[0], a[1] - b[1], a[2] - b[2]


def scale(a: Vec3, k: float) -> Vec3:
    """The vector times k."""
    return a[0] * k, a[1] * k, a[2] * k


def integrate(pos: Vec3, vel: Vec3, dt: float) -> Vec3:
    """One Euler step of x' = u, with the ground (down = 0) as a floor."""
    n, e, d = (p + v * dt for p, v in zip(pos, vel, strict=True))
    return n, e, min(d, 0.0)


def rotate_by_yaw(north_fwd: float, east_right: float, yaw: float) -> tuple[float, float]:
    """Body forward/right components turned into north/east by heading `yaw` (rad)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return north_fwd * c - east_right * s, north_fwd * s + east_right * c


def wrap_pi(angle: float) -> float:
    """The angle (rad) in [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi
