"""Will the batteries last? Each vehicle's charge is followed from take-off; before every
step the rate it used so far (per second of its own clock) is set against the least the rest
of the mission can take (a straight line to the target at cruise speed, then the landing),
and the mission ends, landing both vehicles, while what is left still covers the landing
and ``[ground_station] energy_reserve``: well before the autopilots' own low-battery
failsafes (PX4 ``BAT_LOW_THR``, ArduPilot ``BATT_LOW_VOLT``) would act on their own."""

from __future__ import annotations

import math
from dataclasses import dataclass

from coopnav_mav.grid import Coord
from coopnav_mav.mavlink.types import VehicleError
from coopnav_mav.mission.flight import Flight

MIN_MEASURED = 0.02
"""Charge (of full) a vehicle must have used before its rate counts: autopilots report
whole percents, so a rate from less is mostly rounding."""
LANDING_DESCENT_M_S = 0.5
"""The descent speed the estimate assumes for the whole landing: the slowest LAND of the
autopilots (ArduPilot ``LAND_SPEED``), so it never promises a landing faster than it is."""
BATTERY_EVENT_STEP = 0.1
"""A ``battery`` event is logged each time a vehicle's charge falls by this much."""


class LowEnergy(VehicleError):
    """A vehicle's battery cannot take the rest of the mission and keep its reserve."""


@dataclass(frozen=True)
class Charge:
    """A vehicle's charge (0 to 1) at a time of its own clock (seconds)."""

    left: float
    at_s: float


def shortfall(start: Charge, now: Charge, rest_s: float, reserve: float) -> str | None:
    """Why ``now`` cannot last ``rest_s`` more seconds at the rate used since ``start`` and
    keep ``reserve`` (None: it can, or too little was used yet to say)."""
    if now.left <= reserve:
        return f"is at {now.left:.0%}, its reserve of {reserve:.0%}"
    used, flown = start.left - now.left, now.at_s - start.at_s
    if used < MIN_MEASURED or flown <= 0:
        return None
    rate = used / flown
    after = now.left - rate * rest_s
    if after >= reserve:
        return None
    return (
        f"has {now.left:.0%} left and uses {rate * 60:.1%} a minute: the {rest_s:.0f} s "
        f"the rest of the mission takes at least would leave {max(after, 0.0):.0%}, below "
        f"the {reserve:.0%} reserve"
    )


class EnergyWatch:
    """Follows both batteries through one flight (a vehicle that reports none is not
    judged)."""

    def __init__(self, flight: Flight) -> None:
        self.flight = flight
        self.start: dict[str, Charge] = {}
        self._logged: dict[str, float] = {}

    def rest_s(self, cell: Coord) -> float:
        """The least the mission can still take from ``cell``: a straight line to the
        target at cruise speed, the high vehicle's move aside and its descent."""
        f = self.flight
        world, gs, (x, y), (tx, ty) = f.config.world, f.config.ground_station, cell, f.config.target
        to_target = math.hypot(tx - x, ty - y) * world.cell_size_m / world.speed_m_s
        aside = (gs.horizontal_separation_m + f.acceptance_m) / world.speed_m_s
        return to_target + aside + f.place.altitudes.high / LANDING_DESCENT_M_S

    def check(self, cell: Coord) -> None:
        """Before a step from ``cell``: log the charges, raise ``LowEnergy`` if a battery
        cannot finish the mission with its reserve."""
        f, reserve = self.flight, self.flight.config.ground_station.energy_reserve
        for role in f.team.roles:
            v = f.team[role]
            left, clock = v.battery(), v.clock_s()
            if left is None or clock is None:
                continue
            now = Charge(left, clock)
            start = self.start.setdefault(role, now)
            if self._logged.get(role, math.inf) - left >= BATTERY_EVENT_STEP:  # first, or fell
                self._logged[role] = left
                f.supervisor.event("battery", v, charge=round(left, 3))
            if reserve > 0 and (why := shortfall(start, now, self.rest_s(cell), reserve)):
                f.supervisor.event("energy_low", v, charge=round(left, 3), reserve=reserve)
                raise LowEnergy(f"the {role} vehicle's battery {why}: landing both")
