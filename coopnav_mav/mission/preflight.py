"""Preflight checks: pure functions over a snapshot of what one vehicle reported (its last
messages as plain fields, the parameters read) -> a ``CheckResult`` per item, with an
explicit ``Status``. No MAVLink, clock or file here: ``mavlink/snapshot.py`` reads the
snapshot, ``mission/checkup.py`` runs the checks for ``coopnav check`` and ``coopnav run``;
docs/preflight.md says what each check reads and why."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

Fields = Mapping[str, Any]


class Status(StrEnum):
    """How one check came out: only FAIL keeps the vehicles on the ground."""

    PASS = "pass"
    WARN = "warn"
    FAIL = "fail"
    SKIPPED = "skipped"


@dataclass(frozen=True)
class Limits:
    """The thresholds (``[ground_station] preflight_*``) and the link-loss timeout."""

    min_fix_type: int = 3
    min_satellites: int = 6
    min_battery: float = 0.5
    heartbeat_timeout_s: float = 2.0


@dataclass(frozen=True)
class Snapshot:
    """What one vehicle reported before take-off, as plain data. ``messages``: message type
    -> its fields; ``params``: name -> value (None: not answered); ``planned``: the
    parameters the ground station will write before arming (they are what will be in
    force then); ``signing``: ``"off"``, ``"signed"`` or ``"unsigned"`` (we sign, it
    does not)."""

    autopilot: str
    heartbeat_age_s: float
    messages: Mapping[str, Fields] = field(default_factory=dict)
    params: Mapping[str, float | None] = field(default_factory=dict)
    planned: Mapping[str, float] = field(default_factory=dict)
    signing: str = "off"

    def param(self, name: str) -> float | None:
        """The value ``name`` will have at arming: planned, else as read."""
        return self.planned.get(name, self.params.get(name))


@dataclass(frozen=True)
class CheckResult:
    """One row of the table: the check's name, its status, what was read (``value``) and,
    unless it passed, why (the end of a sentence about the vehicle)."""

    name: str
    status: Status
    value: str
    reason: str = ""


GCS_FAILSAFE_OK = {
    "px4": {1, 2, 3},  # NAV_DLL_ACT: 1 Hold, 2 Return, 3 Land (0 off, 5 terminate, 6 disarm)
    "ardupilot": {1, 3, 4, 5, 6, 7},  # FS_GCS_ENABLE: RTL, SmartRTL, Land, ... (0 off, 2 old)
}
OFFBOARD_LOSS_OK = {0, 3, 4, 5}  # COM_OBL_RC_ACT: Position, Return, Land, Hold (no pilot modes)
FENCE_ACTION_OK = {
    "px4": {2, 3, 5},  # GF_ACTION: Hold, Return, Land (0 none, 1 warning, 4 terminate)
    "ardupilot": {1, 2, 3, 4, 5},  # FENCE_ACTION: RTL / Land, Land, SmartRTL, Brake (0 report)
}
MAX_FAILSAFE_TIMEOUT_S = 300.0
"""Longest link-loss timeout either autopilot takes (PX4 COM_DL_LOSS_T 300 s)."""
EKF_NEEDED = 0x01 | 0x02 | 0x04 | 0x10 | 0x20
"""Estimator flags needed: attitude, both velocities, absolute horizontal and vertical position."""
EKF_BAD = 0x80 | 0x400 | 0x8000
"""Constant position mode (no position aiding), uninitialised, GPS glitch."""
SYS_STATUS_ESTIMATOR = 0x1 | 0x2 | 0x4 | 0x8 | 0x20 | 0x200000
"""SYS_STATUS sensors the estimator rests on: gyro, accel, mag, baro, GPS, AHRS."""
SYS_STATUS_BATTERY = 0x2000000
HEALTH = "onboard_control_sensors_health"
FIX_NAMES = {0: "no GPS", 1: "no fix", 2: "2D fix", 3: "3D fix", 4: "DGPS", 5: "RTK float"}


def _result(name: str, problem: str, value: str, warn: bool = False) -> CheckResult:
    """PASS without a problem, else FAIL (WARN with ``warn``) naming it."""
    if not problem:
        return CheckResult(name, Status.PASS, value)
    return CheckResult(name, Status.WARN if warn else Status.FAIL, value, problem)


def _fmt(x: float | None, unit: str = "") -> str:
    return "no answer" if x is None else f"{x:g}{unit}"


def check_heartbeat(s: Snapshot, limits: Limits) -> CheckResult:
    """A live heartbeat from a PX4 or ArduPilot autopilot."""
    value = f"{s.autopilot}, last {s.heartbeat_age_s:.1f} s ago"
    late = s.heartbeat_age_s > limits.heartbeat_timeout_s
    return _result("heartbeat", "has not sent a heartbeat lately" if late else "", value)


def check_version(s: Snapshot, limits: Limits) -> CheckResult:
    """AUTOPILOT_VERSION's flight software version (unknown: a warning, not a refusal)."""
    msg = s.messages.get("AUTOPILOT_VERSION")
    if msg is None:
        return _result("autopilot_version", "did not answer AUTOPILOT_VERSION", "unknown", True)
    v = int(msg["flight_sw_version"])
    return _result("autopilot_version", "", f"{v >> 24 & 255}.{v >> 16 & 255}.{v >> 8 & 255}")


