"""The ranges a config's numbers must lie in, and the ``ConfigError`` every bad input raises."""

from __future__ import annotations

import math
from dataclasses import dataclass

from coopnav_mav.errors import UserError

MAX_MAP_SIDE = 1024
"""Longest map side in cells: a 1024 x 1024 map (the largest benchmarked) takes about
0.5 GB to load and check; 2048 x 2048 already 1.7 GB."""


class ConfigError(UserError):
    """A mission config that cannot be used; the message is one sentence for the user."""


@dataclass(frozen=True)
class Range:
    """The values a numeric field may take: finite, ``low`` .. ``high`` (each end included
    unless ``*_open``), an ``int`` when ``integer``; None only when ``optional``."""

    low: float
    high: float
    """May be ``math.inf``: no upper bound (for integers, which are always finite)."""
    integer: bool = False
    low_open: bool = False
    high_open: bool = False
    optional: bool = False
    label: str = ""
    """Names one component of a list field (``home``'s latitude, say)."""
    note: str = ""
    """Why the range is what it is, when the bounds alone do not say."""

    def contains(self, value: object) -> bool:
        """Whether ``value`` is a number of the right kind inside the range."""
        if isinstance(value, bool) or not isinstance(value, int if self.integer else int | float):
            return False
        if not (self.integer or math.isfinite(value)):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def describe(self) -> str:
        """``an integer >= 1``, ``a finite number > 0 and <= 86400``, ..."""
        kind = "an integer" if self.integer else "a finite number"
        text = f"{kind} {'>' if self.low_open else '>='} {fmt_number(self.low)}"
        if math.isfinite(self.high):
            text += f" and {'<' if self.high_open else '<='} {fmt_number(self.high)}"
        return text + self.note

    def check(self, value: object, name: str) -> None:
        """Raise ConfigError naming ``name`` unless ``value`` fits (or is an allowed None)."""
        if value is None and self.optional:
            return
        if not self.contains(value):
            raise ConfigError(f"{name} must be {self.describe()}, not {value!r}")


def fmt_number(x: float) -> str:
    """A finite number as a user would write it: ``120``, ``0.3``, ``2000000000``
    (rounded to 6 decimals, so float noise does not show)."""
    x = round(x, 6)
    return str(int(x)) if x == int(x) and abs(x) < 1e15 else f"{x:g}"


SECONDS = Range(0, 86400, low_open=True)
"""A timeout or grace period: more than nothing, at most a day."""
METRES = Range(0, 10000, low_open=True)
"""A distance or altitude: more than nothing, at most 10 km."""
MAP_SIDE = Range(
    1, MAX_MAP_SIDE, integer=True, note=f" (maps are at most {MAX_MAP_SIDE} x {MAX_MAP_SIDE} cells)"
)
SPEED = Range(0, 100, low_open=True)
SYSID = Range(1, 255, integer=True)
CELLS = Range(1, math.inf, integer=True)
"""A count of cells (a radius of view, a run of free cells): any beyond the map's longest
side acts as that side, so there is no upper bound (a flight's radius has the ceiling)."""
LATITUDE = Range(-89, 89, label="latitude", note=" (at a pole north and east have no direction)")
"""Where a map or a home may lie: off the poles, where local north and east are defined."""
