"""Mission log records for the view's tests, made by the grid simulator (no vehicles)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.sim import simulate

CONFIGS = Path(__file__).resolve().parents[2] / "mission_configs" / "thesis"


def simulated_records(name: str = "simple_example") -> tuple[MissionConfig, list[dict[str, Any]]]:
    """The config and the records a flight of ``name`` would log if the vehicles flew
    exactly over the cells (both local origins on the mission origin)."""
    config = load_config(CONFIGS / f"{name}.toml")
    result = simulate(config)
    cs = config.world.cell_size_m
    records: list[dict[str, Any]] = [
        {"type": "config", "t": 100.0, "config": config.to_dict()},
        {"type": "event", "t": 101.0, "event": "frames",
         "origins": {"low": [0.0, 0.0, 0.0], "high": [0.0, 0.0, 0.0]},
         "altitudes": {"low": 2.0, "high": 6.0}},
    ]
    for rec, reached in zip(result.records, result.path[1:], strict=False):
        north, east = (reached[1] - config.start[1]) * cs, (reached[0] - config.start[0]) * cs
        records.append({"type": "step", "t": 102.0 + rec.step, **rec.to_json(),
                        "observed": list(rec.cell), "reached": list(reached),
                        "trajectory": [list(c) for c in rec.trajectory],
                        "setpoints": {"high": [north, east, -6.0], "low": [north, east, -2.0]},
                        "plan_ms": 1.0, "setpoint_latency_ms": 0.1})
    records.append({"type": "summary", "t": 200.0, **result.to_json()})
    return config, records