def check_gps(s: Snapshot, limits: Limits) -> CheckResult:
    """GPS_RAW_INT: at least ``min_fix_type`` and ``min_satellites``."""
    msg = s.messages.get("GPS_RAW_INT")
    if msg is None:
        return _result("gps", "sent no GPS_RAW_INT", "no report")
    fix, sats = int(msg["fix_type"]), int(msg["satellites_visible"])
    shown = "unknown" if sats == 255 else str(sats)
    value = f"{FIX_NAMES.get(fix, f'fix type {fix}')}, {shown} satellites"
    problems = []
    if fix < limits.min_fix_type:
        problems.append(f"fix type {fix} below {limits.min_fix_type}")
    if sats == 255 or sats < limits.min_satellites:
        problems.append(f"{shown} satellites, fewer than {limits.min_satellites}")
    why = f"has no good GPS fix ({' and '.join(problems)})" if problems else ""
    return _result("gps", why, value)


def check_estimator(s: Snapshot, limits: Limits) -> CheckResult:
    """The estimator's flags (ArduPilot EKF_STATUS_REPORT, PX4 ESTIMATOR_STATUS), else
    (PX4) the SYS_STATUS health of the sensors it rests on."""
    flags_msg = s.messages.get("EKF_STATUS_REPORT") or s.messages.get("ESTIMATOR_STATUS")
    if flags_msg is not None:
        flags = int(flags_msg["flags"])
        missing, bad = EKF_NEEDED & ~flags, EKF_BAD & flags
        value = f"flags 0x{flags:04x}"
        why = f"reports its estimator not ready (flags 0x{flags:04x}: missing 0x{missing:x}"
        why += f", bad 0x{bad:x})" if bad else ")"
        return _result("estimator", why if missing or bad else "", value)
    if s.autopilot == "ardupilot":
        return _result("estimator", "sent no EKF_STATUS_REPORT", "no report")
    sys = s.messages.get("SYS_STATUS")
    if sys is None:
        return _result("estimator", "sent no SYS_STATUS", "no report")
    on = int(sys["onboard_control_sensors_present"]) & int(sys["onboard_control_sensors_enabled"])
    unhealthy = on & SYS_STATUS_ESTIMATOR & ~int(sys[HEALTH])
    why = f"reports estimator sensors unhealthy (SYS_STATUS 0x{unhealthy:x})" if unhealthy else ""
    return _result("estimator", why, f"SYS_STATUS health 0x{int(sys[HEALTH]):x}")


