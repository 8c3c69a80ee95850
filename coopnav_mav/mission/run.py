"""``coopnav run``: connect (or start the bundled mocks), fly the mission, keep the logs."""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as dt
import functools
import logging
import signal
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coopnav_mav.config import ConfigError, MissionConfig
from coopnav_mav.errors import UserError
from coopnav_mav.logs import (
    ConfigRecord,
    FlownStepRecord,
    MissionLog,
    MissionObserver,
    SummaryRecord,
    TlogWriter,
)
from coopnav_mav.mavlink import (
    Autopilot,
    MavlinkLink,
    UrlError,
    Vehicle,
    VehicleError,
    flavour_of,
    make_vehicle,
)
from coopnav_mav.mavlink.guard import Plausibility
from coopnav_mav.mavlink.mission_protocol import install_geofence, install_params
from coopnav_mav.mavlink.signing import Signing, SigningKeyError, read_key
from coopnav_mav.mission.autopilot_setup import GeofenceInstaller, ParamInstaller
from coopnav_mav.mission.manager import MissionAborted, MissionManager

ROLES = ("low", "high")
logger = logging.getLogger(__name__)

EXIT_REACHED = 0
"""The target was reached and both vehicles were seen on the ground, disarmed."""
EXIT_STOPPED = 1
"""The planner stopped short of the target; both vehicles are down."""
EXIT_ERROR = 2
"""Bad input, no vehicle, or an abort after which both vehicles are down (or never flew)."""
EXIT_AIRBORNE = 3
"""A vehicle may still be in the air (no link to it, or it did not land in time)."""


class RunError(UserError):
    """A mission that could not start or had to be aborted; one sentence for the user, the
    summary written to the mission log (if any) and the exit status it calls for."""

    def __init__(
        self, message: str, summary: dict[str, Any] | None = None, exit_status: int = EXIT_ERROR
    ) -> None:
        super().__init__(message)
        self.summary = summary
        self.exit_status = exit_status


@dataclass(frozen=True)
class Endpoint:
    """Where one vehicle is reached: its URL, backend and how fast its clock runs."""

    url: str
    backend: str
    time_scale: float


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

JITTER_TOLERANCE_S = 0.5
"""Wall seconds of host scheduling jitter the bundled mocks' link-loss failsafes tolerate."""


GROUND_WAIT_S = 2.0
"""Wall seconds an armed mock waits on the ground for its take-off before it disarms."""


def mock_params(autopilot: str, speedup: float) -> dict[str, float]:
    """Failsafe timeouts for mocks at ``speedup``: at least ``JITTER_TOLERANCE_S`` of wall
    time, so a busy host does not trip PX4's offboard loss (1 s of vehicle time is 20 ms of
    wall time at speedup 50) or ArduPilot's GCS failsafe; and the disarm-on-the-ground
    delays (10 s of vehicle time by default) stretched to ``GROUND_WAIT_S`` of wall time
    (the parameters: :meth:`Flavour.failsafe_params`)."""
    return flavour_of(Autopilot(autopilot)).failsafe_params(
        JITTER_TOLERANCE_S * speedup, GROUND_WAIT_S * speedup
    )


MOCK_PARAM_FIELDS = {"speed_h": "[world] speed_m_s"}
"""The mock parameter roles a config field sets, by the field's name in a TOML file: the
mocks refuse a value out of the parameter's range, as a real autopilot refuses the
PARAM_SET, and that refusal is a config error naming the field."""


