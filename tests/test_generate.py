"""Map generators: the thesis's random rule, feasibility, determinism, the CLI."""

from __future__ import annotations

import random
import tomllib
from collections import deque
from pathlib import Path

import numpy as np
import pytest

from coopnav_mav.cli import main
from coopnav_mav.cli.common import save_maps
from coopnav_mav.config import load_config
from coopnav_mav.families import FAMILIES, family_maps, generate_maps
from coopnav_mav.generate import KINDS, _maze_links
from coopnav_mav.grid import Cell


def test_simple_follows_the_thesis_rule(tmp_path: Path) -> None:
    for path in save_maps(generate_maps("simple", 0, 20, 10), tmp_path):
        c = load_config(path)
        obstacles = {
            (x + 1, y + 1) for y, x in zip(*np.nonzero(c.grid.types == Cell.OBSTACLE), strict=True)
        }
        assert (c.grid.width, c.grid.height, c.start, c.target) == (10, 10, (1, 1), (10, 10))
        assert len(obstacles) == 5
        assert all(3 <= x <= 8 and 3 <= y <= 8 for x, y in obstacles)


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_is_feasible_seeded_and_loadable(tmp_path: Path, kind: str) -> None:
    size = 10 if kind == "simple" else 34
    a = save_maps(generate_maps(kind, 5, 6, size), tmp_path / "a")
    b = save_maps(generate_maps(kind, 5, 6, size), tmp_path / "b")
    texts = [p.read_text() for p in a]
    assert texts == [p.read_text() for p in b]
    assert len(set(texts)) == len(texts)
    for path in a:
        c = load_config(path)  # validation includes a feasible start-target path
        assert (c.start, c.target) == ((1, 1), (c.grid.width, c.grid.height))
        assert c.grid.width == c.grid.height == size


def test_rectangles_reach_the_density(tmp_path: Path) -> None:
    (path,) = save_maps(generate_maps("rects", 1, 1, 40, density=0.3), tmp_path)
    types = load_config(path).grid.types
    assert np.count_nonzero(types == Cell.OBSTACLE) >= 0.3 * types.size


def test_city_keeps_the_outer_streets_open(tmp_path: Path) -> None:
    (path,) = save_maps(generate_maps("city", 2, 1, 50, block=6, street=2, closed=0.5), tmp_path)
    types = load_config(path).grid.types
    assert not np.any(types[:2] == Cell.OBSTACLE) and not np.any(types[:, :2] == Cell.OBSTACLE)
    assert np.any(types == Cell.OBSTACLE)


@pytest.mark.parametrize("depth", [1, 2, 4])
def test_maze_is_a_tree_with_dead_ends_no_deeper_than_asked(depth: int) -> None:
    nx, ny = 9, 7
    links = _maze_links(random.Random(depth), nx, ny, depth)
    nodes = {c for link in links for c in link}
    adj: dict[tuple[int, int], set[tuple[int, int]]] = {c: set() for c in nodes}
    for a, b in links:
        assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1
        adj[a].add(b)
        adj[b].add(a)
    assert len(links) == len(nodes) - 1  # with the BFS below: connected and acyclic
    parent = {(0, 0): (0, 0)}
    queue = deque([(0, 0)])
    while queue:
        c = queue.popleft()
        for n in adj[c] - parent.keys():
            parent[n] = c
            queue.append(n)
    assert parent.keys() == nodes
    route = [(nx - 1, ny - 1)]
    while route[-1] != (0, 0):
        route.append(parent[route[-1]])
    on_route = set(route)
    for c in nodes - on_route:
        hops = 0
        while c not in on_route:
            c, hops = parent[c], hops + 1
        assert hops <= depth


def test_cli_writes_count_files_and_rejects_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert (
        main(
            [
                "generate",
                "maze",
                "--seed",
                "3",
                "--count",
                "2",
                "--size",
                "21",
                "--depth",
                "2",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "maze_21_s0003.toml",
        "maze_21_s0004.toml",
    ]
    capsys.readouterr()
    assert (
        main(["generate", "rects", "--seed", "1", "--density", "0.9", "--out", str(tmp_path)]) == 2
    )
    err = capsys.readouterr().err
    assert err.startswith("coopnav: error: ") and err.count("\n") == 1


def test_boxes_follow_issue_13s_rule(tmp_path: Path) -> None:
    for path in save_maps(generate_maps("boxes", 0, 12, 24), tmp_path):
        data = tomllib.loads(path.read_text())
        rects = data["map"]["obstacles"]
        assert 4 <= len(rects) <= 10
        assert all(1 <= r["length"] <= 9 and 1 <= r["height"] <= 9 for r in rects)
        assert data["mission"]["free_space_threshold"] == 4
        load_config(path)  # no overlaps, start and target clear, feasible


def test_uniform_density_lies_in_its_range(tmp_path: Path) -> None:
    for path in save_maps(generate_maps("uniform", 0, 8, 32), tmp_path):
        types = load_config(path).grid.types
        assert 0.05 <= np.count_nonzero(types == Cell.OBSTACLE) / types.size <= 0.35


@pytest.mark.parametrize("family", list(FAMILIES))
def test_family_splits_are_disjoint_and_reproducible(tmp_path: Path, family: str) -> None:
    dev = save_maps(family_maps(family, "dev"), tmp_path / "dev")
    held = save_maps(family_maps(family, "held-out"), tmp_path / "held")
    again = save_maps(family_maps(family, "held-out"), tmp_path / "again")
    assert [p.read_text() for p in held] == [p.read_text() for p in again]
    texts = {p.read_text() for p in dev}
    assert len(texts) == len(dev) and not texts & {p.read_text() for p in held}
    for path in dev[:3] + held[:3]:
        load_config(path)


def test_out_naming_an_existing_file_is_one_sentence(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    target = tmp_path / "taken"
    target.write_text("keep me")
    for argv in (
        ["generate", "rects", "--seed", "1", "--out", str(target)],
        ["generate", "family", "boxes", "--split", "dev", "--out", str(target)],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err == f"coopnav: error: --out {target} is a file, not a folder\n"
    assert target.read_text() == "keep me"
