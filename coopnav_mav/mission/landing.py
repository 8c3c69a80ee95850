"""Bringing both vehicles down without stacking: where each one lands, the route it flies
there, fresh evidence of its mode, and the landing state machine that sees each vehicle on
the ground and disarmed.

The low vehicle lands where it is (``land``), or flies back over the cells it came by to
the start cell and lands there (``rtl``). The high vehicle flies at its own altitude to a
point ``horizontal_separation_m`` from the low vehicle's landing point (the nearest known
free cell, or its launch point) and comes down there once the low one is down. Every leg
of either route starts only when the separation rule clears it against the other vehicle's
current leg, so neither a landing nor a return ever crosses the other vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from coopnav_mav.clock import WALL, Clock
from coopnav_mav.grid import Cell, Coord, GridMap, KnownMap
from coopnav_mav.logs import VehicleOutcome
from coopnav_mav.mavlink.types import LandedState, Ned, Telemetry
from coopnav_mav.mavlink.vehicle import Vehicle, is_down, wait_until
from coopnav_mav.mission.separation import Leg, Separation

MODE_CONFIRM_HEARTBEATS = 3
"""Heartbeats in a row, after a command's ACK, that must show a mode before it counts."""


class ModeWatch:
    """Fresh evidence of one vehicle's mode: what its heartbeats showed after the last
    command was answered, and since when without a break. A stale heartbeat that arrived
    before the ACK, or one forged heartbeat among the real ones, never makes a steady mode."""

    def __init__(self, confirm_s: float, clock: Clock = WALL) -> None:
        self.confirm_s = confirm_s
        """Seconds (of ``clock``) a mode must be seen without a break."""
        self._clock = clock
        self._after = -1
        self._mode: str | None = None
        self._first = (0, 0.0)  # heartbeat count and time the current mode was first seen
        self._last = 0

    def commanded(self, heartbeats: int) -> None:
        """A command was answered when ``heartbeats`` heartbeats had come: only later ones
        count from now."""
        self._after, self._mode = heartbeats, None

    def observe(self, mode: str, heartbeats: int) -> None:
        """One look at the vehicle: the mode of its latest heartbeat and how many came."""
        if heartbeats <= self._after or heartbeats == self._last:
            return
        if mode != self._mode:
            self._mode, self._first = mode, (heartbeats, self._clock.now())
        self._last = heartbeats

    def steady(self) -> str | None:
        """The mode every fresh heartbeat showed for ``confirm_s`` and at least
        ``MODE_CONFIRM_HEARTBEATS`` heartbeats; None while there is no such evidence."""
        if self._mode is None:
            return None
        count, since = self._first
        if self._last - count + 1 < MODE_CONFIRM_HEARTBEATS:
            return None
        return self._mode if self._clock.now() - since >= self.confirm_s else None


def retrace(path: Sequence[Coord]) -> list[Coord]:
    """The flown ``path`` backwards from its last cell to its first, loops cut out and only
    the corners kept: every straight run between two kept cells passes cells flown over."""
    back: list[Coord] = []
    for cell in reversed(path):
        if cell in back:
            del back[back.index(cell) + 1 :]
        else:
            back.append(cell)
    corners = back[:1]
    for i in range(1, len(back) - 1):
        a, b, c = back[i - 1], back[i], back[i + 1]
        if (b[0] - a[0], b[1] - a[1]) != (c[0] - b[0], c[1] - b[1]):
            corners.append(b)
    return corners + back[1:][-1:]


def aside_cell(
    grid: GridMap,
    known: KnownMap,
    center: Callable[[Coord], Ned],
    away_from: Ned,
    near: Ned,
    distance_m: float,
) -> Coord | None:
    """The known, non-obstacle cell whose centre lies at least ``distance_m`` from
    ``away_from`` and nearest to ``near`` (ties: the lowest row, then column); None if no
    known cell is that far."""
    best: tuple[float, int, int] | None = None
    ys, xs = np.nonzero(known.mask)
    for y0, x0 in zip(ys.tolist(), xs.tolist(), strict=True):
        cell = (x0 + 1, y0 + 1)
        if grid[cell] is Cell.OBSTACLE:
            continue
        p = center(cell)
        if math.hypot(p.north - away_from.north, p.east - away_from.east) < distance_m:
            continue
        key = (round(math.hypot(p.north - near.north, p.east - near.east), 9), cell[1], cell[0])
        if best is None or key < best:
            best = key
    return None if best is None else (best[2], best[1])


@dataclass
class Descent:
    """One vehicle's way down: the points it flies through (mission frame), then the point
    it lands on; ``after`` names the role that must be down first. The last ``lowering``
    route points take it below its flight altitude: they wait until the vehicle it lands
    after has flown its own route (and is coming down where it lands), so a vehicle low
    over its landing point never stands in the other's way back."""

    route: list[Ned]
    touchdown: Ned
    after: str | None = None
    lowering: int = 0
    landing: bool = False
    """Whether the touchdown was commanded."""
    tries: int = 0
    commanded_at: int = field(default=-(10**9))
    """Heartbeat count at the last command (a new one waits for two more)."""


