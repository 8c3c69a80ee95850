"""Discovered-edge loops: walk order, several loops, and coverage of every edge cell."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from coopnav_mav.grid import KnownMap
from coopnav_mav.planning import edge_loops, edge_mask


def coords(loop, width):
    return [(c % width + 1, c // width + 1) for c in loop]


def test_square_window_is_one_ring_walked_clockwise_from_bottom_left():
    k = KnownMap(14, 16)
    k.reveal((6, 8), 3)
    (loop,) = edge_loops(k.mask)
    ring = coords(loop, 14)
    assert len(ring) == 24
    assert ring[:3] == [(3, 5), (3, 6), (3, 7)]  # first up the left side
    assert ring[6:9] == [(3, 11), (4, 11), (5, 11)]  # then along the top, left to right
    assert ring[-1] == (4, 5)  # back along the bottom
    for node in (loop.node(i) for i in range(len(loop))):
        assert loop.node(loop.cells.index(node.next)).prev == node.cell


def test_pocket_inside_known_region_gives_a_second_loop_walked_other_way():
    k = KnownMap(12, 12)
    k.mask[1:10, 1:10] = True
    k.mask[4:6, 4:7] = False  # an undiscovered pocket of 3 x 2 cells
    outer, pocket = edge_loops(k.mask)
    assert coords(outer, 12)[:2] == [(2, 2), (2, 3)]
    ring = coords(pocket, 12)
    assert ring[0] == (4, 4)  # lowest y, then lowest x
    assert ring[1] == (5, 4)  # known region on the right: east along the pocket's bottom
    assert set(ring) == {(x, y) for x in range(4, 9) for y in range(4, 8)} - {
        (x, y) for x in range(5, 8) for y in range(5, 7)
    }


def test_separate_known_regions_each_have_a_loop():
    k = KnownMap(20, 6)
    k.reveal((3, 3), 1)
    k.reveal((15, 3), 1)
    loops = edge_loops(k.mask)
    assert [len(lp) for lp in loops] == [8, 8]
    assert coords(loops[0], 20)[0] == (2, 2) and coords(loops[1], 20)[0] == (14, 2)


def test_window_clipped_at_border_keeps_border_cells_on_the_edge():
    k = KnownMap(10, 10)
    k.reveal((1, 1), 2)
    (loop,) = edge_loops(k.mask)
    assert set(coords(loop, 10)) == {(x, y) for x in range(1, 4) for y in range(1, 4)} - {(2, 2)}


@st.composite
def known_masks(draw):
    w, h = draw(st.integers(3, 14)), draw(st.integers(3, 14))
    k = KnownMap(w, h)
    for _ in range(draw(st.integers(1, 6))):
        k.reveal((draw(st.integers(1, w)), draw(st.integers(1, h))), draw(st.integers(0, 3)))
    holes = draw(st.lists(st.tuples(st.integers(0, w - 1), st.integers(0, h - 1)), max_size=6))
    for x, y in holes:
        k.mask[y, x] = False
    return k.mask


@settings(max_examples=300, deadline=None)
@given(known_masks())
def test_loops_cover_exactly_the_edge_cells_with_4_adjacent_steps(mask):
    w = mask.shape[1]
    loops = edge_loops(mask)
    seen = set()
    for loop in loops:
        cells = coords(loop, w)
        assert cells[0] == min(cells, key=lambda c: (c[1], c[0]))
        for (x1, y1), (x2, y2) in zip(cells, cells[1:] + cells[:1], strict=True):
            if len(cells) > 1:
                assert abs(x1 - x2) + abs(y1 - y2) == 1
        seen.update(loop.cells)
    assert seen == set(np.flatnonzero(edge_mask(mask)).tolist())
    assert [lp.cells[0] for lp in loops] == sorted(lp.cells[0] for lp in loops)
