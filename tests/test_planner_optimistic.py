"""optimistic: the cheapest trip through any frontier cell, the straight-line tie rule,
and the open-map case that made poi-lookahead wander (issue 13); learned's expected prices."""

import math
import tomllib

import numpy as np
import pytest
from hypothesis import assume, given, settings
from test_planner_lookahead import knowledge

from coopnav_mav.config import parse_config
from coopnav_mav.families import family_map
from coopnav_mav.grid import Cell
from coopnav_mav.planning import Problem, make_planner
from coopnav_mav.planning.edges import frontier
from coopnav_mav.planning.lookahead import ring_weights
from coopnav_mav.planning.optimistic import LearnedPlanner, stop_share
from coopnav_mav.planning.support import passable_weights, weighted_graph
from coopnav_mav.sim import simulate


@settings(max_examples=100, deadline=None)
@given(knowledge())
def test_its_cost_is_poi_lookaheads_j_minimised_over_every_frontier_cell(case):
    # J = d(at, f) + h(f) over all frontier cells (and the target once known) is what
    # poi-lookahead would pick without its candidate restriction.
    grid, known = case
    at = (1, 1)
    assume(grid[at] != Cell.OBSTACLE and grid[(grid.width, grid.height)] != Cell.OBSTACLE)
    known.reveal(at, 1)
    problem = Problem(grid, at, (grid.width, grid.height))
    decision = make_planner("optimistic", problem).plan(known, at)
    h = weighted_graph(problem, ring_weights(problem, known.mask)).distances_to(
        grid.index(problem.target)
    )
    d = weighted_graph(problem, passable_weights(problem), known.mask).distances(grid.index(at))
    cands = frontier(known.mask).tolist()
    if problem.target in known:
        cands.append(grid.index(problem.target))
    best = min((d[c] + h[c] for c in cands), default=math.inf)
    if not math.isfinite(best):
        assert decision.next_cell is None
    else:
        assert decision.chosen_cost == pytest.approx(best, rel=1e-9)
        assert decision.trajectory[0] == at and decision.trajectory[-1] == problem.target


def test_an_open_map_is_flown_near_the_straight_line():
    # Every path here is optimal; the tie rule picks one within about two cells of the
    # straight segment, where the lowest-number rule (the oracle's) runs along the border.
    def run(planner: str):
        config = parse_config(
            {
                "map": {"rows": ["." * 20] * 12},
                "mission": {"start": [1, 1], "target": [20, 12], "radius": 2, "planner": planner},
            }
        )
        return simulate(config)

    def deviation(path) -> float:
        u = np.array([19.0, 11.0]) / math.hypot(19, 11)
        return max(abs((x - 1) * u[1] - (y - 1) * u[0]) for x, y in path)

    result, oracle = run("optimistic"), run("oracle")
    assert result.time == pytest.approx(result.optimal_time)
    assert result.path[1] == (2, 2)
    assert deviation(result.path) < 2.5 < 4 < deviation(oracle.path)
    assert run("optimistic") == result


def test_issue_13s_open_map_is_not_crossed_twice():
    # boxes dev seed 7 at r = 3: poi-lookahead climbs the left border into a walled-off
    # corner, turns back across the map, then turns back again (docs/planners.md).
    _, text = family_map("boxes", 7)
    config = parse_config(tomllib.loads(text)).replace(radius=3)
    runs = {p: simulate(config.replace(planner=p)) for p in ("poi-lookahead", "optimistic")}
    assert runs["poi-lookahead"].back_and_forth >= 2
    assert runs["optimistic"].back_and_forth == 0 and runs["optimistic"].revisits == 0
    assert runs["optimistic"].time < runs["poi-lookahead"].time / 2


def test_the_stop_share_counts_straight_free_runs_and_where_they_end():
    # A row F F F B and a column F F O: along the row one run stops (at B) and F F F
    # goes on both ways (two); the column's run stops once (read toward O; the other way
    # it leaves the map, which is not a known cell). Nothing else is a run of two free cells.
    free = np.array([[1, 1, 1, 0], [1, 0, 0, 0], [0, 0, 0, 0]], dtype=bool)
    non_free = np.array([[0, 0, 0, 1], [0, 0, 0, 0], [1, 0, 0, 0]], dtype=bool)
    assert stop_share(free, non_free) == pytest.approx(2 / 4)
    assert stop_share(free, np.zeros_like(free)) == 0.0
    assert stop_share(np.zeros_like(free), non_free) == 0.0


@settings(max_examples=150, deadline=None)
@given(knowledge())
def test_learned_raises_only_the_unknown_cells_optimistic_prices_at_lambda_f(case):
    grid, known = case
    problem = Problem(grid, (1, 1), (grid.width, grid.height))
    ring = ring_weights(problem, known.mask)
    learned = LearnedPlanner(problem).assumed_weights(known)
    mask, types = known.mask, grid.types
    q = stop_share(mask & (types == Cell.FREE), mask & (types != Cell.FREE))
    assert 0 <= q <= 1
    raised = ~mask.ravel() & (ring[:-1] == 1.0)
    assert np.array_equal(learned[:-1][~raised], ring[:-1][~raised])  # known cells, ring
    assert np.allclose(learned[:-1][raised], 10.0 if q == 1 else min(10.0, 1 / (1 - q)))
    assert learned[-1] == ring[-1]
    assert np.all(learned[:-1][raised] <= 10.0)  # never dearer than a boundary cell


def test_learned_goes_through_scattered_obstacles_where_optimistic_goes_round():
    # uniform dev seed 15 (16 x 16, development seeds only) at r = 3: the optimistic map
    # prices every unseen cell at lambda_F, so each newly seen obstacle ring sends it
    # round into unseen space that turns out the same; learned expects what it has seen.
    _, text = family_map("uniform", 15)
    config = parse_config(tomllib.loads(text)).replace(radius=3)
    optimistic, learned = (simulate(config.replace(planner=p)) for p in ("optimistic", "learned"))
    assert learned.reached and optimistic.reached
    assert learned.time == pytest.approx(learned.optimal_time)
    assert optimistic.time > 1.5 * optimistic.optimal_time
    assert learned.cost < optimistic.cost
    assert simulate(config.replace(planner="learned")) == learned
