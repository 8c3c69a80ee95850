"""What several subcommands share: the mission flags, flag checks, cell and number types,
JSON and ASCII output, maps written to a folder."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from coopnav_mav.config import GroundStationConfig, MissionConfig, load_config
from coopnav_mav.config.checks import RANGES, check_url
from coopnav_mav.config.ranges import Range
from coopnav_mav.errors import UserError
from coopnav_mav.families import GeneratedMap
from coopnav_mav.grid import Coord, GridMap, KnownMap
from coopnav_mav.outputs import refuse_overwrite, writing
from coopnav_mav.perception.settings import NOISE_LEVELS, SENSOR_KINDS
from coopnav_mav.planning import GRAPH_MODES, PLANNERS

MISSION_FLAGS = ("radius", "free_space_threshold", "graph", "planner")
"""The ``[mission]`` fields a flag of the same name (``--free-space-threshold``) overrides."""


def add_mission_options(p: argparse.ArgumentParser) -> None:
    """The flags that override a config's ``[mission]`` table."""
    p.add_argument("config", help="mission config (TOML)")
    p.add_argument("--radius", type=int, help="radius of view r (cells)")
    p.add_argument("--free-space-threshold", type=int, help="Algorithm 2's threshold")
    p.add_argument("--graph", choices=GRAPH_MODES, help="plan on the known map or the true map")
    p.add_argument("--planner", choices=sorted(PLANNERS), help="planner (default: thesis)")


def add_sensor_options(p: argparse.ArgumentParser) -> None:
    """The flags that override a config's ``[sensor] kind`` and ``noise``."""
    p.add_argument("--sensor", choices=SENSOR_KINDS, help="the true-map window or the camera")
    p.add_argument("--sensor-noise", choices=NOISE_LEVELS, help="the synthetic camera's noise")


def _range_of(section: type, key: str) -> Range:
    """The range of one numeric config field (a scalar field, not a list such as home)."""
    rule = RANGES[section][key]
    if not isinstance(rule, Range):
        raise TypeError(f"{section.__name__}.{key} is a list field; a flag overrides one number")
    return rule


FLAG_RANGES: dict[str, Range] = {
    "radius": _range_of(MissionConfig, "radius"),
    "free_space_threshold": _range_of(MissionConfig, "free_space_threshold"),
    "max_steps": _range_of(MissionConfig, "max_steps"),
    "speedup": _range_of(GroundStationConfig, "speedup"),
    "gcs_sysid": _range_of(GroundStationConfig, "gcs_sysid"),
    "timeout": _range_of(GroundStationConfig, "heartbeat_timeout_s"),
    "jobs": Range(1, 256, integer=True),
}
"""Numeric flags (by argparse dest) and the range of the config field each overrides
(``signing setup --timeout`` waits for heartbeats, as ``heartbeat_timeout_s`` does), or,
for ``--jobs``, its own: worker processes are forked up front."""


def flag_name(dest: str) -> str:
    """``free_space_threshold`` -> ``--free-space-threshold``."""
    return f"--{dest.replace('_', '-')}"


def check_flag(dest: str, value: float, flag: str | None = None) -> None:
    """Raise UserError naming ``flag`` (default ``--dest``) unless ``value`` is in the range
    of ``dest``."""
    rule = FLAG_RANGES[dest]
    if not rule.contains(value):
        raise UserError(f"{flag or flag_name(dest)} must be {rule.describe()}, not {value!r}")


URL_FLAGS = ("low", "high")
"""Flags (by argparse dest) holding a vehicle's connection URL."""


INPUT_FILES = {
    "config": "the config CONFIG",
    "configs": "the config",
    "source": "the map SOURCE",
    "scen": "the --scen file",
    "key": "the --key file",
    "current_key": "the --current-key file",
    "signing_key": "the --signing-key file",
}
"""Arguments (by argparse dest) naming files a command reads, and how a message names each."""
INPUT_FOLDERS = {"run_dir": (".jsonl", ".tlog"), "configs": (".toml",)}
"""Arguments naming folders a command reads, and the suffixes of the files it reads there."""
OUTPUT_FLAGS = ("out", "plot", "kml", "geojson", "plan", "animate")
"""Flags (by dest) naming a file a command writes (``generate``'s ``--out`` folder too)."""


def _paths(value: object) -> list[Path]:
    """The paths an argument holds (one, or a list of them; none if not given)."""
    values = value if isinstance(value, list) else [value]
    return [Path(v) for v in values if isinstance(v, str | Path)]


def check_outputs(args: argparse.Namespace) -> None:
    """No output flag may name a file the command reads (``refuse_overwrite``)."""
    outputs = {flag_name(d): p for d in OUTPUT_FLAGS for p in _paths(getattr(args, d, None))}
    if not outputs:
        return
    inputs = {
        f"{label} {p}" if dest == "configs" else label: p
        for dest, label in INPUT_FILES.items()
        for p in _paths(getattr(args, dest, None))
    }
    folders = {
        "the folder" if dest == "configs" else dest.upper(): (p, suffixes)
        for dest, suffixes in INPUT_FOLDERS.items()
        for p in _paths(getattr(args, dest, None))
        if p.is_dir()
    }
    refuse_overwrite(outputs, inputs, folders)


