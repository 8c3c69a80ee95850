"""Grid cells <-> each vehicle's local NED frame, and the two vehicles' altitudes.

The mission frame is NED with its origin at the start cell's centre at ground level:
north = (y - y_start) * cell_size, east = (x - x_start) * cell_size. The low vehicle
stands on the start cell at take-off, so the mission origin is its take-off point. Each
vehicle's LOCAL_NED origin is its own home / EKF origin; the high vehicle's frame is
shifted onto the mission frame by the geodetic difference of the two origins.

On a geo-referenced map (``coopnav_mav.mission.geo``) the start cell's centre is a fixed
point on the earth instead, the grid's offsets from it are turned by the map's heading,
and each vehicle's origin is placed against it; ground level is where the low vehicle
stands, wherever that is.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from coopnav_mav.geometry import Fence, Geodetic, Ned, ned_offset
from coopnav_mav.grid import Coord
from coopnav_mav.mission.geo import GeoGrid, flat_earth_scale, rotate, unrotate

if TYPE_CHECKING:
    from coopnav_mav.config import MissionConfig

DEFAULT_LOW_ALTITUDE_M = 2.0
FENCE_FLOOR_M = 1.0
"""How far below the start cell's ground a setpoint may point (a hold on the ground of a
vehicle standing a little lower than the start cell)."""


def high_altitude(
    radius: int, cell_size_m: float, fov_deg: float, low_altitude_m: float, separation_m: float
) -> float:
    """``h = r * s / tan(fov / 2)``: the camera sees half-width r cells; never below the low
    vehicle's altitude plus the separation margin."""
    h = radius * cell_size_m / math.tan(math.radians(fov_deg) / 2)
    return max(h, low_altitude_m + separation_m)


@dataclass(frozen=True)
class Altitudes:
    """The two vehicles' flight altitudes, metres above the start cell's ground."""

    low: float
    high: float

    @classmethod
    def of(cls, config: MissionConfig) -> Altitudes:
        """Low: ``altitude_m`` or 2 m; high: ``altitude_m`` or r * s / tan(fov / 2), never
        below the low altitude plus ``separation_m``."""
        v, gs = config.vehicles, config.ground_station
        low = v.low.altitude_m or DEFAULT_LOW_ALTITUDE_M
        high = v.high.altitude_m or high_altitude(
            config.radius, config.world.cell_size_m, v.high.fov_deg, low, gs.separation_m
        )
        return cls(low, max(high, low + gs.separation_m))

    def by_role(self) -> dict[str, float]:
        """Each role's altitude (as the log writes them)."""
        return {"low": self.low, "high": self.high}

    def of_role(self, role: str) -> float:
        """The altitude the vehicle flying ``role`` holds."""
        return self.by_role()[role]


