"""First-order integrator dynamics in local NED and the flat-earth map between NED and WGS84."""

from __future__ import annotations

import math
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
        return lat, lon, self.alt - d

    def to_local(self, lat: float, lon: float, alt: float) -> Vec3:
        """Local NED point of a global position; the inverse of `to_global`."""
        n = math.radians(lat - self.lat) * EARTH_RADIUS_M
        e = math.radians(lon - self.lon) * EARTH_RADIUS_M * math.cos(math.radians(self.lat))
        return n, e, self.alt - alt

    def offset(self, north_m: float, east_m: float) -> Home:
        """The home `north_m`, `east_m` metres away, at the same altitude (for a second vehicle)."""
        lat, lon, _ = self.to_global((north_m, east_m, 0.0))
        return Home(lat, lon, self.alt)


@dataclass(frozen=True)
class SpeedLimits:
    """Saturation of the commanded velocity, m/s: horizontal, climb and descent."""

    horizontal: float
    up: float
    down: float

    def saturate(self, vel: Vec3) -> Vec3:
        """Velocity scaled into the horizontal disc and clipped vertically."""
        vn, ve, vd = vel
        speed = math.hypot(vn, ve)
        scale = self.horizontal / speed if speed > self.horizontal else 1.0
        return vn * scale, ve * scale, min(max(vd, -self.up), self.down)

    def toward(self, pos: Vec3, target: Vec3, dt: float) -> Vec3:
        """Saturated velocity that brings `pos` to `target`, landing on it without overshoot."""
        return self.saturate(tuple((t - p) / dt for p, t in zip(pos, target, strict=True)))


def integrate(pos: Vec3, vel: Vec3, dt: float) -> Vec3:
    """One Euler step of x' = u, with the ground (down = 0) as a floor."""
    n, e, d = (p + v * dt for p, v in zip(pos, vel, strict=True))
    return n, e, min(d, 0.0)


def rotate_by_yaw(north_fwd: float, east_right: float, yaw: float) -> tuple[float, float]:
    """Body forward/right components turned into north/east by heading `yaw` (rad)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return north_fwd * c - east_right * s, north_fwd * s + east_right * c
