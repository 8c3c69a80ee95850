"""Fault injection: lossy, late or dead links, denied commands, silent vehicles."""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass
class Faults:
    """What goes wrong on one vehicle; all off by default and mutable while the fleet runs.

    Times are simulated seconds. `latency_s` is added in each direction. For the first
    `position_delay_s` the vehicle boots without a position estimate: no position messages,
    GPS and pre-arm health bits unhealthy, arming refused.
    """

    loss_in: float = 0.0
    loss_out: float = 0.0
    latency_s: float = 0.0
    blackout: tuple[float, float] | None = None
    deny_commands: set[int] = field(default_factory=set)
    no_heartbeat: bool = False
    position_delay_s: float = 0.0
    _clock: Callable[[], float] | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Reject probabilities and delays no link can have."""
        for name in ("loss_in", "loss_out"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"Faults.{name} must be a probability in [0, 1].")
        if self.latency_s < 0:
            raise ValueError("Faults.latency_s must not be negative.")
        if not self.position_delay_s >= 0:
            raise ValueError("Faults.position_delay_s must be a non-negative number of seconds.")

    def blackout_for(self, seconds: float) -> None:
        """Cut the link both ways for `seconds` of simulated time from now."""
        if self._clock is None:
            raise RuntimeError("blackout_for needs Faults attached to a vehicle.")
        now = self._clock()
        self.blackout = (now, now + seconds)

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
