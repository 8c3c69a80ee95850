"""frontier: the goal bias decides between frontier cells."""

from coopnav_mav.grid import GridMap, KnownMap
from coopnav_mav.planning import Problem, make_planner


def test_the_goal_bias_picks_the_far_frontier_cell_on_the_target_side():
    # Open 20 x 9 map, the known square x, y = 2..8, the vehicle at (3, 5) and the target
    # at (20, 5). The nearest frontier cell is (2, 5), one step behind; the goal bias
    # (J = d + octile to the target) must pick (8, 5): 5 + 12 = 17 against 1 + 18 = 19.
    grid = GridMap.from_rows(["." * 20] * 9)
    known = KnownMap(grid.width, grid.height)
    known.reveal((5, 5), 3)
    d = make_planner("frontier", Problem(grid, (3, 5), (20, 5))).plan(known, (3, 5))
    assert d.chosen == (8, 5)
    assert d.next_cell == (4, 5)
    assert d.chosen_cost == 17.0
