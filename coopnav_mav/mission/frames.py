"""Grid cells <-> each vehicle's local NED frame, and the two vehicles' altitudes.

The mission frame is NED with its origin at the start cell's centre at ground level:
north = (y - y_start) * cell_size, east = (x - x_start) * cell_size. The low vehicle
stands on the start cell at take-off, so the mission origin is its take-off point. Each
vehicle's LOCAL_NED origin is its own home / EKF origin; the high vehicle's frame is
shifted onto the mission frame by the geodetic difference of the two origins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from coopnav_mav.grid import Coord
from coopnav_mav.mavlink.guard import Fence
from coopnav_mav.mavlink.types import Geodetic, Ned, ned_offset

DEFAULT_LOW_ALTITUDE_M = 2.0
FENCE_FLOOR_M = 1.0
"""How far below the start cell's ground a setpoint may point (a hold on the ground of a
vehicle standing a little lower than the start cell)."""


def high_altitude(radius: int, cell_size_m: float, fov_deg: float, low_altitude_m: float,
                  separation_m: float) -> float:
    """``h = r * s / tan(fov / 2)``: the camera sees half-width r cells; never below the low
    vehicle's altitude plus the separation margin."""
    h = radius * cell_size_m / math.tan(math.radians(fov_deg) / 2)
    return max(h, low_altitude_m + separation_m)


@dataclass(frozen=True)
class VehicleFrame:
    """One vehicle's view of the mission: where its local origin lies in the mission frame
    and the altitude it flies at."""

    origin_in_mission: Ned
    """The vehicle's LOCAL_NED origin expressed in the mission frame."""
    altitude_m: float

    def to_local(self, mission: Ned) -> Ned:
        """A mission-frame point in this vehicle's local frame."""
        o = self.origin_in_mission
        return Ned(mission.north - o.north, mission.east - o.east, mission.down - o.down)

    def to_mission(self, local: Ned) -> Ned:
        """A point of this vehicle's local frame in the mission frame."""
        o = self.origin_in_mission
        return Ned(local.north + o.north, local.east + o.east, local.down + o.down)


@dataclass(frozen=True)
class MissionFrame:
    """Cells <-> mission NED for one grid: start cell and cell size."""

    start: Coord
    cell_size_m: float

    def cell_center(self, cell: Coord, altitude_m: float) -> Ned:
        """The mission-frame point above the centre of ``cell`` at ``altitude_m``."""
        return Ned((cell[1] - self.start[1]) * self.cell_size_m,
                   (cell[0] - self.start[0]) * self.cell_size_m, -altitude_m)

    def fence(self, width: int, height: int, margin_m: float, ceiling_m: float) -> Fence:
        """The mission volume in the mission frame: the map's cells (1..width, 1..height)
        plus ``margin_m`` around, from :data:`FENCE_FLOOR_M` below ground up to
        ``ceiling_m``."""
        s, (x0, y0) = self.cell_size_m, self.start
        pad = s / 2 + margin_m
        return Fence(((1 - y0) * s - pad, (height - y0) * s + pad),
                     ((1 - x0) * s - pad, (width - x0) * s + pad),
                     (-ceiling_m, FENCE_FLOOR_M))

    def nearest_cell(self, point: Ned) -> Coord:
        """The cell whose centre is nearest to ``point`` (horizontally)."""
        return (self.start[0] + round(point.east / self.cell_size_m),
                self.start[1] + round(point.north / self.cell_size_m))

    def align(self, reference_takeoff: Ned, reference_origin: Geodetic | None,
              vehicle_origin: Geodetic | None, altitude_m: float) -> VehicleFrame:
        """The frame of a vehicle whose local origin is ``vehicle_origin``.

        The reference (low) vehicle stood at ``reference_takeoff`` of its own frame, whose
        origin is ``reference_origin``, on the start cell: that is the mission origin. With
        either geodetic origin unknown the two local frames are taken as equal.
        """
        shift = (ned_offset(reference_origin, vehicle_origin)
                 if vehicle_origin is not None and reference_origin is not None
                 else Ned(0.0, 0.0, 0.0))
        return VehicleFrame(Ned(shift.north - reference_takeoff.north,
                                shift.east - reference_takeoff.east,
                                shift.down - reference_takeoff.down), altitude_m)
