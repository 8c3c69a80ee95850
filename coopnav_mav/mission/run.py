"""``coopnav run``: connect (or start the bundled mocks), fly the mission, keep the logs."""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as dt
import logging
import signal
from collections.abc import Callable, Collection, Iterator, Sequence
from pathlib import Path
from typing import Any

from coopnav_mav.config import MissionConfig
from coopnav_mav.errors import UserError
from coopnav_mav.logs import (
    ConfigRecord,
    FlownStepRecord,
    MissionLog,
    MissionObserver,
    SummaryRecord,
)
from coopnav_mav.mission.autopilot_setup import GeofenceInstaller, ParamInstaller
from coopnav_mav.mission.checkup import Probe, check_all, preflight
from coopnav_mav.mission.connect import ROLES, Endpoint, check_liveness_timeouts, connect
from coopnav_mav.mission.exits import EXIT_AIRBORNE, EXIT_ERROR, RunError
from coopnav_mav.mission.manager import MissionAborted, MissionManager
from coopnav_mav.mission.mocks import bundled_mocks
from coopnav_mav.mission.preflight import CheckResult

logger = logging.getLogger(__name__)


def run_dir_for(config: MissionConfig, log_dir: str | Path | None = None) -> Path:
    """A fresh ``<log_dir>/<UTC timestamp>-<config name>/`` directory; ``RunError`` if the
    log folder is a file or cannot be written."""
    base = Path(log_dir or config.ground_station.log_dir)
    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%S.%fZ")
    path = base / f"{stamp}-{config.name}"
    try:
        path.mkdir(parents=True, exist_ok=False)
        (path / "mission.jsonl").touch()
    except OSError as exc:
        raise RunError(
            f"cannot write the mission logs under {base}: {exc.strerror or exc}"
        ) from None
    return path


MAVSDK_MAX_SPEEDUP = 5.0
"""Fastest bundled mocks the MAVSDK backend flies: MAVSDK streams offboard setpoints at
20 Hz of wall time, and PX4 enters OFFBOARD only while they come at > 2 Hz of its time."""


@contextlib.contextmanager
def signals_handled(handler: Callable[[], None]) -> Iterator[None]:
    """Call ``handler()`` on SIGINT and SIGTERM instead of raising wherever the main thread
    happens to be (a lock held mid-write, say); the previous handlers come back after."""
    signals = (signal.SIGINT, signal.SIGTERM)
    try:
        previous = [signal.signal(s, lambda signum, frame: handler()) for s in signals]
    except ValueError:  # not the main thread: no signals arrive here
        yield
        return
    try:
        yield
    finally:
        for s, p in zip(signals, previous, strict=True):
            signal.signal(s, p)


def _raise_interrupt() -> None:
    raise KeyboardInterrupt


def _where(summary: SummaryRecord) -> tuple[str, int]:
    """Where the vehicles ended up, in words, and the exit status that follows."""
    up = []
    for name, v in (summary.vehicles or {}).items():
        if v.state == "down":
            continue
        alt = v.altitude_m
        at = f"last altitude {alt:g} m" if alt is not None else "altitude unknown"
        link = "no link" if v.state == "unknown" else f"mode {v.mode}"
        up.append(f"the {name} vehicle may still be in the air ({at}, {link})")
    if up:
        return "; ".join(up), EXIT_AIRBORNE
    return "both vehicles are on the ground and disarmed", EXIT_ERROR


def _check_urls(config: MissionConfig) -> None:
    """Raise RunError unless both vehicles have a URL or neither does."""
    if (config.vehicles.low.url is None) != (config.vehicles.high.url is None):
        raise RunError(
            "give a URL for both vehicles or for neither (neither starts the bundled mock vehicles)"
        )


def reach(
    config: MissionConfig, speedup: float | None, stack: contextlib.ExitStack
) -> tuple[MissionConfig, dict[str, Endpoint]]:
    """Where each vehicle is reached: the bundled mocks (started on ``stack``) without URLs,
    at ``[ground_station] speedup`` (at most ``MAVSDK_MAX_SPEEDUP`` with the MAVSDK backend:
    the config returned says so), else the URLs, whose vehicles run ``speedup`` times
    faster than real time (a SITL's speedup)."""
    low, high = config.vehicles.low, config.vehicles.high
    _check_urls(config)
    if low.url is None or high.url is None:  # neither (checked above): the mocks
        asked = config.ground_station.speedup
        if "mavsdk" in (low.backend, high.backend) and asked > MAVSDK_MAX_SPEEDUP:
            logger.warning(
                "the bundled mocks fly at speedup %g, not %g: the MAVSDK "
                "backend streams its setpoints at 20 Hz of wall time, too "
                "slowly for faster mocks",
                MAVSDK_MAX_SPEEDUP,
                asked,
            )
            config = config.replace(
                ground_station=dataclasses.replace(
                    config.ground_station, speedup=MAVSDK_MAX_SPEEDUP
                )
            )
        scale = config.ground_station.speedup
        check_liveness_timeouts(config, scale)
        urls = stack.enter_context(bundled_mocks(config))
    else:
        scale = speedup or 1.0
        check_liveness_timeouts(config, scale)
        urls = [low.url, high.url]
    endpoints = {
        role: Endpoint(url, v.backend, scale)
        for role, url, v in zip(ROLES, urls, (low, high), strict=True)
    }
    return config, endpoints


