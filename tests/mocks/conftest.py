"""Fixtures for mock-vehicle tests: fleets and ground stations that always close."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from mockgcs import Gcs

from mock_vehicles import Fleet, free_udp_port_block


@pytest.fixture
def make_fleet() -> Iterator[Callable[..., Fleet]]:
    """Factory for started fleets on free ports; every fleet is stopped at teardown."""
    fleets: list[Fleet] = []

    def make(count: int = 1, **kwargs: Any) -> Fleet:
        if "base_port" not in kwargs and "endpoints" not in kwargs:
            kwargs["base_port"] = free_udp_port_block(count)
        fleet = Fleet(count=count, **kwargs)
        fleets.append(fleet)
        return fleet.start()

    yield make
    for fleet in fleets:
        fleet.stop()


@pytest.fixture
def one_vehicle(
    make_fleet: Callable[..., Fleet], gcs_factory: Callable[..., Gcs]
) -> Callable[..., tuple[Fleet, Any, Gcs]]:
    """Factory: one started vehicle (`make_fleet(1, **kwargs)`) and a ground station that has
    seen its heartbeat: `(fleet, vehicle, gcs)`."""

    def make(**kwargs: Any) -> tuple[Fleet, Any, Gcs]:
        fleet = make_fleet(1, **kwargs)
        gcs = gcs_factory(fleet.client_urls[0])
        gcs.heartbeat(1)
        return fleet, fleet.vehicles[0], gcs

    return make


@pytest.fixture(autouse=True)
def no_leaked_fleet_threads() -> Iterator[None]:
    """Fail a test that leaves a fleet thread running."""
    yield
    alive = [t for t in threading.enumerate() if t.name == "mock-fleet"]
    assert not alive, f"leaked fleet threads: {alive}"


@pytest.fixture
def gcs_factory() -> Iterator[Callable[..., Gcs]]:
    """Factory for pymavlink ground stations (`Gcs(url, sysid=...)`) closed at teardown."""
    opened: list[Gcs] = []

    def make(url: str, **kwargs: Any) -> Gcs:
        gcs = Gcs(url, **kwargs)
        opened.append(gcs)
        return gcs

    yield make
    for gcs in opened:
        gcs.close()
