"""Geofence geometry: whether a local NED position breaks the fence items and limits."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.dynamics import Home, Vec3

POLYGON_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
POLYGON_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
CIRCLE_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
CIRCLE_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION


@dataclass(frozen=True)
class Limits:
    """Fence limits besides the items: the highest altitude above home and the largest
    horizontal distance from home, metres (None: no such limit)."""

    max_alt: float | None = None
    max_distance: float | None = None


KINDS = ("alt", "distance", "zones")  # the fences `breached` names, in ArduPilot's order


def breached(
    pos: Vec3, home: Home, items: Sequence[Any], limits: Limits, zones: bool
) -> frozenset[str]:
    """Which fences `pos` (local NED from `home`) breaks (empty: none): "alt" above
    `max_alt`, "distance" farther than `max_distance`, "zones" (when `zones`) inside no
    inclusion zone while there are some, or inside an exclusion zone. Polygons are runs of
    vertex items of param1 vertices."""
    out = set()
    if limits.max_alt is not None and -pos[2] > limits.max_alt:
        out.add("alt")
    if limits.max_distance is not None and math.hypot(pos[0], pos[1]) > limits.max_distance:
        out.add("distance")
    if zones and _outside_zones(pos, home, items):
        out.add("zones")
    return frozenset(out)


def describe(kinds: frozenset[str], names: dict[str, str]) -> str:
    """ArduPilot's words for a set of fences: "Max Alt fence", "Max Alt and Circle fences"."""
    words = [names[kind] for kind in KINDS if kind in kinds]
    listed = words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]
    return f"{listed} fence" + ("s" if len(words) > 1 else "")


def _outside_zones(pos: Vec3, home: Home, items: Sequence[Any]) -> bool:
    """Inside an exclusion zone, or inside no inclusion zone while there are some."""
    inclusions, inside_any = 0, False
    for command, shape in _zones(items, home):
        inside = _inside(pos, shape)
        if command in (CIRCLE_EXCLUSION, POLYGON_EXCLUSION) and inside:
            return True
        if command in (CIRCLE_INCLUSION, POLYGON_INCLUSION):
            inclusions += 1
            inside_any |= inside
    return inclusions > 0 and not inside_any


def _zones(items: Sequence[Any], home: Home) -> list[tuple[int, Any]]:
    """(command, circle (north, east, radius) or polygon [(north, east), ...]) per zone."""
    zones: list[tuple[int, Any]] = []
    i = 0
    while i < len(items):
        item = items[i]
        n, e, _ = home.to_local(item.x / 1e7, item.y / 1e7, home.alt)
        if item.command in (CIRCLE_INCLUSION, CIRCLE_EXCLUSION):
            zones.append((item.command, (n, e, item.params[0])))
            i += 1
        elif item.command in (POLYGON_INCLUSION, POLYGON_EXCLUSION):
            count = max(int(item.params[0]), 1)
            run = items[i : i + count]
            vertices = [home.to_local(v.x / 1e7, v.y / 1e7, home.alt)[:2] for v in run]
            zones.append((item.command, vertices))
            i += count
        else:  # return points and anything else bound nothing
            i += 1
    return zones


def _inside(pos: Vec3, shape: Any) -> bool:
    n, e = pos[0], pos[1]
    if isinstance(shape, tuple):
        cn, ce, radius = shape
        return math.hypot(n - cn, e - ce) <= radius
    inside = False  # even-odd ray casting along east
    for (n1, e1), (n2, e2) in zip(shape, shape[1:] + shape[:1], strict=True):
        if (n1 > n) != (n2 > n) and e < e1 + (n - n1) * (e2 - e1) / (n2 - n1):
            inside = not inside
    return inside
