"""Algorithm 1's digraph: eq. 2.5 weights, the CSR form, and the path tie rule."""

import itertools
import math

import networkx as nx
import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import grids

from coopnav_mav.grid import Cell, GridMap, Obstacle
from coopnav_mav.planning import GridGraph, Weights, to_networkx
from coopnav_mav.planning.graph import cell_weights, dijkstra


def test_3x2_map_has_opposite_edges_weighted_by_the_entered_cell():
    g = GridMap.from_rows(["#..", "..."])
    d = to_networkx(g, Weights(1.0, 10.0, 10000.0))
    assert d.number_of_nodes() == 6
    # 3 x 2 cells: 7 straight + 4 diagonal adjacent pairs, two directed edges each
    assert d.number_of_edges() == 2 * (7 + 4)
    assert all(d.has_edge(v, u) for u, v in d.edges)
    assert d[(2, 2)][(1, 2)]["weight"] == 10000.0
    assert d[(1, 2)][(2, 2)]["weight"] == 10.0
    assert math.isclose(d[(3, 1)][(2, 2)]["weight"], 10 * math.sqrt(2))
    assert math.isclose(d[(2, 2)][(3, 1)]["weight"], math.sqrt(2))
    weights = {round(w, 9) for *_, w in d.edges(data="weight")}
    assert weights <= {round(k * m, 9) for k in (1, math.sqrt(2)) for m in (1, 10, 10000)}


@settings(max_examples=60, deadline=None)
@given(grids(cells=".....#"), st.data())
def test_csr_dijkstra_equals_networkx(grid, data):
    weights = Weights()
    known = np.asarray(
        data.draw(
            st.lists(
                st.booleans(), min_size=grid.width * grid.height, max_size=grid.width * grid.height
            )
        )
    )
    src = data.draw(st.integers(0, grid.width * grid.height - 1))
    known[src] = True
    mask = known.reshape(grid.height, grid.width)
    gg = GridGraph(grid.width, grid.height, mask, cell_weights(grid, weights))
    dist = gg.distances(src)
    ref = nx.single_source_dijkstra_path_length(to_networkx(grid, weights, mask), grid.coord(src))
    for i in range(grid.width * grid.height):
        c = grid.coord(i)
        if c in ref:
            assert math.isclose(dist[i], ref[c], rel_tol=1e-12)
            path = gg.trace(dist, src, i)
            assert path[0] == src and path[-1] == i
            total = sum(
                math.dist(grid.coord(a), grid.coord(b)) * weights.by_type()[grid[grid.coord(b)]]
                for a, b in itertools.pairwise(path)
            )
            assert math.isclose(total, ref[c], rel_tol=1e-9)
        else:
            assert math.isinf(dist[i])


@settings(max_examples=80, deadline=None)
@given(grids(max_side=12), st.data())
def test_the_python_and_scipy_searches_give_the_same_floats_both_ways(grid, data):
    lam = data.draw(st.sampled_from([Weights(), Weights(1.0, 3.7, 0.3), Weights(0.1, 1e4, 1.0)]))
    keep = data.draw(st.lists(st.booleans(), min_size=grid.flat.size, max_size=grid.flat.size))
    gg = GridGraph(grid.width, grid.height, np.array(keep), cell_weights(grid, lam))
    assume(gg.ids.size > 0)
    src = int(gg.local[gg.ids[data.draw(st.integers(0, gg.ids.size - 1))]])
    heap = dijkstra(gg.indptr, gg.indices, gg.data, src, compiled=False)
    assert np.array_equal(heap, dijkstra(gg.indptr, gg.indices, gg.data, src, compiled=True))
    target = int(gg.ids[src])
    to = gg.distances_to(target)
    for cell in gg.ids.tolist():
        assert math.isclose(to[cell], gg.distances(cell)[target], rel_tol=1e-12)


def test_equal_cost_paths_take_the_lowest_numbered_predecessor():
    grid = GridMap.from_obstacles(3, 3, [])
    gg = GridGraph(3, 3, np.ones((3, 3), dtype=bool), cell_weights(grid, Weights()))
    s, t = grid.index((1, 1)), grid.index((3, 2))
    # (1,1) -> (3,2): via (2,1) or (2,2), both 1 + sqrt(2); (2,1) has the lower number
    path = [grid.coord(c) for c in gg.trace(gg.distances(s), s, t)]
    assert path == [(1, 1), (2, 1), (3, 2)]


def test_obstacle_costs_lambda_o_and_unknown_cells_are_not_nodes():
    grid = GridMap.from_obstacles(5, 1, [Obstacle((3, 1), 1, 1)])
    assert [grid[(x, 1)] for x in range(1, 6)] == [
        Cell.FREE,
        Cell.BOUNDARY,
        Cell.OBSTACLE,
        Cell.BOUNDARY,
        Cell.FREE,
    ]
    full = GridGraph(5, 1, np.ones((1, 5), dtype=bool), cell_weights(grid, Weights()))
    assert full.distances(0)[4] == 10 + 10000 + 10 + 1
    mask = np.array([[True, True, True, False, True]])
    part = GridGraph(5, 1, mask, cell_weights(grid, Weights()))
    assert math.isinf(part.distances(0)[4])
