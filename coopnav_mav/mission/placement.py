"""Where the vehicles are and may go: each vehicle's frame in the mission frame, the fence
around the map and the launch points, and the legs every move is checked on so that the two
vehicles stay apart (``separation.py``)."""

from __future__ import annotations

import math
from collections.abc import Mapping

from coopnav_mav.config import MissionConfig
from coopnav_mav.geometry import Fence, Ned
from coopnav_mav.grid import Coord
from coopnav_mav.mavlink.types import VehicleError, origin_from
from coopnav_mav.mavlink.vehicle import Vehicle, describe
from coopnav_mav.mission.frames import FENCE_FLOOR_M, Altitudes, MissionFrame, VehicleFrame
from coopnav_mav.mission.geo import GeoGrid
from coopnav_mav.mission.separation import ClosestApproach, Leg, Separation
from coopnav_mav.mission.team import Team


def where(p: Ned) -> str:
    """A mission-frame point in words, signed: "9 m west of the start cell", "3 m south,
    9 m west of the start cell and 2 m below its ground" (metres rounded; under half a
    metre is nothing)."""
    parts = [
        f"{abs(value):.0f} m {plus if value > 0 else minus}"
        for value, plus, minus in ((p.north, "north", "south"), (p.east, "east", "west"))
        if abs(value) >= 0.5
    ]
    said = f"{', '.join(parts)} of the start cell" if parts else "on the start cell"
    if abs(p.down) >= 0.5:
        said += f" and {abs(p.down):.0f} m {'below' if p.down > 0 else 'above'} its ground"
    return said


class TooClose(VehicleError):
    """A move would bring the two vehicles closer than the separation rule allows."""


