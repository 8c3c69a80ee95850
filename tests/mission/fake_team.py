"""Fake vehicles on a test's own clock, for the mission manager's unit tests: every wait of
the manager sleeps on ``SimClock``, which moves the vehicles on by that much, so a whole
mission flies in a fraction of a wall second, with no sockets and the same way every time.

A fake flies straight to its setpoint in the setpoint mode, holds in any other mode, comes
down in LAND (and disarms on the ground, as both autopilots do) and sends ten heartbeats a
second; its local frame is the mission frame (both share one geodetic origin)."""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

from coopnav_mav.geometry import Fence, Geodetic
from coopnav_mav.mavlink.flavour import PX4, Flavour
from coopnav_mav.mavlink.types import (
    CommandResult,
    LandedState,
    LinkReport,
    Ned,
    Telemetry,
    VehicleError,
)

ORIGIN = Geodetic(47.0, 8.0, 400.0)
HEARTBEAT_S = 0.1
SPEED_M_S = 40.0
"""How fast a fake flies (and climbs, and comes down in LAND)."""


class SimClock:
    """Time that passes only when the manager waits: ``sleep`` moves the fake vehicles on
    and runs what was scheduled for the time it reaches."""

    def __init__(self) -> None:
        self.t = 0.0
        self.vehicles: list[FakeVehicle] = []
        self._due: list[tuple[float, int, Callable[[], object]]] = []
        self._order = itertools.count()

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += seconds
        for v in self.vehicles:
            v.tick(seconds)
        while self._due and self._due[0][0] <= self.t:
            heapq.heappop(self._due)[2]()

    def after(self, seconds: float, action: Callable[[], object]) -> None:
        """Run ``action`` once ``seconds`` more have passed."""
        heapq.heappush(self._due, (self.t + seconds, next(self._order), action))


@dataclass(eq=False)
class FakeVehicle:
    """One fake multirotor; ``refuses`` names the commands it denies, ``silent`` stops its
    heartbeats and telemetry, ``bug`` is reported as an internal error of its link."""

    name: str
    clock: SimClock
    position: Ned
    flavour: Flavour = PX4
    time_scale: float = 1.0
    url: str = "fake:"
    sysid: int = 1
    mode: str = "POSCTL"
    armed: bool = False
    silent: bool = False
    bug: str | None = None
    charge: float = 1.0
    drain_per_s: float = 0.0
    """How much of its charge it uses a second while armed."""
    land_m_s: float = SPEED_M_S
    """How fast it comes down in LAND."""
    clock_rate: float = 1.0
    """How fast its own clock runs against the test's (a simulator behind its speedup)."""
    broken_reads: int = 0
    """Telemetry reads still to raise (a bug below the manager)."""
    refuses: set[str] = field(default_factory=set)
    target: Ned | None = None
    heartbeats: int = 0
    commands: list[str] = field(default_factory=list)
    fence: Fence | None = None
    coast_s: float = 0.0
    """How long it keeps its speed after LAND (a braking distance of speed x coast_s)."""
    velocity: Ned = field(default_factory=lambda: Ned(0.0, 0.0, 0.0))
    _beat_s: float = 0.0

    def __post_init__(self) -> None:
        self.clock.vehicles.append(self)

    @property
    def on_ground(self) -> bool:
        return self.position.down >= 0.0

    def tick(self, dt: float) -> None:
        """Fly ``dt`` seconds on."""
        self._beat_s += dt
        if not self.silent:
            while self._beat_s >= HEARTBEAT_S:
                self._beat_s -= HEARTBEAT_S
                self.heartbeats += 1
        p, reach = self.position, SPEED_M_S * dt
        if not self.armed:
            return
        self.charge = max(0.0, self.charge - self.drain_per_s * dt)
        if self.mode == "LAND":
            self.position = Ned(p.north, p.east, min(0.0, p.down + self.land_m_s * dt))
            if self.on_ground:
                self.armed = False
        elif self.mode == self.flavour.setpoint_mode and self.target is not None:
            d = p.distance(self.target)
            f = 1.0 if d <= reach else reach / d
            self.position = Ned(
                *(a + f * (b - a) for a, b in zip(p.to_list(), self.target.to_list(), strict=True))
            )
        moved = self.position
        self.velocity = Ned((moved.north - p.north) / dt, (moved.east - p.east) / dt, 0.0)

    # -- the Vehicle protocol --------------------------------------------------------------
    def telemetry(self) -> Telemetry:
        if self.broken_reads:
            self.broken_reads -= 1
            raise RuntimeError(f"a bug reading the {self.name} vehicle's telemetry")
        landed = LandedState.ON_GROUND if self.on_ground else LandedState.IN_AIR
        reason = "no heartbeat" if self.silent else None
        return Telemetry(
            self.position,
            ORIGIN,
            self.armed,
            self.mode,
            landed,
            not self.silent,
            True,
            heartbeat_ok=not self.silent,
            heartbeats=self.heartbeats,
            stale_reason=reason,
        )

    def clock_s(self) -> float | None:
        return self.clock.t * self.clock_rate

    def battery(self) -> float | None:
        return int(self.charge * 100) / 100  # whole percents, as the autopilots report

    def link_report(self) -> LinkReport:
        return LinkReport(0, None, 0, None, 0, frozenset(), internal_error=self.bug)

    def set_fence(self, fence: Fence) -> None:
        self.fence = fence

    def _obey(self, action: str) -> None:
        self.commands.append(action)
        if action in self.refuses or self.silent:
            raise VehicleError(f"the {self.name} vehicle denied {action}")

    def prepare_to_arm(self) -> None:
        self.mode = self.flavour.arming_mode

    def arm(self) -> CommandResult:
        if "arm" in self.refuses:
            return CommandResult.DENIED
        self.armed = True
        return CommandResult.ACCEPTED

    def takeoff(self, altitude_m: float) -> None:
        self._obey("takeoff")
        p = self.position
        self.target, self.mode = (
            Ned(p.north, p.east, p.down - altitude_m),
            self.flavour.setpoint_mode,
        )

    def set_target(self, target: Ned, velocity: Ned | None = None) -> None:
        if self.fence is not None and not self.fence.contains(target):
            raise AssertionError(f"a setpoint outside the fence: {target}")
        self.target = target

    def resume(self) -> None:
        self._obey("resume")
        self.mode = self.flavour.setpoint_mode

    def hold(self) -> None:
        self.target = self.position

    def land(self) -> None:
        self._obey("land")
        self.mode = "LAND"
        p, v = self.position, self.velocity
        self.position = Ned(
            p.north + v.north * self.coast_s, p.east + v.east * self.coast_s, p.down
        )

    def return_to_launch(self) -> None:
        raise AssertionError("the ground station never sends RTL")

    def disarm(self) -> None:
        self._obey("disarm")
        if self.on_ground:
            self.armed = False

    def close(self) -> None:
        pass


def fake_team(clock: SimClock, apart_m: float = 6.0) -> tuple[FakeVehicle, FakeVehicle]:
    """The low vehicle on the start cell, the high one ``apart_m`` east of it, on the ground."""
    low = FakeVehicle("low", clock, Ned(0.0, 0.0, 0.0), sysid=1)
    high = FakeVehicle("high", clock, Ned(0.0, apart_m, 0.0), sysid=2)
    return low, high
