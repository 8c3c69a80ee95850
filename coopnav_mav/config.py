"""Mission configs: the TOML schema, its validation, and the resolved ``MissionConfig``.

Every error a user can cause is a ``ConfigError`` whose message is one sentence naming
the file and the field. Unknown keys are errors, so a typo never silently falls back to
a default. Every number must be finite and lie in the physical range ``RANGES`` gives for
its field, and a map is at most ``MAX_MAP_SIDE`` cells a side, checked before it is built.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from coopnav_mav.errors import UserError
from coopnav_mav.grid import Cell, Coord, GridMap, MapError, Obstacle
from coopnav_mav.planning import GRAPH_MODES, PLANNERS, Weights
from coopnav_mav.planning.graph import free_space_distances

AUTOPILOTS = ("px4", "ardupilot")
BACKENDS = ("pymavlink", "mavsdk")
ABORT_ACTIONS = ("land", "rtl")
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


@dataclass(frozen=True)
class VehicleConfig:
    """One vehicle's connection and flight settings (``[vehicles.low]``/``[vehicles.high]``).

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
    low: VehicleConfig = field(default_factory=VehicleConfig)
    high: VehicleConfig = field(default_factory=VehicleConfig)


@dataclass(frozen=True)
class WorldConfig:
    """How the grid lies in the world: cell size, cruise speed, home (lat, lon, alt), and the
    bundled mocks' opt-in realism: an acceleration limit (None: first-order, instant speed
    changes) and hover wander of ``position_noise_m`` metres."""

    cell_size_m: float = 2.0
    speed_m_s: float = 2.0
    home: tuple[float, float, float] = DEFAULT_HOME
    accel_m_s2: float | None = None
    position_noise_m: float = 0.0


@dataclass(frozen=True)
class GeoReference:
    """Where the map lies on the earth (``[map] origin``, ``heading_deg``): the south-west
    corner of cell (1, 1) at ``origin`` (WGS-84 latitude, longitude), the grid's +y axis
    (its rows, upward) at azimuth ``heading_deg`` clockwise from true north."""

    origin: tuple[float, float]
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


@dataclass(frozen=True)
class MissionConfig:
    """A resolved, validated mission: map, start, target, planner settings, vehicles."""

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

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def step_cap(self) -> int:
        """Most moves a run may take before it ends as not reached (default 20 x w x h)."""
        if self.max_steps is not None:
            return self.max_steps
        return 20 * self.grid.width * self.grid.height

    def replace(self, **changes: Any) -> MissionConfig:
        """A copy with some fields changed (``None`` values are ignored), re-validated."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as a JSON-able dict (for logs)."""
        return {
            "name": self.name,
            "source": str(self.source) if self.source else None,
            "map": {"width": self.grid.width, "height": self.grid.height,
                    "rows": self.grid.to_rows(),
                    **({"origin": list(self.geo.origin), "heading_deg": self.geo.heading_deg}
                       if self.geo is not None else {})},
            "mission": {"start": list(self.start), "target": list(self.target),
                        "radius": self.radius, "free_space_threshold": self.free_space_threshold,
                        "graph": self.graph, "planner": self.planner,
                        "max_steps": self.step_cap, "end_action": self.end_action},
            "weights": dataclasses.asdict(self.weights),
            "vehicles": dataclasses.asdict(self.vehicles),
            "world": dataclasses.asdict(self.world),
            "ground_station": dataclasses.asdict(self.ground_station),
        }


SECONDS = Range(0, 86400, low_open=True)
"""A timeout or grace period: more than nothing, at most a day."""
METRES = Range(0, 10000, low_open=True)
"""A distance or altitude: more than nothing, at most 10 km."""
MAP_SIDE = Range(1, MAX_MAP_SIDE, integer=True,
                 note=f" (maps are at most {MAX_MAP_SIDE} x {MAX_MAP_SIDE} cells)")
SPEED = Range(0, 100, low_open=True)
SYSID = Range(1, 255, integer=True)
CELLS = Range(1, math.inf, integer=True)
"""A count of cells (a radius of view, a run of free cells): any beyond the map's longest
side acts as that side, so there is no upper bound (a flight's radius has the ceiling)."""

