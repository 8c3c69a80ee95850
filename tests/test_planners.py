"""Every registered planner: properties over random maps, the oracle bound, the thesis's
oscillation scenario, determinism, unreachable targets."""

import itertools
from collections.abc import Sequence
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from strategies import MODES, missions, sealed_targets

from coopnav_mav.config import load_config
from coopnav_mav.grid import Cell, Coord, GridMap, KnownMap
from coopnav_mav.planning import PLANNERS, Decision, Problem, make_planner, path_cost
from coopnav_mav.sim import problem_of, simulate

THESIS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"
NEW = (
    "poi-lookahead",
    "dstar-lite",
    "frontier",
    "optimistic",
    "learned",
    "scout-learned",
    "oracle",
)


def assert_valid_walk(grid: GridMap, start: Coord, path: Sequence[Coord]) -> None:
    """Starts at the start, moves to an 8-neighbour each step, never enters an obstacle."""
    assert path[0] == start
    for a, b in itertools.pairwise(path):
        assert max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1
        assert grid[b] != Cell.OBSTACLE


def fly(
    planner: str, problem: Problem, radius: int, max_steps: int
) -> tuple[list[Coord], Decision]:
    """Fly a planner on a bare problem (no MissionConfig, so unreachable targets are
    allowed) until it makes no move; return the walk and the final decision."""
    grid = problem.world
    planner_ = make_planner(planner, problem)
    known = KnownMap(grid.width, grid.height)
    path = [problem.start]
    while True:
        assert len(path) - 1 < max_steps, f"{planner} still moving after {max_steps} steps"
        known.reveal(path[-1], radius)
        decision = planner_.plan(known, path[-1])
        if decision.next_cell is None:
            return path, decision
        path.append(decision.next_cell)


@pytest.mark.parametrize("planner", sorted(PLANNERS))
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(config=missions())
def test_every_planner_reaches_a_reachable_target_on_a_valid_walk(planner, config):
    # Every config is solvable (MissionConfig rejects the others), so each run must
    # end at the target, and no run may cost less than the full-knowledge optimum.
    config = config.replace(planner=planner)
    result = simulate(config)
    assert result.status == "reached", (planner, config.grid.to_rows(), result.status)
    assert result.path[-1] == config.target
    assert_valid_walk(config.grid, config.start, result.path)
    oracle = simulate(config.replace(planner="oracle"))
    assert result.cost >= oracle.cost - 1e-9


@pytest.mark.parametrize("planner", sorted(PLANNERS))
def test_an_unreachable_target_ends_with_no_move_and_no_obstacle_entered(planner):
    # The target sits in a pocket sealed by obstacles: the walk explores, then stops.
    grid = GridMap.from_rows(
        [
            "..........",
            "......###.",
            "......#.#.",
            "......###.",
            "..........",
            "..........",
        ]
    )
    problem = Problem(grid, (1, 1), (8, 4))
    path, decision = fly(planner, problem, 2, 200)
    assert_valid_walk(grid, problem.start, path)
    assert decision.reason


@pytest.mark.parametrize("planner", sorted(PLANNERS))
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(case=sealed_targets())
def test_every_planner_stops_short_of_a_walled_in_target(planner, case):
    # Within the simulator's default step cap (20 x cells) the planner must say the
    # target is unreachable, having walked only through non-obstacle cells.
    problem, radius = case
    grid = problem.world
    path, decision = fly(planner, problem, radius, 20 * grid.width * grid.height)
    assert_valid_walk(grid, problem.start, path)
    assert decision.next_cell is None and "unreachable" in decision.reason


def test_the_oracle_costs_exactly_the_full_knowledge_optimum_on_every_thesis_map():
    for path in sorted(THESIS.glob("*.toml")):
        result = simulate(load_config(path).replace(planner="oracle"))
        assert result.reached
        assert result.cost == pytest.approx(result.reference.optimal_cost, rel=1e-12)


def test_the_thesis_oscillates_in_its_own_scenario_and_poi_lookahead_does_not():
    config = load_config(THESIS / "optimization_issue.toml")
    thesis = simulate(config)
    assert thesis.reached
    assert thesis.back_and_forth > 0
    assert thesis.records[-1].back_and_forth > 0
    look = simulate(config.replace(planner="poi-lookahead"))
    assert look.reached
    assert look.back_and_forth == 0
    assert all(r.back_and_forth == 0 for r in look.records)
    assert look.time < thesis.time


@pytest.mark.parametrize("planner", NEW)
@pytest.mark.parametrize("graph", MODES)
def test_the_same_mission_gives_the_same_path(planner, graph):
    config = load_config(THESIS / "complex_03.toml").replace(planner=planner, graph=graph)
    assert simulate(config).path == simulate(config).path


@pytest.mark.parametrize("planner", ["poi-lookahead", "frontier"])
def test_a_goal_planner_reports_a_trajectory_that_starts_here_and_costs_what_it_says(planner):
    config = load_config(THESIS / "complex_01.toml").replace(planner=planner)
    problem = problem_of(config)
    known = KnownMap(config.grid.width, config.grid.height)
    known.reveal(config.start, config.radius)
    d = make_planner(planner, problem).plan(known, config.start)
    assert d.trajectory[0] == config.start and d.trajectory[1] == d.next_cell
    assert d.trajectory[-1] == d.chosen
    assert all(c in known for c in d.trajectory)
    # J = path cost to the chosen cell + an estimate that is >= 0.
    assert d.chosen_cost >= path_cost(config.grid, list(d.trajectory), config.weights) - 1e-9


def test_poi_lookahead_candidates_are_the_thesis_pois():
    config = load_config(THESIS / "fig3_1.toml")
    problem = problem_of(config)
    known = KnownMap(config.grid.width, config.grid.height)
    known.reveal(config.start, config.radius)
    thesis = make_planner("thesis", problem).plan(known, config.start)
    look = make_planner("poi-lookahead", problem).plan(known, config.start)
    assert look.pois == thesis.pois
    assert look.chosen in look.pois
