"""Sweeps: configs x radii x options, run in worker processes or on a Dask cluster, to CSV.

Each run is one ``simulate`` call; its row holds only deterministic fields, so the CSV of
a sweep is byte-identical whatever the number of workers or the scheduler. Rows are
written in task order (configs as given, then planner, graph, threshold, radius), and a
sweep resumes: tasks whose key is already in the CSV are not rerun.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from coopnav_mav.cli import FLAG_RANGES, check_flag, output_file, writing
from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.errors import UserError
from coopnav_mav.planning import GRAPH_MODES, PLANNERS
from coopnav_mav.sim import simulate

KEY = ("config", "planner", "graph", "free_space_threshold", "max_steps", "radius")
COLUMNS = (*KEY, "width", "height", "reached", "status", "steps", "time", "cost",
           "optimal_time", "optimal_cost", "shortest_time", "ratio", "revisits",
           "back_and_forth")
TIMING = ("wall_ms", "ms_per_step", "plan_ms_per_step")


@dataclass(frozen=True)
class Task:
    """One run of a sweep: the config (already resolved) and its key columns."""

    label: str
    config: MissionConfig

    @property
    def key(self) -> tuple[str, ...]:
        """The run's identity in the CSV (as strings, the way the CSV stores them)."""
        c = self.config
        return (self.label, c.planner, c.graph, str(c.free_space_threshold), str(c.step_cap),
                str(c.radius))


def run_task(task: Task, timing: bool = False) -> dict[str, Any]:
    """Simulate one task and return its CSV row (timing columns only when asked)."""
    t0 = time.perf_counter()
    r = simulate(task.config)
    wall = time.perf_counter() - t0
    c = task.config
    row: dict[str, Any] = dict(zip(KEY, task.key, strict=True))
    row.update(width=c.grid.width, height=c.grid.height, reached=r.reached, status=r.status,
               steps=r.steps, time=r.time, cost=r.cost, optimal_time=r.reference.optimal_time,
               optimal_cost=r.reference.optimal_cost, shortest_time=r.reference.shortest_time,
               ratio=r.ratio,
               revisits=r.revisits, back_and_forth=r.back_and_forth)
    if timing:
        row.update(wall_ms=round(wall * 1000, 3),
                   ms_per_step=round(wall * 1000 / max(1, len(r.records)), 3),
                   plan_ms_per_step=round(r.planning_s * 1000 / max(1, len(r.records)), 3))
    return {k: str(v) for k, v in row.items()}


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
        raise UserError(f"{flag} {text!r} must be LO:HI, LO:HI:STEP or R,R,... with "
                        "integers, LO <= HI") from None
    if len(radii) > MAX_RADII:
        raise UserError(f"{flag} {text} names {len(radii)} radii; at most {MAX_RADII}")
    for r in radii:
        check_flag("radius", r, flag)
    return radii


def expand_configs(paths: Iterable[str]) -> list[Path]:
    """Config files named directly, and every ``*.toml`` under a named folder (sorted)."""
    out: list[Path] = []
    for name in paths:
        p = Path(name)
        if p.is_dir():
            found = sorted(p.rglob("*.toml"))
            if not found:
                raise UserError(f"{p}: folder holds no .toml configs")
            out.extend(found)
        else:
            out.append(p)
    return out


def make_tasks(paths: Sequence[Path], radii: Sequence[int], planners: Sequence[str | None],
               graphs: Sequence[str | None], thresholds: Sequence[int | None],
               max_steps: int | None = None) -> list[Task]:
    """Every combination, in task order; ``None`` keeps the config's own setting."""
    tasks = []
    for path in paths:
        base = load_config(path)
        for planner, graph, threshold, radius in itertools.product(planners, graphs,
                                                                    thresholds, radii):
            try:
                config = base.replace(planner=planner, graph=graph,
                                      free_space_threshold=threshold, radius=radius,
                                      max_steps=max_steps)
            except UserError as exc:
                raise UserError(f"{path}: {exc}") from None
            tasks.append(Task(path.as_posix(), config))
    return tasks


def read_rows(path: Path, columns: Sequence[str]) -> list[dict[str, str]]:
    """Rows of an existing sweep CSV (empty if there is none); its header must match."""
    if not path.exists():
        return []
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames is None:
                return []
            if tuple(reader.fieldnames) != tuple(columns):
                raise UserError(f"{path} has columns {','.join(reader.fieldnames)}, not this "
                                "sweep's; write to another --out or delete it")
            return list(reader)
    except (UnicodeDecodeError, csv.Error):
        raise UserError(f"{path} is not a sweep CSV; write to another --out or delete "
                        "it") from None


def run_sweep(tasks: Sequence[Task], out: Path, jobs: int = 1, scheduler: str | None = None,
              timing: bool = False, progress: bool = False) -> list[dict[str, str]]:
    """Run the tasks not yet in ``out``, append each row as it finishes, then rewrite the
    CSV in task order (rows of other sweeps already in the file first); return the rows
    of ``tasks``."""
    columns = COLUMNS + TIMING if timing else COLUMNS
    existing = read_rows(out, columns)
    done = {tuple(r[k] for k in KEY): r for r in existing}
    todo = [t for t in tasks if t.key not in done]
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("a", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, columns, lineterminator="\n")
        if not existing:
            f.seek(0)
            f.truncate()
            writer.writeheader()
        bar = tqdm(total=len(todo), unit="run", disable=not progress, file=sys.stderr,
                   smoothing=0.05)
        for row in _execute(todo, jobs, scheduler, timing):
            writer.writerow(row)
            f.flush()
            done[tuple(row[k] for k in KEY)] = row
            bar.update()
        bar.close()
    wanted = {t.key for t in tasks}
    rows = [done[t.key] for t in tasks]
    others = [r for r in existing if tuple(r[k] for k in KEY) not in wanted]
    tmp = out.with_name(out.name + ".tmp")
    with tmp.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, columns, lineterminator="\n")
        writer.writeheader()
        writer.writerows(others + rows)
    tmp.replace(out)
    return rows


