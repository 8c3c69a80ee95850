"""D* Lite: equal to a from-scratch search at every step, incremental, obstacle-safe."""

import itertools
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from strategies import missions

from coopnav_mav.config import load_config, parse_config
from coopnav_mav.generate import generate
from coopnav_mav.grid import Cell, GridMap
from coopnav_mav.planning import make_planner
from coopnav_mav.planning.dstar_lite import UNIT, DStarLite, DStarLitePlanner
from coopnav_mav.planning.graph import step_length
from coopnav_mav.planning.support import octile, passable_weights, weighted_graph
from coopnav_mav.sim import GridMission, problem_of, simulate

THESIS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"


def maze(seed: int, size: int):
    return parse_config(tomllib.loads(generate("maze", seed, size)))


def fly_checking_every_step(config) -> GridMission:
    """Fly D* Lite; at every step compare it with Dijkstra run from scratch on the same
    knowledge (unknown cells free at lambda_F, known obstacles removed)."""
    mission = GridMission(config.replace(planner="dstar-lite"))
    planner = mission.planner
    assert isinstance(planner, DStarLitePlanner)
    problem, world = mission.problem, config.grid
    target = world.index(config.target)
    mission.observe(config.start)
    while (rec := mission.plan()) is not None and rec.next_cell is not None:
        known = mission.known.mask if config.graph == "known" else None
        weight = passable_weights(problem, known)
        scratch = weighted_graph(problem, weight).distances(world.index(rec.cell))[target]
        assert planner.search.cost() == pytest.approx(scratch, rel=1e-8)
        assert rec.chosen_cost == pytest.approx(scratch, rel=1e-8)
        # The move is into a known, non-obstacle cell, and the reported path costs what
        # the search says.
        assert rec.next_cell in mission.known
        assert world[rec.next_cell] != Cell.OBSTACLE
        path = [world.coord(c) for c in planner.search.path()]
        assert path[0] == rec.cell and path[1] == rec.next_cell and path[-1] == config.target
        cost = sum(step_length(a, b) * weight[world.index(b)] for a, b in itertools.pairwise(path))
        assert cost == pytest.approx(scratch, rel=1e-8)
        mission.advance(rec.next_cell)
        mission.observe(rec.next_cell)
    assert mission.status == "reached"
    return mission


@pytest.mark.parametrize(
    "name", ["complex_01", "complex_05", "complex_10", "optimization_issue", "dead_end_2"]
)
@pytest.mark.parametrize("radius", [2, 5])
def test_every_step_equals_a_from_scratch_search_on_the_thesis_maps(name, radius):
    fly_checking_every_step(load_config(THESIS / f"{name}.toml").replace(radius=radius))


def test_every_step_equals_a_from_scratch_search_in_a_maze_with_dead_ends():
    fly_checking_every_step(maze(3, 33).replace(radius=3))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(config=missions())
def test_every_step_equals_a_from_scratch_search_on_random_maps(config):
    fly_checking_every_step(config)


def test_revealed_free_cells_cost_no_work():
    # On an obstacle-free map the freespace assumption is the truth: after the first
    # search no step may expand a vertex.
    grid = GridMap(np.zeros((20, 30), dtype=np.int8))
    config = load_config(THESIS / "simple_example.toml")
    config = config.replace(grid=grid, start=(1, 1), target=(30, 20), radius=3)
    mission = GridMission(config.replace(planner="dstar-lite"))
    mission.observe(config.start)
    mission.plan()
    first = mission.planner.search.expanded
    assert first > 0
    while (rec := mission.plan()) is not None and rec.next_cell is not None:
        mission.advance(rec.next_cell)
        mission.observe(rec.next_cell)
    assert mission.status == "reached"
    assert mission.planner.search.expanded == first


def test_an_incremental_step_expands_far_fewer_vertices_than_a_fresh_search():
    config = maze(5, 65).replace(radius=3, planner="dstar-lite")
    mission = GridMission(config)
    mission.observe(config.start)
    incremental = fresh = step = 0
    while True:
        # Read the search afresh each step: a planner that built a new one would start
        # its own count, all of which is that step's work.
        search = mission.planner.search
        before = search.expanded
        rec = mission.plan()
        if rec is None or rec.next_cell is None:
            break
        if step % 4 == 3:  # step 0 is a fresh search itself
            after = mission.planner.search
            incremental += after.expanded - (before if after is search else 0)
            again = DStarLitePlanner(mission.problem)
            again.observe(mission.known, rec.cell)
            fresh += again.search.expanded
        mission.advance(rec.next_cell)
        mission.observe(rec.next_cell)
        step += 1
    assert mission.status == "reached"
    assert incremental * 10 < fresh


def test_the_heuristic_is_support_octile_times_the_cheapest_weight_rounded_down():
    width, height, lowest = 7, 5, 2.5
    search = DStarLite(width, height, np.ones(width * height + 1), 0, 1, lowest)
    y, x = np.divmod(np.arange(width * height), width)
    dx, dy = np.abs(x[:, None] - x[None, :]), np.abs(y[:, None] - y[None, :])
    want = np.floor(lowest * UNIT * octile(dx, dy)).astype(np.int64)
    pad = [search._pad(i) for i in range(width * height)]
    assert [[search._h(a, b) for b in pad] for a in pad] == want.tolist()


def test_true_map_mode_flies_the_full_knowledge_optimum():
    for name in ("complex_01", "complex_07", "optimization_issue"):
        config = load_config(THESIS / f"{name}.toml").replace(
            planner="dstar-lite", graph="true-map", radius=3
        )
        result = simulate(config)
        assert result.cost == pytest.approx(result.reference.optimal_cost, rel=1e-12)


def test_asked_at_the_target_it_makes_no_move_and_says_why():
    config = load_config(THESIS / "simple_example.toml").replace(planner="dstar-lite")
    mission = GridMission(config)
    mission.observe(config.target)
    decision = make_planner("dstar-lite", problem_of(config, config.target)).plan(
        mission.known, config.target
    )
    assert (decision.next_cell, decision.reason) == (None, "already at the target")