class Crew(Protocol):
    """What the landing needs from the mission, everything keyed by role."""

    @property
    def separation(self) -> Separation: ...
    @property
    def legs(self) -> dict[str, Leg]: ...
    @property
    def modes(self) -> dict[str, ModeWatch]: ...
    @property
    def outcome(self) -> dict[str, VehicleOutcome]: ...
    @property
    def vehicles(self) -> tuple[Vehicle, ...]: ...
    def role(self, v: Vehicle) -> str: ...
    def event(self, name: str, vehicle: Vehicle | None = None, **detail: Any) -> None: ...
    def observe_vehicles(self) -> None: ...
    def mission_position(self, v: Vehicle) -> Ned | None: ...
    def to_local(self, v: Vehicle, point: Ned) -> Ned: ...
    def command(self, v: Vehicle, action: str, target: Ned | None = None) -> bool: ...
    def altitude_of(self, v: Vehicle, t: Telemetry) -> float | None: ...


class Landing:
    """The landing state machine: each vehicle flies its ``Descent`` leg by leg, each leg
    cleared by the separation rule; its touchdown is LAND (or, refused, a descent on the
    setpoint), re-commanded only on fresh evidence that it left the landing modes; once on
    the ground it is disarmed if its autopilot did not. A vehicle without a link is
    commanded once it is back."""

    def __init__(
        self,
        crew: Crew,
        plans: dict[str, Descent],
        acceptance_m: float,
        patience_s: float,
        clock: Clock = WALL,
    ) -> None:
        self.crew = crew
        self.plans = plans
        self.acceptance_m = acceptance_m
        self.patience_s = patience_s
        """Wall seconds a vehicle waits for the one it lands ``after`` before it lands
        anyway (where the separation rule allows)."""
        self._clock = clock
        self._start = clock.now()

    def run(self, timeout_s: float) -> None:
        """Poll until both vehicles are down or ``timeout_s`` passed; outcomes to the crew."""
        self._start = self._clock.now()
        wait_until(self.settle, timeout_s, 0.005, clock=self._clock)

    def settle(self) -> bool:
        """One look at both vehicles, each moved on its way down; whether both are down."""
        crew = self.crew
        crew.observe_vehicles()
        waiting = False
        for v in crew.vehicles:
            t, role = v.telemetry(), crew.role(v)
            plan = self.plans.get(role)
            if is_down(t):
                if plan is not None and plan.landing and role not in crew.outcome:
                    crew.event("landed", v)
                crew.outcome.setdefault(role, VehicleOutcome("down"))
                if (here := crew.mission_position(v)) is not None:
                    crew.legs[role] = Leg.at(here)  # it stays where it stands
                continue
            waiting = True
            if t.heartbeat_ok and plan is not None:
                self._advance(v, plan, t)
        return not waiting

    def _clear(self, v: Vehicle, leg: Leg) -> bool:
        """Whether ``leg`` of ``v`` is apart from every other vehicle's current leg."""
        crew = self.crew
        return all(
            crew.separation.apart(leg, crew.legs[crew.role(o)])
            for o in crew.vehicles
            if o is not v and crew.role(o) in crew.legs
        )

    def _advance(self, v: Vehicle, plan: Descent, t: Telemetry) -> None:
        """One step of ``v``'s way down: the next route point, its touchdown (re-commanded
        on fresh evidence that it stopped landing), or its disarming on the ground."""
        crew = self.crew
        role = crew.role(v)
        here = crew.mission_position(v)
        if plan.route:
            target = plan.route[0]
            if here is not None and here.distance(target) <= self.acceptance_m:
                plan.route.pop(0)
                crew.legs[role] = Leg.at(target)
            elif crew.legs[role].end != target:
                if len(plan.route) <= plan.lowering and not self._waited_for(plan, landed=False):
                    return
                leg = crew.legs[role].then(target)
                if self._clear(v, leg) and crew.command(v, "goto", target):
                    crew.legs[role] = leg
            return
        if t.heartbeats < plan.commanded_at + 2:
            return  # the last command may not show in its heartbeat yet
        if t.landed is LandedState.ON_GROUND:
            plan.commanded_at = t.heartbeats
            crew.command(v, "disarm")
            return
        if plan.landing:
            steady = crew.modes[role].steady()
            expected = v.flavour.landing_modes if plan.tries % 2 else (v.flavour.setpoint_mode,)
            if steady is None or steady in expected:
                return  # still landing, or no fresh evidence that it stopped
        elif not self._waited_for(plan, landed=True):
            return
        leg = crew.legs[role].then(plan.touchdown)
        if not self._clear(v, leg):
            return
        plan.tries += 1
        plan.commanded_at = t.heartbeats
        descend = plan.tries % 2 == 0
        if crew.command(v, "descend" if descend else "land", plan.touchdown if descend else None):
            crew.legs[role], plan.landing = leg, True

    def _waited_for(self, plan: Descent, landed: bool) -> bool:
        """Whether the vehicle ``plan`` lands after is down (with ``landed``; else: has no
        route left to fly), unreachable, or was waited for long enough."""
        if plan.after is None:
            return True
        other = next(o for o in self.crew.vehicles if self.crew.role(o) == plan.after)
        t, theirs = other.telemetry(), self.plans.get(plan.after)
        flown = is_down(t) if landed else theirs is None or not theirs.route or is_down(t)
        waited = self._clock.now() - self._start
        return flown or not t.heartbeat_ok or waited > self.patience_s
