"""A flight whose batteries cannot finish: the ground station lands both vehicles while
the charge still covers the landing and its reserve, before the autopilots' own
low-battery failsafes act."""

from __future__ import annotations

import pytest
from flying import mission, with_urls

from coopnav_mav.mission.exits import EXIT_ERROR, RunError
from coopnav_mav.mission.run import run_mission

pytestmark = pytest.mark.integration


@pytest.mark.timeout(120)
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_a_battery_that_cannot_finish_brings_both_down_before_the_autopilots_failsafe(
    fleet_factory, tmp_path, autopilot
):
    config = mission("complex_01", 5)
    # PX4 SITL's simulated battery empties in SIM_BAT_DRAIN s; ArduPilot's pack holds
    # BATT_CAPACITY mAh against the mock's hover current: both last ~60 s of flight here
    drain = (
        {"SIM_BAT_DRAIN": 60.0, "SIM_BAT_MIN_PCT": 0.0}
        if autopilot == "px4"
        else {"BATT_CAPACITY": 170}
    )
    fleet = fleet_factory(config, autopilot, params=drain)
    with pytest.raises(RunError) as caught:
        run_mission(
            with_urls(config, fleet.client_urls, "pymavlink"), log_dir=tmp_path, speedup=50.0
        )
    error = caught.value
    assert error.exit_status == EXIT_ERROR  # aborted, both vehicles down
    summary = error.summary or {}
    assert "battery" in summary["reason"] and summary["reason"].endswith("landing both")
    assert [e for e in summary["events"] if e["event"] == "energy_low"]
    assert {v: o["state"] for v, o in summary["vehicles"].items()} == {
        "low": "down",
        "high": "down",
    }
    for v in fleet.vehicles:  # down and disarmed, its own low-battery failsafe never due
        assert v.landed and not v.armed
        assert not v._battery_low
