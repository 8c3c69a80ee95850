"""``coopnav report``: a flown mission rebuilt from its ``mission.jsonl``, and its picture."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from coopnav_mav.errors import UserError
from coopnav_mav.grid import Coord, GridMap, KnownMap
from coopnav_mav.logs import read_records
from coopnav_mav.planning import path_time

if TYPE_CHECKING:
    from matplotlib.figure import Figure

COMPARED = ("reached", "steps", "time", "path")
"""Summary keys the report recomputes from the step records and checks."""


class ReportError(UserError):
    """A run directory that holds no readable mission log."""


def load_run(run_dir: str | Path) -> tuple[list[dict[str, Any]], str | None]:
    """The records of ``RUN_DIR/mission.jsonl`` and a warning about a truncated last line."""
    path = Path(run_dir) / "mission.jsonl"
    if not path.is_file():
        raise ReportError(f"{run_dir}: no mission.jsonl (not a coopnav run directory)")
    try:
        records, warning = read_records(path)
    except UnicodeDecodeError:
        raise ReportError(f"{path}: not UTF-8 text, so not a mission log") from None
    except ValueError as exc:
        raise ReportError(str(exc)) from None
    except OSError as exc:
        raise ReportError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not all(isinstance(r, dict) for r in records):
        raise ReportError(f"{path}: holds a line that is not a JSON object")
    if not records or records[0].get("type") != "config":
        raise ReportError(f"{path}: does not start with the config record")
    return records, warning


def map_of(config: dict[str, Any]) -> GridMap:
    """The true map from the logged rows (boundary rings are rebuilt from the obstacles)."""
    return GridMap.from_rows([row.replace("+", ".") for row in config["map"]["rows"]])


@contextlib.contextmanager
def well_formed(run_dir: str | Path) -> Iterator[None]:
    """A record lacking a field or holding the wrong kind of value is one sentence."""
    try:
        yield
    except (KeyError, TypeError, IndexError, ValueError) as exc:
        raise ReportError(f"{Path(run_dir) / 'mission.jsonl'}: a record is malformed "
                          f"({type(exc).__name__}: {exc}); not a coopnav mission log") from None


def build_report(run_dir: str | Path) -> dict[str, Any]:
    """Reached, steps, grid time, flight time, optimal time and ratio, events, path, and
    whether the figures rebuilt from the step records match the run's own summary."""
    records, warning = load_run(run_dir)
    with well_formed(run_dir):
        return _report(run_dir, records, warning)


def _report(run_dir: str | Path, records: list[dict[str, Any]], warning: str | None
            ) -> dict[str, Any]:
    config = records[0]["config"]
    mission = config["mission"]
    steps = [r for r in records if r["type"] == "step"]
    events = [r for r in records if r["type"] == "event"]
    summary = next((r for r in records if r["type"] == "summary"), None)
    path: list[Coord] = [tuple(mission["start"])] + [tuple(s["reached"]) for s in steps]
    report: dict[str, Any] = {
        "run_dir": str(run_dir), "name": config["name"], "radius": mission["radius"],
        "reached": path[-1] == tuple(mission["target"]) and (
            summary is None or summary.get("status") != "aborted"),
        "steps": len(steps), "time": path_time(path), "path": [list(c) for c in path],
        "status": summary["status"] if summary else "incomplete",
        "flight_time_s": summary.get("flight_time_s") if summary else None,
        "optimal_time": summary.get("optimal_time") if summary else None,
        "events": [{k: v for k, v in e.items() if k != "type"} for e in events],
        "warnings": [warning] if warning else [],
    }
    if summary is not None and "abort_reason" in summary:
        report["abort_reason"] = summary["abort_reason"]
    if summary is not None and "phases" in summary:
        report["phases"] = summary["phases"]
        report["path_length_m"] = report["time"] * config["world"]["cell_size_m"]
        report["ideal_steps_s"] = report["path_length_m"] / config["world"]["speed_m_s"]
    opt = report["optimal_time"]
    report["ratio"] = report["time"] / opt if opt and report["reached"] else None
    if summary is None:
        report["warnings"].append("no summary record: the run was cut short")
        report["matches_summary"] = None
    else:
        report["matches_summary"] = all(
            summary.get(k) == report[k] for k in COMPARED if k in summary)
    return report


def format_report(report: dict[str, Any]) -> str:
    """The report as a few lines of text."""
    opt, ratio = report["optimal_time"], report["ratio"]
    lines = [
        f"{report['name']} (r = {report['radius']}): {report['status']} after "
        f"{report['steps']} steps, target {'reached' if report['reached'] else 'not reached'}",
        f"grid time {report['time']:.2f}"
        + (f", optimal {opt:.2f}" if opt else "") + (f", ratio {ratio:.3f}" if ratio else "")
        + (f"; flight time {report['flight_time_s']:.1f} s"
           if report["flight_time_s"] is not None else ""),
    ]
    if "phases" in report:
        p, ideal = report["phases"], report["ideal_steps_s"]
        against = f" ({p['steps_s'] / ideal:.2f} x ideal {ideal:.1f} s)" if ideal else ""
        lines.append(f"vehicle time: pre-flight {p['preflight_s']:.1f} s, take-off "
                     f"{p['takeoff_s']:.1f} s, steps {p['steps_s']:.1f} s{against}, landing "
                     f"{p['landing_s']:.1f} s; path {report['path_length_m']:.1f} m")
    if "abort_reason" in report:
        lines.append(f"aborted: {report['abort_reason']}")
    notable = [e for e in report["events"] if e["event"] not in ("frames", "mode")]
    lines.append("events: " + ", ".join(
        f"{e['event']}" + (f" ({e['vehicle']})" if "vehicle" in e else "") for e in notable))
    if report["matches_summary"] is False:
        lines.append("warning: the step records do not match the run's summary")
    lines += [f"warning: {w}" for w in report["warnings"]]
    return "\n".join(lines)


def plot_report(run_dir: str | Path, out: str | Path) -> None:
    """Draw the true map, the known map, the last POIs and the flown path (thesis Fig. 6.2)
    into ``out`` (any format ``coopnav plot`` writes; a missing folder is created)."""
    from coopnav_mav.plotting import figure_file, save

    out = figure_file(out, "--plot")
    records, _ = load_run(run_dir)
    with well_formed(run_dir):
        fig = _figure(records)
    save(fig, out)


def _figure(records: list[dict[str, Any]]) -> Figure:
    from matplotlib.figure import Figure

    from coopnav_mav.plotting import draw_mission

    config = records[0]["config"]
    mission = config["mission"]
    grid = map_of(config)
    steps = [r for r in records if r["type"] == "step"]
    path = [tuple(mission["start"])] + [tuple(s["reached"]) for s in steps]
    known = KnownMap(grid.width, grid.height)
    for cell in [tuple(s["observed"]) for s in steps] + [path[-1]]:
        known.reveal(cell, mission["radius"])
    pois = [tuple(p) for p in steps[-1]["pois"]] if steps else []
    fig = Figure(figsize=(7.8, 5.6), layout="constrained")
    draw_mission(fig.subplots(), grid, known.mask, pois, path, tuple(mission["target"]),
                 start=tuple(mission["start"]), legend=True,
                 title=f"{config['name']}, r = {mission['radius']} (flown)")
    return fig
