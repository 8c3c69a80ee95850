"""Fault injection: lossy, late or dead links, denied or unanswered commands, silent vehicles,
bad telemetry, stray ACKs."""

from __future__ import annotations

import math
import random
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from mock_vehicles.dynamics import Vec3, add

T = TypeVar("T")

# Unsolicited ACKs (`stray_acks`): ACCEPTED for these in turn, 4 per simulated second.
STRAY_ACK_COMMANDS = (21, 400, 176)  # MAV_CMD_NAV_LAND, COMPONENT_ARM_DISARM, DO_SET_MODE
STRAY_ACK_PERIOD_S = 0.25


@dataclass
class Faults:
    """What goes wrong on one vehicle; all off by default and mutable while the fleet runs.

    Times are simulated seconds. `latency_s` is added in each direction. For the first
    `position_delay_s` the vehicle boots without a position estimate: no position messages,
    GPS and pre-arm health bits unhealthy, arming refused. The telemetry faults change what is
    reported, never where the vehicle is: `nan_position`, `position_offset` (north, east, down
    metres), `garbage_global`; `no_gps_fix`: GPS_RAW_INT says no fix and no satellites (the
    estimator flies on, as with an injected GPS failure). `battery_remaining`: the charge the
    battery boots with (a weak battery: 0.2). `silent_commands` are neither executed nor
    ACKed; `stray_acks` sends unsolicited ACCEPTED ACKs; `blackout_on_mode = (mode name,
    seconds)` starts a blackout whenever the vehicle enters that mode.
    """

    loss_in: float = 0.0
    loss_out: float = 0.0
    latency_s: float = 0.0
    blackout: tuple[float, float] | None = None
    deny_commands: set[int] = field(default_factory=set)
    no_heartbeat: bool = False
    position_delay_s: float = 0.0
    nan_position: bool = False
    position_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    garbage_global: bool = False
    silent_commands: set[int] = field(default_factory=set)
    stray_acks: bool = False
    blackout_on_mode: tuple[str, float] | None = None
    no_gps_fix: bool = False
    battery_remaining: float = 1.0
    _clock: Callable[[], float] | None = field(default=None, init=False, repr=False, compare=False)
    _stray_next: float = field(default=0.0, init=False, repr=False, compare=False)
    _stray_count: int = field(default=0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Reject probabilities and delays no link can have."""
        for name in ("loss_in", "loss_out"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"Faults.{name} must be a probability in [0, 1].")
        if self.latency_s < 0:
            raise ValueError("Faults.latency_s must not be negative.")
        if not self.position_delay_s >= 0:
            raise ValueError("Faults.position_delay_s must be a non-negative number of seconds.")
        if not 0.0 <= self.battery_remaining <= 1.0:
            raise ValueError("Faults.battery_remaining must be a fraction in [0, 1].")
        offset = tuple(self.position_offset)
        if len(offset) != 3 or not all(math.isfinite(c) for c in offset):
            raise ValueError("Faults.position_offset must be three finite metres (N, E, D).")
        if self.blackout_on_mode is not None:
            mode, seconds = self.blackout_on_mode
            if not isinstance(mode, str) or not seconds >= 0:
                raise ValueError("Faults.blackout_on_mode must be (mode name, seconds >= 0).")

    def attach_clock(self, clock: Callable[[], float]) -> None:
        """Read "now" (simulated seconds) from `clock`: the vehicle these faults belong to."""
        self._clock = clock

    def blackout_for(self, seconds: float) -> None:
        """Cut the link both ways for `seconds` of simulated time from now."""
        if self._clock is None:
            raise RuntimeError("blackout_for needs Faults attached to a vehicle.")
        now = self._clock()
        self.blackout = (now, now + seconds)

    def entering(self, mode_name: str) -> None:
        """The vehicle enters `mode_name`: start the blackout `blackout_on_mode` asks for."""
        if self.blackout_on_mode is not None and self.blackout_on_mode[0] == mode_name:
            self.blackout_for(self.blackout_on_mode[1])

    def reported(self, pos: Vec3) -> Vec3:
        """A local NED position as the telemetry reports it: moved by `position_offset`."""
        return add(pos, self.position_offset)

    def stray_ack_due(self, now: float) -> int | None:
        """The MAV_CMD of the unsolicited ACK to send now, if `stray_acks` wants one."""
        if not self.stray_acks:
            return None
        if now < self._stray_next:
            return None
        self._stray_next = now + STRAY_ACK_PERIOD_S
        self._stray_count += 1
        return STRAY_ACK_COMMANDS[self._stray_count % len(STRAY_ACK_COMMANDS)]

    def in_blackout(self, now: float) -> bool:
        """Whether the link is cut at simulated time `now`."""
        return self.blackout is not None and self.blackout[0] <= now < self.blackout[1]


class DelayLine(Generic[T]):
    """FIFO that holds items until their release time (constant latency keeps it ordered)."""

    def __init__(self) -> None:
        """Start empty."""
        self._items: deque[tuple[float, T]] = deque()

    def push(self, release: float, item: T) -> None:
        """Hold `item` until simulated time `release`."""
        self._items.append((release, item))

    def pop_due(self, now: float) -> Iterator[T]:
        """Yield, in order, every item whose release time has come."""
        while self._items and self._items[0][0] <= now:
            yield self._items.popleft()[1]


def dropped(probability: float, rng: random.Random) -> bool:
    """Whether a packet is lost on a link with this loss probability."""
    return probability > 0.0 and rng.random() < probability