def check_flags(args: argparse.Namespace) -> None:
    """Every numeric and URL flag given, and that no output replaces an input, before a
    command reads any file. Flags holding text (a sweep's comma-separated lists) are
    checked value by value where parsed."""
    for dest in FLAG_RANGES:
        value = getattr(args, dest, None)
        if isinstance(value, int | float):
            check_flag(dest, value)
    for dest in URL_FLAGS:
        if (url := getattr(args, dest, None)) is not None:
            check_url(url, f"--{dest}")
    check_outputs(args)


def with_flags(
    config: MissionConfig, source: object, shown: dict[str, str] | None = None, **changes: object
) -> MissionConfig:
    """``config`` with the flags' values ``changes`` (by dest; None: not given) applied; a
    value the config rejects is named as the flag (or as ``shown`` says), with the file it
    does not fit."""
    given = {dest: value for dest, value in changes.items() if value is not None}
    try:
        return config.replace(**given)
    except UserError as exc:
        flags = " ".join(
            (shown or {}).get(dest, f"{flag_name(dest)} {value}") for dest, value in given.items()
        )
        raise UserError(f"{flags} does not fit {source}: {exc}") from None


def mission_config(args: argparse.Namespace) -> MissionConfig:
    """The config named on the command line with its flags applied (``--sensor`` and
    ``--sensor-noise`` set ``[sensor] kind`` and ``noise``)."""
    config = load_config(args.config)
    changes: dict[str, object] = {dest: getattr(args, dest) for dest in MISSION_FLAGS}
    sensor = {
        key: value
        for key, value in (
            ("kind", getattr(args, "sensor", None)),
            ("noise", getattr(args, "sensor_noise", None)),
        )
        if value is not None
    }
    shown = {}
    if sensor:
        changes["sensor"] = dataclasses.replace(config.sensor, **sensor)
        shown["sensor"] = " ".join(
            f"{flag} {sensor[key]}"
            for key, flag in (("kind", "--sensor"), ("noise", "--sensor-noise"))
            if key in sensor
        )
    return with_flags(config, args.config, shown, **changes)


def print_json(data: object) -> None:
    """One JSON document on stdout, byte-identical for equal data."""
    sys.stdout.write(json.dumps(data, separators=(", ", ": ")) + "\n")


def render(grid: GridMap, known: KnownMap | None, marks: dict[Coord, str]) -> str:
    """ASCII picture, top row first: ``#`` obstacle, ``+`` boundary, ``.`` free, ``:``
    unknown, then the given marks on top."""
    lines = []
    for y in range(grid.height, 0, -1):
        row = []
        for x in range(1, grid.width + 1):
            c = (x, y)
            if c in marks:
                row.append(marks[c])
            elif known is not None and c not in known:
                row.append(":")
            else:
                row.append(".+#"[grid[c]])
        lines.append("".join(row))
    return "\n".join(lines)


def output_path(text: str) -> Path:
    """The type of every output flag: a path, never an empty one (an unset shell variable,
    ``--out "$DIR"``, would otherwise write into the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("is empty; name a file (or a folder) to write")
    return Path(text)


def parse_cell(text: str) -> Coord:
    """``X,Y`` -> (x, y)."""
    try:
        x, y = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y with integers, not {text!r}") from None
    return (x, y)


def positive_float(text: str) -> float:
    """A finite number > 0 (a speedup, say)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, not {text!r}")
    return value


MAX_RADII = 1024
"""Most radii one ``--radius`` (or ``plot --compare``) may name."""


def parse_radii(text: str, flag: str = "--radius") -> list[int]:
    """``3:16`` (inclusive), ``3:16:2`` or ``3,5,8`` -> the list of radii (each >= 1, at
    most ``MAX_RADII`` of them); errors name ``flag``."""
    try:
        if ":" in text:
            parts = [int(v) for v in text.split(":")]
            if len(parts) not in (2, 3):
                raise ValueError
            lo, hi, step = (*parts, 1) if len(parts) == 2 else parts
            if step < 1 or hi < lo:
                raise ValueError
            check_flag("radius", lo, flag)
            count = (hi - lo) // step + 1
            if count > MAX_RADII:
                raise UserError(f"{flag} {text} names {count} radii; at most {MAX_RADII}")
            radii = list(range(lo, hi + 1, step))
        else:
            radii = [int(v) for v in text.split(",")]
    except ValueError:
        raise UserError(
            f"{flag} {text!r} must be LO:HI, LO:HI:STEP or R,R,... with integers, LO <= HI"
        ) from None
    if len(radii) > MAX_RADII:
        raise UserError(f"{flag} {text} names {len(radii)} radii; at most {MAX_RADII}")
    for r in radii:
        check_flag("radius", r, flag)
    return radii


def save_maps(maps: Sequence[GeneratedMap], out: Path) -> list[Path]:
    """Write each map to ``out/<stem>.toml`` (the folder created); the paths written."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create the folder --out {out}: {exc.strerror}") from None
    paths = []
    for m in maps:
        path = out / f"{m.stem}.toml"
        with writing(path, "--out"):
            path.write_text(m.text, encoding="utf-8")
        paths.append(path)
    return paths