RANGES: dict[type, dict[str, Range | tuple[Range, ...]]] = {
    MissionConfig: {
        "radius": CELLS,
        "free_space_threshold": CELLS,
        "max_steps": Range(1, 20 * MAX_MAP_SIDE**2, integer=True, optional=True),
    },
    Weights: dict.fromkeys(("free", "boundary", "obstacle"), Range(0, 1e9, low_open=True)),
    VehicleConfig: {
        "altitude_m": dataclasses.replace(METRES, optional=True),
        "fov_deg": Range(0, 180, low_open=True, high_open=True),
        "sysid": dataclasses.replace(SYSID, optional=True),
        "max_lead_cells": Range(0, math.inf, integer=True, optional=True),
    },
    WorldConfig: {
        "cell_size_m": Range(0, 1000, low_open=True),
        "speed_m_s": SPEED,
        "home": (Range(-90, 90, label="latitude"), Range(-180, 180, label="longitude"),
                 Range(-500, 10000, label="altitude")),
        "accel_m_s2": Range(0, 100, low_open=True, optional=True),
        "position_noise_m": Range(0, 100),
    },
    GeoReference: {
        "origin": (Range(-89, 89, label="latitude",
                         note=" (a grid at a pole has no north)"),
                   Range(-180, 180, label="longitude")),
        "heading_deg": Range(-360, 360),
    },
    GroundStationConfig: {
        **dict.fromkeys(("heartbeat_timeout_s", "link_loss_timeout_s", "link_grace_s",
                         "step_timeout_s", "preflight_timeout_s", "telemetry_timeout_s",
                         "landing_timeout_s"), SECONDS),
        **dict.fromkeys(("separation_m", "fence_margin_m", "max_altitude_m",
                         "jump_margin_m", "max_transit_m"), METRES),
        **dict.fromkeys(("acceptance_radius_m", "capture_distance_m"),
                        dataclasses.replace(METRES, optional=True)),
        "speedup": Range(0, 1000, low_open=True),
        "max_speed_m_s": SPEED,
        "reengage_attempts": Range(0, 100, integer=True),
        "gcs_sysid": SYSID,
    },
}
"""The physical range of every numeric field of each config table, by table type."""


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
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    try:
        return parse_config(data, name=path.stem, source=path)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def parse_config(data: dict[str, Any], name: str = "mission", source: Path | None = None
                 ) -> MissionConfig:
    """Build a ``MissionConfig`` from already-parsed TOML data."""
    _keys(data, "", {"map", "mission", "weights", "vehicles", "world", "ground_station",
                     "description"})
    m = _table(data, "map")
    _keys(m, "[map]", {"width", "height", "obstacles", "rows", "origin", "heading_deg"})
    mission = _table(data, "mission")
    _keys(mission, "[mission]", {"start", "target", "radius", "free_space_threshold", "graph",
                                 "planner", "max_steps", "end_action"})
    grid = _grid(m)
    w = _table(data, "weights", required=False)
    _keys(w, "[weights]", {"free", "boundary", "obstacle"})
    weights = Weights(**{k: _number(w, k, "[weights]") for k in w})
    vehicles = _table(data, "vehicles", required=False)
    _keys(vehicles, "[vehicles]", {"autopilot", "low", "high"})
    return MissionConfig(
        name=name,
        grid=grid,
        start=_coord(mission, "start"),
        target=_coord(mission, "target"),
        radius=_int(mission, "radius", "[mission]", 3),
        free_space_threshold=_int(mission, "free_space_threshold", "[mission]", 4),
        graph=_str(mission, "graph", "[mission]", "known"),
        planner=_str(mission, "planner", "[mission]", "thesis"),
        weights=weights,
        max_steps=_int(mission, "max_steps", "[mission]") if "max_steps" in mission else None,
        source=source,
        vehicles=VehiclesConfig(
            autopilot=_str(vehicles, "autopilot", "[vehicles]", "px4"),
            low=_section(VehicleConfig, _table(vehicles, "low", False), "[vehicles.low]"),
            high=_section(VehicleConfig, _table(vehicles, "high", False), "[vehicles.high]"),
        ),
        world=_section(WorldConfig, _table(data, "world", False), "[world]"),
        ground_station=_section(GroundStationConfig, _table(data, "ground_station", False),
                                "[ground_station]"),
        geo=_geo(m),
        end_action=_str(mission, "end_action", "[mission]", "land"),
    )


