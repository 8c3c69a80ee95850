"""Pass-through steps: setpoints carry the cruise velocity along the planned trajectory, a
step ends once each vehicle is well into its next cell, the low vehicle lifts off while the
high one climbs, and the summary times each phase. The decisions stay those of
``coopnav sim``."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
from flying import mission, with_urls

from coopnav_mav.logs.tlog import read_tlog
from coopnav_mav.mavlink.flavour import PX4
from coopnav_mav.mission.report import load_run
from coopnav_mav.mission.run import run_mission
from coopnav_mav.sim import simulate

pytestmark = pytest.mark.integration


def realistic(config, accel: float = 2.5, noise: float = 0.3):
    """``config`` with mocks that accelerate at ``accel`` and wander ``noise`` metres."""
    return config.replace(
        world=dataclasses.replace(config.world, accel_m_s2=accel, position_noise_m=noise)
    )


def sent_setpoints(run_dir: Path, role: str) -> list:
    """The SET_POSITION_TARGET_LOCAL_NED frames we sent to ``role`` (from its tlog)."""
    return [
        m
        for m in read_tlog(run_dir / f"{role}.tlog")
        if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" and m.get_srcSystem() == 255
    ]


@pytest.mark.timeout(180)
@pytest.mark.parametrize(
    ("name", "radius", "speedup", "autopilot"),
    [
        ("complex_01", 5, 50.0, "px4"),
        ("complex_01", 8, 50.0, "ardupilot"),
        ("fig3_1", 3, 5.0, "px4"),
    ],
)
def test_flown_equals_simulated_with_pass_through_on_realistic_mocks(
    fleet_factory, tmp_path, name, radius, speedup, autopilot
):
    config = realistic(mission(name, radius))
    fleet = fleet_factory(config, autopilot, speedup, accel_m_s2=2.5, position_noise_m=0.3, seed=3)
    summary = run_mission(
        with_urls(config, fleet.client_urls, "pymavlink"), log_dir=tmp_path, speedup=speedup
    )
    assert summary["path"] == simulate(config).to_json()["path"]
    assert all(v.landed and not v.armed for v in fleet.vehicles)


@pytest.mark.timeout(90)
def test_setpoints_carry_the_cruise_velocity_along_the_trajectory(fly):
    config = mission("complex_01", 8)
    summary, _ = fly(config)
    run = Path(summary["run_dir"])
    low = sent_setpoints(run, "low")
    moving = [m for m in low if m.type_mask == PX4.position_velocity_type_mask]
    assert len(moving) > len(low) / 3  # most steps fly through
    speeds = {round(math.hypot(m.vx, m.vy), 6) for m in moving}
    assert speeds == {config.world.speed_m_s}
    # the last setpoint, over the target, stops there: position only
    assert low[-1].type_mask == PX4.position_type_mask
    steps = load_run(run)[0].steps
    assert [s.reached for s in steps] == [s.next_cell for s in steps]


@pytest.mark.timeout(90)
@pytest.mark.parametrize("pass_through", [True, False])
def test_the_summary_times_each_phase_in_vehicle_time(fly, pass_through):
    config = mission("simple_example", 3, pass_through=pass_through)
    summary, _ = fly(config)
    phases = summary["phases"]
    assert set(phases) == {"preflight_s", "takeoff_s", "steps_s", "landing_s"}
    assert all(phases[k] > 0 for k in ("takeoff_s", "steps_s", "landing_s"))
    assert summary["path_length_m"] == pytest.approx(summary["time"] * 2.0, abs=1e-3)
    # vehicle seconds, not wall seconds (50 times fewer at this speedup); the margin is the
    # host's scheduling jitter, which the wall-clock marks see magnified 50 times
    assert phases["steps_s"] >= 0.5 * summary["path_length_m"] / config.world.speed_m_s
    assert summary["path"] == simulate(config).to_json()["path"]


@pytest.mark.timeout(90)
def test_the_low_vehicle_lifts_off_while_the_high_one_climbs(fly):
    config = mission("simple_example", 5)  # the high vehicle climbs to 10 m
    # at speedup 10 the climb to 10 m lasts a few tenths of a wall second: room for the
    # ground station's reaction on a loaded host
    summary, _ = fly(config, speedup=10.0)
    run = Path(summary["run_dir"])
    armed_low = next(
        e["t"] for e in summary["events"] if e["event"] == "armed" and e["vehicle"] == "low"
    )
    high = [m for m in read_tlog(run / "high.tlog") if m.get_type() == "LOCAL_POSITION_NED"]
    at_arming = min(high, key=lambda m: abs(m._timestamp - armed_low))
    assert -at_arming.z < summary["altitudes"]["high"] - 1.0  # the climbs overlap
    assert summary["closest_approach_m"] >= config.ground_station.separation_m
