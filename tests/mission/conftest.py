"""Fly missions against a real mock fleet on 127.0.0.1: configs, fleets, runs."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest
from flying import with_urls

from coopnav_mav.config import MissionConfig
from coopnav_mav.logs import MissionObserver
from coopnav_mav.mission.mocks import mock_params
from coopnav_mav.mission.run import run_mission
from mock_vehicles import Fleet, free_udp_port_block


@pytest.fixture
def fleet_factory() -> Iterator[Callable[..., Fleet]]:
    """Start two-vehicle mock fleets on free ports, with the bundled mocks' jitter-tolerant
    failsafe timeouts; all are stopped at teardown, and no thread may outlive the test."""
    fleets: list[Fleet] = []
    before = set(threading.enumerate())

    def make(
        config: MissionConfig, autopilot: str = "px4", speedup: float = 50.0, **options: Any
    ) -> Fleet:
        options["params"] = {**mock_params(autopilot, speedup), **(options.get("params") or {})}
        fleet = Fleet(
            count=2,
            autopilot=autopilot,
            speedup=speedup,
            base_port=free_udp_port_block(2),
            home=config.world.home,
            max_speed_h=config.world.speed_m_s,
            **options,
        )
        fleets.append(fleet.start())
        return fleet

    yield make
    for fleet in fleets:
        fleet.stop()
    leaked = [t for t in threading.enumerate() if t not in before and t.is_alive()]
    for t in leaked:
        t.join(timeout=10.0)  # ends at once unless a thread hangs
    assert not [t.name for t in leaked if t.is_alive()], "threads leaked"


Progress = Callable[[Fleet, dict[str, Any]], None]


@pytest.fixture
def fly(
    fleet_factory: Callable[..., Fleet], tmp_path: Path
) -> Callable[..., tuple[dict[str, Any], Fleet]]:
    """Fly ``config`` against a fresh fleet (``fleet_options`` go to ``Fleet``); the run's
    summary and the fleet. ``progress(fleet, step_record)`` runs after every step;
    ``observers`` get every log record as it is written; ``skip_checks`` are the preflight
    checks overridden."""

    def run(
        config: MissionConfig,
        autopilot: str = "px4",
        backend: str = "pymavlink",
        speedup: float = 50.0,
        progress: Progress | None = None,
        observers: Sequence[MissionObserver] = (),
        skip_checks: Sequence[str] = (),
        **fleet_options: Any,
    ) -> tuple[dict[str, Any], Fleet]:
        fleet = fleet_factory(config, autopilot, speedup, **fleet_options)
        hook = None if progress is None else (lambda record: progress(fleet, record))
        summary = run_mission(
            with_urls(config, fleet.client_urls, backend),
            log_dir=tmp_path,
            speedup=speedup,
            progress=hook,
            observers=observers,
            skip_checks=skip_checks,
        )
        return summary, fleet

    return run
