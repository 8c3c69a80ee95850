"""``coopnav report``: a flown mission rebuilt from its ``mission.jsonl``, and its picture."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from coopnav_mav.errors import UserError
from coopnav_mav.grid import Coord, GridMap, KnownMap
from coopnav_mav.logs import (
    ConfigRecord,
    EventRecord,
    FlownStepRecord,
    MissionSetup,
    Record,
    RecordError,
    SummaryRecord,
    read_records,
)
from coopnav_mav.planning import path_time

if TYPE_CHECKING:
    from matplotlib.figure import Figure

COMPARED = ("reached", "steps", "time", "path")
"""Summary keys the report recomputes from the step records and checks."""


class ReportError(UserError):
    """A run directory that holds no readable mission log."""


def load_run(run_dir: str | Path) -> tuple[RunLog, str | None]:
    """The records of ``RUN_DIR/mission.jsonl`` and a warning about a truncated last line."""
    path = Path(run_dir) / "mission.jsonl"
    if not path.is_file():
        raise ReportError(f"{run_dir}: no mission.jsonl (not a coopnav run directory)")
    try:
        records, warning = read_records(path)
    except UnicodeDecodeError:
        raise ReportError(f"{path}: not UTF-8 text, so not a mission log") from None
    except RecordError as exc:
        raise ReportError(f"{exc}; not a mission log this version of coopnav wrote") from None
    except ValueError as exc:
        raise ReportError(str(exc)) from None
    except OSError as exc:
        raise ReportError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not records or not isinstance(records[0], ConfigRecord):
        raise ReportError(f"{path}: does not start with the config record")
    return RunLog.of(records[0], records[1:]), warning


@dataclass(frozen=True)
class RunLog:
    """A mission log's records by kind: the config, the flown steps, the events and the
    summary (None: the run was cut short)."""

    config: ConfigRecord
    steps: tuple[FlownStepRecord, ...]
    events: tuple[EventRecord, ...]
    summary: SummaryRecord | None

    @classmethod
    def of(cls, config: ConfigRecord, records: list[Record]) -> RunLog:
        """Sort the records after the config ones by kind (the first summary counts)."""
        return cls(
            config,
            tuple(r for r in records if isinstance(r, FlownStepRecord)),
            tuple(r for r in records if isinstance(r, EventRecord)),
            next((r for r in records if isinstance(r, SummaryRecord)), None),
        )

    @property
    def setup(self) -> MissionSetup:
        """The logged config's fields a reader needs."""
        return self.config.setup

    @property
    def path(self) -> list[Coord]:
        """The cells the low vehicle reached, from the start."""
        return [self.setup.start, *(s.reached for s in self.steps)]


def map_of(setup: MissionSetup) -> GridMap:
    """The true map from the logged rows (boundary rings are rebuilt from the obstacles)."""
    return GridMap.from_rows([row.replace("+", ".") for row in setup.rows])


def build_report(run_dir: str | Path) -> dict[str, Any]:
    """Reached, steps, grid time, flight time, optimal time and ratio, events, path, and
    whether the figures rebuilt from the step records match the run's own summary."""
    run, warning = load_run(run_dir)
    return _report(run_dir, run, warning)


def _report(run_dir: str | Path, run: RunLog, warning: str | None) -> dict[str, Any]:
    setup, summary, path = run.setup, run.summary, run.path
    time = path_time(path)
    reached = path[-1] == setup.target and (summary is None or summary.status != "aborted")
    report: dict[str, Any] = {
        "run_dir": str(run_dir),
        "name": setup.name,
        "radius": setup.radius,
        "reached": reached,
        "steps": len(run.steps),
        "time": time,
        "path": [list(c) for c in path],
        "status": summary.status if summary else "incomplete",
        "flight_time_s": summary.flight_time_s if summary else None,
        "optimal_time": summary.optimal_time if summary else None,
        "events": [e.to_json(with_type=False) for e in run.events],
        "warnings": [warning] if warning else [],
    }
    if summary is not None and summary.abort_reason is not None:
        report["abort_reason"] = summary.abort_reason
    if summary is not None and summary.approach is not None:
        report["approach"] = dataclasses.asdict(summary.approach)
        report["landed_apart_m"] = summary.landed_apart_m
        if summary.approach.closest_approach_m < setup.separation_m:
            report["warnings"].append(
                f"the vehicles came {summary.approach.closest_approach_m:g} m close, within "
                f"the separation of {setup.separation_m:g} m"
            )
    if summary is not None and summary.phases is not None:
        report["phases"] = dataclasses.asdict(summary.phases)
        report["path_length_m"] = time * setup.cell_size_m
        report["ideal_steps_s"] = report["path_length_m"] / setup.speed_m_s
    opt = report["optimal_time"]
    report["ratio"] = time / opt if opt and reached else None
    if summary is None:
        report["warnings"].append("no summary record: the run was cut short")
        report["matches_summary"] = None
    else:
        rebuilt = {"reached": reached, "steps": len(run.steps), "time": time, "path": tuple(path)}
        logged = {
            "reached": summary.reached,
            "steps": summary.steps,
            "time": summary.time,
            "path": summary.path,
        }
        report["matches_summary"] = all(
            logged[k] == rebuilt[k] for k in COMPARED if logged[k] is not None
        )
    return report


