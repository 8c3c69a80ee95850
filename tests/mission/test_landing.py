"""The landing state machine with fake vehicles and an injected clock: who lands first,
where, on what evidence it re-commands, and that the two never come within the
separation, in milliseconds and with no sockets."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fake_team import SimClock

from coopnav_mav.logs import VehicleOutcome
from coopnav_mav.mavlink.flavour import PX4
from coopnav_mav.mavlink.types import LandedState, Ned, Telemetry
from coopnav_mav.mission.landing import Descent, Landing, ModeWatch
from coopnav_mav.mission.separation import Leg, Separation

RULE = Separation(vertical_m=3.0, horizontal_m=4.0)
STEP_M = 0.5
"""How far a fake vehicle moves per tick (and descends in LAND)."""


@dataclass(eq=False)
class FakeVehicle:
    """A vehicle that flies toward its setpoint in OFFBOARD, comes down in LAND, and sends one
    heartbeat a tick; positions are in the mission frame (its local frame is the same)."""

    name: str
    position: Ned
    mode: str = "OFFBOARD"
    armed: bool = True
    link: bool = True
    refuses: set[str] = field(default_factory=set)
    target: Ned | None = None
    heartbeats: int = 0
    forged: list[int] = field(default_factory=list)
    """Heartbeat counts at which one forged heartbeat shows OFFBOARD."""
    flavour = PX4

    @property
    def on_ground(self) -> bool:
        return self.position.down >= 0.0

    def telemetry(self) -> Telemetry:
        mode = "OFFBOARD" if self.heartbeats in self.forged else self.mode
        return Telemetry(
            self.position,
            None,
            self.armed,
            mode,
            LandedState.ON_GROUND if self.on_ground else LandedState.IN_AIR,
            self.link,
            True,
            heartbeat_ok=self.link,
            heartbeats=self.heartbeats,
        )

    def tick(self) -> None:
        self.heartbeats += 1
        p = self.position
        if self.mode == "LAND" and not self.on_ground:
            self.position = Ned(p.north, p.east, min(0.0, p.down + STEP_M))
        elif self.mode == "OFFBOARD" and self.target is not None:
            d = p.distance(self.target)
            f = 1.0 if d <= STEP_M else STEP_M / d
            self.position = Ned(
                *(a + f * (b - a) for a, b in zip(p.to_list(), self.target.to_list(), strict=True))
            )


class FakeCrew:
    """What the landing asks of the mission manager, over fake vehicles."""

    def __init__(self, clock: SimClock, *vehicles: FakeVehicle) -> None:
        self._vehicles = vehicles
        self.separation = RULE
        self.legs = {v.name: Leg.at(v.position) for v in vehicles}
        self.modes = {v.name: ModeWatch(1.0, clock) for v in vehicles}
        self.outcome: dict[str, VehicleOutcome] = {}
        self.events: list[tuple[str, str | None]] = []
        self.closest = math.inf

    @property
    def vehicles(self) -> tuple[FakeVehicle, ...]:
        return self._vehicles

    def role(self, v) -> str:
        return v.name

    def event(self, name, vehicle=None, **detail) -> None:
        self.events.append((name, vehicle.name if vehicle else None))

    def observe_vehicles(self) -> None:
        for v in self._vehicles:
            t = v.telemetry()
            self.modes[v.name].observe(t.mode, t.heartbeats)
        a, b = (v.position for v in self._vehicles)
        if not (self._vehicles[0].on_ground and self._vehicles[1].on_ground):
            self.closest = min(self.closest, a.distance(b))

    def mission_position(self, v):
        return v.position

    def to_local(self, v, point):
        return point

    def command(self, v, action, target=None) -> bool:
        if action in v.refuses:
            self.event("refused", v)
            return False
        if target is not None:
            v.target, v.mode = target, "OFFBOARD"
        elif action == "land":
            v.mode = "LAND"
        elif action == "disarm":
            v.armed = False
        self.modes[v.name].commanded(v.heartbeats)
        self.event(action, v)
        return True

    def altitude_of(self, v, t):
        return -v.position.down


def at(n: float, e: float, alt: float) -> Ned:
    return Ned(n, e, -alt)


def stacked(clock, **faults):
    """The two vehicles over one cell, the low at 2 m and the high at 10 m; their crew and a
    landing that puts the high one down 4 m east, after the low one."""
    low = FakeVehicle("low", at(0, 0, 2), **faults.get("low", {}))
    high = FakeVehicle("high", at(0, 0, 10), **faults.get("high", {}))
    crew = FakeCrew(clock, low, high)
    plans = {
        "low": Descent([], at(0, 0, 0)),
        "high": Descent([at(0, 4, 10)], at(0, 4, 0), after="low"),
    }
    return low, high, crew, Landing(crew, plans, acceptance_m=0.3, patience_s=30.0, clock=clock)


def fly(landing, clock, *vehicles, ticks=400) -> int:
    """Run the landing tick by tick (0.1 s of the clock each) until both are down; ticks."""
    for n in range(ticks):
        if landing.settle():
            return n
        clock.t += 0.1
        for v in vehicles:
            v.tick()
    raise AssertionError("the landing did not end")


def test_the_low_vehicle_lands_first_and_the_high_one_beside_it_never_closer_than_the_rule():
    clock = SimClock()
    low, high, crew, landing = stacked(clock)
    fly(landing, clock, low, high)
    assert crew.events.index(("landed", "low")) < crew.events.index(("land", "high"))
    assert (
        math.hypot(low.position.north - high.position.north, low.position.east - high.position.east)
        >= 4.0
    )
    assert crew.closest >= 3.0
    assert crew.outcome == {"low": VehicleOutcome("down"), "high": VehicleOutcome("down")}


def test_a_refused_land_becomes_a_descent_on_the_setpoint_where_the_vehicle_is():
    clock = SimClock()
    low, high, crew, landing = stacked(clock, low={"refuses": {"land"}})
    fly(landing, clock, low, high)
    mine = [e for e, v in crew.events if v == "low"]
    assert mine[:2] == ["refused", "descend"]
    assert low.position.north == 0 and low.position.east == 0  # came down in place
    assert crew.closest >= 3.0


def test_one_forged_heartbeat_during_the_landing_is_not_a_reason_to_command_again():
    clock = SimClock()
    low, high, crew, landing = stacked(clock, low={"forged": [3]})
    fly(landing, clock, low, high)
    assert [e for e, v in crew.events if v == "low"].count("land") == 1
    assert ("descend", "low") not in crew.events


def test_a_vehicle_that_steadily_left_land_is_commanded_again():
    clock = SimClock()
    low, high, crew, landing = stacked(clock)
    for _ in range(3):
        landing.settle()
        clock.t += 0.1
        low.tick()
        high.tick()
    assert ("land", "low") in crew.events
    low.mode = "LOITER"  # a pilot or a failsafe took it out of LAND, for good
    fly(landing, clock, low, high)
    assert ("descend", "low") in crew.events
    assert crew.closest >= 3.0


def test_the_high_vehicle_waits_for_the_low_one_but_not_for_one_without_link():
    clock = SimClock()
    low, high, crew, landing = stacked(clock, low={"refuses": {"land", "descend"}})
    for _ in range(100):  # 10 s: the low one hovers, the high one waits aside
        landing.settle()
        clock.t += 0.1
        high.tick()
    assert ("land", "high") not in crew.events
    assert high.position.distance(at(0, 4, 10)) <= 0.3
    low.link = False  # gone: its own failsafe is its business, the high one may land apart
    landing.settle()
    assert ("land", "high") in crew.events
    assert crew.closest >= 3.0


def test_a_touchdown_that_would_not_be_apart_waits():
    clock = SimClock()
    low = FakeVehicle("low", at(0, 0, 2), refuses={"land", "descend"})
    high = FakeVehicle("high", at(0, 0, 10))
    crew = FakeCrew(clock, low, high)
    plans = {"low": Descent([], at(0, 0, 0)), "high": Descent([], at(0, 1, 0), after="low")}
    landing = Landing(crew, plans, acceptance_m=0.3, patience_s=1.0, clock=clock)
    for _ in range(100):  # past its patience: still not over a vehicle in the air
        landing.settle()
        clock.t += 0.1
        high.tick()
    assert not [e for e, v in crew.events if v == "high"]
    assert high.position == at(0, 0, 10)