def _geo(m: dict[str, Any]) -> GeoReference | None:
    """``[map] origin`` and ``heading_deg`` (None without an origin; a heading needs one)."""
    placed = {k: m[k] for k in ("origin", "heading_deg") if k in m}
    if not placed:
        return None
    if "origin" not in placed:
        raise ConfigError("[map] heading_deg needs [map] origin = [lat, lon] (the south-west "
                          "corner of cell (1, 1))")
    origin = placed["origin"]
    if not (isinstance(origin, list) and len(origin) == 2
            and all(type(v) in (int, float) for v in origin)):
        raise ConfigError(f"[map] origin must be [lat, lon] (two numbers), not {origin!r}")
    heading = _number(placed, "heading_deg", "[map]") if "heading_deg" in placed else 0.0
    return GeoReference((float(origin[0]), float(origin[1])), heading)


def _validate(c: MissionConfig) -> None:
    """Check every field of a resolved config; raise ConfigError naming the first bad one."""
    g = c.grid
    for k in ("width", "height"):
        MAP_SIDE.check(getattr(g, k), f"[map] {k}")
    for label, cell in (("start", c.start), ("target", c.target)):
        if not g.in_bounds(cell):
            raise ConfigError(f"[mission] {label} {list(cell)} is outside the "
                              f"{g.width} x {g.height} map")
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
    _choice(c.end_action, END_ACTIONS, "[mission] end_action")
    if gs.max_speed_m_s < c.world.speed_m_s:
        raise ConfigError(f"[ground_station] max_speed_m_s {gs.max_speed_m_s:g} is below "
                          f"[world] speed_m_s {c.world.speed_m_s:g}: telemetry at cruise speed "
                          "would be rejected")
    if gs.capture_distance_m is not None and gs.capture_distance_m >= c.world.cell_size_m / 2:
        raise ConfigError(f"[ground_station] capture_distance_m {gs.capture_distance_m:g} must "
                          f"be below half of [world] cell_size_m {c.world.cell_size_m:g}: a "
                          "vehicle that close to a cell's centre must be over that cell")
    low, high = c.vehicles.low, c.vehicles.high
    if low.sysid is not None and low.sysid == high.sysid and low.url == high.url:
        raise ConfigError(f"[vehicles] low and high share the url and sysid {low.sysid}")
    if low.max_lead_cells is not None:
        raise ConfigError("[vehicles.low] max_lead_cells is the high vehicle's leash; set it "
                          "in [vehicles.high]")
    if high.max_lead_cells is not None and high.max_lead_cells > c.radius - 1:
        raise ConfigError(f"[vehicles.high] max_lead_cells {high.max_lead_cells} must be at "
                          f"most [mission] radius - 1 = {c.radius - 1}, so that the low vehicle "
                          "and every cell it may step into stay in the high vehicle's window")
    if not _connected(g, c.start, c.target):
        raise ConfigError(f"no feasible path from start {list(c.start)} to target "
                          f"{list(c.target)} through free or boundary cells of the map")


def _sections(c: MissionConfig) -> list[tuple[str, Any]]:
    """Each config table with the name it has in a TOML file."""
    return [("[mission]", c), ("[weights]", c.weights), ("[vehicles.low]", c.vehicles.low),
            ("[vehicles.high]", c.vehicles.high), ("[world]", c.world),
            ("[ground_station]", c.ground_station)] + (
                [("[map]", c.geo)] if c.geo is not None else [])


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
    from coopnav_mav.mission.frames import high_altitude
    from coopnav_mav.mission.manager import Altitudes

    v, gs = c.vehicles, c.ground_station
    ceiling = gs.max_altitude_m
    where = f" of {c.source}" if c.source else ""
    above = f"above [ground_station] max_altitude_m {_fmt(ceiling)} m{where}"
    alt = Altitudes.of(c)
    if alt.low > ceiling:
        raise ConfigError(f"the low vehicle's altitude {_fmt(alt.low)} m ([vehicles.low] "
                          f"altitude_m) is {above}")
    if alt.high <= ceiling:
        return
    floor = alt.low + gs.separation_m
    if floor > ceiling:
        raise ConfigError(f"the high vehicle must fly at least {_fmt(floor)} m (the low "
                          f"altitude + [ground_station] separation_m), {above}")
    if v.high.altitude_m is not None:
        raise ConfigError(f"[vehicles.high] altitude_m {_fmt(v.high.altitude_m)} is {above}")
    tangent = math.tan(math.radians(v.high.fov_deg) / 2)
    best = math.floor(ceiling * tangent / c.world.cell_size_m)
    while best > 0 and high_altitude(best, c.world.cell_size_m, v.high.fov_deg, alt.low,
                                     gs.separation_m) > ceiling:
        best -= 1
    fits = (f"the largest radius that fits is {best}" if best >= 1
            else "no radius fits; raise the ceiling, shrink cell_size_m or widen fov_deg")
    raise ConfigError(f"{radius_from} {c.radius} puts the high vehicle at {_fmt(alt.high)} m, "
                      f"{above}; {fits}")


