"""Pure geometry shared by every layer: points in a local NED frame and on the earth, the
flat-earth conversion between them, and the mission fence's box.

Nothing here knows MAVLink, the network, the clock or a file, so the records, the frames and
the config import it without loading a MAVLink stack (``tests/test_layers.py`` holds that).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Ned:
    """A point in a local North-East-Down frame, metres."""

    north: float
    east: float
    down: float

    def distance(self, other: Ned) -> float:
        """Euclidean distance in metres."""
        return (
            (self.north - other.north) ** 2
            + (self.east - other.east) ** 2
            + (self.down - other.down) ** 2
        ) ** 0.5

    def to_list(self) -> list[float]:
        """``[north, east, down]`` rounded to the millimetre, for logs."""
        return [round(self.north, 3), round(self.east, 3), round(self.down, 3)]


@dataclass(frozen=True)
class Geodetic:
    """Latitude and longitude in degrees, altitude AMSL in metres."""

    lat: float
    lon: float
    alt: float


EARTH_RADIUS_M = 6_378_137.0


def origin_from(position: Geodetic, local: Ned) -> Geodetic:
    """Geodetic point of a local NED frame's origin, given one point known in both
    (flat-earth, fine over a few kilometres)."""
    lat = position.lat - math.degrees(local.north / EARTH_RADIUS_M)
    lon = position.lon - math.degrees(
        local.east / (EARTH_RADIUS_M * math.cos(math.radians(position.lat)))
    )
    return Geodetic(lat, lon, position.alt + local.down)


def ned_offset(origin: Geodetic, point: Geodetic) -> Ned:
    """NED position of ``point`` relative to ``origin``; the inverse of ``origin_from``."""
    north = math.radians(point.lat - origin.lat) * EARTH_RADIUS_M
    east = (
        math.radians(point.lon - origin.lon) * EARTH_RADIUS_M * math.cos(math.radians(origin.lat))
    )
    return Ned(north, east, origin.alt - point.alt)


@dataclass(frozen=True)
class Fence:
    """An axis-aligned box in one vehicle's local NED frame, metres: where its setpoints may
    point. ``down`` runs from ``-ceiling`` (highest) to ``floor`` (lowest)."""

    north: tuple[float, float]
    east: tuple[float, float]
    down: tuple[float, float]

    def contains(self, p: Ned) -> bool:
        """Whether ``p`` is finite and inside the box."""
        return all(
            math.isfinite(v) and lo <= v <= hi
            for v, (lo, hi) in ((p.north, self.north), (p.east, self.east), (p.down, self.down))
        )

    def shifted(self, by: Ned) -> Fence:
        """The same box seen from a frame whose origin lies at ``-by`` (``p + by`` inside)."""
        return Fence(
            (self.north[0] + by.north, self.north[1] + by.north),
            (self.east[0] + by.east, self.east[1] + by.east),
            (self.down[0] + by.down, self.down[1] + by.down),
        )

    def to_json(self) -> dict[str, list[float]]:
        """The box for the mission log."""
        return {k: [round(v, 3) for v in getattr(self, k)] for k in ("north", "east", "down")}
