"""The safety layer at the vehicle boundary: which telemetry is believed, which setpoints leave.

Every position sample a vehicle sends passes :meth:`TelemetryGuard.admit` before anything
else (the link's state, MAVSDK, the mission) sees it; every setpoint the ground station
sends passes :func:`setpoint_refusal` against its vehicle's ``Fence`` (the box itself is
pure geometry, ``coopnav_mav.geometry``). Both are plain functions of the message and a
little per-vehicle state, so one rule serves the pymavlink and the MAVSDK backends alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from coopnav_mav.geometry import Fence, Geodetic, Ned, ned_offset

POSITION_TYPES = ("LOCAL_POSITION_NED", "GLOBAL_POSITION_INT")
SETPOINT_TYPES = ("SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT")
POSITION_IGNORED = (
    mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
)
"""type_mask bits that mark a setpoint's position fields unused."""

MAX_JUMP_WINDOW_S = 1.0
"""Longest gap (vehicle seconds) a position may have moved over since the last valid
sample: past it the allowed jump stops growing, so a forged offset is never accepted just
because enough time went by."""


@dataclass(frozen=True)
class Plausibility:
    """How far a vehicle can move between two samples: ``max_speed_m_s`` times the gap (in
    vehicle seconds, capped at :data:`MAX_JUMP_WINDOW_S`) plus ``margin_m``."""

    max_speed_m_s: float = 15.0
    margin_m: float = 3.0

    def allowed_m(self, gap_s: float) -> float:
        """The largest believable displacement after ``gap_s`` vehicle seconds."""
        return self.margin_m + self.max_speed_m_s * min(max(gap_s, 0.0), MAX_JUMP_WINDOW_S)


@dataclass
class GuardState:
    """The last believed position of one vehicle and what was dropped since."""

    local: Ned | None = None
    local_at: float = -math.inf
    glob: Geodetic | None = None
    glob_at: float = -math.inf
    rejected: int = 0
    last_reason: str | None = None
    reasons: dict[str, int] = field(default_factory=dict)


class TelemetryGuard:
    """Drops position samples that are non-finite, out of range or physically implausible.

    ``time_scale`` converts the wall seconds between samples into vehicle seconds (a SITL
    or mock running ``time_scale`` times faster than real time).
    """

    def __init__(self, plausibility: Plausibility, time_scale: float = 1.0) -> None:
        self.plausibility = plausibility
        self.time_scale = time_scale
        self._states: dict[int, GuardState] = {}

    def state(self, sysid: int) -> GuardState:
        """The guard's record of ``sysid`` (created empty)."""
        return self._states.setdefault(sysid, GuardState())

    def admit(self, sysid: int, msg: Any, now: float, armed: bool = True) -> bool:
        """Whether ``msg`` (any message; only positions are judged) may be believed; a
        rejection is counted with its reason. ``now`` is wall time (monotonic seconds).
        Jumps count only while the vehicle is ``armed``: on the ground an estimator that
        converges or a GPS that gets its fix moves the position at once, and the ground
        station checks where each vehicle stands before take-off (the mission fence)."""
        kind = msg.get_type()
        if kind not in POSITION_TYPES:
            return True
        s = self.state(sysid)
        judge = self._judge_local if kind == "LOCAL_POSITION_NED" else self._judge_global
        reason = judge(s, msg, now, armed)
        if reason is None:
            return True
        s.rejected += 1
        s.last_reason = f"{kind}: {reason}"
        s.reasons[reason] = s.reasons.get(reason, 0) + 1
        return False

    def _gap(self, since: float, now: float) -> float:
        return (now - since) * self.time_scale

    def _judge_local(self, s: GuardState, msg: Any, now: float, armed: bool) -> str | None:
        values = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz)
        if not all(math.isfinite(v) for v in values):
            return "non-finite field"
        here = Ned(msg.x, msg.y, msg.z)
        if armed and s.local is not None:
            jump = here.distance(s.local)
            if jump > self.plausibility.allowed_m(self._gap(s.local_at, now)):
                return f"jump of {jump:.1f} m"
        s.local, s.local_at = here, now
        return None

    def _judge_global(self, s: GuardState, msg: Any, now: float, armed: bool) -> str | None:
        if msg.lat == 0 and msg.lon == 0:
            return "no fix (latitude = longitude = 0)"  # ArduPilot, before its GPS fix
        lat, lon, alt = msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0 and -1e3 <= alt <= 1e5):
            return "latitude, longitude or altitude out of range"
        here = Geodetic(lat, lon, alt)
        if armed and s.glob is not None:
            d = ned_offset(s.glob, here)
            jump = math.sqrt(d.north**2 + d.east**2 + d.down**2)
            if jump > self.plausibility.allowed_m(self._gap(s.glob_at, now)):
                return f"jump of {jump:.1f} m"
        s.glob, s.glob_at = here, now
        return None


def setpoint_refusal(fence: Fence, msg: Any) -> str | None:
    """Why the setpoint ``msg`` must not be sent (None: it may). Only local-NED position
    setpoints with finite fields inside ``fence`` pass; global setpoints are never sent by
    the ground station."""
    if msg.get_type() != "SET_POSITION_TARGET_LOCAL_NED":
        return "global setpoints are not used by the ground station"
    fields = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz, msg.afx, msg.afy, msg.afz)
    if not all(math.isfinite(v) for v in fields):
        return "a non-finite field"
    if msg.type_mask & POSITION_IGNORED == POSITION_IGNORED:
        return None  # velocity or acceleration only: finite is all a box can say
    p = Ned(msg.x, msg.y, msg.z)
    if not fence.contains(p):
        return f"target [{p.north:.1f}, {p.east:.1f}, {p.down:.1f}] lies outside the mission fence"
    return None
