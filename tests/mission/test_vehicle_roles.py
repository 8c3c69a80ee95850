"""Which vehicle is which on a shared socket, and what happens when an autopilot leaves the
setpoint mode on its own."""

from __future__ import annotations

import dataclasses

import pytest
from flying import mission, with_urls

from coopnav_mav.mavlink.vehicle import wait_until
from coopnav_mav.mission.exits import RunError
from coopnav_mav.mission.run import run_mission
from coopnav_mav.sim import simulate
from mock_vehicles import free_udp_port_block

pytestmark = pytest.mark.integration


def with_sysids(config, low: int, high: int):
    """``config`` with explicit system ids for both vehicles."""
    v = config.vehicles
    return config.replace(
        vehicles=dataclasses.replace(
            v,
            low=dataclasses.replace(v.low, sysid=low),
            high=dataclasses.replace(v.high, sysid=high),
        )
    )


@pytest.mark.timeout(90)
def test_configured_sysids_pick_the_vehicles_on_one_socket(fleet_factory, tmp_path):
    config = mission("simple_example")
    port = free_udp_port_block(1)
    fleet = fleet_factory(config, endpoints=[f"udpout:127.0.0.1:{port}"] * 2)
    url = f"udpin:127.0.0.1:{port}"
    altitudes: dict[int, list[float]] = {1: [], 2: []}

    def watch(record):
        for v in fleet.vehicles:
            altitudes[v.sysid].append(-v.position_ned[2])

    config = with_sysids(with_urls(config, [url, url], "pymavlink"), low=2, high=1)
    summary = run_mission(config, log_dir=tmp_path, speedup=fleet.speedup, progress=watch)
    assert summary["reached"]
    assert summary["path"] == [list(c) for c in simulate(config).path]
    # sysid 2 flew at the low vehicle's altitude, sysid 1 above it
    assert max(altitudes[2]) < 2.5 < min(altitudes[1])


def drop_out_of_offboard_at(step: int):
    """A progress hook that, after ``step``, cuts the low vehicle's incoming link until its
    autopilot leaves OFFBOARD by its setpoint-loss failsafe, then restores the link."""

    def hook(fleet, record):
        if record.step == step:
            low = fleet.vehicles[0]
            low.faults.loss_in = 1.0
            until = fleet.sim_time + 30.0  # vehicle seconds: the failsafe acts after ~1 s
            wait_until(lambda: low.mode_name != "OFFBOARD" or fleet.sim_time > until, 60.0)
            assert low.mode_name != "OFFBOARD"
            low.faults.loss_in = 0.0

    return hook


@pytest.mark.timeout(90)
def test_a_failsafe_mode_change_is_reengaged_by_default(fly):
    config = mission("simple_example")
    summary, _ = fly(config, progress=drop_out_of_offboard_at(2))
    assert summary["reached"]
    assert summary["path"] == [list(c) for c in simulate(config).path]
    failsafes = [e for e in summary["events"] if e["event"] == "failsafe"]
    assert failsafes and failsafes[0]["vehicle"] == "low"
    low_modes = [
        e["mode"] for e in summary["events"] if e["event"] == "mode" and e["vehicle"] == "low"
    ]
    left = low_modes.index(failsafes[0]["mode"])
    assert low_modes[left + 1] == "OFFBOARD"  # the switch back is logged too


@pytest.mark.timeout(90)
def test_reengage_attempts_0_aborts_at_the_first_mode_change(fly):
    config = mission("simple_example", reengage_attempts=0)
    with pytest.raises(RunError, match=r"low vehicle .* left OFFBOARD for \w+ 1 times"):
        fly(config, progress=drop_out_of_offboard_at(2))
