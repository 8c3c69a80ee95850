"""Algorithm 2 and the golden example of the thesis (Fig. 3.1 / 3.2)."""

import json
import subprocess
import sys

from coopnav_mav.grid import Cell, GridMap, KnownMap, Obstacle
from coopnav_mav.planning import EdgeLoop, Problem, ThesisPlanner, loop_points_of_interest

F, B, OB = Cell.FREE, Cell.BOUNDARY, Cell.OBSTACLE
THESIS_POIS = [(3, 6), (4, 11), (7, 11), (9, 11), (9, 9), (9, 5), (5, 5)]


def fig3_1() -> GridMap:
    return GridMap.from_obstacles(
        14, 16, [Obstacle((3, 7), 1, 8), Obstacle((8, 12), 4, 2), Obstacle((10, 6), 2, 3)]
    )


def test_golden_fig_3_2_pois_in_walk_order():
    k = KnownMap(14, 16)
    k.reveal((6, 8), 3)
    d = ThesisPlanner(Problem(fig3_1(), (6, 8), (14, 14), 4)).plan(k, (6, 8))
    assert list(d.pois) == THESIS_POIS


def test_golden_through_the_cli(thesis_configs):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "coopnav_mav.cli",
            "pois",
            str(thesis_configs / "fig3_1.toml"),
            "--at",
            "6,8",
            "--radius",
            "3",
            "--free-space-threshold",
            "4",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert json.loads(out) == {"pois": [list(p) for p in THESIS_POIS]}


def run(types, threshold):
    return loop_points_of_interest(list(types), EdgeLoop(tuple(range(len(types)))), threshold)


def test_transitions_mark_the_boundary_side():
    assert run([F, B, OB, OB, B, F], 99) == [1, 4]


def test_free_run_marks_every_threshold_th_cell_and_resets_on_non_free():
    # B -> F marks the B; the closing F -> B marks it again (deduplicated later)
    assert run([B, F, F, F, F, F, F, F], 3) == [0, 3, 6, 0]
    assert run([OB, F, F, OB, F, F, OB, OB], 3) == []


def test_closing_transition_counts():
    # only the closing step, last cell (F) -> first cell (B), is an F -> B transition
    assert run([B, OB, OB, F], 99) == [0]


def test_border_cells_are_never_pois_and_the_discovered_target_comes_last():
    g = GridMap.from_obstacles(10, 10, [])
    k = KnownMap(10, 10)
    k.reveal((3, 3), 2)
    pois = ThesisPlanner(Problem(g, (3, 3), (2, 3), 1)).plan(k, (3, 3)).pois
    # threshold 1: every free edge cell off the border, walked clockwise, then the target
    assert list(pois) == [(2, 5), (3, 5), (4, 5), (5, 5), (5, 4), (5, 3), (5, 2), (2, 3)]
