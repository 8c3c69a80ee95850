"""Mission configs: the TOML schema, its validation, and the resolved ``MissionConfig``.

The dataclasses below are the schema: each TOML table is one of them, and a field's
default and type (read with ``typing.get_type_hints``) are the key's default and type, so
neither is written anywhere else. Reading a table checks types; :func:`validate` then
checks ranges, choices and how fields fit together, and :func:`check_feasible` runs the
one search (is the target reachable?), once per map, start and target.

Every error a user can cause is a ``ConfigError`` whose message is one sentence naming
the file and the field. Unknown keys are errors, so a typo never silently falls back to
a default. Every number must be finite and lie in the physical range ``RANGES`` gives for
its field, and a map is at most ``MAX_MAP_SIDE`` cells a side, checked before it is built.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import tomllib
import types
import typing
from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from coopnav_mav.errors import UserError, parse_nested
from coopnav_mav.grid import Cell, Coord, GridMap, MapError, Obstacle
from coopnav_mav.perception import settings as perception
from coopnav_mav.perception.settings import MapChange, SensorConfig
from coopnav_mav.planning import GRAPH_MODES, PLANNERS, Weights
from coopnav_mav.planning.graph import free_space_distances

AUTOPILOTS = ("px4", "ardupilot")
BACKENDS = ("pymavlink", "mavsdk")
ABORT_ACTIONS = ("land", "rtl")
HIGH_LANDINGS = ("aside", "launch")
"""Where the high vehicle lands: the nearest known free cell ``horizontal_separation_m``
from the low one, or its own launch point."""
END_ACTIONS = ("land", "rtl")
DEFAULT_HOME = (36.9990, -122.0600, 0.0)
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
        text = f"{kind} {'>' if self.low_open else '>='} {_fmt(self.low)}"
        if math.isfinite(self.high):
            text += f" and {'<' if self.high_open else '<='} {_fmt(self.high)}"
        return text + self.note

    def check(self, value: object, name: str) -> None:
        """Raise ConfigError naming ``name`` unless ``value`` fits (or is an allowed None)."""
        if value is None and self.optional:
            return
        if not self.contains(value):
            raise ConfigError(f"{name} must be {self.describe()}, not {value!r}")


def _fmt(x: float) -> str:
    """A finite number as a user would write it: ``120``, ``0.3``, ``2000000000``
    (rounded to 6 decimals, so float noise does not show)."""
    x = round(x, 6)
    return str(int(x)) if x == int(x) and abs(x) < 1e15 else f"{x:g}"


def _shape(text: str) -> dict[str, str]:
    """Field metadata: how a list-valued key is written, for its error message (a field
    without one is an ``[x, y]`` cell)."""
    return {"shape": text}


@dataclass(frozen=True)
class VehicleRoleConfig:
    """One role's vehicle: connection and flight settings (``[vehicles.low]`` /
    ``[vehicles.high]``; the bundled mocks' own setup is ``mock_vehicles.VehicleConfig``).

    ``url`` None means the bundled mock vehicle; ``altitude_m`` None means the default
    (low: 2 m; high: the altitude whose camera sees the window of half-width r); ``sysid``
    None means the vehicle's system id is found on its URL (low takes the lower one).
    ``max_lead_cells`` (high only) is a scouting planner's leash in cells; None means r - 1.
    """

    url: str | None = None
    backend: str = "pymavlink"
    altitude_m: float | None = None
    fov_deg: float = 90.0
    sysid: int | None = None
    max_lead_cells: int | None = None


@dataclass(frozen=True)
class VehiclesConfig:
    """Both vehicles and the autopilot the bundled mocks imitate."""

    autopilot: str = "px4"
    low: VehicleRoleConfig = field(default_factory=VehicleRoleConfig)
    high: VehicleRoleConfig = field(default_factory=VehicleRoleConfig)


@dataclass(frozen=True)
class WorldConfig:
    """How the grid lies in the world: cell size, cruise speed, home (lat, lon, alt), and the
    bundled mocks' opt-in realism: an acceleration limit (None: first-order, instant speed
    changes) and hover wander of ``position_noise_m`` metres."""

    cell_size_m: float = 2.0
    speed_m_s: float = 2.0
    home: tuple[float, float, float] = field(
        default=DEFAULT_HOME, metadata=_shape("[lat, lon, alt] (three numbers)")
    )
    accel_m_s2: float | None = None
    position_noise_m: float = 0.0


@dataclass(frozen=True)
class GeoReference:
    """Where the map lies on the earth (``[map] origin``, ``heading_deg``): the south-west
    corner of cell (1, 1) at ``origin`` (WGS-84 latitude, longitude), the grid's +y axis
    (its rows, upward) at azimuth ``heading_deg`` clockwise from true north."""

    origin: tuple[float, float] = field(metadata=_shape("[lat, lon] (two numbers)"))
    heading_deg: float = 0.0


@dataclass(frozen=True)
class GroundStationConfig:
    """Timeouts and policies of the flying ground station (``[ground_station]``).

    ``reengage_attempts``: how often the ground station switches a vehicle back to the
    setpoint mode after the autopilot left it on its own (a setpoint-loss failsafe) before
    aborting; 0 never fights a mode change, which suits flights with a pilot on the RC.

    Safety: every setpoint stays inside the mission fence (the map's extent plus
    ``fence_margin_m``, up to ``max_altitude_m`` above the start cell); a telemetry sample
    that is non-finite, out of range or implies a speed above ``max_speed_m_s`` (plus
    ``jump_margin_m``) is dropped, and telemetry invalid for ``telemetry_timeout_s`` counts
    as a lost link. ``landing_timeout_s`` bounds the wait for each vehicle to be on the
    ground and disarmed. ``gcs_sysid`` is our own MAVLink system id; ``allow_other_gcs``
    lets another ground station command the vehicles (else an error before take-off).
    ``signing_key`` names a MAVLink 2 signing key file (docs/signing.md): every frame we send
    is signed, and with ``require_signed`` frames from the vehicles without a valid signature
    are dropped.
    ``autopilot_fence``: before arming, the same area (a polygon) and ceiling go to each
    autopilot as its own geofence (mission protocol, PX4 GF_* / ArduPilot FENCE_*).
    ``max_transit_m``: on a geo-referenced map, the farthest a vehicle may stand from the
    start cell (a wrong ``[map] origin`` must not send the vehicles kilometres away).

    Separation (docs/ground_station.md): every move keeps the two vehicles ``separation_m``
    apart in altitude or ``horizontal_separation_m`` over the ground. At the end the high
    vehicle lands ``high_landing``: ``aside`` (the nearest known free cell that far from
    the low one) or at its ``launch`` point. With ``configure_failsafes`` each autopilot's
    own link-loss failsafe is set before take-off (low: land in place; high: return at its
    own altitude), and put back afterwards with ``restore_failsafes``. A mode a vehicle
    reports counts only once it was seen ``mode_confirm_s`` (vehicle seconds) steadily.

    Motion: with ``pass_through`` a step ends once both vehicles are within
    ``capture_distance_m`` (default 0.4 cell) of their next cell's centre, horizontally, and
    setpoints carry the cruise velocity along the planned trajectory, so the vehicles fly
    through the cells; without it each step stops within ``acceptance_radius_m`` (default:
    what the autopilot holds, ``Flavour.hold_tolerance_m``) of the cell's centre.
    """

    heartbeat_timeout_s: float = 10.0
    link_loss_timeout_s: float = 2.0
    link_grace_s: float = 5.0
    abort_action: str = "land"
    acceptance_radius_m: float | None = None
    capture_distance_m: float | None = None
    pass_through: bool = True
    step_timeout_s: float = 30.0
    preflight_timeout_s: float = 60.0
    separation_m: float = 3.0
    speedup: float = 50.0
    log_dir: str = "runs"
    reengage_attempts: int = 3
    fence_margin_m: float = 5.0
    max_altitude_m: float = 120.0
    max_speed_m_s: float = 15.0
    jump_margin_m: float = 3.0
    telemetry_timeout_s: float = 2.0
    landing_timeout_s: float = 120.0
    gcs_sysid: int = 255
    allow_other_gcs: bool = False
    signing_key: str = ""
    require_signed: bool = True
    autopilot_fence: bool = True
    max_transit_m: float = 500.0
    horizontal_separation_m: float = 4.0
    high_landing: str = "aside"
    configure_failsafes: bool = True
    restore_failsafes: bool = False
    mode_confirm_s: float = 1.0


@dataclass(frozen=True)
class MissionConfig:
    """A resolved mission: map, start, target, planner settings, vehicles. The ones
    :func:`parse_config`, :func:`load_config` and :meth:`replace` hand out are validated;
    one built directly is not until it passes :func:`validated`."""

    name: str
    grid: GridMap
    start: Coord
    target: Coord
    radius: int = 3
    free_space_threshold: int = 4
    graph: str = "known"
    planner: str = "thesis"
    weights: Weights = field(default_factory=Weights)
    max_steps: int | None = None
    source: Path | None = None
    vehicles: VehiclesConfig = field(default_factory=VehiclesConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    ground_station: GroundStationConfig = field(default_factory=GroundStationConfig)
    geo: GeoReference | None = None
    """None: the map lies where the low vehicle stands (its start cell under it)."""
    end_action: str = "land"
    """What both vehicles do once the mission ends: ``land`` where they are (over the
    target) or ``rtl`` (each autopilot's return to launch)."""
    sensor: SensorConfig = field(default_factory=SensorConfig)
    changes: tuple[MapChange, ...] = ()
    """``[map] changes``: obstacles that appear or vanish as the mission goes."""

    @property
    def step_cap(self) -> int:
        """Most moves a run may take before it ends as not reached (default 20 x w x h)."""
        if self.max_steps is not None:
            return self.max_steps
        return 20 * self.grid.width * self.grid.height

    def replace(self, **changes: Any) -> MissionConfig:
        """A copy with some fields changed (``None`` values are ignored), validated; the
        feasibility search runs again only if the map, start or target changed."""
        changed = {k: v for k, v in changes.items() if v is not None}
        copy = dataclasses.replace(self, **changed)
        validate(copy)
        if not ROUTE_FIELDS.isdisjoint(changed):
            check_feasible(copy)
        return copy

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as a JSON-able dict (for logs)."""
        return {
            "name": self.name,
            "source": str(self.source) if self.source else None,
            "map": {
                "width": self.grid.width,
                "height": self.grid.height,
                "rows": self.grid.to_rows(),
                **(
                    {"origin": list(self.geo.origin), "heading_deg": self.geo.heading_deg}
                    if self.geo is not None
                    else {}
                ),
            },
            "mission": {
                "start": list(self.start),
                "target": list(self.target),
                "radius": self.radius,
                "free_space_threshold": self.free_space_threshold,
                "graph": self.graph,
                "planner": self.planner,
                "max_steps": self.step_cap,
                "end_action": self.end_action,
            },
            "weights": dataclasses.asdict(self.weights),
            "vehicles": dataclasses.asdict(self.vehicles),
            "world": dataclasses.asdict(self.world),
            "ground_station": dataclasses.asdict(self.ground_station),
        }


ROUTE_FIELDS = frozenset({"grid", "start", "target"})
"""The fields the feasibility search depends on."""
MISSION_KEYS = (
    "start",
    "target",
    "radius",
    "free_space_threshold",
    "graph",
    "planner",
    "max_steps",
    "end_action",
)
"""The ``MissionConfig`` fields the ``[mission]`` table sets (the rest come from other
tables, the file's name and path)."""
GEO_KEYS = frozenset(f.name for f in dataclasses.fields(GeoReference))
MAP_KEYS = frozenset({"width", "height", "obstacles", "rows", "changes"}) | GEO_KEYS
TOP_LEVEL_KEYS = frozenset(
    {"map", "mission", "weights", "vehicles", "world", "ground_station", "description", "sensor"}
)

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


def load_config(path: str | Path) -> MissionConfig:
    """Read and validate a mission TOML file."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{path}: is a folder, not a config file")
    if path.exists() and not path.is_file():
        raise ConfigError(f"{path}: not a regular file, so not a config file")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not UTF-8 text, so not a TOML file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        data = parse_nested(tomllib.loads, text, lambda why: ConfigError(f"{path}: {why}"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    try:
        return parse_config(data, name=path.stem, source=path)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def parse_config(
    data: dict[str, Any], name: str = "mission", source: Path | None = None
) -> MissionConfig:
    """Build a ``MissionConfig`` from already-parsed TOML data, validated."""
    _keys(data, "", TOP_LEVEL_KEYS)
    m = _table(data, "map")
    _keys(m, "[map]", MAP_KEYS)
    mission = _values(MissionConfig, _table(data, "mission"), "[mission]", MISSION_KEYS)
    config = MissionConfig(
        name=name,
        grid=_grid(m),
        weights=_section(Weights, _table(data, "weights", required=False), "[weights]"),
        source=source,
        vehicles=_section(VehiclesConfig, _table(data, "vehicles", False), "[vehicles]"),
        world=_section(WorldConfig, _table(data, "world", False), "[world]"),
        ground_station=_section(
            GroundStationConfig, _table(data, "ground_station", False), "[ground_station]"
        ),
        geo=_geo(m),
        sensor=_section(SensorConfig, _table(data, "sensor", False), "[sensor]"),
        changes=tuple(_listed(MapChange, m.get("changes", []), "[map] changes")),
        **mission,
    )
    return validated(config)


def validated(config: MissionConfig) -> MissionConfig:
    """``config`` itself, once :func:`validate` and :func:`check_feasible` pass: how a
    config built in code (``MissionConfig(...)`` does not check) becomes a checked one."""
    validate(config)
    check_feasible(config)
    return config


def _geo(m: dict[str, Any]) -> GeoReference | None:
    """``[map] origin`` and ``heading_deg`` (None without an origin; a heading needs one)."""
    placed = {k: v for k, v in m.items() if k in GEO_KEYS}
    if not placed:
        return None
    if "origin" not in placed:
        raise ConfigError(
            "[map] heading_deg needs [map] origin = [lat, lon] (the south-west "
            "corner of cell (1, 1))"
        )
    return _section(GeoReference, placed, "[map]")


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
    above = f"above [ground_station] max_altitude_m {_fmt(ceiling)} m{where}"
    alt = Altitudes.of(c)
    if alt.low > ceiling:
        raise ConfigError(
            f"the low vehicle's altitude {_fmt(alt.low)} m ([vehicles.low] altitude_m) is {above}"
        )
    if alt.high <= ceiling:
        return
    floor = alt.low + gs.separation_m
    if floor > ceiling:
        raise ConfigError(
            f"the high vehicle must fly at least {_fmt(floor)} m (the low "
            f"altitude + [ground_station] separation_m), {above}"
        )
    if v.high.altitude_m is not None:
        raise ConfigError(f"[vehicles.high] altitude_m {_fmt(v.high.altitude_m)} is {above}")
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
        f"{radius_from} {c.radius} puts the high vehicle at {_fmt(alt.high)} m, {above}; {fits}"
    )


def _grid(m: dict[str, Any]) -> GridMap:
    try:
        if "rows" in m:
            if "obstacles" in m:
                raise ConfigError("[map] takes either obstacles or rows, not both")
            rows = m["rows"]
            if not isinstance(rows, list) or not all(isinstance(r, str) for r in rows):
                raise ConfigError("[map] rows must be a list of strings")
            if rows:
                MAP_SIDE.check(len(rows), "[map] height (the number of rows)")
                MAP_SIDE.check(len(rows[0]), "[map] width (the length of row 1)")
            grid = GridMap.from_rows(rows)
            for k, actual in (("width", grid.width), ("height", grid.height)):
                if k in m and m[k] != actual:
                    raise ConfigError(f"[map] {k} is {m[k]} but rows give {actual}")
            return grid
        width, height = (_required(m, k, "[map]", int) for k in ("width", "height"))
        for k, side in (("width", width), ("height", height)):
            MAP_SIDE.check(side, f"[map] {k}")
        obstacles = m.get("obstacles", [])
        if not isinstance(obstacles, list):
            raise ConfigError("[map] obstacles must be a list of tables")
        return GridMap.from_obstacles(
            width, height, [_obstacle(o, i) for i, o in enumerate(obstacles)]
        )
    except MapError as exc:
        raise ConfigError(f"[map] {exc}") from None


def _obstacle(o: Any, i: int) -> Obstacle:
    where = f"[map] obstacles[{i + 1}]"
    if not isinstance(o, dict):
        raise ConfigError(f"{where} must be a table {{ corner = [x, y], length, height }}")
    return _section(Obstacle, o, where)


def _listed(cls: type[_T], items: Any, where: str) -> list[_T]:
    """A list of tables, each the dataclass ``cls`` (``[map] changes``)."""
    if not isinstance(items, list) or not all(isinstance(o, dict) for o in items):
        raise ConfigError(f"{where} must be a list of tables")
    return [_section(cls, o, f"{where}[{i + 1}]") for i, o in enumerate(items)]


def _table(d: dict[str, Any], key: str, required: bool = True) -> dict[str, Any]:
    if key not in d:
        if required:
            raise ConfigError(f"missing table [{key}]")
        return {}
    if not isinstance(d[key], dict):
        raise ConfigError(f"{key} must be a table")
    table: dict[str, Any] = d[key]
    return table


def _keys(d: dict[str, Any], where: str, allowed: Collection[str]) -> None:
    for k in d:
        if k not in allowed:
            raise ConfigError(
                f"unknown key {k!r} in {where or 'the top level'}; expected one "
                f"of {', '.join(sorted(allowed))}"
            )


_T = typing.TypeVar("_T")


def _section(cls: type[_T], table: dict[str, Any], where: str) -> _T:
    """The dataclass ``cls`` from the TOML table ``where``: its fields' defaults for the
    keys left out, each key given checked against its field's type."""
    return cls(**_values(cls, table, where))


def _values(
    cls: type, table: dict[str, Any], where: str, keys: Collection[str] | None = None
) -> dict[str, Any]:
    """The keys of ``table`` as values of the fields of ``cls`` they name (only ``keys``,
    if given), each checked against its field's type; a field without a default is
    required."""
    fields = [f for f in dataclasses.fields(cls) if keys is None or f.name in keys]
    _keys(table, where, {f.name for f in fields})
    values: dict[str, Any] = {}
    for f in fields:
        if f.name in table:
            values[f.name] = _read(_hints(cls)[f.name], table[f.name], where, f)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{where} {f.name} is missing")
    return values


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    """The resolved field types of a dataclass."""
    return typing.get_type_hints(cls)


KINDS: dict[type, str] = {
    bool: "true or false",
    int: "an integer",
    float: "a number",
    str: "a string",
}
"""The scalar field types a TOML key may have, as an error message names them."""

COORD_SHAPE = "[x, y] with integer x and y"


def _read(hint: Any, value: Any, where: str, f: dataclasses.Field[Any]) -> Any:
    """``value`` as the field ``f`` of type ``hint`` takes it (an int given for a float
    becomes a float, a list a tuple); ConfigError naming the key if it does not fit."""
    name = f"{where} {f.name}"
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        hint = next(a for a in typing.get_args(hint) if a is not type(None))  # TOML: no null
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise ConfigError(f"{name} must be a table")
        return _section(hint, value, f"{where[:-1]}.{f.name}]")
    if typing.get_origin(hint) is tuple:
        parts = typing.get_args(hint)
        if not (
            isinstance(value, list)
            and len(value) == len(parts)
            and all(_fits(p, v) for p, v in zip(parts, value, strict=True))
        ):
            raise ConfigError(
                f"{name} must be {f.metadata.get('shape', COORD_SHAPE)}, not {value!r}"
            )
        return tuple(_scalar(p, v, name) for p, v in zip(parts, value, strict=True))
    return _scalar(hint, value, name)


def _scalar(kind: type[_T], value: Any, name: str) -> _T:
    """``value`` as a ``kind`` (bool, int, float or str); ConfigError naming ``name`` if it
    is not one."""
    if not _fits(kind, value):
        raise ConfigError(f"{name} must be {KINDS[kind]}, not {value!r}")
    return typing.cast(_T, float(value) if kind is float else value)


def _fits(kind: type, value: Any) -> bool:
    """Whether a TOML value is of the scalar ``kind`` (an integer is a float, not a bool)."""
    return type(value) is kind or (kind is float and type(value) is int)


def _required(d: dict[str, Any], key: str, where: str, kind: type[_T]) -> _T:
    """The scalar key ``key`` of ``d``, which must be there."""
    if key not in d:
        raise ConfigError(f"{where} {key} is missing")
    return _scalar(kind, d[key], f"{where} {key}")


def _choice(value: str, choices: tuple[str, ...], where: str) -> None:
    if value not in choices:
        raise ConfigError(f"{where} must be one of {', '.join(choices)}, not {value!r}")
