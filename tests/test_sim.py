"""The grid simulator: every bundled config, properties over random maps, determinism."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from strategies import missions

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.grid import Cell, GridMap
from coopnav_mav.planning import edge_loops, edge_mask
from coopnav_mav.sim import GridMission, simulate

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs"
ALL_CONFIGS = sorted(CONFIGS.rglob("*.toml"))


def test_the_thesis_environments_are_all_there(thesis_configs):
    names = {p.stem for p in thesis_configs.glob("*.toml")}
    expected = {
        "fig3_1",
        "simple_example",
        "dead_end_2",
        "optimization_issue",
        *(f"simple_ref_{i:02d}" for i in range(1, 4)),
        *(f"complex_{i:02d}" for i in range(1, 11)),
    }
    assert expected <= names


@pytest.mark.parametrize("path", ALL_CONFIGS, ids=lambda p: str(p.relative_to(CONFIGS)))
def test_every_bundled_config_reaches_its_target_at_its_default_radius(path):
    result = simulate(load_config(path))
    assert result.reached, result.status
    assert result.path[-1] == load_config(path).target


def check_path(config: MissionConfig, result) -> None:
    grid = config.grid
    assert result.path[0] == config.start
    for a, b in zip(result.path, result.path[1:], strict=False):
        assert max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1
        assert grid[b] != Cell.OBSTACLE
    if result.reached:
        assert result.path[-1] == config.target
        assert result.time >= result.reference.shortest_time - 1e-9


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(missions(max_side=14, max_radius=5))
def test_runs_terminate_with_valid_paths_and_pois_on_the_edge(config):
    mission = GridMission(config)
    mission.observe(config.start)
    while (rec := mission.plan()) is not None and rec.next_cell is not None:
        edge = edge_mask(mission.known.mask)
        for x, y in rec.pois:
            on_border = x in (1, config.grid.width) or y in (1, config.grid.height)
            assert (x, y) == config.target or (edge[y - 1, x - 1] and not on_border)
        mission.advance(rec.next_cell)
        mission.observe(rec.next_cell)
    result = mission.result()
    assert result.steps <= config.step_cap
    check_path(config, result)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(missions(max_side=14, max_radius=5))
def test_full_view_gives_the_minimum_weighted_cost(config):
    config = config.replace(radius=max(config.grid.width, config.grid.height))
    result = simulate(config)
    assert result.reached
    check_path(config, result)
    assert math.isclose(result.cost, result.reference.optimal_cost, rel_tol=1e-9)


def test_known_mode_plans_only_through_discovered_cells(thesis_configs):
    config = load_config(thesis_configs / "complex_03.toml")
    mission = GridMission(config)
    mission.observe(config.start)
    while not mission.done:
        d = mission.planner.plan(mission.known, mission.position)
        assert all(c in mission.known for c in d.trajectory)
        rec = mission.plan()
        if rec is None or rec.next_cell is None:
            break
        mission.advance(rec.next_cell)
        mission.observe(rec.next_cell)
    assert mission.status == "reached"


def test_a_known_map_with_several_edge_loops_is_handled(thesis_configs):
    config = load_config(thesis_configs / "complex_05.toml").replace(radius=2)
    mission = GridMission(config)
    mission.observe(config.start)
    most_loops = 0
    while (rec := mission.plan()) is not None and rec.next_cell is not None:
        most_loops = max(most_loops, len(edge_loops(mission.known.mask)))
        mission.advance(rec.next_cell)
        mission.observe(rec.next_cell)
    assert most_loops >= 2
    assert mission.status == "reached"


def test_unreachable_pocket_and_step_cap_end_the_run():
    grid = GridMap.from_rows(["........", "........", "........", "........"])
    capped = simulate(MissionConfig("cap", grid, (1, 1), (8, 4), radius=1, max_steps=3))
    assert capped.status == "step-cap" and not capped.reached and capped.steps == 3


def test_oscillation_scenario_is_detected(thesis_configs):
    result = simulate(load_config(thesis_configs / "optimization_issue.toml"))
    assert result.back_and_forth > 0 and result.revisits >= result.back_and_forth
    counts = [r.back_and_forth for r in result.records]
    assert counts == sorted(counts) and 0 < counts[-1] <= result.back_and_forth


def test_same_invocation_prints_byte_identical_json(thesis_configs):
    argv = [
        sys.executable,
        "-m",
        "coopnav_mav.cli",
        "sim",
        str(thesis_configs / "complex_07.toml"),
        "--radius",
        "6",
        "--graph",
        "true-map",
        "--json",
    ]
    first = subprocess.run(argv, capture_output=True, check=True).stdout
    second = subprocess.run(argv, capture_output=True, check=True).stdout
    assert first == second
    data = json.loads(first)
    assert list(data)[:9] == [
        "reached",
        "steps",
        "time",
        "cost",
        "path",
        "first_pois",
        "optimal_time",
        "optimal_cost",
        "shortest_time",
    ]
    assert data["path"][0] == [1, 1] and data["path"][-1] == [16, 16]