class Placement:
    """The mission frame and each vehicle in it. Everything here is keyed by role."""

    def __init__(self, config: MissionConfig, team: Team) -> None:
        self.config = config
        self.team = team
        gs = config.ground_station
        self.altitudes = Altitudes.of(config)
        self.grid_frame = MissionFrame(
            config.start,
            config.world.cell_size_m,
            GeoGrid(config.geo.origin, config.geo.heading_deg, config.world.cell_size_m)
            if config.geo is not None
            else None,
        )
        self.fence = self.grid_frame.fence(
            config.grid.width, config.grid.height, gs.fence_margin_m, gs.max_altitude_m
        )
        self.frames: dict[str, VehicleFrame] = {}
        self.launch: dict[str, Ned] = {}
        """Where each vehicle stood at take-off, in the mission frame."""
        self.separation = Separation(gs.separation_m, gs.horizontal_separation_m)
        self.legs: dict[str, Leg] = {}
        """What each vehicle was last commanded to do (mission frame): every new leg must
        be apart from the other vehicle's."""
        self.approach = ClosestApproach()

    @property
    def aligned(self) -> bool:
        """Whether every vehicle has its frame and a leg (after ``align``)."""
        return all(r in self.legs for r in self.team.roles)

    def position(self, v: Vehicle) -> Ned:
        """The vehicle's reported local position; raises if it sends none."""
        position = v.telemetry().position
        if position is None:
            raise VehicleError(f"{describe(v)} sends no LOCAL_POSITION_NED")
        return position

    def mission_position(self, v: Vehicle) -> Ned | None:
        """Where ``v`` is in the mission frame (None before the frames or a position)."""
        frame, p = self.frames.get(self.team.role(v)), v.telemetry().position
        return None if frame is None or p is None else frame.to_mission(p)

    def to_local(self, v: Vehicle, point: Ned) -> Ned:
        """A mission-frame point in ``v``'s local frame."""
        return self.frames[self.team.role(v)].to_local(point)

    def cell_of(self, v: Vehicle, position: Ned | None = None) -> Coord:
        """The cell under the vehicle's reported position (or ``position`` of its frame),
        clamped to the map."""
        local = position or self.position(v)
        x, y = self.grid_frame.nearest_cell(self.frames[self.team.role(v)].to_mission(local))
        g = self.config.grid
        return (min(max(x, 1), g.width), min(max(y, 1), g.height))

    def over(self, cells: Mapping[str, Coord]) -> dict[Vehicle, Ned]:
        """Each vehicle's local setpoint over its role's cell, at its own altitude (in
        take-off order)."""
        return {
            self.team[role]: self.frames[role].to_local(
                self.grid_frame.cell_center(cells[role], self.frames[role].altitude_m)
            )
            for role in self.team.roles
            if role in cells
        }

    def align(self) -> None:
        """Frames of both vehicles from the anchor's ground position and each one's
        geodetic origin; the fence spans the map and both launch points (each within
        ``max_transit_m`` of the start cell); each vehicle's first leg is where it stands."""
        team, gs = self.team, self.config.ground_station
        anchor = team.anchor.telemetry()
        ground = self.position(team.anchor)
        self.frames = {
            role: self.grid_frame.align(
                ground, anchor.origin, team[role].telemetry().origin, self.altitudes.of_role(role)
            )
            for role in team.roles
        }
        self.launch = {r: self.frames[r].to_mission(self.position(team[r])) for r in team.roles}
        for role, at in self.launch.items():
            if (away := math.hypot(at.north, at.east)) > gs.max_transit_m:
                check = (
                    "check [map] origin and heading_deg"
                    if self.grid_frame.geo is not None
                    else "fly it closer first"
                )
                raise VehicleError(
                    f"{describe(team[role])} stands {where(at)} ({away:.0f} m), farther than "
                    f"[ground_station] max_transit_m {gs.max_transit_m:g} m: {check}"
                )
        g = self.config.grid
        self.fence = self.grid_frame.fence(
            g.width, g.height, gs.fence_margin_m, gs.max_altitude_m, self.launch.values()
        )
        for role, here in self.launch.items():
            self.legs[role] = Leg.at(here)
            if not self.fence.contains(here):
                raise VehicleError(
                    f"{describe(team[role])} stands {where(here)}, outside the mission "
                    f"fence ({gs.fence_margin_m:g} m around the map and the launch points, "
                    f"down to {FENCE_FLOOR_M:g} m below the start cell's ground)"
                )

    def local_fences(self) -> dict[str, Fence]:
        """The mission fence in each vehicle's local frame."""
        return {role: frame.local_fence(self.fence) for role, frame in self.frames.items()}

    def claim(self, ends: Mapping[Vehicle, Ned], from_here: bool = False) -> None:
        """Give each vehicle in ``ends`` its new leg (from its last leg's end, or with
        ``from_here`` from where it is now, to its end; mission frame) if every pair of
        current legs stays apart; else raise ``TooClose`` and keep the legs: separation is
        checked here for every move in flight."""
        legs = dict(self.legs)
        for v, end in ends.items():
            role = self.team.role(v)
            here = self.mission_position(v) if from_here else None
            legs[role] = Leg(here, end) if here is not None else legs[role].then(end)
        moved, roles = {self.team.role(v) for v in ends}, list(legs)
        for i, a in enumerate(roles):
            for b in roles[i + 1 :]:
                if (a in moved or b in moved) and not self.separation.apart(legs[a], legs[b]):
                    raise TooClose(
                        f"the {a} and {b} vehicles would come within the separation: their "
                        f"next moves are {self.separation.why_not(legs[a], legs[b])}"
                    )
        self.legs = legs

    def arrived(self, v: Vehicle) -> None:
        """``v`` reached the end of its leg: it now holds there."""
        role = self.team.role(v)
        self.legs[role] = Leg.at(self.legs[role].end)

    def measure(self, phase: str) -> None:
        """One look at how close the vehicles are (once both have a mission position)."""
        positions = {r: self.mission_position(self.team[r]) for r in self.team.roles}
        if all(p is not None for p in positions.values()):
            self.approach.update({r: p for r, p in positions.items() if p is not None}, phase)

    def wgs84(self, point: Ned) -> tuple[float, float]:
        """Latitude / longitude of a mission-frame point: from the map's geo-reference, or
        (without one) from the anchor's geodetic origin, flat-earth as the link's."""
        if self.grid_frame.geo is not None:
            return self.grid_frame.to_wgs84(point)
        anchor = self.team.anchor
        origin = anchor.telemetry().origin
        if origin is None:
            raise VehicleError(f"{describe(anchor)} reports no geodetic origin")
        local = self.to_local(anchor, point)
        at = origin_from(origin, Ned(-local.north, -local.east, 0.0))  # origin + local
        return (at.lat, at.lon)

    def landed_apart(self) -> float | None:
        """How far apart (horizontally) the two vehicles stand (None without positions)."""
        low, high = (self.mission_position(self.team[r]) for r in ("low", "high"))
        if low is None or high is None:
            return None
        return round(math.hypot(low.north - high.north, low.east - high.east), 2)
