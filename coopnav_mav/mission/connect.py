"""Reach a run's vehicles: open their links, match heartbeats to roles, build each vehicle."""

from __future__ import annotations

import contextlib
import functools
from dataclasses import dataclass
from pathlib import Path

from coopnav_mav.config import MissionConfig
from coopnav_mav.logs import TlogWriter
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
from coopnav_mav.mavlink.snapshot import read_vehicle
from coopnav_mav.mission.autopilot_setup import GeofenceInstaller, ParamInstaller
from coopnav_mav.mission.checkup import Probe
from coopnav_mav.mission.exits import RunError

ROLES = ("low", "high")


@dataclass(frozen=True)
class Endpoint:
    """Where one vehicle is reached: its URL, backend and how fast its clock runs."""

    url: str
    backend: str
    time_scale: float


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
    run_dir: Path | None,
    stack: contextlib.ExitStack,
    geofences: dict[str, GeofenceInstaller] | None = None,
    params: dict[str, ParamInstaller] | None = None,
    probes: dict[str, Probe] | None = None,
) -> dict[str, Vehicle]:
    """Open one link per URL, wait for the heartbeats, open a .tlog per vehicle (in
    ``run_dir``; None: none), and build each vehicle with its backend. A vehicle takes its
    ``sysid`` if configured; vehicles sharing a URL otherwise take its remaining system ids
    in order (low first). Into ``geofences``, ``params`` and ``probes`` go, per vehicle,
    what installs a geofence on it, what writes its parameters and what reads it for the
    preflight checks, over its pymavlink link (the MAVSDK backend's vehicles too)."""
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
        if run_dir is not None:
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
        if probes is not None:
            probes[role] = Probe(
                functools.partial(read_vehicle, link, sysid, autopilot),
                autopilot,
                e.time_scale,
                f"the {role} vehicle (sysid {sysid} at {e.url})",
            )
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
