"""Links to real mock vehicles on 127.0.0.1: fleets that always stop, links that always close."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from coopnav_mav.mavlink import MavlinkLink
from coopnav_mav.mission.mocks import mock_params
from mock_vehicles import Fleet, free_udp_port_block


@pytest.fixture
def connect() -> Iterator[Callable[..., tuple[Fleet, MavlinkLink]]]:
    """``connect(count, autopilot, speedup, **fleet_options)``: a started fleet and an open
    link to its first vehicle's URL (or to ``url`` if given); all closed at teardown and no
    thread may outlive the test."""
    opened: list[Any] = []
    before = set(threading.enumerate())

    def make(
        count: int = 1,
        autopilot: str = "px4",
        speedup: float = 20.0,
        url: str | None = None,
        **options: Any,
    ) -> tuple[Fleet, MavlinkLink]:
        if "endpoints" not in options:
            options["base_port"] = free_udp_port_block(count)
        options.setdefault("params", mock_params(autopilot, speedup))
        fleet = Fleet(count=count, autopilot=autopilot, speedup=speedup, **options).start()
        opened.append(fleet)
        link = MavlinkLink(url or fleet.client_urls[0], time_scale=speedup).open()
        opened.append(link)
        return fleet, link

    yield make
    for thing in reversed(opened):
        (thing.close if isinstance(thing, MavlinkLink) else thing.stop)()
    leaked = [t for t in threading.enumerate() if t not in before]
    for t in leaked:
        t.join(timeout=10.0)  # ends at once unless a thread hangs
    assert not [t.name for t in leaked if t.is_alive()], "threads leaked"