def _execute(tasks: Sequence[Task], jobs: int, scheduler: str | None, timing: bool
             ) -> Iterator[dict[str, str]]:
    """Rows of the tasks in completion order: in-process, in a process pool, or on Dask."""
    if not tasks:
        return
    if scheduler is not None:
        yield from _on_dask(tasks, scheduler, timing)
    elif jobs <= 1:
        for t in tasks:
            yield run_task(t, timing)
    else:
        with ProcessPoolExecutor(max_workers=min(jobs, len(tasks))) as pool:
            futures = [pool.submit(run_task, t, timing) for t in tasks]
            for fut in as_completed(futures):
                yield fut.result()


def _on_dask(tasks: Sequence[Task], scheduler: str, timing: bool) -> Iterator[dict[str, str]]:
    """Run the tasks on the dask.distributed cluster at ``scheduler``."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise UserError("--scheduler needs dask.distributed: pip install "
                        "'coopnav-mav[dask]'") from None
    try:
        client = Client(scheduler, timeout=10)
    except OSError as exc:
        raise UserError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    with client:
        futures = client.map(run_task, list(tasks), timing=timing, pure=False)
        for fut in dask_completed(futures):
            yield fut.result()


def _choices(text: str | None, parse: Callable[[str], Any], allowed: Sequence[Any] | None,
             flag: str) -> list[Any]:
    """A comma-separated option value as a list; [None] (the config's own) when absent."""
    if text is None:
        return [None]
    try:
        values = [parse(v) for v in text.split(",")]
    except ValueError:
        raise UserError(f"{flag} {text!r} must be a comma-separated list") from None
    bad = [v for v in values if allowed is not None and v not in allowed]
    if bad:
        raise UserError(f"{flag} {bad[0]!r} is not one of {', '.join(map(str, allowed))}")
    dest = flag.removeprefix("--").replace("-", "_")
    for v in values:
        if dest in FLAG_RANGES:
            check_flag(dest, v)
    return values


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopnav sweep`` to the CLI."""
    p = sub.add_parser("sweep", help="run configs x radii x options, in parallel, to CSV")
    p.add_argument("configs", nargs="+", metavar="CONFIG_OR_DIR",
                   help="mission configs, or folders of them")
    p.add_argument("--radius", required=True, help="radii: LO:HI (inclusive), LO:HI:STEP "
                   "or R,R,...")
    p.add_argument("--free-space-threshold", metavar="T[,T...]",
                   help="Algorithm 2's threshold(s) (default: each config's)")
    p.add_argument("--graph", metavar="MODE[,MODE]",
                   help=f"graph mode(s): {', '.join(GRAPH_MODES)} (default: each config's)")
    p.add_argument("--planner", metavar="NAME[,NAME...]",
                   help="planner(s) (default: each config's)")
    p.add_argument("--max-steps", type=int,
                   help="end a run as step-cap after this many moves (default: each config's)")
    p.add_argument("--jobs", type=int, default=min(os.cpu_count() or 1,
                                                    int(FLAG_RANGES["jobs"].high)),
                   help="worker processes (default: one per CPU)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on this dask.distributed scheduler instead of local processes")
    p.add_argument("--out", type=Path, required=True, help="results CSV (resumed if present)")
    p.add_argument("--plot", type=Path, metavar="CURVES.png",
                   help="also draw time vs radius per environment (PNG, or the format "
                   "the suffix names)")
    p.add_argument("--timing", action="store_true",
                   help="add wall_ms, ms_per_step (both of the whole simulation) and "
                   "plan_ms_per_step (the planner alone) columns; these vary run to run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a sweep from the command line and print a one-line summary."""
    output_file(args.out, "--out")
    if args.plot is not None:
        from coopnav_mav.plotting import figure_file

        figure_file(args.plot, "--plot")
    tasks = make_tasks(
        expand_configs(args.configs), parse_radii(args.radius),
        _choices(args.planner, str, sorted(PLANNERS), "--planner"),
        _choices(args.graph, str, GRAPH_MODES, "--graph"),
        _choices(args.free_space_threshold, int, None, "--free-space-threshold"),
        args.max_steps)
    t0 = time.perf_counter()
    with writing(args.out, "--out"):
        rows = run_sweep(tasks, args.out, args.jobs, args.scheduler, args.timing,
                         progress=not args.quiet and sys.stderr.isatty())
    wall = time.perf_counter() - t0
    reached = sum(r["reached"] == "True" for r in rows)
    print(f"{len(rows)} runs ({reached} reached the target) in {wall:.1f} s -> {args.out}")
    if args.plot is not None:
        from coopnav_mav.plotting import save, sweep_figure

        save(sweep_figure(rows), args.plot)
        print(f"wrote {args.plot}")
    return 0
