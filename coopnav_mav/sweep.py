"""Sweeps: configs x radii x options, run in worker processes or on a Dask cluster, to CSV.

Each run is one ``simulate`` call; its row holds only deterministic fields, so the CSV of
a sweep is byte-identical whatever the number of workers or the scheduler. Rows are
written in task order (configs as given, then planner, graph, threshold, radius), and a
sweep resumes: tasks whose key is already in the CSV are not rerun.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
import logging
import re
import sys
import time
from collections.abc import Collection, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.errors import UserError
from coopnav_mav.perception.settings import NOISE_LEVELS, SENSOR_KINDS
from coopnav_mav.planning import GRAPH_MODES, PLANNERS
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
SENSOR_KEY = ("sensor", "sensor_noise")
PERCEPTION = ("collisions", "map_accuracy")
"""A sweep with a camera run gets these key and result columns (the window's rows: 0
collisions, accuracy 1: it reads the true map); a sweep without one keeps its columns."""
logger = logging.getLogger(__name__)
COMPILED_BATCH = 80
"""From this many runs on, scipy's faster search repays its import (``SMALL_GRAPH``)."""


@dataclass(frozen=True)
class Task:
    """One run of a sweep: the config (already resolved) and its key columns."""

    label: str
    config: MissionConfig
    perception: bool = False
    """Whether the sweep has the sensor columns (it has a camera run)."""

    @property
    def key(self) -> tuple[str, ...]:
        """The run's identity in the CSV (as strings, the way the CSV stores them)."""
        c = self.config
        sensor = (c.sensor.kind, c.sensor.noise) if self.perception else ()
        return (
            self.label,
            c.planner,
            c.graph,
            str(c.free_space_threshold),
            str(c.step_cap),
            str(c.radius),
            *sensor,
        )


def run_task(task: Task, timing: bool = False) -> dict[str, Any]:
    """Simulate one task and return its CSV row (timing columns only when asked)."""
    t0 = time.perf_counter()
    r = simulate(task.config)
    wall = time.perf_counter() - t0
    c = task.config
    row: dict[str, Any] = dict(zip(KEY + SENSOR_KEY, task.key, strict=False))
    row.update((k, v) for k, v in r.to_json().items() if k in COLUMNS)
    row.update(width=c.grid.width, height=c.grid.height, ratio=r.ratio)
    if task.perception:
        p = r.perception
        row.update(
            collisions=len(p.collisions) if p else 0, map_accuracy=p.map_accuracy if p else 1.0
        )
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
    sensors: Sequence[str | None] = (None,),
    noises: Sequence[str | None] = (None,),
) -> list[Task]:
    """Every combination, in task order; ``None`` keeps the config's own setting."""
    tasks = []
    for path in paths:
        base = load_config(path)
        for planner, graph, threshold, kind, noise, radius in itertools.product(
            planners, graphs, thresholds, sensors, noises, radii
        ):
            sensor: dict[str, Any] = {
                k: v for k, v in (("kind", kind), ("noise", noise)) if v is not None
            }
            try:
                config = base.replace(
                    planner=planner,
                    graph=graph,
                    free_space_threshold=threshold,
                    radius=radius,
                    max_steps=max_steps,
                    sensor=dataclasses.replace(base.sensor, **sensor) if sensor else None,
                )
            except UserError as exc:
                raise UserError(f"{path}: {exc}") from None
            tasks.append(Task(path.as_posix(), config))
    if any(t.config.sensor.kind != "window" for t in tasks):
        tasks = [dataclasses.replace(t, perception=True) for t in tasks]
    return tasks


INT_COLUMNS = frozenset(
    {"free_space_threshold", "max_steps", "radius", "width", "height", "steps"}
    | {"revisits", "back_and_forth", "collisions"}
)
FLOAT_COLUMNS = frozenset(
    {"time", "cost", "optimal_time", "optimal_cost", "shortest_time", "ratio", "map_accuracy"}
    | set(TIMING)
)
CHOICES: dict[str, Collection[str]] = {
    "planner": PLANNERS,
    "graph": GRAPH_MODES,
    "reached": ("True", "False"),
    "sensor": SENSOR_KINDS,
    "sensor_noise": NOISE_LEVELS,
}


