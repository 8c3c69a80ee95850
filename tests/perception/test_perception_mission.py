"""Camera missions in the simulator: reached without collisions, every planner on the fused
map, the safety rule, the collision check, a changing world; the window unchanged."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from perception_helpers import camera_config

from coopnav_mav.config import load_config
from coopnav_mav.grid import Cell
from coopnav_mav.perception.fusion import probability
from coopnav_mav.perception.mission import CameraMission
from coopnav_mav.planning import PLANNERS
from coopnav_mav.sim import GridMission, simulate

ROOT = Path(__file__).resolve().parents[2]
WALL = ROOT / "mission_configs" / "perception" / "appearing_wall.toml"


@pytest.mark.parametrize("noise", ["none", "low", "high"])
def test_a_camera_mission_reaches_without_collision_and_repeats_exactly(noise):
    config = camera_config({"noise": noise, "seed": 3})
    result = simulate(config)
    assert result.reached and result.perception is not None
    assert result.perception.collisions == ()
    assert result.perception.map_accuracy > 0.9
    assert simulate(config) == result


@pytest.mark.parametrize("planner", sorted(PLANNERS))
def test_every_planner_works_on_the_fused_map(planner):
    result = simulate(camera_config(planner=planner, radius=3))
    assert result.reached, result.status
    assert result.perception is not None and result.perception.collisions == ()


@pytest.mark.parametrize(("pitch", "roll", "yaw"), [(20, 0, 0), (0, -15, 30)])
def test_a_tilted_or_turned_mount_still_reaches_without_collision(pitch, roll, yaw):
    config = camera_config(
        {"noise": "low", "mount_pitch_deg": pitch, "mount_roll_deg": roll, "mount_yaw_deg": yaw}
    )
    result = simulate(config)
    assert result.reached and result.perception is not None
    assert result.perception.collisions == ()
    level = simulate(camera_config({"noise": "low"})).perception
    assert level is not None and result.perception.footprints != level.footprints


@pytest.mark.parametrize("cell", [(1, 1), (6, 6), (8, 5)])
def test_the_window_footprint_knows_the_windows_cells_and_the_frame_more(cell):
    config = camera_config()
    window = GridMission(config.replace(sensor=dataclasses.replace(config.sensor, kind="window")))
    window.observe(cell)
    known = {}
    for roi in ("window", "frame"):
        mission = CameraMission(
            config.replace(sensor=dataclasses.replace(config.sensor, footprint=roi))
        )
        mission.observe(cell)
        known[roi] = mission.known.mask
    assert (known["window"] == window.known.mask).all()
    more = known["frame"] & ~known["window"]
    assert (known["frame"] >= known["window"]).all() and more.any()


def test_the_low_vehicle_only_enters_cells_the_camera_has_seen_free():
    config = camera_config({"noise": "high"}, planner="optimistic")
    mission = CameraMission(config)
    mission.observe(config.start)
    limit = config.sensor.max_step_probability
    while (rec := mission.plan()) is not None and rec.next_cell is not None:
        x, y = rec.next_cell
        assert probability(mission.log_odds)[y - 1, x - 1] <= limit
        mission.advance(rec.next_cell, rec.high_next_cell)
        mission.observe(mission.high)
    report = mission.report()
    assert mission.status == "reached" and report.blocked > 0 and report.holds > 0


def test_a_move_into_a_true_obstacle_is_reported_as_a_collision():
    config = camera_config()
    mission = CameraMission(config)
    mission.observe(config.start)
    obstacle = (4, 3)
    assert config.grid[obstacle] == Cell.OBSTACLE
    mission.advance((2, 2))
    mission.advance((3, 3))
    mission.advance(obstacle)
    assert mission.report().collisions == ((3, obstacle),)
    assert mission.result().to_json()["collisions"] == [[3, [4, 3]]]


def test_an_obstacle_that_appears_across_the_route_is_seen_and_gone_around():
    config = load_config(WALL)
    config = config.replace(sensor=dataclasses.replace(config.sensor, width_px=320, height_px=240))
    change = config.changes[0]
    wall = {(change.corner[0], change.corner[1] + i) for i in range(change.height)}
    result = simulate(config)
    assert result.reached and result.perception is not None
    assert result.perception.collisions == ()
    assert not wall & set(result.path[change.step :])
    still = simulate(config.replace(changes=()))  # without the change, straight through
    assert wall & set(still.path)
    assert result.time > still.time


def test_the_default_sensor_is_the_window_and_changes_nothing():
    base = load_config(ROOT / "mission_configs" / "thesis" / "complex_03.toml")
    window = dataclasses.replace(base.sensor, kind="window", noise="high", seed=9)
    a, b = simulate(base), simulate(base.replace(sensor=window))
    assert a == b and a.perception is None
    assert a.to_json() == b.to_json() and "collisions" not in a.to_json()