def check_home(s: Snapshot, limits: Limits) -> CheckResult:
    """HOME_POSITION has come: the vehicle knows where home is."""
    msg = s.messages.get("HOME_POSITION")
    if msg is None:
        return _result("home", "has no home position (no HOME_POSITION)", "not set")
    return _result("home", "", f"{msg['latitude'] / 1e7:.6f}, {msg['longitude'] / 1e7:.6f}")


def check_battery(s: Snapshot, limits: Limits) -> CheckResult:
    """A battery is present (BATTERY_STATUS, or SYS_STATUS's battery sensor bit) and holds at
    least ``min_battery`` of its charge."""
    batt, sys = s.messages.get("BATTERY_STATUS"), s.messages.get("SYS_STATUS")
    present = batt is not None or (
        sys is not None and int(sys["onboard_control_sensors_present"]) & SYS_STATUS_BATTERY
    )
    if not present:
        return _result("battery", "reports no battery", "none")
    pct = int((batt or sys or {})["battery_remaining"])
    if pct < 0:
        return _result("battery", "does not report its battery's charge", "charge unknown")
    need = round(limits.min_battery * 100)
    why = f"has {pct} % battery, below the {need} % a take-off needs" if pct < need else ""
    return _result("battery", why, f"{pct} %")


def _failsafe(
    s: Snapshot, name: str, action: str, timeout: str | None, ok: Collection[int]
) -> CheckResult:
    """An action parameter among ``ok`` and its timeout in (0, MAX_FAILSAFE_TIMEOUT_S]."""
    what = name.replace("_", "-")
    a = s.param(action)
    t = s.param(timeout) if timeout else None
    value = f"{action} {_fmt(a)}" + (f", {timeout} {_fmt(t, ' s')}" if timeout else "")
    if any(n in s.planned for n in (action, timeout)):
        value += " (set before arming)"
    if unread := [n for n, x in ((action, a), (timeout, t)) if n and x is None]:
        return _result(name, f"did not answer {' or '.join(unread)}", value)
    if int(a or 0) not in ok:  # read: not None
        safe = ", ".join(map(str, sorted(ok)))
        return _result(name, f"has its {what} failsafe at {action} {_fmt(a)} (safe: {safe})", value)
    if t is not None and not 0 < t <= MAX_FAILSAFE_TIMEOUT_S:
        why = f"has its {what} failsafe timeout {timeout} {t:g} s, not in (0, 300] s"
        return _result(name, why, value)
    return _result(name, "", value)


def check_link_loss(s: Snapshot, limits: Limits) -> CheckResult:
    """The data-link (PX4) / GCS (ArduPilot) loss failsafe: enabled, acting in time."""
    if s.autopilot == "px4":
        return _failsafe(s, "link_loss", "NAV_DLL_ACT", "COM_DL_LOSS_T", GCS_FAILSAFE_OK["px4"])
    ok = GCS_FAILSAFE_OK["ardupilot"]
    return _failsafe(s, "link_loss", "FS_GCS_ENABLE", "FS_GCS_TIMEOUT", ok)


def check_offboard_loss(s: Snapshot, limits: Limits) -> CheckResult:
    """PX4's offboard-loss failsafe: no pilot mode (nobody holds the sticks), in time."""
    return _failsafe(s, "offboard_loss", "COM_OBL_RC_ACT", "COM_OF_LOSS_T", OFFBOARD_LOSS_OK)


def check_geofence(s: Snapshot, limits: Limits) -> CheckResult:
    """The geofence breach action stops or lands the vehicle (ArduPilot: fence enabled)."""
    if s.autopilot == "px4":
        return _failsafe(s, "geofence", "GF_ACTION", None, FENCE_ACTION_OK["px4"])
    enabled = s.param("FENCE_ENABLE")
    if enabled is None or int(enabled) == 0:
        value = f"FENCE_ENABLE {_fmt(enabled)}"
        return _result("geofence", f"has its fence off ({value})", value)
    r = _failsafe(s, "geofence", "FENCE_ACTION", None, FENCE_ACTION_OK["ardupilot"])
    return dataclasses.replace(r, value=f"FENCE_ENABLE {_fmt(enabled)}, {r.value}")