def check_mission(
    config: MissionConfig, *, speedup: float | None = None, skip: Collection[str] = ()
) -> dict[str, tuple[str, list[CheckResult]]]:
    """``coopnav check``: reach the vehicles as ``run_mission`` does and run the preflight
    checks; per role, who the vehicle is and its results. Nothing is armed or written."""
    with contextlib.ExitStack() as stack, signals_handled(_raise_interrupt):
        config, endpoints = reach(config, speedup, stack)
        probes: dict[str, Probe] = {}
        connect(endpoints, config, None, stack, probes=probes)
        results = check_all(config, probes, skip)
        return {role: (probes[role].who, rs) for role, rs in results.items()}


def run_mission(
    config: MissionConfig,
    *,
    log_dir: str | Path | None = None,
    speedup: float | None = None,
    progress: Callable[[FlownStepRecord], None] | None = None,
    observers: Sequence[MissionObserver] = (),
    skip_checks: Collection[str] = (),
) -> dict[str, Any]:
    """Fly ``config``; the summary with ``run_dir``. Without URLs the bundled mocks fly at
    ``[ground_station] speedup`` (at most ``MAVSDK_MAX_SPEEDUP`` with the MAVSDK backend);
    ``speedup`` tells how fast named vehicles run (a SITL's speedup). Raises ``RunError``
    with the logged summary when the mission fails (after bringing both vehicles down, or
    with ``EXIT_AIRBORNE`` when one may still be in the air); Ctrl-C at any stage is such
    an abort. ``observers`` (a live view) get every log record and the manager's vehicle
    sampler. The preflight checks (``mission/checkup.py``, but ``skip_checks``) run after
    connecting and before anything arms; a failed one is a ``RunError``, its results logged."""
    _check_urls(config)
    run_dir = run_dir_for(config, log_dir)
    log = MissionLog(run_dir / "mission.jsonl")
    for observer in observers:
        log.subscribe(observer.on_record)
    try:
        with contextlib.ExitStack() as stack, signals_handled(_raise_interrupt):
            config, endpoints = reach(config, speedup, stack)
            log.write(
                ConfigRecord(
                    config=config.to_dict(),
                    urls={r: e.url for r, e in endpoints.items()},
                    time_scale=endpoints["low"].time_scale,
                )
            )
            geofences: dict[str, GeofenceInstaller] = {}
            params: dict[str, ParamInstaller] = {}
            probes: dict[str, Probe] = {}
            vehicles = connect(
                endpoints,
                config,
                run_dir,
                stack,
                geofences if config.ground_station.autopilot_fence else None,
                params,
                probes,
            )
            preflight(config, probes, log, skip_checks)
            manager = MissionManager(
                config,
                vehicles["low"],
                vehicles["high"],
                log,
                progress=progress,
                geofences=geofences,
                params=params,
            )
            for observer in observers:
                observer.on_vehicles(manager.vehicle_states)
            with signals_handled(manager.interrupt.set):
                summary = manager.run()
    except MissionAborted as exc:
        where, status = _where(exc.summary)
        when = "" if exc.took_off else " before take-off"
        raise RunError(
            f"mission aborted{when}: {exc}; {where} (logs in {run_dir})",
            exc.summary.to_summary(str(run_dir)),
            status,
        ) from None
    except (UserError, KeyboardInterrupt) as exc:  # a config error the mocks raise, too
        reason = str(exc) if isinstance(exc, UserError) else "interrupted (Ctrl-C) before take-off"
        failed = SummaryRecord(status="failed", reached=False, abort_reason=reason, reason=reason)
        log.write(failed)
        raise RunError(reason, failed.to_summary(str(run_dir))) from None
    finally:
        log.close()
    return summary.to_summary(str(run_dir))
