"""`coopnav ...`: the command-line interface.

Each command is a function over parsed arguments returning an exit status; errors a user
can cause (``UserError``) print one sentence and exit 2, without a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
from collections.abc import Collection, Iterator, Sequence
from pathlib import Path

from coopnav_mav.config import (
    RANGES,
    GroundStationConfig,
    MissionConfig,
    Range,
    check_url,
    load_config,
)
from coopnav_mav.errors import UserError
from coopnav_mav.grid import Coord, GridMap, KnownMap
from coopnav_mav.planning import GRAPH_MODES, PLANNERS, Problem, make_planner
from coopnav_mav.sim import simulate


def add_mission_options(p: argparse.ArgumentParser) -> None:
    """The flags that override a config's ``[mission]`` table."""
    p.add_argument("config", help="mission config (TOML)")
    p.add_argument("--radius", type=int, help="radius of view r (cells)")
    p.add_argument("--free-space-threshold", type=int, help="Algorithm 2's threshold")
    p.add_argument("--graph", choices=GRAPH_MODES, help="plan on the known map or the true map")
    p.add_argument("--planner", choices=sorted(PLANNERS), help="planner (default: thesis)")


FLAG_RANGES: dict[str, Range] = {
    "radius": RANGES[MissionConfig]["radius"],
    "free_space_threshold": RANGES[MissionConfig]["free_space_threshold"],
    "max_steps": RANGES[MissionConfig]["max_steps"],
    "speedup": RANGES[GroundStationConfig]["speedup"],
    "gcs_sysid": RANGES[GroundStationConfig]["gcs_sysid"],
    "jobs": Range(1, 256, integer=True),
}
"""Numeric flags (by argparse dest) and the range of the config field each overrides (or,
for ``--jobs``, its own: worker processes are forked up front)."""


def check_flag(dest: str, value: float, flag: str | None = None) -> None:
    """Raise UserError naming ``flag`` (default ``--dest``) unless ``value`` is in the range
    of ``dest``."""
    rule = FLAG_RANGES[dest]
    if not rule.contains(value):
        flag = flag or f"--{dest.replace('_', '-')}"
        raise UserError(f"{flag} must be {rule.describe()}, not {value!r}")


URL_FLAGS = ("low", "high")
"""Flags (by argparse dest) holding a vehicle's connection URL."""


def check_flags(args: argparse.Namespace) -> None:
    """Every numeric and URL flag given, before a command reads any file. Flags holding
    text (a sweep's comma-separated lists) are checked value by value where parsed."""
    for dest in FLAG_RANGES:
        value = getattr(args, dest, None)
        if isinstance(value, int | float):
            check_flag(dest, value)
    for dest in URL_FLAGS:
        if (url := getattr(args, dest, None)) is not None:
            check_url(url, f"--{dest}")


def output_file(path: str | Path, flag: str, suffixes: Collection[str] | None = None) -> Path:
    """An output file named with ``flag``, checked before any work is done: not a folder,
    a suffix among ``suffixes`` (lower case, without the dot) when given, its folder
    created if missing, and writable (probed by opening it for appending)."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{flag} {path} is a folder; name a file")
    suffix = path.suffix.lower().lstrip(".")
    if suffixes is not None and suffix not in suffixes:
        named = f"suffix .{suffix}" if suffix else "no suffix"
        raise UserError(f"{flag} {path} has {named}; use one of "
                        + ", ".join(f".{s}" for s in sorted(suffixes)))
    with writing(path, flag):
        path.parent.mkdir(parents=True, exist_ok=True)
        existed = path.exists()
        with path.open("ab"):
            pass
        if not existed:
            path.unlink()
    return path


@contextlib.contextmanager
def writing(path: Path, flag: str = "") -> Iterator[None]:
    """Turn an OSError while writing ``path`` (named with ``flag``) into one sentence."""
    try:
        yield
    except OSError as exc:
        named = f"{flag} {path}" if flag else str(path)
        raise UserError(f"{named} cannot be written ({exc.strerror or exc})") from None


def mission_config(args: argparse.Namespace) -> MissionConfig:
    """The config named on the command line with its flags applied."""
    config = load_config(args.config)
    try:
        return config.replace(radius=args.radius, free_space_threshold=args.free_space_threshold,
                              graph=args.graph, planner=args.planner)
    except UserError as exc:
        raise UserError(f"{args.config}: {exc}") from None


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


def cmd_sim(args: argparse.Namespace) -> int:
    """Run a mission on the grid and print its result."""
    config = mission_config(args)
    result = simulate(config)
    if args.json:
        print_json(result.to_json())
        return 0
    ref = result.reference
    print(f"{config.name}: {result.status} in {result.steps} steps, time {result.time:.2f} "
          f"(minimum {ref.optimal_time:.2f}, ratio {result.ratio:.3f}), "
          f"cost {result.cost:.2f}")
    print(f"radius {config.radius}, threshold {config.free_space_threshold}, graph "
          f"{config.graph}, planner {config.planner}")
    known = KnownMap(config.grid.width, config.grid.height)
    for cell in result.path:
        known.reveal(cell, config.radius)
    marks = dict.fromkeys(result.path, "*")
    marks[config.start], marks[config.target] = "S", "T"
    print(render(config.grid, known, marks))
    return 0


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


def cmd_pois(args: argparse.Namespace) -> int:
    """Print the points of interest of a first planning step at ``--at``."""
    config = mission_config(args)
    at = args.at
    if not config.grid.in_bounds(at):
        raise UserError(f"--at {at[0]},{at[1]} is outside the "
                        f"{config.grid.width} x {config.grid.height} map")
    known = KnownMap(config.grid.width, config.grid.height)
    known.reveal(at, config.radius)
    problem = Problem(config.grid, at, config.target, config.free_space_threshold,
                      config.graph, config.weights)
    decision = make_planner(config.planner, problem).plan(known, at)
    if args.json:
        print_json({"pois": [list(p) for p in decision.pois]})
        return 0
    print(f"{len(decision.pois)} points of interest at {at} (r = {config.radius}, "
          f"threshold {config.free_space_threshold}): "
          + " ".join(f"({x},{y})" for x, y in decision.pois))
    if decision.chosen:
        print(f"chosen {decision.chosen} (J = {decision.chosen_cost:.2f}), next cell "
              f"{decision.next_cell}")
    marks = dict.fromkeys(decision.pois, "P")
    marks[at] = "@"
    print(render(config.grid, known, marks))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``coopnav`` argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="coopnav", description="Plan, simulate and fly cooperative two-vehicle missions "
        "(the thesis planner, MAVLink vehicles, bundled mocks).")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("sim", help="run a mission on the grid (no vehicles)")
    add_mission_options(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=cmd_sim)

    p = sub.add_parser("pois", help="points of interest of one planning step")
    add_mission_options(p)
    p.add_argument("--at", type=parse_cell, required=True, metavar="X,Y",
                   help="the vehicles' cell")
    p.add_argument("--json", action="store_true", help="print the POIs as JSON")
    p.set_defaults(func=cmd_pois)

    from coopnav_mav import cli_signing, generate, importers, plot_cli, sweep
    from coopnav_mav.mission import cli as mission_cli  # run, report
    from coopnav_mav.view import cli as view_cli  # view
    for module in (generate, sweep, plot_cli, mission_cli, view_cli, cli_signing, importers):
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``coopnav`` console script."""
    args = build_parser().parse_args(argv)
    try:
        check_flags(args)
        return args.func(args)
    except UserError as exc:
        print(f"coopnav: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("coopnav: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `coopnav sim ... | head`: the reader left, nothing to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