def _connected(g: GridMap, a: Coord, b: Coord) -> bool:
    """Whether a path of 8-adjacent non-obstacle cells leads from a to b."""
    return bool(np.isfinite(free_space_distances(g, g.index(a))[g.index(b)]))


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
        width, height = _int(m, "width", "[map]"), _int(m, "height", "[map]")
        for k, side in (("width", width), ("height", height)):
            MAP_SIDE.check(side, f"[map] {k}")
        obstacles = m.get("obstacles", [])
        if not isinstance(obstacles, list):
            raise ConfigError("[map] obstacles must be a list of tables")
        return GridMap.from_obstacles(width, height, [_obstacle(o, i)
                                                      for i, o in enumerate(obstacles)])
    except MapError as exc:
        raise ConfigError(f"[map] {exc}") from None


def _obstacle(o: Any, i: int) -> Obstacle:
    where = f"[map] obstacles[{i + 1}]"
    if not isinstance(o, dict):
        raise ConfigError(f"{where} must be a table {{ corner = [x, y], length, height }}")
    _keys(o, where, {"corner", "length", "height"})
    return Obstacle(_coord(o, "corner", where), _int(o, "length", where), _int(o, "height", where))


def _table(d: dict[str, Any], key: str, required: bool = True) -> dict[str, Any]:
    if key not in d:
        if required:
            raise ConfigError(f"missing table [{key}]")
        return {}
    if not isinstance(d[key], dict):
        raise ConfigError(f"{key} must be a table")
    return d[key]


def _keys(d: dict[str, Any], where: str, allowed: set[str]) -> None:
    for k in d:
        if k not in allowed:
            raise ConfigError(f"unknown key {k!r} in {where or 'the top level'}; expected one "
                              f"of {', '.join(sorted(allowed))}")


def _section(cls: type, d: dict[str, Any], where: str) -> Any:
    """A dataclass from a TOML table, each value checked against the field's default."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    _keys(d, where, set(fields))
    values: dict[str, Any] = {}
    for k, v in d.items():
        default = fields[k].default
        if isinstance(default, tuple):
            if not (isinstance(v, list) and len(v) == len(default)
                    and all(isinstance(x, int | float) for x in v)):
                raise ConfigError(f"{where} {k} must be a list of {len(default)} numbers")
            v = tuple(float(x) for x in v)
        elif isinstance(default, bool):
            if not isinstance(v, bool):
                raise ConfigError(f"{where} {k} must be true or false, not {v!r}")
        elif isinstance(rule := RANGES[cls].get(k), Range):
            v = _int(d, k, where) if rule.integer else _number(d, k, where)
        elif not isinstance(v, str):
            raise ConfigError(f"{where} {k} must be a string, not {v!r}")
        values[k] = v
    return cls(**values)


def _coord(d: dict[str, Any], key: str, where: str = "[mission]") -> Coord:
    v = d.get(key)
    if not (isinstance(v, list) and len(v) == 2 and all(type(x) is int for x in v)):
        raise ConfigError(f"{where} {key} must be [x, y] with integer x and y, not {v!r}")
    return (v[0], v[1])


def _int(d: dict[str, Any], key: str, where: str, default: int | None = None) -> int:
    if key not in d:
        if default is None:
            raise ConfigError(f"{where} {key} is missing")
        return default
    v = d[key]
    if type(v) is not int:
        raise ConfigError(f"{where} {key} must be an integer, not {v!r}")
    return v


def _number(d: dict[str, Any], key: str, where: str) -> float:
    v = d[key]
    if type(v) not in (int, float):
        raise ConfigError(f"{where} {key} must be a number, not {v!r}")
    return float(v)


def _str(d: dict[str, Any], key: str, where: str, default: str) -> str:
    v = d.get(key, default)
    if not isinstance(v, str):
        raise ConfigError(f"{where} {key} must be a string, not {v!r}")
    return v


def _choice(value: str, choices: tuple[str, ...], where: str) -> None:
    if value not in choices:
        raise ConfigError(f"{where} must be one of {', '.join(choices)}, not {value!r}")