@contextlib.contextmanager
def bundled_mocks(config: MissionConfig) -> Iterator[list[str]]:
    """Start two mock vehicles (low = sysid 1, high = sysid 2) cruising at ``[world]
    speed_m_s``, with its ``accel_m_s2`` and ``position_noise_m``; their client URLs."""
    from mock_vehicles import Fleet, ParamRangeError, free_udp_port_block

    autopilot, speedup = config.vehicles.autopilot, config.ground_station.speedup
    world = config.world
    try:
        fleet = Fleet(
            count=2,
            autopilot=autopilot,
            speedup=speedup,
            home=world.home,
            base_port=free_udp_port_block(2),
            max_speed_h=world.speed_m_s,
            accel_m_s2=world.accel_m_s2,
            position_noise_m=world.position_noise_m,
            params=mock_params(autopilot, speedup),
            signing_key=signing_key(config),
        )
    except ParamRangeError as exc:
        if exc.role not in MOCK_PARAM_FIELDS:
            raise
        key, value = MOCK_PARAM_FIELDS[exc.role], exc.native * exc.spec.scale
        where = f"{config.source}: " if config.source else ""
        raise ConfigError(
            f"{where}{key} {value:g} is outside what the bundled {autopilot} mock vehicles take: "
            f"{str(exc).rstrip('.')}"
        ) from None
    with fleet:
        yield list(fleet.client_urls)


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


def signing_key(config: MissionConfig) -> bytes | None:
    """The ``[ground_station] signing_key`` file's key (None: no signing)."""
    path = config.ground_station.signing_key
    try:
        return read_key(path) if path else None
    except SigningKeyError as exc:
        raise RunError(str(exc)) from None


def connect(
    endpoints: dict[str, Endpoint],
    config: MissionConfig,
    run_dir: Path,
    stack: contextlib.ExitStack,
    geofences: dict[str, GeofenceInstaller] | None = None,
    params: dict[str, ParamInstaller] | None = None,
) -> dict[str, Vehicle]:
    """Open one link per URL, wait for the heartbeats, open a .tlog per vehicle, and build
    each vehicle with its backend. A vehicle takes its ``sysid`` if configured; vehicles
    sharing a URL otherwise take its remaining system ids in order (low first). Into
    ``geofences`` and ``params`` go, per vehicle, what installs a geofence on it and what
    writes its parameters, over its pymavlink link (the MAVSDK backend's vehicles too)."""
    gs = config.ground_station
    key = signing_key(config)
    links: dict[str, MavlinkLink] = {}
    for role in ROLES:
        e = endpoints[role]
        if e.url not in links:
            try:
                link = MavlinkLink(
                    e.url,
                    heartbeat=e.backend == "pymavlink",
                    time_scale=e.time_scale,
                    gcs_sysid=gs.gcs_sysid,
                    plausibility=Plausibility(gs.max_speed_m_s, gs.jump_margin_m),
                    signing=Signing(key, gs.require_signed) if key else None,
                )
            except UrlError as exc:
                raise RunError(f"[vehicles.{role}] url: {exc}") from None
            try:
                links[e.url] = stack.enter_context(link)
            except OSError as exc:
                hint = "" if link.serial else " (is another ground station using it?)"
                raise RunError(
                    f"cannot open {e.url} for the {role} vehicle: {exc.strerror or exc}{hint}"
                ) from None
    taken: dict[str, int] = {}
    for url, link in links.items():
        roles = [r for r in ROLES if endpoints[r].url == url]
        fixed = {
            r: getattr(config.vehicles, r).sysid
            for r in roles
            if getattr(config.vehicles, r).sysid is not None
        }
        seen = link.wait_vehicles(len(roles), gs.heartbeat_timeout_s, fixed.values())
        free = iter(s for s in seen if s not in fixed.values())
        for role in roles:
            sysid = fixed.get(role, next(free, None))
            if sysid is None or sysid not in seen:
                which = f" (sysid {fixed[role]})" if role in fixed else ""
                raise RunError(
                    f"no heartbeat from the {role} vehicle{which} at {url} within "
                    f"{gs.heartbeat_timeout_s:g} s{link.dropped_note()}"
                )
            if problem := link.signing_problem(sysid):
                raise RunError(f"the {role} vehicle at {url} {problem}")
            taken[role] = sysid
    vehicles: dict[str, Vehicle] = {}
    for role in ROLES:
        e = endpoints[role]
        link, sysid = links[e.url], taken[role]
        autopilot = Autopilot.from_heartbeat(link.state(sysid).autopilot_id)
        if autopilot is None:
            raise RunError(
                f"the {role} vehicle at {e.url} (sysid {sysid}) is neither PX4 nor ArduPilot"
            )
        tlog = TlogWriter(run_dir / f"{role}.tlog")
        stack.callback(tlog.close)
        link.add_tap(sysid, tlog)
        try:
            vehicle = make_vehicle(
                e.backend,
                role,
                link,
                sysid,
                flavour_of(autopilot),
                link_loss_timeout_s=gs.link_loss_timeout_s,
                telemetry_timeout_s=gs.telemetry_timeout_s,
                time_scale=e.time_scale,
            )
        except VehicleError as exc:
            raise RunError(str(exc)) from None
        stack.callback(vehicle.close)
        vehicles[role] = vehicle
        if geofences is not None:
            geofences[role] = functools.partial(install_geofence, link, sysid, autopilot)
        if params is not None:
            params[role] = functools.partial(install_params, link, sysid, autopilot)
    return vehicles


