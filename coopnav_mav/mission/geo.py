"""Geo-referenced maps: grid <-> mission plane <-> WGS-84.

A map with ``[map] origin = [lat, lon]`` (the south-west corner of cell (1, 1)) and
``heading_deg`` (the azimuth of the grid's +y axis, clockwise from true north) is a fixed
place on the earth. Grid points are first put on a plane of metres north / east of the
origin (the grid rotated by the heading), then onto the WGS-84 ellipsoid by the
azimuthal-equidistant projection about the origin: a point ``d`` metres from the origin
at azimuth ``a`` on the plane is the point at geodesic distance ``d`` and azimuth ``a``
on the ellipsoid (geographiclib's ``Direct`` / ``Inverse``, exact to nanometres). Over a
mission area of a few kilometres that plane is the local tangent plane to within
centimetres, so its north / east are the mission frame's.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from geographiclib.geodesic import Geodesic

from coopnav_mav.geometry import EARTH_RADIUS_M
from coopnav_mav.grid import Coord

WGS84 = Geodesic.WGS84

LatLon = tuple[float, float]
"""Latitude and longitude in degrees (WGS-84)."""
NorthEast = tuple[float, float]
"""Metres north and east of the map's origin on the mission plane."""


def rotate(u: float, v: float, heading_deg: float) -> NorthEast:
    """North / east of ``u`` metres along the grid's x axis and ``v`` along its y axis, the
    y axis at azimuth ``heading_deg`` (heading 0 returns ``(v, u)`` exactly)."""
    h = math.radians(heading_deg)
    c, s = math.cos(h), math.sin(h)
    return (v * c - u * s, v * s + u * c)


def unrotate(north: float, east: float, heading_deg: float) -> tuple[float, float]:
    """The inverse of :func:`rotate`: metres ``(u, v)`` along the grid's x and y axes."""
    h = math.radians(heading_deg)
    c, s = math.cos(h), math.sin(h)
    return (east * c - north * s, north * c + east * s)


def flat_earth_scale(lat: float) -> tuple[float, float]:
    """Flat-earth metres per true metre, north and east, at ``lat``: the vehicles' local
    frames are read with a sphere of ``EARTH_RADIUS_M`` (``mavlink.types.origin_from``, as
    the mocks and ArduPilot's location scaling do), the ellipsoid's meridional radius M
    and prime-vertical radius N differ from it by up to 0.7 %."""
    e2 = WGS84.f * (2 - WGS84.f)
    w = 1 - e2 * math.sin(math.radians(lat)) ** 2
    meridional, prime_vertical = WGS84.a * (1 - e2) / w**1.5, WGS84.a / math.sqrt(w)
    return EARTH_RADIUS_M / meridional, EARTH_RADIUS_M / prime_vertical


@dataclass(frozen=True)
class GeoGrid:
    """Where a grid of ``cell_size_m`` cells lies on the earth: the south-west corner of
    cell (1, 1) at ``origin``, its +y axis (rows upward) at azimuth ``heading_deg``."""

    origin: LatLon
    heading_deg: float
    cell_size_m: float

    @classmethod
    def through(
        cls, cell: Coord, centre: LatLon, heading_deg: float, cell_size_m: float
    ) -> GeoGrid:
        """The grid whose ``cell`` has its centre at ``centre``."""
        north, east = rotate(
            (cell[0] - 0.5) * cell_size_m, (cell[1] - 0.5) * cell_size_m, heading_deg
        )
        g = WGS84.Direct(
            centre[0], centre[1], math.degrees(math.atan2(-east, -north)), math.hypot(north, east)
        )
        return cls((g["lat2"], g["lon2"]), heading_deg, cell_size_m)

    def plane(self, x: float, y: float) -> NorthEast:
        """North / east of the point ``(x, y)`` in cell units from the origin corner (cell
        (1, 1) spans ``0..1`` on both axes, so its centre is ``(0.5, 0.5)``)."""
        return rotate(x * self.cell_size_m, y * self.cell_size_m, self.heading_deg)

    def grid_point(self, north: float, east: float) -> tuple[float, float]:
        """The inverse of :meth:`plane`: cell units ``(x, y)`` from the origin corner."""
        u, v = unrotate(north, east, self.heading_deg)
        return (u / self.cell_size_m, v / self.cell_size_m)

    def cell_plane(self, cell: Coord) -> NorthEast:
        """North / east of ``cell``'s centre from the origin."""
        return self.plane(cell[0] - 0.5, cell[1] - 0.5)

    def to_wgs84(self, north: float, east: float) -> LatLon:
        """The WGS-84 point of a mission-plane point (azimuthal equidistant about the
        origin)."""
        lat0, lon0 = self.origin
        g = WGS84.Direct(lat0, lon0, math.degrees(math.atan2(east, north)), math.hypot(north, east))
        return (g["lat2"], g["lon2"])

    def from_wgs84(self, lat: float, lon: float) -> NorthEast:
        """The mission-plane point of a WGS-84 point: the inverse of :meth:`to_wgs84`."""
        lat0, lon0 = self.origin
        g = WGS84.Inverse(lat0, lon0, lat, lon)
        a = math.radians(g["azi1"])
        return (g["s12"] * math.cos(a), g["s12"] * math.sin(a))

    def cell_wgs84(self, cell: Coord) -> LatLon:
        """Latitude / longitude of ``cell``'s centre."""
        return self.to_wgs84(*self.cell_plane(cell))

    def corners(self, x0: float, y0: float, x1: float, y1: float) -> list[NorthEast]:
        """The rectangle ``x0..x1`` by ``y0..y1`` (cell units from the origin corner) as
        four plane points, counter-clockwise from the south-west one."""
        return [self.plane(x, y) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]

    def ring_wgs84(self, points: Iterable[NorthEast]) -> list[LatLon]:
        """Plane points as WGS-84 points (a polygon's ring, say)."""
        return [self.to_wgs84(n, e) for n, e in points]