def format_report(report: dict[str, Any]) -> str:
    """The report as a few lines of text."""
    opt, ratio = report["optimal_time"], report["ratio"]
    lines = [
        f"{report['name']} (r = {report['radius']}): {report['status']} after "
        f"{report['steps']} steps, target {'reached' if report['reached'] else 'not reached'}",
        f"grid time {report['time']:.2f}"
        + (f", optimal {opt:.2f}" if opt else "")
        + (f", ratio {ratio:.3f}" if ratio else "")
        + (
            f"; flight time {report['flight_time_s']:.1f} s"
            if report["flight_time_s"] is not None
            else ""
        ),
    ]
    if "phases" in report:
        p, ideal = report["phases"], report["ideal_steps_s"]
        against = f" ({p['steps_s'] / ideal:.2f} x ideal {ideal:.1f} s)" if ideal else ""
        lines.append(
            f"vehicle time: pre-flight {p['preflight_s']:.1f} s, take-off "
            f"{p['takeoff_s']:.1f} s, steps {p['steps_s']:.1f} s{against}, landing "
            f"{p['landing_s']:.1f} s; path {report['path_length_m']:.1f} m"
        )
    if "approach" in report:
        a, apart = report["approach"], report["landed_apart_m"]
        lines.append(
            f"closest approach {a['closest_approach_m']:.1f} m ({a['horizontal_m']:.1f} m over "
            f"the ground, {a['vertical_m']:.1f} m in altitude, {a['phase']})"
            + (f"; landed {apart:.1f} m apart" if apart is not None else "")
        )
    if "abort_reason" in report:
        lines.append(f"aborted: {report['abort_reason']}")
    notable = [e for e in report["events"] if e["event"] not in ("frames", "mode")]
    lines.append(
        "events: "
        + ", ".join(
            f"{e['event']}" + (f" ({e['vehicle']})" if "vehicle" in e else "") for e in notable
        )
    )
    if report["matches_summary"] is False:
        lines.append("warning: the step records do not match the run's summary")
    lines += [f"warning: {w}" for w in report["warnings"]]
    return "\n".join(lines)


def plot_report(run_dir: str | Path, out: str | Path) -> None:
    """Draw the true map, the known map, the last step's POIs and the flown path (thesis
    Fig. 6.2) into ``out`` (any format ``coopnav plot`` writes; a missing folder is
    created), titled with the outcome, the grid time and its ratio to the minimum."""
    from coopnav_mav.plotting.files import figure_file, save

    out = figure_file(out, "--plot")
    run, warning = load_run(run_dir)
    save(report_figure(run, _report(run_dir, run, warning)), out)


def report_figure(run: RunLog, report: dict[str, Any]) -> Figure:
    """The picture of a run and its report (``build_report``)."""
    from matplotlib.figure import Figure

    from coopnav_mav.plotting.maps import draw_mission
    from coopnav_mav.plotting.missions import outcome_text

    setup, path = run.setup, run.path
    grid = map_of(setup)
    known = KnownMap(grid.width, grid.height)
    for cell in [s.observed for s in run.steps] + [path[-1]]:
        known.reveal(cell, setup.radius)
    last = run.steps[-1] if run.steps else None
    fig = Figure(figsize=(7.8, 5.6), layout="constrained")
    draw_mission(
        fig.subplots(),
        grid,
        known.mask,
        last.pois if last else (),
        path,
        setup.target,
        start=setup.start,
        legend=True,
        pois_label=f"point of interest (step {last.step})" if last else None,
        title=f"{setup.name}, r = {setup.radius} (flown): "
        + outcome_text(report["status"], report["time"], report["optimal_time"], report["ratio"]),
    )
    return fig
