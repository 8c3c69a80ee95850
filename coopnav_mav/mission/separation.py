"""Separation between our own vehicles, in one place: the rule every commanded move passes,
and the closest approach measured from telemetry. Pure geometry in the mission frame (NED
metres, down negative above the start cell's ground); no clock, no network.

A *leg* is what a vehicle is commanded to do now: a straight line from where it was sent
last to where it is sent (a point while it hovers). Two legs are apart when the altitude
bands they sweep are ``vertical_m`` apart, or their ground tracks ``horizontal_m`` apart.
That holds whatever the two vehicles' timing along their legs, so a new leg that is apart
from the other vehicle's current leg can start at once; at any moment the two current legs
were checked against each other when the later of them began.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from coopnav_mav.geometry import Ned
from coopnav_mav.logs.records import Approach

TOLERANCE_M = 1e-6
"""Rounding slack of the comparisons: a gap of exactly the separation counts as apart."""


@dataclass(frozen=True)
class Leg:
    """A straight move from ``start`` to ``end`` (mission frame); equal ends: a hover."""

    start: Ned
    end: Ned

    @classmethod
    def at(cls, point: Ned) -> Leg:
        """A vehicle staying at ``point``."""
        return cls(point, point)

    def then(self, end: Ned) -> Leg:
        """The leg from this leg's end to ``end``."""
        return Leg(self.end, end)

    @property
    def band(self) -> tuple[float, float]:
        """The lowest and highest altitude the leg passes (metres above the ground)."""
        a, b = -self.start.down, -self.end.down
        return (min(a, b), max(a, b))


Point2 = tuple[float, float]
"""A horizontal point: (north, east)."""


def _point_to_track(p: Point2, a: Point2, b: Point2) -> float:
    """Horizontal distance from ``p`` to the segment ``a``-``b``."""
    dn, de = b[0] - a[0], b[1] - a[1]
    length2 = dn * dn + de * de
    along = ((p[0] - a[0]) * dn + (p[1] - a[1]) * de) / length2 if length2 else 0.0
    t = max(0.0, min(1.0, along))
    return math.hypot(p[0] - a[0] - t * dn, p[1] - a[1] - t * de)


def _crosses(a: Point2, b: Point2, c: Point2, d: Point2) -> bool:
    """Whether the segments a-b and c-d properly cross (touching ends excluded)."""

    def side(p: Point2, q: Point2, r: Point2) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    return side(a, b, c) * side(a, b, d) < 0 and side(c, d, a) * side(c, d, b) < 0


def track_distance(a: Leg, b: Leg) -> float:
    """The smallest horizontal distance between two legs' ground tracks."""
    a0, a1 = (a.start.north, a.start.east), (a.end.north, a.end.east)
    b0, b1 = (b.start.north, b.start.east), (b.end.north, b.end.east)
    if _crosses(a0, a1, b0, b1):
        return 0.0
    return min(
        _point_to_track(a0, b0, b1),
        _point_to_track(a1, b0, b1),
        _point_to_track(b0, a0, a1),
        _point_to_track(b1, a0, a1),
    )


def vertical_gap(a: Leg, b: Leg) -> float:
    """How far apart the two legs' altitude bands are (0 where they overlap)."""
    (a_low, a_high), (b_low, b_high) = a.band, b.band
    return max(0.0, b_low - a_high, a_low - b_high)


@dataclass(frozen=True)
class Separation:
    """How far apart our vehicles stay: ``vertical_m`` in altitude, or ``horizontal_m`` over
    the ground (``[ground_station] separation_m`` and ``horizontal_separation_m``)."""

    vertical_m: float
    horizontal_m: float

    def apart(self, a: Leg, b: Leg) -> bool:
        """Whether two legs keep the vehicles apart, whatever their timing along them."""
        return (
            vertical_gap(a, b) >= self.vertical_m - TOLERANCE_M
            or track_distance(a, b) >= self.horizontal_m - TOLERANCE_M
        )

    def why_not(self, a: Leg, b: Leg) -> str:
        """What two legs that are not apart come to, for a message."""
        return (
            f"{vertical_gap(a, b):.1f} m apart in altitude (separation_m {self.vertical_m:g}) "
            f"and {track_distance(a, b):.1f} m over the ground "
            f"(horizontal_separation_m {self.horizontal_m:g})"
        )


@dataclass
class ClosestApproach:
    """The smallest 3-D distance between two vehicles seen so far, and where it was."""

    distance_m: float = math.inf
    horizontal_m: float = math.inf
    vertical_m: float = math.inf
    phase: str | None = None

    def update(self, positions: Mapping[str, Ned], phase: str) -> None:
        """Take one simultaneous look at the vehicles' positions (mission frame)."""
        points = list(positions.values())
        for i, p in enumerate(points):
            for q in points[i + 1 :]:
                d = p.distance(q)
                if d < self.distance_m:
                    self.distance_m = d
                    self.horizontal_m = math.hypot(p.north - q.north, p.east - q.east)
                    self.vertical_m = abs(p.down - q.down)
                    self.phase = phase

    def record(self) -> Approach | None:
        """The summary's ``approach``, rounded to the centimetre (None: never seen)."""
        if self.phase is None:
            return None
        return Approach(
            closest_approach_m=round(self.distance_m, 2),
            horizontal_m=round(self.horizontal_m, 2),
            vertical_m=round(self.vertical_m, 2),
            phase=self.phase,
        )
