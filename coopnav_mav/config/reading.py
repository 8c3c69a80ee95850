"""Reading a mission TOML file into a checked ``MissionConfig``: tables, keys and their types."""

from __future__ import annotations

import dataclasses
import functools
import tomllib
import types
import typing
from collections.abc import Collection
from pathlib import Path
from typing import Any

from coopnav_mav.config.checks import (
    validated,
)
from coopnav_mav.config.ranges import (
    MAP_SIDE,
    ConfigError,
)
from coopnav_mav.config.schema import (
    GeoReference,
    GroundStationConfig,
    MissionConfig,
    VehiclesConfig,
    WorldConfig,
)
from coopnav_mav.errors import parse_nested
from coopnav_mav.grid import GridMap, MapError, Obstacle
from coopnav_mav.perception.settings import MapChange, SensorConfig
from coopnav_mav.planning import Weights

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