def check_battery_failsafe(s: Snapshot, limits: Limits) -> CheckResult:
    """The low-battery failsafe acts (off only warns: the SITLs ship it off, and which action
    suits the low vehicle is the operator's choice; terminate fails)."""
    name = "COM_LOW_BAT_ACT" if s.autopilot == "px4" else "BATT_FS_LOW_ACT"
    a = s.param(name)
    value = f"{name} {_fmt(a)}"
    if a is None:
        return _result("battery_failsafe", f"did not answer {name}", value)
    if int(a) == 5 and s.autopilot == "ardupilot":  # terminate
        return _result("battery_failsafe", f"has {name} 5, which stops the motors", value)
    why = f"has a low-battery failsafe that only warns ({value})" if not a else ""
    return _result("battery_failsafe", why, value, True)


def check_signing(s: Snapshot, limits: Limits) -> CheckResult:
    """MAVLink 2 signing: off, or a vehicle that does not sign (``require_signed = false``),
    warns: anyone on the link may command the vehicle, or pose as it."""
    if s.signing == "signed":
        return _result("signing", "", "signed")
    if s.signing == "unsigned":  # flown only with [ground_station] require_signed = false
        return _result("signing", "does not sign its messages", "unsigned", True)
    return _result("signing", "has MAVLink signing off (no signing key)", "off", True)


CHECKS: dict[str, Callable[[Snapshot, Limits], CheckResult]] = {
    "heartbeat": check_heartbeat,
    "autopilot_version": check_version,
    "gps": check_gps,
    "estimator": check_estimator,
    "home": check_home,
    "battery": check_battery,
    "link_loss": check_link_loss,
    "offboard_loss": check_offboard_loss,
    "geofence": check_geofence,
    "battery_failsafe": check_battery_failsafe,
    "signing": check_signing,
}
"""Every check by the name ``--skip-check`` takes, in table order."""
SETTLING = frozenset({"gps", "estimator", "home"})
"""Checks a booting autopilot passes by itself given time (a fix, a converged EKF)."""
PARAMS = {
    "px4": (
        *("NAV_DLL_ACT", "COM_DL_LOSS_T", "COM_OBL_RC_ACT", "COM_OF_LOSS_T"),
        *("GF_ACTION", "COM_LOW_BAT_ACT"),
    ),
    "ardupilot": (
        *("FS_GCS_ENABLE", "FS_GCS_TIMEOUT", "FENCE_ENABLE", "FENCE_ACTION"),
        "BATT_FS_LOW_ACT",
    ),
}
"""The parameters the checks read, per autopilot."""


def run_checks(s: Snapshot, limits: Limits, skip: Collection[str] = ()) -> list[CheckResult]:
    """Every check that applies to the snapshot's autopilot, in table order; a skipped one
    keeps what it read, with status SKIPPED."""
    out = []
    for name, check in CHECKS.items():
        if name == "offboard_loss" and s.autopilot != "px4":
            continue  # ArduPilot's GUIDED has no setpoint-loss failsafe for position targets
        r = check(s, limits)
        out.append(CheckResult(name, Status.SKIPPED, r.value, r.reason) if name in skip else r)
    return out


def failed(results: Collection[CheckResult]) -> list[CheckResult]:
    """The results that keep the vehicle on the ground."""
    return [r for r in results if r.status is Status.FAIL]


def worth_waiting(results: Collection[CheckResult]) -> bool:
    """Whether waiting may help: something failed, and all that failed may settle."""
    bad = failed(results)
    return bool(bad) and all(r.name in SETTLING for r in bad)
