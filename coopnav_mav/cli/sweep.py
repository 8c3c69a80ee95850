"""``coopnav sweep CONFIG_OR_DIR ... --radius ... --out CSV``: configs x radii x options, run
in worker processes or on a Dask cluster, to CSV (the library is ``coopnav_mav.sweep``)."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from coopnav_mav.cli.common import FLAG_RANGES, check_flag, output_path, parse_radii
from coopnav_mav.errors import UserError
from coopnav_mav.outputs import output_file, writing
from coopnav_mav.perception.settings import NOISE_LEVELS, SENSOR_KINDS
from coopnav_mav.planning import GRAPH_MODES, PLANNERS
from coopnav_mav.sweep import expand_configs, make_tasks, pending, run_sweep


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav sweep``."""
    p.add_argument(
        "configs", nargs="+", metavar="CONFIG_OR_DIR", help="mission configs, or folders of them"
    )
    p.add_argument(
        "--radius", required=True, help="radii: LO:HI (inclusive), LO:HI:STEP or R,R,..."
    )
    p.add_argument(
        "--free-space-threshold",
        metavar="T[,T...]",
        help="Algorithm 2's threshold(s) (default: each config's)",
    )
    p.add_argument(
        "--graph",
        metavar="MODE[,MODE]",
        help=f"graph mode(s): {', '.join(GRAPH_MODES)} (default: each config's)",
    )
    p.add_argument(
        "--planner", metavar="NAME[,NAME...]", help="planner(s) (default: each config's)"
    )
    p.add_argument(
        "--sensor",
        metavar="KIND[,KIND]",
        help=f"sensor(s): {', '.join(SENSOR_KINDS)} (default: each config's); a camera run "
        "adds the sensor, sensor_noise, collisions and map_accuracy columns",
    )
    p.add_argument(
        "--sensor-noise",
        metavar="LEVEL[,LEVEL...]",
        help=f"the camera's noise level(s): {', '.join(NOISE_LEVELS)} (default: each config's)",
    )
    p.add_argument(
        "--max-steps",
        type=int,
        help="end a run as step-cap after this many moves (default: each config's)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=min(os.cpu_count() or 1, int(FLAG_RANGES["jobs"].high)),
        help="worker processes (default: one per CPU)",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run on this dask.distributed scheduler instead of local processes",
    )
    p.add_argument(
        "--out", type=output_path, required=True, help="results CSV (resumed if present)"
    )
    p.add_argument(
        "--plot",
        type=output_path,
        metavar="CURVES.png",
        help="also draw time vs radius per environment (PNG, or the format the suffix names)",
    )
    p.add_argument(
        "--timing",
        action="store_true",
        help="add wall_ms, ms_per_step (both of the whole simulation) and "
        "plan_ms_per_step (the planner alone) columns; these vary run to run",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)


def _choices(
    text: str | None, parse: Callable[[str], Any], allowed: Sequence[Any] | None, flag: str
) -> list[Any]:
    """A comma-separated option value as a list; [None] (the config's own) when absent."""
    if text is None:
        return [None]
    try:
        values = [parse(v) for v in text.split(",")]
    except ValueError:
        raise UserError(f"{flag} {text!r} must be a comma-separated list") from None
    bad = [v for v in values if allowed is not None and v not in allowed]
    if bad:
        raise UserError(f"{flag} {bad[0]!r} is not one of {', '.join(map(str, allowed or ()))}")
    dest = flag.removeprefix("--").replace("-", "_")
    for v in values:
        if dest in FLAG_RANGES:
            check_flag(dest, v)
    return values


def summary(runs: int, reached: int, ran: int, wall_s: float, out: Path) -> str:
    """The sweep's one line: how many runs, how many reached the target, and, for a resumed
    sweep, how many ran now and how many were already in the CSV."""
    outcome = f"{runs} runs ({reached} reached the target)"
    if ran == runs:
        return f"{outcome} in {wall_s:.1f} s -> {out}"
    if ran == 0:
        return (
            f"all {runs} runs were already in {out}, so nothing ran ({reached} reached the target)"
        )
    before = runs - ran
    return (
        f"{outcome}: {ran} ran in {wall_s:.1f} s, {before} "
        f"{'was' if before == 1 else 'were'} already in {out}"
    )


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a sweep from the command line and print a one-line summary."""
    output_file(args.out, "--out")
    if args.plot is not None:
        from coopnav_mav.plotting.files import figure_file

        figure_file(args.plot, "--plot")
    tasks = make_tasks(
        expand_configs(args.configs),
        parse_radii(args.radius),
        _choices(args.planner, str, sorted(PLANNERS), "--planner"),
        _choices(args.graph, str, GRAPH_MODES, "--graph"),
        _choices(args.free_space_threshold, int, None, "--free-space-threshold"),
        args.max_steps,
        _choices(args.sensor, str, SENSOR_KINDS, "--sensor"),
        _choices(args.sensor_noise, str, NOISE_LEVELS, "--sensor-noise"),
    )
    t0 = time.perf_counter()
    with writing(args.out, "--out"):
        ran = len(pending(tasks, args.out, args.timing))
        rows = run_sweep(
            tasks,
            args.out,
            args.jobs,
            args.scheduler,
            args.timing,
            progress=not (args.quiet or args.log_quiet) and sys.stderr.isatty(),
        )
    reached = sum(r["reached"] == "True" for r in rows)
    print(summary(len(rows), reached, ran, time.perf_counter() - t0, args.out))
    if args.plot is not None:
        from coopnav_mav.plotting.files import save
        from coopnav_mav.plotting.sweeps import sweep_figure

        save(sweep_figure(rows), args.plot)
        print(f"wrote {args.plot}")
    return 0
