"""Helpers for the mission tests: bundled configs with overrides, vehicles at given URLs."""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.logs import EventRecord, FlownStepRecord, Record, VehicleSampler
from mock_vehicles import Fleet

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


class OnEvent:
    """A mission observer that calls ``act()`` once, on the first ``event`` (of ``vehicle``,
    if given) the ground station logs after ``arm()``. A fault a test ends on what the
    ground station reported lasts as long as the ground station took to see it, on its own
    clock, however far the vehicles fall behind their speedup (a fault window in vehicle
    time against a grace period in wall time lets load turn a short fault into a long one).
    Armed only once the fault is on: a loaded machine can make the ground station report,
    say, a lost heartbeat before any fault was injected."""

    def __init__(
        self, event: str, act: Callable[[], object], vehicle: str | None = None, armed: bool = True
    ) -> None:
        self.event, self.vehicle, self._act = event, vehicle, act
        self._armed = threading.Event()
        if armed:
            self._armed.set()
        self.fired = threading.Event()

    def arm(self) -> None:
        """Act on the next matching event (not on any logged before)."""
        self._armed.set()

    def on_record(self, record: Record) -> None:
        """Act on the first matching event once armed (called on the log's writer thread)."""
        if (
            self._armed.is_set()
            and isinstance(record, EventRecord)
            and record.event == self.event
            and self.vehicle in (None, record.vehicle)
            and not self.fired.is_set()
        ):
            self.fired.set()
            self._act()

    def on_vehicles(self, sample: VehicleSampler) -> None:
        """Not used: the observer watches the log only."""


class Blackout:
    """The high vehicle's link cut both ways from the end of step ``step`` until the ground
    station logs ``until`` (of ``vehicle``): a window on the ground station's clock. Pass
    ``progress`` as the run's progress hook and ``end`` among its observers."""

    def __init__(self, until: str, vehicle: str | None = None, step: int = 3) -> None:
        self.step = step
        self.fleets: list[Fleet] = []
        self.end = OnEvent(until, self._end, vehicle, armed=False)

    def progress(self, fleet: Fleet, record: FlownStepRecord) -> None:
        """Start the blackout after step ``step``."""
        if record.step == self.step:
            self.fleets.append(fleet)
            fleet.vehicles[1].faults.blackout_for(math.inf)
            self.end.arm()

    def _end(self) -> None:
        self.fleets[0].vehicles[1].faults.blackout = None
