"""Run the preflight checks (``mission/preflight.py``) on the vehicles of a run: what the
ground station will write before arming counts as in force, checks that settle by
themselves are waited for, and each vehicle's results become a ``preflight`` event."""

from __future__ import annotations

import time
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import asdict, dataclass

from coopnav_mav.config import MissionConfig
from coopnav_mav.logs import EventRecord, MissionLog
from coopnav_mav.mavlink import Autopilot, flavour_of
from coopnav_mav.mavlink.snapshot import Reading
from coopnav_mav.mission.exits import RunError
from coopnav_mav.mission.preflight import (
    PARAMS,
    CheckResult,
    Limits,
    Snapshot,
    Status,
    failed,
    run_checks,
    worth_waiting,
)


@dataclass(frozen=True)
class Probe:
    """What reads one vehicle for the checks: ``read(param_names)``, its autopilot, how fast
    its clock runs, and who it is in a sentence (``the low vehicle (sysid 1 at URL)``)."""

    read: Callable[[Iterable[str]], Reading]
    autopilot: Autopilot
    time_scale: float
    who: str


def planned_params(config: MissionConfig, role: str, probe: Probe) -> dict[str, float]:
    """The parameters the ground station writes before arming (``configure_failsafes``,
    ``autopilot_fence``): their values, not the ones read, are in force at take-off. The
    return altitudes depend on the frames, not known yet; they are no check's business."""
    gs, flavour = config.ground_station, flavour_of(probe.autopilot)
    out: dict[str, float] = {}
    if gs.configure_failsafes:
        after_s = (gs.link_loss_timeout_s + gs.link_grace_s) * probe.time_scale
        out |= {n: v for n, v, _ in flavour.separation_failsafes(role, 0.0, after_s)}
    if gs.autopilot_fence:
        out |= {n: v for n, v, _ in flavour.fence_params(gs.max_altitude_m)}
    return out


def limits_of(config: MissionConfig) -> Limits:
    """The thresholds of ``[ground_station]``."""
    gs = config.ground_station
    return Limits(
        gs.preflight_min_fix_type,
        gs.preflight_min_satellites,
        gs.preflight_min_battery,
        gs.link_loss_timeout_s,
    )


def check_vehicle(
    config: MissionConfig, role: str, probe: Probe, skip: Collection[str], deadline: float
) -> list[CheckResult]:
    """The checks of one vehicle, read again (about once a second of its time) while all
    that fails may settle by itself (GPS fix, estimator, home), up to ``deadline``
    (monotonic s)."""
    autopilot = str(probe.autopilot)
    names, planned = PARAMS[autopilot], planned_params(config, role, probe)
    while True:
        r = probe.read(names)
        snap = Snapshot(autopilot, r.heartbeat_age_s, r.messages, r.params, planned, r.signing)
        results = run_checks(snap, limits_of(config), skip)
        left = deadline - time.monotonic()
        if not worth_waiting(results) or left <= 0:
            return results
        time.sleep(min(left, 1.0 / probe.time_scale))


def check_all(
    config: MissionConfig, probes: Mapping[str, Probe], skip: Collection[str] = ()
) -> dict[str, list[CheckResult]]:
    """Every vehicle's checks, the settling ones waited for up to ``[ground_station]
    preflight_timeout_s`` from now, for all vehicles together."""
    deadline = time.monotonic() + config.ground_station.preflight_timeout_s
    return {role: check_vehicle(config, role, p, skip, deadline) for role, p in probes.items()}


def as_json(r: CheckResult) -> dict[str, str]:
    """One result as JSON fields (the ``preflight`` event's, ``coopnav check --json``'s)."""
    return asdict(r) | {"status": str(r.status)}


def preflight_event(role: str, results: Collection[CheckResult]) -> EventRecord:
    """The ``preflight`` event of one vehicle: every check's result, and the skipped ones."""
    return EventRecord(
        event="preflight",
        vehicle=role,
        detail={
            "passed": not failed(results),
            "checks": [as_json(r) for r in results],
            "skipped": [r.name for r in results if r.status is Status.SKIPPED],
        },
    )


def refusal(who: str, results: Iterable[CheckResult]) -> list[str]:
    """One sentence per failed check of a vehicle."""
    return [f"{who} {r.reason} (check {r.name})." for r in failed(list(results))]


def preflight(
    config: MissionConfig,
    probes: Mapping[str, Probe],
    log: MissionLog,
    skip: Collection[str] = (),
) -> None:
    """Check every vehicle before anything arms, log a ``preflight`` event per vehicle,
    and raise ``RunError`` with one sentence per failed check."""
    sentences = []
    for role, results in check_all(config, probes, skip).items():
        log.write(preflight_event(role, results))
        sentences += refusal(probes[role].who, results)
    if sentences:
        raise RunError(
            "preflight checks failed: " + " ".join(sentences) + " (--skip-check NAME overrides one)"
        )
