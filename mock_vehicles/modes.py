"""Modes and failsafes of a mock vehicle: mode requests as each autopilot allows them, disarm
and the mode after it, offboard / GCS loss, the low battery and the ground auto-disarm.
A mixin of MockVehicle."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.battery import ARMED_CURRENT_A
from mock_vehicles.mission import MISSION
from mock_vehicles.navigation import Orbit
from mock_vehicles.personality import Behaviour, Mode
from mock_vehicles.setpoints import Setpoint

if TYPE_CHECKING:
    from mock_vehicles.state import VehicleState


class ModesAndFailsafes:
    """Mode changes and failsafes of MockVehicle (a mixin)."""

    _setpoint: Setpoint | None
    _guided_takeoff: Setpoint | None
    _ground_since: float | None
    _failsafe_action: tuple[float, str] | None  # when, and the mode a failsafe selects then
    _orbit: Orbit | None

    def _request_mode(self: VehicleState, mode: Mode | None) -> bool:
        """Switch to `mode` if the autopilot would allow it now (PX4: anything while disarmed)."""
        if mode is None:
            return False
        checked = self._armed or self.personality.mode_checks_disarmed
        if checked and mode.needs_setpoints and not self.setpoints_streaming:
            return False
        if mode.behaviour is Behaviour.MISSION and mode != self._mode:
            if checked and not self.has_mission():
                return False
            if self._run.seq >= len(self._stored(MISSION)):  # finished: fly it again
                self._set_current(self._first_seq())
            if not self._mission_startable():
                return False
        self._choose_mode(mode)
        return True

    def _choose_mode(self: VehicleState, mode: Mode) -> None:
        """A mode change the user asked for (not a failsafe); PX4 remembers the last one that
        can arm, other than take-off, to return to on disarm (its UserModeIntention)."""
        self._set_mode(mode)
        if mode.arming and mode.behaviour is not Behaviour.TAKEOFF:
            self._user_mode = mode

    def _disarm(self: VehicleState) -> None:
        self._armed, self._ground_since = False, None
        self._arming_history.append((self._now, False))
        if self.personality.returns_to_user_mode:
            self._set_mode(self._user_mode)

    def _set_mode(self: VehicleState, mode: Mode) -> None:
        if mode != self._mode:
            self._mode_history.append((self._now, mode.name))
            self.faults.entering(mode.name)
        self._mode = mode
        self._hold = self._pos
        self._speed_overrides.clear()
        self._failsafe_action = None
        self._guided_takeoff = None
        self._orbit = None
        if mode.behaviour is Behaviour.RTL:
            self._rtl_alt = max(-self._pos[2], self.params.get("rtl_alt"))
        if mode.behaviour is Behaviour.SETPOINT and not mode.needs_setpoints:
            self._setpoint = None

    def _check_failsafes(self: VehicleState) -> None:
        p = self.personality
        if self._armed and self._mode.needs_setpoints and p.failsafe_hold_mode is not None:
            last = self._setpoint.time if self._setpoint else -math.inf
            if self._now - last > self.params.get("offboard_loss_timeout"):
                action = p.offboard_loss_actions.get(int(self.params.get("offboard_loss_action")))
                later = action is not None and action != p.failsafe_hold_mode
                delay = self.params.get("failsafe_delay")
                self._failsafe_text(delay if later else 0.0)
                self._set_mode(p.mode(p.failsafe_hold_mode))
                if action is not None and later:
                    self._failsafe_action = (self._now + delay, action)
        if self._failsafe_action and self._now >= self._failsafe_action[0]:
            self._set_mode(p.mode(self._failsafe_action[1]))
        if (
            p.gcs_failsafe_actions
            and self._armed
            and self._gcs_last is not None
            and not self._gcs_failsafe
            and self._now - self._gcs_last > self.params.get("gcs_timeout")
            and not (p.gcs_failsafe_spares_landing and self._mode.behaviour is Behaviour.LAND)
        ):
            action = p.gcs_failsafe_actions.get(int(self.params.get("gcs_action")))
            if action:
                self._gcs_failsafe = True
                text = p.gcs_failsafe_disarm_text if self.landed else p.gcs_failsafe_text
                if text is not None:
                    self._statustext(mavlink.MAV_SEVERITY_WARNING, text)
                if self.landed:
                    self._disarm()
                else:
                    self._set_mode(p.mode(action))

    def _failsafe_text(self: VehicleState, hold_s: float = 0.0) -> None:
        """The autopilot's words for a failsafe taking over (PX4: holding `hold_s` first)."""
        p = self.personality
        text = p.failsafe_hold_text if hold_s > 0 else p.failsafe_text
        if text is not None:
            self._statustext(mavlink.MAV_SEVERITY_CRITICAL, text.format(seconds=round(hold_s)))

    def _battery_step(self: VehicleState, dt: float) -> None:
        """Drain the battery; once it turns low, warn and take the low-battery action
        (PX4 COM_LOW_BAT_ACT at BAT_LOW_THR, ArduPilot BATT_FS_LOW_ACT at BATT_LOW_VOLT)."""
        p, b = self.personality, self.battery
        if self.params.has_role("battery_drain_s"):  # PX4 SITL's simulated battery
            drain = 1 / self.params.get("battery_drain_s")
            floor = self.params.get("battery_floor_pct") / 100
        else:
            drain = ARMED_CURRENT_A / 3.6 / self.params.get("battery_capacity_mah")
            floor = 0.0
        top = self.params.get("speed_h")
        b.load = min(1.0, math.hypot(*self._vel[:2]) / top) if top > 0 else 0.0
        b.step(dt, self._armed, drain, floor)
        if self.params.has_role("battery_low_fraction"):
            low = b.remaining <= self.params.get("battery_low_fraction")
        else:
            low = b.voltage() <= self.params.get("battery_low_v")
        if not low or self._battery_low:
            return
        self._battery_low = True
        text = p.low_battery_text.format(volts=b.voltage(), mah=b.consumed_mah)
        self._statustext(mavlink.MAV_SEVERITY_WARNING, text)
        action = p.low_battery_actions.get(int(self.params.get("battery_action")))
        if action and self._armed and not self.landed:
            self._set_mode(p.mode(action))

    def _check_ground_disarm(self: VehicleState) -> None:
        """Disarm an armed vehicle that sat on the ground for the autopilot's delay: after a
        flight PX4 COM_DISARM_LAND, never flown COM_DISARM_PRFLT, ArduPilot DISARM_DELAY
        (a delay <= 0 disables it, as on the real autopilots)."""
        p = self.personality
        role = p.disarm_landed_role if self._flown else p.disarm_preflight_role
        if not self._armed or self.landed_state != mavlink.MAV_LANDED_STATE_ON_GROUND or not role:
            self._ground_since = None
            return
        if self._ground_since is None:
            self._ground_since = self._now
        delay = self.params.get(role)
        if delay > 0 and self._now - self._ground_since >= delay:
            self._disarm()
