"""poi-lookahead: an estimate that never overestimates, candidates, a choice that only
changes when knowledge does."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import grids

from coopnav_mav.config import load_config
from coopnav_mav.grid import Cell, GridMap, KnownMap, dilate
from coopnav_mav.planning import Problem, make_planner, points_of_interest
from coopnav_mav.planning.edges import edge_loops
from coopnav_mav.planning.lookahead import ring_weights
from coopnav_mav.planning.support import passable_weights, weighted_graph
from coopnav_mav.sim import simulate

THESIS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"


@st.composite
def knowledge(draw):
    """A random map and a known mask made of a few revealed windows."""
    grid = draw(grids(3, 12, "...#"))
    w, h = grid.width, grid.height
    known = KnownMap(w, h)
    for _ in range(draw(st.integers(1, 4))):
        known.reveal((draw(st.integers(1, w)), draw(st.integers(1, h))), draw(st.integers(1, 3)))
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
    estimate = weighted_graph(problem, assumed).distances_to(target)
    truth = weighted_graph(problem, true).distances_to(target)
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
def test_candidates_are_the_thesis_pois_then_passage_ends_and_the_border_frontier(name):
    config = load_config(THESIS / f"{name}.toml")
    grid = config.grid
    problem = Problem(grid, config.start, config.target, config.free_space_threshold)
    known = KnownMap(grid.width, grid.height)
    known.reveal(config.start, config.radius)
    cands = make_planner("poi-lookahead", problem).candidates(known)
    target = grid.index(config.target)
    pois = points_of_interest(
        grid,
        edge_loops(known.mask),
        config.free_space_threshold,
        target,
        bool(known.mask.flat[target]),
    )
    assert cands[: len(pois)] == pois
    assert len(set(cands)) == len(cands)
    unknown_nearby = dilate(~known.mask).ravel()
    for c in cands[len(pois) :]:
        x, y = grid.coord(c)
        assert known.mask.flat[c] and unknown_nearby[c]
        assert x in (1, grid.width) or y in (1, grid.height) or grid.flat[c] == Cell.BOUNDARY


def test_a_passage_of_boundary_cells_only_is_a_candidate():
    # A two-cell-wide gap between obstacles is all boundary cells: Algorithm 2 finds no
    # POI in it, the O <-> B crossings of the edge walk do.
    grid = GridMap.from_rows(
        [
            "..............",
            "..............",
            "#####..#######",
            "..............",
            "..............",
        ]
    )
    problem = Problem(grid, (7, 1), (7, 5), free_space_threshold=1)
    known = KnownMap(grid.width, grid.height)
    known.reveal((7, 1), 2)
    cands = make_planner("poi-lookahead", problem).candidates(known)
    gap = {grid.index((6, 3)), grid.index((7, 3))}
    assert not gap & set(
        points_of_interest(grid, edge_loops(known.mask), 1, grid.index((7, 5)), False)
    )
    assert gap <= set(cands)


@pytest.mark.parametrize("path", sorted(THESIS.glob("*.toml")), ids=lambda p: p.stem)
@pytest.mark.parametrize("graph", ["known", "true-map"])
def test_the_chosen_poi_changes_only_when_a_step_reveals_something(path, graph):
    result = simulate(load_config(path).replace(planner="poi-lookahead", graph=graph))
    assert result.reached
    for before, after in zip(result.records, result.records[1:], strict=False):
        if after.known_cells == before.known_cells and before.chosen != before.next_cell:
            assert after.chosen == before.chosen


def test_a_pocket_seen_to_be_closed_is_not_entered():
    # A pocket opening to the left, its walls and its closed right-hand end already seen
    # (flown along from outside), its middle unknown; the vehicle is back at the mouth and
    # the target lies straight on behind the end wall. By straight-line distance the cells
    # at the mouth are the best candidates; the estimate knows the only way on from them
    # runs back out, so the planner goes round the outside instead.
    grid = GridMap.from_rows(
        [
            "....................",
            "....................",
            "...##########.......",
            ".............#......",
            ".............#......",
            ".............#......",
            ".............#......",
            ".............#......",
            "...##########.......",
            "....................",
            "....................",
        ]
    )
    start, mouth = (2, 6), (5, 6)
    problem = Problem(grid, start, (20, 6), free_space_threshold=1)
    known = KnownMap(grid.width, grid.height)
    known.reveal((3, 6), 2)
    for x in range(4, 17):
        known.reveal((x, 10), 1)
        known.reveal((x, 2), 1)
    known.reveal((15, 6), 2)
    walls = [grid.coord(int(c)) for c in np.flatnonzero(grid.flat == Cell.OBSTACLE)]
    assert all(c in known for c in walls) and (8, 6) not in known
    pocket = {(x, y) for x in range(4, 14) for y in range(4, 9)}
    planner = make_planner("poi-lookahead", problem)
    assert grid.index(mouth) in planner.candidates(known)
    d = planner.plan(known, start)
    assert d.chosen not in pocket and d.next_cell not in pocket
    assert not pocket & set(d.trajectory)


def test_equal_j_keeps_the_previous_goal():
    # A wall between the vehicle and the target, the same knowledge on both sides of the
    # axis y = 6. From (3, 5) the way round below is strictly best; from (3, 6), where the
    # low vehicle lands instead (a gust), the ways round above and below cost the same,
    # the first candidate is above, and the planner must keep going below.
    grid = GridMap.from_rows(["." * 13] * 3 + ["......#......"] * 5 + ["." * 13] * 3)
    problem = Problem(grid, (3, 5), (13, 6), free_space_threshold=1)
    known = KnownMap(grid.width, grid.height)
    known.reveal((4, 6), 4)
    below = make_planner("poi-lookahead", problem).plan(known, (3, 5)).chosen
    assert below is not None and below[1] < 6
    fresh = make_planner("poi-lookahead", problem).plan(known, (3, 6))
    assert fresh.chosen is not None and fresh.chosen[1] > 6
    planner = make_planner("poi-lookahead", problem)
    planner.plan(known, (3, 5))
    kept = planner.plan(known, (3, 6))
    assert kept.chosen == below
    assert kept.chosen_cost == pytest.approx(fresh.chosen_cost, rel=1e-12)
