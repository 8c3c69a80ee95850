"""The world: obstacle rectangles, boundary rings, ASCII rows, the known window."""

import numpy as np
import pytest

from coopnav_mav.grid import Cell, GridMap, KnownMap, MapError, Obstacle


def test_obstacle_gets_one_cell_ring_clipped_at_border():
    g = GridMap.from_obstacles(6, 5, [Obstacle((1, 2), 2, 2)])
    assert g[(1, 2)] == g[(2, 3)] == Cell.OBSTACLE
    ring = {(1, 1), (2, 1), (3, 1), (3, 2), (3, 3), (3, 4), (2, 4), (1, 4)}
    for x in range(1, 7):
        for y in range(1, 6):
            expected = (
                Cell.OBSTACLE
                if (x, y) in {(1, 2), (2, 2), (1, 3), (2, 3)}
                else Cell.BOUNDARY
                if (x, y) in ring
                else Cell.FREE
            )
            assert g[(x, y)] == expected, (x, y)


def test_touching_obstacles_keep_their_cells_and_overlap_is_refused():
    g = GridMap.from_obstacles(8, 4, [Obstacle((2, 2), 2, 1), Obstacle((4, 2), 2, 1)])
    assert [g[(x, 2)] for x in range(2, 6)] == [Cell.OBSTACLE] * 4
    with pytest.raises(MapError, match="overlaps obstacle 1"):
        GridMap.from_obstacles(8, 4, [Obstacle((2, 2), 2, 1), Obstacle((3, 2), 2, 1)])
    with pytest.raises(MapError, match="outside the 8 x 4 map"):
        GridMap.from_obstacles(8, 4, [Obstacle((7, 3), 2, 3)])


def test_rows_are_top_first_and_match_rectangles():
    rows = ["......", "..##..", "......", "......"]
    g = GridMap.from_rows(rows)
    assert (g.width, g.height) == (6, 4)
    assert g == GridMap.from_obstacles(6, 4, [Obstacle((3, 3), 2, 1)])
    assert g.to_rows() == [".++++.", ".+##+.", ".++++.", "......"]
    with pytest.raises(MapError, match="row 2 has 5 characters"):
        GridMap.from_rows(["......", "....."])


def test_index_is_node_number_minus_one():
    g = GridMap.from_obstacles(14, 16, [])
    assert g.index((1, 1)) == 0
    assert g.index((3, 2)) == 14 + 2
    assert g.coord(g.index((9, 11))) == (9, 11)


def test_known_window_is_chebyshev_square_clipped_and_accumulates():
    k = KnownMap(10, 8)
    assert k.reveal((2, 2), 3) == 5 * 5
    assert (5, 5) in k and (6, 1) not in k
    assert k.reveal((3, 2), 3) == 5
    expected = np.zeros((8, 10), dtype=bool)
    expected[0:5, 0:6] = True
    assert np.array_equal(k.mask, expected)
    assert k.count == 30
