"""Mission log records for the view's tests, made by the grid simulator (no vehicles)."""

from __future__ import annotations

from pathlib import Path

from simulated_log import simulated_log

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.logs import Record

CONFIGS = Path(__file__).resolve().parents[2] / "mission_configs" / "thesis"


def simulated_records(name: str = "simple_example") -> tuple[MissionConfig, list[Record]]:
    """The config and the records a flight of ``name`` would log (``simulated_log``)."""
    config = load_config(CONFIGS / f"{name}.toml")
    return config, simulated_log(config)
