"""Checking a resolved config: ranges, choices, how fields fit together, feasibility, ceiling."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from coopnav_mav.config.ranges import (
    CELLS,
    LATITUDE,
    MAP_SIDE,
    MAX_MAP_SIDE,
    METRES,
    SECONDS,
    SPEED,
    SYSID,
    ConfigError,
    Range,
    fmt_number,
)
from coopnav_mav.config.schema import (
    ABORT_ACTIONS,
    AUTOPILOTS,
    BACKENDS,
    END_ACTIONS,
    HIGH_LANDINGS,
    GeoReference,
    GroundStationConfig,
    MissionConfig,
    VehicleRoleConfig,
    WorldConfig,
)
from coopnav_mav.grid import Cell
from coopnav_mav.perception import settings as perception
from coopnav_mav.planning import GRAPH_MODES, PLANNERS, Weights
from coopnav_mav.planning.graph import free_space_distances

RANGES: dict[type, dict[str, Range | tuple[Range, ...]]] = {
    MissionConfig: {
        "radius": CELLS,
        "free_space_threshold": CELLS,
        "max_steps": Range(1, 20 * MAX_MAP_SIDE**2, integer=True, optional=True),
    },
    Weights: dict.fromkeys(("free", "boundary", "obstacle"), Range(0, 1e9, low_open=True)),
    VehicleRoleConfig: {
        "altitude_m": dataclasses.replace(METRES, optional=True),
        "fov_deg": Range(0, 180, low_open=True, high_open=True),
        "sysid": dataclasses.replace(SYSID, optional=True),
        "max_lead_cells": Range(0, math.inf, integer=True, optional=True),
    },
    WorldConfig: {
        "cell_size_m": Range(0, 1000, low_open=True),
        "speed_m_s": SPEED,
        "home": (
            LATITUDE,
            Range(-180, 180, label="longitude"),
            Range(-500, 10000, label="altitude"),
        ),
        "accel_m_s2": Range(0, 100, low_open=True, optional=True),
        "position_noise_m": Range(0, 100),
    },
    GeoReference: {
        "origin": (
            LATITUDE,
            Range(-180, 180, label="longitude"),
        ),
        "heading_deg": Range(-360, 360),
    },
    GroundStationConfig: {
        **dict.fromkeys(
            (
                "heartbeat_timeout_s",
                "link_loss_timeout_s",
                "link_grace_s",
                "step_timeout_s",
                "preflight_timeout_s",
                "telemetry_timeout_s",
                "landing_timeout_s",
                "mode_confirm_s",
            ),
            SECONDS,
        ),
        **dict.fromkeys(
            (
                "separation_m",
                "horizontal_separation_m",
                "fence_margin_m",
                "max_altitude_m",
                "jump_margin_m",
                "max_transit_m",
                "handover_altitude_m",
            ),
            METRES,
        ),
        **dict.fromkeys(
            ("acceptance_radius_m", "capture_distance_m"),
            dataclasses.replace(METRES, optional=True),
        ),
        "speedup": Range(0, 1000, low_open=True),
        "max_speed_m_s": SPEED,
        "reengage_attempts": Range(0, 100, integer=True),
        "gcs_sysid": SYSID,
        "preflight_min_fix_type": Range(0, 8, integer=True),
        "preflight_min_satellites": Range(0, 254, integer=True),
        "preflight_min_battery": Range(0, 1),
        "energy_reserve": Range(0, 1, high_open=True),
    },
}
"""The physical range of every numeric field of each config table, by table type."""
RANGES |= {
    table: {
        k: Range(lo, hi, integer=i, low_open=lo_o, high_open=hi_o)
        for k, (lo, hi, i, lo_o, hi_o) in rules.items()
    }
    for table, rules in perception.SENSOR_RANGES.items()
}


def validated(config: MissionConfig) -> MissionConfig:
    """``config`` itself, once :func:`validate` and :func:`check_feasible` pass: how a
    config built in code (``MissionConfig(...)`` does not check) becomes a checked one."""
    validate(config)
    check_feasible(config)
    return config


def validate(c: MissionConfig) -> None:
    """Check every field of a resolved config (ranges, choices, how fields fit together;
    not the feasibility search); raise ConfigError naming the first bad one."""
    g = c.grid
    for k in ("width", "height"):
        MAP_SIDE.check(getattr(g, k), f"[map] {k}")
    for label, cell in (("start", c.start), ("target", c.target)):
        if not g.in_bounds(cell):
            raise ConfigError(
                f"[mission] {label} {list(cell)} is outside the {g.width} x {g.height} map"
            )
        if g[cell] == Cell.OBSTACLE:
            raise ConfigError(f"[mission] {label} {list(cell)} is inside an obstacle")
    for where, section in _sections(c):
        _check_ranges(where, section)
    _choice(c.graph, GRAPH_MODES, "[mission] graph")
    _choice(c.planner, tuple(PLANNERS), "[mission] planner")
    _choice(c.vehicles.autopilot, AUTOPILOTS, "[vehicles] autopilot")
    for which, v in (("low", c.vehicles.low), ("high", c.vehicles.high)):
        _choice(v.backend, BACKENDS, f"[vehicles.{which}] backend")
        if v.url is not None:
            check_url(v.url, f"[vehicles.{which}] url")
    gs = c.ground_station
    _choice(gs.abort_action, ABORT_ACTIONS, "[ground_station] abort_action")
    _choice(gs.high_landing, HIGH_LANDINGS, "[ground_station] high_landing")
    _choice(c.end_action, END_ACTIONS, "[mission] end_action")
    if gs.max_speed_m_s < c.world.speed_m_s:
        raise ConfigError(
            f"[ground_station] max_speed_m_s {gs.max_speed_m_s:g} is below "
            f"[world] speed_m_s {c.world.speed_m_s:g}: telemetry at cruise speed "
            "would be rejected"
        )
    if gs.capture_distance_m is not None and gs.capture_distance_m >= c.world.cell_size_m / 2:
        raise ConfigError(
            f"[ground_station] capture_distance_m {gs.capture_distance_m:g} must "
            f"be below half of [world] cell_size_m {c.world.cell_size_m:g}: a "
            "vehicle that close to a cell's centre must be over that cell"
        )
    low, high = c.vehicles.low, c.vehicles.high
    if low.sysid is not None and low.sysid == high.sysid and low.url == high.url:
        raise ConfigError(f"[vehicles] low and high share the url and sysid {low.sysid}")
    if low.max_lead_cells is not None:
        raise ConfigError(
            "[vehicles.low] max_lead_cells is the high vehicle's leash; set it in [vehicles.high]"
        )
    try:
        perception.check_perception(c)
    except perception.SettingsError as exc:
        raise ConfigError(str(exc)) from None
    if high.max_lead_cells is not None and high.max_lead_cells > c.radius - 1:
        raise ConfigError(
            f"[vehicles.high] max_lead_cells {high.max_lead_cells} must be at "
            f"most [mission] radius - 1 = {c.radius - 1}, so that the low vehicle "
            "and every cell it may step into stay in the high vehicle's window"
        )


def check_feasible(c: MissionConfig) -> None:
    """Raise ConfigError unless a path of 8-adjacent non-obstacle cells leads from start to
    target: the one search a config needs (a Dijkstra over the map), run once per map,
    start and target (:meth:`MissionConfig.replace` skips it when none of them changed)."""
    g = c.grid
    if not np.isfinite(free_space_distances(g, g.index(c.start))[g.index(c.target)]):
        raise ConfigError(
            f"no feasible path from start {list(c.start)} to target "
            f"{list(c.target)} through free or boundary cells of the map"
        )


def _sections(c: MissionConfig) -> list[tuple[str, Any]]:
    """Each config table with the name it has in a TOML file."""
    return (
        [
            ("[mission]", c),
            ("[weights]", c.weights),
            ("[vehicles.low]", c.vehicles.low),
            ("[vehicles.high]", c.vehicles.high),
            ("[world]", c.world),
            ("[ground_station]", c.ground_station),
        ]
        + ([("[map]", c.geo)] if c.geo is not None else [])
        + [("[sensor]", c.sensor)]
        + [(f"[map] changes[{i + 1}]", ch) for i, ch in enumerate(c.changes)]
    )


def _check_ranges(where: str, section: Any) -> None:
    """Every numeric field of ``section`` against its ``RANGES`` entry."""
    for key, rule in RANGES[type(section)].items():
        value = getattr(section, key)
        if isinstance(rule, Range):
            rule.check(value, f"{where} {key}")
            continue
        if not (isinstance(value, tuple) and len(value) == len(rule)):
            raise ConfigError(f"{where} {key} must be [{', '.join(r.label for r in rule)}]")
        for part, v in zip(rule, value, strict=True):
            part.check(v, f"{where} {key} {part.label}")


def _choice(value: str, choices: tuple[str, ...], where: str) -> None:
    if value not in choices:
        raise ConfigError(f"{where} must be one of {', '.join(choices)}, not {value!r}")


def check_url(url: str, where: str) -> None:
    """Raise ConfigError naming ``where`` unless the vehicle links understand ``url``
    (imported here: the link module loads pymavlink)."""
    from coopnav_mav.mavlink.urls import UrlError, normalize_url

    try:
        normalize_url(url)
    except UrlError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def check_ceiling(c: MissionConfig, radius_from: str = "[mission] radius") -> None:
    """Raise ConfigError if a vehicle would fly above ``[ground_station] max_altitude_m``,
    naming the largest radius that fits when the radius (from ``radius_from``, a config
    field or a flag) sets the high altitude. For flights only: the simulator has no
    ceiling. Compared exactly, as the mission fence compares setpoints: float rounding
    puts r = 60 of 2 m cells under a 90 degree camera at 120.00000000000001 m."""
    from coopnav_mav.mission.frames import Altitudes, high_altitude

    v, gs = c.vehicles, c.ground_station
    ceiling = gs.max_altitude_m
    where = f" of {c.source}" if c.source else ""
    above = f"above [ground_station] max_altitude_m {fmt_number(ceiling)} m{where}"
    alt = Altitudes.of(c)
    if alt.low > ceiling:
        raise ConfigError(
            f"the low vehicle's altitude {fmt_number(alt.low)} m ([vehicles.low] altitude_m) "
            f"is {above}"
        )
    if alt.high <= ceiling:
        return
    floor = alt.low + gs.separation_m
    if floor > ceiling:
        raise ConfigError(
            f"the high vehicle must fly at least {fmt_number(floor)} m (the low "
            f"altitude + [ground_station] separation_m), {above}"
        )
    if v.high.altitude_m is not None:
        raise ConfigError(f"[vehicles.high] altitude_m {fmt_number(v.high.altitude_m)} is {above}")
    tangent = math.tan(math.radians(v.high.fov_deg) / 2)
    best = math.floor(ceiling * tangent / c.world.cell_size_m)
    while (
        best > 0
        and high_altitude(best, c.world.cell_size_m, v.high.fov_deg, alt.low, gs.separation_m)
        > ceiling
    ):
        best -= 1
    fits = (
        f"the largest radius that fits is {best}"
        if best >= 1
        else "no radius fits; raise the ceiling, shrink cell_size_m or widen fov_deg"
    )
    raise ConfigError(
        f"{radius_from} {c.radius} puts the high vehicle at {fmt_number(alt.high)} m, "
        f"{above}; {fits}"
    )
