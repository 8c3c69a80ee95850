"""Sweeps: configs x radii x options, run in worker processes or on a Dask cluster, to CSV.

Each run is one ``simulate`` call; its row holds only deterministic fields, so the CSV of
a sweep is byte-identical whatever the number of workers or the scheduler. Rows are
written in task order (configs as given, then planner, graph, threshold, radius), and a
sweep resumes: tasks whose key is already in the CSV are not rerun.
"""

from __future__ import annotations

import csv
import itertools
import sys
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.errors import UserError
from coopnav_mav.planning.graph import load_compiled_search
from coopnav_mav.sim import simulate

KEY = ("config", "planner", "graph", "free_space_threshold", "max_steps", "radius")
COLUMNS = (
    *KEY,
    "width",
    "height",
    "reached",
    "status",
    "steps",
    "time",
    "cost",
    "optimal_time",
    "optimal_cost",
    "shortest_time",
    "ratio",
    "revisits",
    "back_and_forth",
)
TIMING = ("wall_ms", "ms_per_step", "plan_ms_per_step")
COMPILED_BATCH = 80
"""From this many runs on, scipy's faster search repays its import (``SMALL_GRAPH``)."""


@dataclass(frozen=True)
class Task:
    """One run of a sweep: the config (already resolved) and its key columns."""

    label: str
    config: MissionConfig

    @property
    def key(self) -> tuple[str, ...]:
        """The run's identity in the CSV (as strings, the way the CSV stores them)."""
        c = self.config
        return (
            self.label,
            c.planner,
            c.graph,
            str(c.free_space_threshold),
            str(c.step_cap),
            str(c.radius),
        )


def run_task(task: Task, timing: bool = False) -> dict[str, Any]:
    """Simulate one task and return its CSV row (timing columns only when asked)."""
    t0 = time.perf_counter()
    r = simulate(task.config)
    wall = time.perf_counter() - t0
    c = task.config
    row: dict[str, Any] = dict(zip(KEY, task.key, strict=True))
    row.update((k, v) for k, v in r.to_json().items() if k in COLUMNS)
    row.update(width=c.grid.width, height=c.grid.height, ratio=r.ratio)
    if timing:
        row.update(
            wall_ms=round(wall * 1000, 3),
            ms_per_step=round(wall * 1000 / max(1, len(r.records)), 3),
            plan_ms_per_step=round(r.planning_s * 1000 / max(1, len(r.records)), 3),
        )
    return {k: str(v) for k, v in row.items()}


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


def make_tasks(
    paths: Sequence[Path],
    radii: Sequence[int],
    planners: Sequence[str | None],
    graphs: Sequence[str | None],
    thresholds: Sequence[int | None],
    max_steps: int | None = None,
) -> list[Task]:
    """Every combination, in task order; ``None`` keeps the config's own setting."""
    tasks = []
    for path in paths:
        base = load_config(path)
        for planner, graph, threshold, radius in itertools.product(
            planners, graphs, thresholds, radii
        ):
            try:
                config = base.replace(
                    planner=planner,
                    graph=graph,
                    free_space_threshold=threshold,
                    radius=radius,
                    max_steps=max_steps,
                )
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
                raise UserError(
                    f"{path} has columns {','.join(reader.fieldnames)}, not this "
                    "sweep's; write to another --out or delete it"
                )
            return list(reader)
    except (UnicodeDecodeError, csv.Error):
        raise UserError(f"{path} is not a sweep CSV; write to another --out or delete it") from None


def row_key(row: Mapping[str, str]) -> tuple[str, ...]:
    """The key columns of a CSV row (a ``Task.key``)."""
    return tuple(row[k] for k in KEY)


def columns_of(timing: bool = False) -> tuple[str, ...]:
    """The CSV columns of a sweep, with or without the timing columns."""
    return COLUMNS + TIMING if timing else COLUMNS


def pending(tasks: Sequence[Task], out: Path, timing: bool = False) -> list[Task]:
    """The tasks whose rows ``out`` does not hold yet (the ones ``run_sweep`` will run)."""
    done = {row_key(r) for r in read_rows(out, columns_of(timing))}
    return [t for t in tasks if t.key not in done]


def run_sweep(
    tasks: Sequence[Task],
    out: Path,
    jobs: int = 1,
    scheduler: str | None = None,
    timing: bool = False,
    progress: bool = False,
) -> list[dict[str, str]]:
    """Run the tasks not yet in ``out``, append each row as it finishes, then rewrite the
    CSV in task order (rows of other sweeps already in the file first); return the rows
    of ``tasks``."""
    columns = columns_of(timing)
    existing = read_rows(out, columns)
    done = {row_key(r): r for r in existing}
    todo = [t for t in tasks if t.key not in done]
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("a", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, columns, lineterminator="\n")
        if not existing:
            f.seek(0)
            f.truncate()
            writer.writeheader()
        bar = tqdm(
            total=len(todo), unit="run", disable=not progress, file=sys.stderr, smoothing=0.05
        )
        for row in _execute(todo, jobs, scheduler, timing):
            writer.writerow(row)
            f.flush()
            done[row_key(row)] = row
            bar.update()
        bar.close()
    wanted = {t.key for t in tasks}
    rows = [done[t.key] for t in tasks]
    others = [r for r in existing if row_key(r) not in wanted]
    tmp = out.with_name(out.name + ".tmp")
    with tmp.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, columns, lineterminator="\n")
        writer.writeheader()
        writer.writerows(others + rows)
    tmp.replace(out)
    return rows


def _execute(
    tasks: Sequence[Task], jobs: int, scheduler: str | None, timing: bool
) -> Iterator[dict[str, str]]:
    """Rows of the tasks in completion order: in-process, in a process pool, or on Dask.
    Batches of ``COMPILED_BATCH`` runs or more search with scipy (``load_compiled_search``)."""
    if not tasks:
        return
    compiled = len(tasks) >= COMPILED_BATCH
    if scheduler is not None:
        yield from _on_dask(tasks, scheduler, timing)
    elif jobs <= 1:
        if compiled:
            load_compiled_search()
        for t in tasks:
            yield run_task(t, timing)
    else:
        start = load_compiled_search if compiled else None
        with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), initializer=start) as pool:
            futures = [pool.submit(run_task, t, timing) for t in tasks]
            for fut in as_completed(futures):
                yield fut.result()


def _on_dask(tasks: Sequence[Task], scheduler: str, timing: bool) -> Iterator[dict[str, str]]:
    """Run the tasks on the dask.distributed cluster at ``scheduler``."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise UserError(
            "--scheduler needs dask.distributed: pip install 'coopnav-mav[dask]'"
        ) from None
    try:
        client = Client(scheduler, timeout=10)
    except OSError as exc:
        raise UserError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    with client:
        futures = client.map(run_task, list(tasks), timing=timing, pure=False)
        for fut in dask_completed(futures):
            yield fut.result()
