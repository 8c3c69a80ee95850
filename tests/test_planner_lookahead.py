"""poi-lookahead: an estimate that never overestimates, candidates, a choice that only
changes when knowledge does."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coopnav_mav.config import load_config
from coopnav_mav.grid import GridMap, KnownMap
from coopnav_mav.planning import Problem, make_planner, points_of_interest
from coopnav_mav.planning.edges import edge_loops
from coopnav_mav.planning.lookahead import ring_weights
from coopnav_mav.planning.support import cost_to_go, passable_weights, weighted_graph
from coopnav_mav.sim import simulate

THESIS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"


@st.composite
def knowledge(draw):
    """A random map and a known mask made of a few revealed windows."""
    w, h = draw(st.integers(3, 12)), draw(st.integers(3, 12))
    rows = ["".join(draw(st.sampled_from("...#")) for _ in range(w)) for _ in range(h)]
    grid = GridMap.from_rows(rows)
    known = KnownMap(w, h)
    for _ in range(draw(st.integers(1, 4))):
        known.reveal((draw(st.integers(1, w)), draw(st.integers(1, h))),
                     draw(st.integers(1, 3)))
    return grid, known


@settings(max_examples=150, deadline=None)
@given(knowledge())
def test_unknown_cells_are_assumed_no_dearer_than_they_are(case):
    grid, known = case
    problem = Problem(grid, (1, 1), (grid.width, grid.height))
    assumed = ring_weights(problem, known.mask)
    true = passable_weights(problem)
    seen = np.append(known.mask.ravel(), True)
    assert np.array_equal(assumed[seen], true[seen])
    assert np.all(assumed <= true)
    # And the estimate built on them never exceeds the true cost-to-go.
    target = grid.index(problem.target)
    estimate = cost_to_go(weighted_graph(problem, assumed), target)
    truth = cost_to_go(weighted_graph(problem, true), target)
    finite = np.isfinite(truth)
    assert np.all(estimate[finite] <= truth[finite] + 1e-9)


def test_an_unknown_cell_beside_a_known_obstacle_costs_lambda_b():
    grid = GridMap.from_rows(["......", "..#...", "......", "......"])
    known = KnownMap(grid.width, grid.height)
    known.reveal((2, 3), 1)  # sees the obstacle at (3, 3), not its right-hand ring
    problem = Problem(grid, (1, 1), (6, 1))
    assumed = ring_weights(problem, known.mask)
    assert assumed[grid.index((4, 3))] == problem.weights.boundary
    assert assumed[grid.index((5, 3))] == problem.weights.free
    assert assumed[grid.index((3, 3))] == np.inf


@pytest.mark.parametrize("name", ["fig3_1", "complex_01", "complex_08"])
def test_candidates_are_the_thesis_pois_then_the_border_frontier(name):
    config = load_config(THESIS / f"{name}.toml")
    problem = Problem(config.grid, config.start, config.target, config.free_space_threshold)
    known = KnownMap(config.grid.width, config.grid.height)
    known.reveal(config.start, config.radius)
    planner = make_planner("poi-lookahead", problem)
    cands = planner.candidates(known)
    target = config.grid.index(config.target)
    pois = points_of_interest(config.grid, edge_loops(known.mask), config.free_space_threshold,
                              target, bool(known.mask.flat[target]))
    assert cands[: len(pois)] == pois
    w, h = config.grid.width, config.grid.height
    for c in cands[len(pois):]:
        x, y = config.grid.coord(c)
        assert x in (1, w) or y in (1, h)
    assert len(set(cands)) == len(cands)
    assert all(known.mask.flat[c] for c in cands)


@pytest.mark.parametrize("path", sorted(THESIS.glob("*.toml")), ids=lambda p: p.stem)
@pytest.mark.parametrize("graph", ["known", "true-map"])
def test_the_chosen_poi_changes_only_when_a_step_reveals_something(path, graph):
    result = simulate(load_config(path).replace(planner="poi-lookahead", graph=graph))
    assert result.reached
    for before, after in zip(result.records, result.records[1:], strict=False):
        if after.known_cells == before.known_cells and before.chosen != before.next_cell:
            assert after.chosen == before.chosen
