"""The velocity law of a mock vehicle: what each mode asks for (take-off, land, RTL, mission,
orbit, sticks, setpoints, hold), the speed limits, the ground, and the step of motion.
A mixin of MockVehicle."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

from mock_vehicles.dynamics import SpeedLimits, Vec3, add, integrate, scale, sub, wrap_pi
from mock_vehicles.navigation import MANUAL_TIMEOUT_S, Orbit, follow_point, manual_velocity
from mock_vehicles.personality import Behaviour
from mock_vehicles.setpoints import Setpoint

if TYPE_CHECKING:
    from mock_vehicles.state import VehicleState

REACHED_M = 1e-3


class Flight:
    """Motion of MockVehicle (a mixin)."""

    _guided_takeoff: Setpoint | None
    _orbit: Orbit | None

    def _change_speed(self: VehicleState, role: str, speed: float | None) -> None:
        """Replace the limit `role` by `speed` m/s until the next mode change (None: back to
        its parameter), as DO_CHANGE_SPEED does."""
        if speed is None:
            self._speed_overrides.pop(role, None)
        else:
            self._speed_overrides[role] = speed

    def _limits(self: VehicleState) -> SpeedLimits:
        get = self.params.get
        h, up, down = (
            min(get(role), self._speed_overrides.get(role, math.inf))
            for role in ("speed_h", "speed_up", "speed_down")
        )
        return SpeedLimits(h, up, down, self.config.accel_m_s2)

    def _fly(self: VehicleState, dt: float) -> None:
        limits = self._limits()
        before, yaw_before = self._vel, self._yaw
        vel, lift = self._command_velocity(limits, dt)
        if not self._armed:
            vel = (0.0, 0.0, limits.down if not self.landed else 0.0)
        elif self.landed and not (lift and vel[2] < 0):
            vel = (0.0, 0.0, 0.0)
        if not (self.landed and vel == (0.0, 0.0, 0.0)):  # the ground stops it at once
            vn, ve, vd = self._vel
            vel = limits.accelerate((vn, ve, min(vd, 0.0) if self.landed else vd), vel, dt)
        was_airborne = not self.landed
        self._pos = integrate(self._pos, vel, dt)
        self._vel = vel
        sp = self._setpoint if self._mode.behaviour is Behaviour.SETPOINT else None
        if sp and sp.yaw is not None:
            self._yaw = sp.yaw
        elif sp and sp.yaw_rate is not None and self._armed and not self.landed:
            self._yaw = wrap_pi(self._yaw + sp.yaw_rate * dt)
        # What the IMU senses of this step: the velocity change only under an acceleration
        # limit (first order, the velocity jumps), and the heading change.
        limited = limits.accel is not None
        self._accel_ned = scale(sub(vel, before), 1 / dt) if limited else (0.0, 0.0, 0.0)
        self._yaw_rate = wrap_pi(self._yaw - yaw_before) / dt
        if self._armed and not self.landed:
            self._flown = True
        elif was_airborne and self._mode.behaviour in self.personality.disarm_on_touchdown:
            self._disarm()

    def _command_velocity(self: VehicleState, limits: SpeedLimits, dt: float) -> tuple[Vec3, bool]:
        """Velocity the current mode asks for, and whether it may lift the vehicle off."""
        behaviour, pos = self._mode.behaviour, self._pos
        if behaviour is Behaviour.TAKEOFF:
            target = (self._hold[0], self._hold[1], -self._takeoff_alt)
            if abs(pos[2] - target[2]) < REACHED_M and self.personality.after_takeoff_mode:
                self._choose_mode(self.personality.mode(self.personality.after_takeoff_mode))
            return limits.toward(pos, target, dt), True
        if behaviour is Behaviour.LAND:
            return self._descend(self._hold, limits, dt), False
        if behaviour is Behaviour.RTL:
            if math.hypot(pos[0], pos[1]) < REACHED_M:
                return self._descend((0.0, 0.0, 0.0), limits, dt), False
            if -pos[2] < self._rtl_alt - REACHED_M:
                return limits.toward(pos, (pos[0], pos[1], -self._rtl_alt), dt), False
            return limits.toward(pos, (0.0, 0.0, -self._rtl_alt), dt), False
        if behaviour is Behaviour.MISSION:
            return self._mission_velocity(limits, dt)
        if behaviour is Behaviour.FOLLOW and self._follow_target is not None:
            get = self.params.get
            goal = follow_point(
                self._follow_target,
                get("follow_distance"),
                get("follow_angle_deg"),
                get("follow_height"),
            )
            follow = replace(limits, horizontal=min(limits.horizontal, get("follow_speed")))
            return follow.toward(pos, goal, dt), False
        if behaviour is Behaviour.ORBIT:
            if self._orbit is None:  # entered by mode: PX4's default orbit
                self._orbit = Orbit.default(pos, self._yaw)
            cruise = self.params.get("cruise_speed")
            self._orbit, vel = self._orbit.step(pos, limits, cruise, dt)
            self._yaw = self._orbit.yaw(pos, self._yaw)
            return vel, False
        manual = self._manual_velocity(limits)
        if manual is not None:
            self._hold = pos  # centred sticks hold where the vehicle is
            return manual, True
        sp = self._setpoint if behaviour is Behaviour.SETPOINT else None
        wander = self._wander.offset(self._now)
        if sp is None:
            return limits.toward(pos, add(self._hold, wander), dt), False
        takeoff = self._guided_takeoff
        lift = self.personality.setpoints_lift_off or takeoff is not None or not self.landed
        # A GUIDED take-off ends at its altitude, or once airborne if a new target replaced it.
        if (
            takeoff
            and not self.landed
            and (sp is not takeoff or sp.position is None or pos[2] <= sp.position[2])
        ):
            self._guided_takeoff = None
        timeout = self._param_or("velocity_timeout_s", math.inf)  # ArduPilot GUID_TIMEOUT
        if sp.position is None and self._now - sp.time > timeout:
            return (0.0, 0.0, 0.0), lift
        gains = (self.params.get("position_gain_h"), self.params.get("position_gain_v"))
        return sp.velocity_command(pos, limits, dt, gains, wander), lift

    def _manual_velocity(self: VehicleState, limits: SpeedLimits) -> Vec3 | None:
        """Velocity from fresh stick input in a stick mode: every stick in PX4 POSCTL and
        ArduPilot LOITER / POSHOLD, the throttle alone in PX4 ALTCTL and ArduPilot ALT_HOLD."""
        p, name = self.personality, self._mode.name
        altitude_only = name in p.altitude_stick_modes
        if self._manual is None or not (altitude_only or name in p.manual_modes):
            return None
        since, msg = self._manual
        if self._now - since > MANUAL_TIMEOUT_S:
            return None
        # MPC_VEL_MANUAL / LOIT_SPEED
        speed = 0.0 if altitude_only else self.params.get("manual_speed_h")
        return manual_velocity(msg, self._yaw, speed, limits.up, limits.down)

    def _descend(self: VehicleState, above: Vec3, limits: SpeedLimits, dt: float) -> Vec3:
        vn, ve, _ = limits.toward(self._pos, (above[0], above[1], self._pos[2]), dt)
        return vn, ve, self.params.get("land_speed")