def row_problem(row: Mapping[str, str | None]) -> str | None:
    """What makes a CSV row not one a sweep wrote (a missing field, an extra one, a value
    of the wrong kind), or None: the check every row a resumed sweep keeps passes."""
    if None in row:
        return "it has more fields than the header"
    for column, value in row.items():
        if value is None or value == "":
            return f"its {column} is missing"
        if column in INT_COLUMNS and not value.isdigit():
            return f"its {column} {value!r} is not a count"
        if column in FLOAT_COLUMNS:
            try:
                float(value)
            except ValueError:
                return f"its {column} {value!r} is not a number"
        if column in CHOICES and value not in CHOICES[column]:
            return f"its {column} {value!r} is not one of {', '.join(sorted(CHOICES[column]))}"
    return None


def read_rows(path: Path, columns: Sequence[str], quiet: bool = False) -> list[dict[str, str]]:
    """Rows of an existing sweep CSV (empty if there is none); its header must match, and
    every row must pass ``row_problem``. A last line without its newline was cut off by a
    killed sweep: it is left out (and so run again), whatever it holds, with a warning
    unless ``quiet``."""
    if not path.exists():
        return []
    try:
        text = path.read_text(encoding="utf-8")
        if "\n" not in text and ",".join(columns).startswith(text):
            return []  # the header of a sweep killed before its first row
        reader = csv.DictReader(io.StringIO(text, newline=""))
        if reader.fieldnames is None:
            return []
        if tuple(reader.fieldnames) != tuple(columns):
            raise UserError(
                f"{path} has columns {','.join(reader.fieldnames)}, not this "
                "sweep's; write to another --out or delete it"
            )
        rows = list(reader)
    except (UnicodeDecodeError, csv.Error):
        raise UserError(f"{path} is not a sweep CSV; write to another --out or delete it") from None
    if rows and not text.endswith("\n"):
        if not quiet:
            logger.warning("%s: its last row was cut off (a killed sweep?); it runs again", path)
        rows.pop()
    for number, row in enumerate(rows, start=2):
        if problem := row_problem(row):
            raise UserError(
                f"{path} line {number} is not a row a sweep wrote ({problem}); write to "
                "another --out or delete that line"
            )
    return rows


def _cut_tail(path: Path) -> None:
    """Drop what follows the last newline of ``path`` (a row cut off by a killed sweep), so
    that rows appended next start on a line of their own."""
    if not path.exists():
        return
    with path.open("rb+") as f:
        data = f.read()
        if data and not data.endswith(b"\n"):
            f.truncate(data.rfind(b"\n") + 1)


def row_key(row: Mapping[str, str]) -> tuple[str, ...]:
    """The key columns of a CSV row (a ``Task.key``)."""
    return tuple(row[k] for k in KEY + (SENSOR_KEY if "sensor" in row else ()))


def columns_of(timing: bool = False, perception: bool = False) -> tuple[str, ...]:
    """The CSV columns of a sweep, with or without the timing and the sensor columns."""
    sensor = (*SENSOR_KEY, *PERCEPTION) if perception else ()
    return COLUMNS + sensor + (TIMING if timing else ())


def _perceiving(tasks: Sequence[Task]) -> bool:
    """Whether a sweep of ``tasks`` has the sensor columns."""
    return any(t.perception for t in tasks)


def pending(tasks: Sequence[Task], out: Path, timing: bool = False) -> list[Task]:
    """The tasks whose rows ``out`` does not hold yet (the ones ``run_sweep`` will run)."""
    columns = columns_of(timing, _perceiving(tasks))
    done = {row_key(r) for r in read_rows(out, columns, quiet=True)}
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
    if scheduler is not None:
        check_scheduler(scheduler)
    columns = columns_of(timing, _perceiving(tasks))
    existing = read_rows(out, columns)
    _cut_tail(out)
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


_SCHEDULER = re.compile(r"^(?:(?:tcp|tls)://)?([^:/\s]+):(\d{1,5})$")


def check_scheduler(address: str) -> None:
    """Raise UserError naming ``--scheduler`` unless ``address`` is a dask.distributed
    scheduler's address, ``[tcp://|tls://]HOST:PORT`` with a port in 1..65535."""
    m = _SCHEDULER.match(address)
    if m is None or not 1 <= int(m.group(2)) <= 65535:
        raise UserError(
            f"--scheduler {address!r} is not a scheduler address; use tcp://HOST:PORT "
            "(port 1..65535), as dask-scheduler prints it"
        )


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
