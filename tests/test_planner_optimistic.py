"""optimistic: the cheapest trip through any frontier cell, the straight-line tie rule,
and the open-map case that made poi-lookahead wander (issue 13); density's learned prices."""

import math
import tomllib

import numpy as np
import pytest
from hypothesis import assume, given, settings
from test_planner_lookahead import knowledge

from coopnav_mav.config import parse_config
from coopnav_mav.generate import family_map
from coopnav_mav.grid import Cell
from coopnav_mav.planning import Problem, make_planner
from coopnav_mav.planning.edges import frontier
from coopnav_mav.planning.lookahead import ring_weights
from coopnav_mav.planning.optimistic import DensityPlanner
from coopnav_mav.planning.support import cost_to_go, passable_weights, weighted_graph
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
    h = cost_to_go(weighted_graph(problem, ring_weights(problem, known.mask)),
                   grid.index(problem.target))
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
        config = parse_config({"map": {"rows": ["." * 20] * 12},
                               "mission": {"start": [1, 1], "target": [20, 12], "radius": 2,
                                           "planner": planner}})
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


@settings(max_examples=150, deadline=None)
@given(knowledge())
def test_density_prices_the_unknown_at_the_learned_share_of_non_free_cells(case):
    grid, known = case
    problem = Problem(grid, (1, 1), (grid.width, grid.height))
    ring = ring_weights(problem, known.mask)
    density = DensityPlanner(problem).assumed_weights(known)
    seen = known.mask.ravel()
    non_free = np.count_nonzero(seen & (grid.flat != Cell.FREE))
    share = non_free / np.count_nonzero(seen)
    expected = 10.0 if share == 1 else min(10.0, 1 / (1 - share))
    raised = ~seen & (ring[:-1] == 1.0)
    assert np.array_equal(density[:-1][~raised], ring[:-1][~raised])  # known cells, ring
    assert np.allclose(density[:-1][raised], expected)
    assert density[-1] == ring[-1]
    if non_free == 0:
        assert np.array_equal(density, ring)  # nothing learned yet: optimistic's map


def test_density_goes_through_scattered_obstacles_optimistic_goes_round():
    # uniform dev seed 3 (development seeds only) at r = 3: the optimistic map prices
    # every unseen cell at lambda_F, so each newly seen obstacle ring sends it round;
    # density expects the unseen to look like the seen and takes the ring cells.
    _, text = family_map("uniform", 3)
    config = parse_config(tomllib.loads(text)).replace(radius=3)
    optimistic, density = (simulate(config.replace(planner=p))
                           for p in ("optimistic", "density"))
    assert density.reached and optimistic.reached
    assert density.time < optimistic.time - 1 and density.cost < optimistic.cost
    assert simulate(config.replace(planner="density")) == density
