"""Time as the ground station waits on it: the wall clock in flight, a test's own clock
in unit tests (which then wait in microseconds, the fake vehicles moving as it ticks)."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """A monotonic clock that can be waited on."""

    def now(self) -> float:
        """Seconds since an arbitrary start; never goes back."""

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass."""


class WallClock:
    """``time.monotonic`` and ``time.sleep``: the clock every flight runs on."""

    def now(self) -> float:
        """Monotonic wall seconds."""
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        """Block the calling thread for ``seconds``."""
        time.sleep(seconds)


WALL = WallClock()
"""The one wall clock (the default of every wait)."""