HEARTBEAT_PERIODS = 2
"""Shortest link-loss or telemetry timeout, in the vehicles' heartbeat periods (1 s of
their time): one late heartbeat must not count as a lost link."""


def check_liveness_timeouts(config: MissionConfig, time_scale: float) -> None:
    """Raise RunError if ``[ground_station] link_loss_timeout_s`` or ``telemetry_timeout_s``
    (wall seconds) is shorter than ``HEARTBEAT_PERIODS`` heartbeats of vehicles running
    ``time_scale`` times faster than real time: every healthy link would count as lost."""
    floor = HEARTBEAT_PERIODS / time_scale
    where = f"{config.source}: " if config.source else ""
    for key in ("link_loss_timeout_s", "telemetry_timeout_s"):
        value = getattr(config.ground_station, key)
        if value < floor:
            raise RunError(
                f"{where}[ground_station] {key} {value:g} is shorter than {HEARTBEAT_PERIODS} "
                f"heartbeat periods of the vehicles ({floor:g} s at speedup {time_scale:g}), "
                "so every healthy link would count as lost"
            )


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


def run_mission(
    config: MissionConfig,
    *,
    log_dir: str | Path | None = None,
    speedup: float | None = None,
    progress: Callable[[FlownStepRecord], None] | None = None,
    observers: Sequence[MissionObserver] = (),
) -> dict[str, Any]:
    """Fly ``config``; the summary with ``run_dir``. Without URLs the bundled mocks fly at
    ``[ground_station] speedup`` (at most ``MAVSDK_MAX_SPEEDUP`` with the MAVSDK backend);
    ``speedup`` tells how fast named vehicles run (a SITL's speedup). Raises ``RunError``
    with the logged summary when the mission fails (after bringing both vehicles down, or
    with ``EXIT_AIRBORNE`` when one may still be in the air); Ctrl-C at any stage is such
    an abort. ``observers`` (a live view) get every log record and the manager's vehicle
    sampler."""
    low, high = config.vehicles.low, config.vehicles.high
    if (low.url is None) != (high.url is None):
        raise RunError(
            "give a URL for both vehicles or for neither (neither starts the bundled mock vehicles)"
        )
    run_dir = run_dir_for(config, log_dir)
    log = MissionLog(run_dir / "mission.jsonl")
    for observer in observers:
        log.subscribe(observer.on_record)
    try:
        with contextlib.ExitStack() as stack, signals_handled(_raise_interrupt):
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
            else:
                scale = speedup or 1.0
            check_liveness_timeouts(config, scale)
            if low.url is None or high.url is None:
                urls = stack.enter_context(bundled_mocks(config))
            else:
                urls = [low.url, high.url]
            endpoints = {
                role: Endpoint(url, v.backend, scale)
                for role, url, v in zip(ROLES, urls, (low, high), strict=True)
            }
            log.write(
                ConfigRecord(
                    config=config.to_dict(),
                    urls={r: e.url for r, e in endpoints.items()},
                    time_scale=scale,
                )
            )
            geofences: dict[str, GeofenceInstaller] = {}
            params: dict[str, ParamInstaller] = {}
            vehicles = connect(
                endpoints,
                config,
                run_dir,
                stack,
                geofences if config.ground_station.autopilot_fence else None,
                params,
            )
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
