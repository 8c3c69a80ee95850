"""Helpers for the mission tests: bundled configs with overrides, vehicles at given URLs."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from coopnav_mav.config import MissionConfig, load_config

CONFIGS = Path(__file__).resolve().parents[2] / "mission_configs" / "thesis"


def mission(name: str, radius: int | None = None, **ground_station: Any) -> MissionConfig:
    """A bundled thesis config with a radius and ``[ground_station]`` fields overridden."""
    config = load_config(CONFIGS / f"{name}.toml")
    gs = dataclasses.replace(config.ground_station, **ground_station)
    return config.replace(radius=radius, ground_station=gs)


def with_urls(config: MissionConfig, urls: list[str], backend: str) -> MissionConfig:
    """``config`` flying the vehicles at ``urls`` (low, high) with ``backend``."""
    low, high = (
        dataclasses.replace(v, url=u, backend=backend)
        for v, u in zip((config.vehicles.low, config.vehicles.high), urls, strict=True)
    )
    return config.replace(vehicles=dataclasses.replace(config.vehicles, low=low, high=high))


def run_argv(
    config: Path | str, urls: list[str], log_dir: Path | str, *flags: str, speedup: float = 50.0
) -> list[str]:
    """``coopnav run`` arguments flying ``config`` with the vehicles at ``urls`` (low, high)
    running at ``speedup``, logging under ``log_dir``; ``flags`` go last."""
    low, high = urls
    return ["run", str(config), "--low", low, "--high", high, "--speedup", f"{speedup:g}",
            "--log-dir", str(log_dir), *flags]  # fmt: skip
