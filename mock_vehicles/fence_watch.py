"""The geofence in force on a mock vehicle and what a breach does (a mixin)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.fence import Limits, breached, describe
from mock_vehicles.mission import FENCE

if TYPE_CHECKING:
    from mock_vehicles.state import VehicleState


class FenceWatch:
    """The fence of MockVehicle (a mixin): its limits from the parameters and the fence list,
    and the fence action on a breach."""

    def fence(self: VehicleState) -> tuple[Limits, bool] | None:
        """The fence in force: its limits and whether its zones count; None if it is off."""
        p, get = self.personality, self.params.get
        if self.params.has_role("fence_enable") and get("fence_enable") < 1:
            return None
        bits = p.fence_type_bits
        kind = int(get("fence_type")) if bits is not None else 0

        def limit(role: str, bit: str) -> float | None:
            on = kind & bits[bit] if bits is not None else get(role) > 0
            return get(role) if on else None

        limits = Limits(limit("fence_alt_max", "alt"), limit("fence_radius", "circle"))
        zones = bool(self._lists[FENCE]) and (bits is None or bool(kind & bits["zones"]))
        if limits == Limits() and not zones:
            return None
        return limits, zones

    def _check_fence(self: VehicleState) -> None:
        """A breach while armed and airborne selects the fence action's mode, once per breach,
        with the autopilot's texts: ArduPilot names each fence newly breached ("Circle fence
        breached") and says when the breach clears; PX4's failsafe says "Failsafe activated"."""
        p, fence = self.personality, self.fence()
        kinds = breached(self._pos, self.home, self._lists[FENCE], *fence) if fence else frozenset()
        if self._armed and not self.landed:
            new = kinds - self._fence_kinds
            if new and p.fence_names is not None:
                self._statustext(
                    mavlink.MAV_SEVERITY_NOTICE, f"{describe(new, p.fence_names)} breached"
                )
            if kinds and not self.fence_breached:
                action = p.fence_actions.get(int(self.params.get("fence_action")))
                if action is not None and self._mode.name != action:
                    self._failsafe_text()
                    self._set_mode(p.mode(action))
            elif not kinds and self.fence_breached and p.fence_cleared_text is not None:
                self._statustext(mavlink.MAV_SEVERITY_NOTICE, p.fence_cleared_text)
        self._fence_kinds = kinds
        self.fence_breached = bool(kinds)