def convex_hull(points: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
    """The convex hull of (north, east) points, counter-clockwise seen from above (north
    up, east right), from the lowest-north point; collinear points dropped (monotone
    chain)."""
    pts = sorted(set(points))

    def turn(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    if len(pts) < 3:
        return pts
    hull: list[tuple[float, float]] = []
    for chain in (pts, pts[::-1]):
        start = len(hull)
        for p in chain:
            while len(hull) >= start + 2 and turn(hull[-2], hull[-1], p) >= 0:
                hull.pop()
            hull.append(p)
        hull.pop()
    return hull


@dataclass(frozen=True)
class VehicleFrame:
    """One vehicle's view of the mission: where its local origin lies in the mission frame
    and the altitude it flies at."""

    origin_in_mission: Ned
    """The vehicle's LOCAL_NED origin expressed in the mission frame."""
    altitude_m: float
    scale: tuple[float, float] = (1.0, 1.0)
    """Local metres per mission metre, north and east: a geo-referenced mission frame is
    true metres on the ellipsoid, a vehicle's local frame the flat-earth sphere of
    :func:`coopnav_mav.mission.geo.flat_earth_scale` (1 without a geo-reference)."""

    def to_local(self, mission: Ned) -> Ned:
        """A mission-frame point in this vehicle's local frame."""
        o, (kn, ke) = self.origin_in_mission, self.scale
        return Ned(
            (mission.north - o.north) * kn, (mission.east - o.east) * ke, mission.down - o.down
        )

    def to_mission(self, local: Ned) -> Ned:
        """A point of this vehicle's local frame in the mission frame."""
        o, (kn, ke) = self.origin_in_mission, self.scale
        return Ned(local.north / kn + o.north, local.east / ke + o.east, local.down + o.down)

    def local_fence(self, fence: Fence) -> Fence:
        """The mission-frame box ``fence`` in this vehicle's local frame."""
        o, (kn, ke) = self.origin_in_mission, self.scale
        return Fence(
            ((fence.north[0] - o.north) * kn, (fence.north[1] - o.north) * kn),
            ((fence.east[0] - o.east) * ke, (fence.east[1] - o.east) * ke),
            (fence.down[0] - o.down, fence.down[1] - o.down),
        )


@dataclass(frozen=True)
class MissionFrame:
    """Cells <-> mission NED for one grid: start cell, cell size and, for a geo-referenced
    map, where the grid lies on the earth (``geo``; its heading turns the grid's axes away
    from north / east). The mission frame's axes are true north and east either way."""

    start: Coord
    cell_size_m: float
    geo: GeoGrid | None = None

    @property
    def heading_deg(self) -> float:
        """The azimuth of the grid's +y axis (0 without a geo-reference)."""
        return self.geo.heading_deg if self.geo is not None else 0.0

    def offset(self, cell: Coord) -> tuple[float, float]:
        """North / east of ``cell``'s centre from the start cell's."""
        s, (x0, y0) = self.cell_size_m, self.start
        return rotate((cell[0] - x0) * s, (cell[1] - y0) * s, self.heading_deg)

    def cell_center(self, cell: Coord, altitude_m: float) -> Ned:
        """The mission-frame point above the centre of ``cell`` at ``altitude_m``."""
        north, east = self.offset(cell)
        return Ned(north, east, -altitude_m)

    def velocity(self, a: Coord, b: Coord, speed_m_s: float) -> Ned:
        """``speed_m_s`` horizontally from ``a``'s centre toward ``b``'s."""
        (na, ea), (nb, eb) = self.offset(a), self.offset(b)
        scale = speed_m_s / math.hypot(nb - na, eb - ea)
        return Ned((nb - na) * scale, (eb - ea) * scale, 0.0)

    def fence(
        self,
        width: int,
        height: int,
        margin_m: float,
        ceiling_m: float,
        include: Iterable[Ned] = (),
    ) -> Fence:
        """The mission volume in the mission frame: the box around the map's cells
        (1..width, 1..height) plus ``margin_m`` (and the points ``include``, each with the
        margin around: the launch points of a geo-referenced map), from
        :data:`FENCE_FLOOR_M` below ground up to ``ceiling_m``."""
        points = self.fence_ring(width, height, margin_m, include)
        norths, easts = [n for n, _ in points], [e for _, e in points]
        return Fence(
            (min(norths), max(norths)), (min(easts), max(easts)), (-ceiling_m, FENCE_FLOOR_M)
        )

    def fence_ring(
        self, width: int, height: int, margin_m: float, include: Iterable[Ned] = ()
    ) -> list[tuple[float, float]]:
        """The mission area as a polygon of mission-frame (north, east) points, counter-
        clockwise: the convex hull of the map's cells plus ``margin_m`` (turned with the
        grid) and of the points ``include`` with the margin around (the transit)."""
        s, (x0, y0) = self.cell_size_m, self.start
        pad = s / 2 + margin_m
        us, vs = (
            ((1 - x0) * s - pad, (width - x0) * s + pad),
            ((1 - y0) * s - pad, (height - y0) * s + pad),
        )
        points = [
            rotate(u, v, self.heading_deg)
            for u, v in ((us[0], vs[0]), (us[1], vs[0]), (us[1], vs[1]), (us[0], vs[1]))
        ]
        points += [
            (p.north + dn, p.east + de)
            for p in include
            for dn in (-margin_m, margin_m)
            for de in (-margin_m, margin_m)
        ]
        return convex_hull(points)

    def nearest_cell(self, point: Ned) -> Coord:
        """The cell whose centre is nearest to ``point`` (horizontally)."""
        u, v = unrotate(point.north, point.east, self.heading_deg)
        return (
            self.start[0] + round(u / self.cell_size_m),
            self.start[1] + round(v / self.cell_size_m),
        )

    def to_wgs84(self, point: Ned) -> tuple[float, float]:
        """Latitude / longitude of a mission-frame point (a geo-referenced map only)."""
        assert self.geo is not None, "a mission frame without a geo-reference"
        n0, e0 = self.geo.cell_plane(self.start)
        return self.geo.to_wgs84(n0 + point.north, e0 + point.east)

    def align(
        self,
        reference_takeoff: Ned,
        reference_origin: Geodetic | None,
        vehicle_origin: Geodetic | None,
        altitude_m: float,
    ) -> VehicleFrame:
        """The frame of a vehicle whose local origin is ``vehicle_origin``.

        The reference (low) vehicle stood at ``reference_takeoff`` of its own frame, whose
        origin is ``reference_origin``: its ground is the mission's ground level. Without a
        geo-reference it stood on the start cell, so that is the mission origin, and with
        either geodetic origin unknown the two local frames are taken as equal. With one,
        the start cell's centre is a fixed point on the earth and each vehicle's origin is
        placed against it (both origins must be known), its frame scaled as the link's
        flat-earth frames are against the ellipsoid.
        """
        if self.geo is not None:
            assert reference_origin is not None and vehicle_origin is not None
            n0, e0 = self.geo.cell_plane(self.start)
            north, east = self.geo.from_wgs84(vehicle_origin.lat, vehicle_origin.lon)
            ground = reference_origin.alt - reference_takeoff.down
            return VehicleFrame(
                Ned(north - n0, east - e0, ground - vehicle_origin.alt),
                altitude_m,
                flat_earth_scale(vehicle_origin.lat),
            )
        shift = (
            ned_offset(reference_origin, vehicle_origin)
            if vehicle_origin is not None and reference_origin is not None
            else Ned(0.0, 0.0, 0.0)
        )
        return VehicleFrame(
            Ned(
                shift.north - reference_takeoff.north,
                shift.east - reference_takeoff.east,
                shift.down - reference_takeoff.down,
            ),
            altitude_m,
        )
