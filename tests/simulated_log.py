"""Mission log records made by the grid simulator (no vehicles): what a flight would log
if the vehicles flew exactly over the cells (both local origins on the mission origin)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from coopnav_mav.config import MissionConfig
from coopnav_mav.logs import (
    ConfigRecord,
    FlownStepRecord,
    FramesEvent,
    MissionLog,
    Record,
    SummaryRecord,
)
from coopnav_mav.sim import simulate


def simulated_log(config: MissionConfig) -> list[Record]:
    """The config, frames, step and summary records of a flight of ``config``."""
    result = simulate(config)
    cs = config.world.cell_size_m
    records: list[Record] = [
        ConfigRecord(t=100.0, config=config.to_dict(), urls={}, time_scale=1.0),
        FramesEvent(
            t=101.0,
            origins={"low": (0.0, 0.0, 0.0), "high": (0.0, 0.0, 0.0)},
            altitudes={"low": 2.0, "high": 6.0},
        ),
    ]
    for rec, reached in zip(result.records, result.path[1:], strict=False):
        north, east = (reached[1] - config.start[1]) * cs, (reached[0] - config.start[0]) * cs
        records.append(
            FlownStepRecord.of(
                rec,
                t=102.0 + rec.step,
                observed=rec.cell,
                new_cells=0,
                reached=reached,
                plan_ms=1.0,
                setpoint_latency_ms=0.1,
                setpoints={"high": (north, east, -6.0), "low": (north, east, -2.0)},
                arrival_s={"high": 1.0, "low": 1.0},
            )
        )
    summary = SummaryRecord.from_summary(result.to_json())  # the sim's fields only
    records.append(dataclasses.replace(summary, t=200.0, flight_time_s=1.0))
    return records


def write_log(path: Path, records: list[Record]) -> Path:
    """Write ``records`` as a mission log at ``path``; the path."""
    log = MissionLog(path)
    for record in records:
        log.write(record)
    log.close()
    return path
