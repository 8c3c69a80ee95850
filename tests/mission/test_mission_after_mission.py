"""Mission after mission on one running fleet: each vehicle is put back into a state it can
arm from (PX4 sits in OFFBOARD after a landing and refuses to arm there without setpoints),
for both personalities and both backends. Three missions: the second arms out of what the
first left behind, the third shows that state does not build up from one mission to the next."""

from __future__ import annotations

import pytest
from flying import mission, with_urls

from coopnav_mav.mission.run import run_mission
from coopnav_mav.sim import simulate

pytestmark = pytest.mark.integration

MISSIONS = 3
FAST_LANDING = {"px4": {"MPC_LAND_SPEED": 3.0}, "ardupilot": {"LAND_SPEED": 300.0}}


@pytest.mark.timeout(120)
@pytest.mark.parametrize(
    ("autopilot", "backend", "speedup"),
    [
        ("px4", "pymavlink", 50.0),
        ("ardupilot", "pymavlink", 50.0),
        ("px4", "mavsdk", 5.0),
        ("ardupilot", "mavsdk", 5.0),
    ],
)
def test_missions_in_a_row_on_one_running_fleet(
    fleet_factory, tmp_path, autopilot, backend, speedup
):
    config = mission("simple_example", 1)
    expected = simulate(config).to_json()["path"]
    fleet = fleet_factory(config, autopilot, speedup, params=FAST_LANDING[autopilot])
    flown = with_urls(config, fleet.client_urls, backend)
    for n in range(MISSIONS):
        summary = run_mission(flown, log_dir=tmp_path / f"m{n}", speedup=speedup)
        assert summary["reached"] and summary["path"] == expected, f"mission {n + 1}"
        assert summary["vehicles"] == {"high": {"state": "down"}, "low": {"state": "down"}}
        assert all(v.landed and not v.armed for v in fleet.vehicles)
    if autopilot == "px4":  # each mission after the first armed out of the mode PX4 left it in
        modes = [m for _, m in fleet.vehicles[0].mode_history]
        assert modes.count("OFFBOARD") >= 2 * MISSIONS - 1
