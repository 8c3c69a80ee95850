"""A mock vehicle flying its stored mission in AUTO (ArduPilot) / Mission (PX4) (a mixin)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.dynamics import SpeedLimits, Vec3
from mock_vehicles.mission import (
    DO_CHANGE_SPEED,
    MISSION,
    NAV_LAND,
    NAV_RTL,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    POINT_ITEMS,
    Item,
    Run,
)
from mock_vehicles.navigation import SPEED_TYPES, requested_speed

if TYPE_CHECKING:
    from mock_vehicles.state import VehicleState

TAKEOFF_REACHED_M = 0.05


class MissionFlight:
    """AUTO / Mission execution of MockVehicle (a mixin): the current item, flown in turn."""

    def _mission_startable(self: VehicleState) -> bool:
        """Whether the mission can start now: ArduPilot refuses AUTO armed on the ground
        unless the next item is a take-off (ModeAuto: "Auto: Missing Takeoff Cmd")."""
        text = self.personality.mission_needs_takeoff
        items, seq = self._stored(MISSION), self._run.seq
        if text is None or not (self._armed and self.landed):
            return True
        if seq < len(items) and items[seq].command == NAV_TAKEOFF:
            return True
        self._statustext(mavlink.MAV_SEVERITY_CRITICAL, text)
        return False

    def _mission_velocity(self: VehicleState, limits: SpeedLimits, dt: float) -> tuple[Vec3, bool]:
        """Velocity the current mission item asks for, and whether it may lift off; advances
        through reached items (ITEM_REACHED, MISSION_CURRENT) and ends the mission."""
        items = self._stored(MISSION)
        pos, run = self._pos, self._run
        while run.seq < len(items):
            item = items[run.seq]
            if item.command == DO_CHANGE_SPEED:
                role = SPEED_TYPES.get(int(item.params[0]), "speed_h")
                self._change_speed(role, requested_speed(item.params[1]))
                limits = self._limits()  # from this step on
            elif item.command == NAV_RTL:
                self._advance(run)
                self._set_mode(self.personality.mode("RTL"))
                return (0.0, 0.0, 0.0), False
            elif item.command in (NAV_TAKEOFF, NAV_LAND, *POINT_ITEMS):
                result = self._fly_item(item, limits, dt)
                if result is not None:
                    return result
            self._advance(run)
        end = self.personality.mission_end_mode
        if end is not None and self._mode.name != end:
            self._set_mode(self.personality.mode(end))
        return limits.toward(pos, self._hold, dt), False

    def _fly_item(
        self: VehicleState, item: Item, limits: SpeedLimits, dt: float
    ) -> tuple[Vec3, bool] | None:
        """Velocity toward a navigation item, or None once it is done."""
        pos, run = self._pos, self._run
        target = item.local(self.home, pos)
        if item.command == NAV_TAKEOFF:
            if not self._armed:
                return (0.0, 0.0, 0.0), False
            target = (pos[0], pos[1], target[2])
            done = abs(pos[2] - target[2]) < TAKEOFF_REACHED_M
            return None if done else (limits.toward(pos, target, dt), True)
        if item.command == NAV_LAND:
            if self.landed:
                return None
            if math.hypot(target[0] - pos[0], target[1] - pos[1]) > 1e-3:
                return limits.toward(pos, (target[0], target[1], pos[2]), dt), False
            return self._descend(target, limits, dt), False
        lift = self.personality.mission_needs_takeoff is None  # PX4 takes off by itself
        radius = (
            item.params[1]
            if item.command == NAV_WAYPOINT and item.params[1] > 0
            else (self.params.get("waypoint_radius"))
        )
        if run.reached_at is None and math.dist(pos, target) <= radius:
            run.reached_at = self._now
            self._emit(self.mav.mission_item_reached_encode(run.seq))
        hold = item.params[0] if math.isfinite(item.params[0]) else 0.0
        if run.reached_at is not None and self._now - run.reached_at >= max(hold, 0.0):
            return None
        return limits.toward(pos, target, dt), lift

    def _advance(self: VehicleState, run: Run) -> None:
        items = self._stored(MISSION)
        item = items[run.seq]
        navigation = item.command in (NAV_TAKEOFF, NAV_LAND, *POINT_ITEMS)
        if (
            item.command in (NAV_TAKEOFF, NAV_LAND)
            or (item.command in POINT_ITEMS and run.reached_at is None)
        ) or (not navigation and self.personality.mission_reports_do_items):
            self._emit(self.mav.mission_item_reached_encode(run.seq))
        run.seq += 1
        run.reached_at = None
        self._hold = self._pos
        self._send_mission_current()
