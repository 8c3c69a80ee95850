"""``coopnav import``: occupancy images and MovingAI .map / .scen files to mission configs,
with small files the tests write."""

from __future__ import annotations

import pytest
from PIL import Image

from coopnav_mav.cli import main
from coopnav_mav.config import load_config
from coopnav_mav.grid import Cell
from coopnav_mav.sim import simulate

MOVINGAI = """type octile
height 4
width 6
map
......
.@@T..
.@....
...WG.
"""
SCEN = """version 1
0\tsmall.map\t6\t4\t0\t3\t5\t0\t6.41421356
0\tsmall.map\t6\t4\t0\t0\t4\t3\t4.82842712
"""


def image(path, rows, dark=20, light=235):
    """A greyscale PNG of ``rows`` (``#`` dark), one pixel per character, top row first."""
    img = Image.new("L", (len(rows[0]), len(rows)))
    img.putdata([dark if ch == "#" else light for row in rows for ch in row])
    img.save(path)
    return path


def test_dark_pixels_of_an_image_become_obstacles(tmp_path):
    rows = ["......", "..##..", "......", ".....#"]
    out = tmp_path / "c.toml"
    assert main(["import", str(image(tmp_path / "m.png", rows)), "--out", str(out)]) == 0
    config = load_config(out)
    assert (config.grid.width, config.grid.height) == (6, 4)
    assert obstacles(config) == {(3, 3), (4, 3), (6, 1)}  # the top row is y = 4
    assert (config.start, config.target) == ((1, 1), (6, 4))


def obstacles(config):
    g = config.grid
    return {
        (x, y)
        for x in range(1, g.width + 1)
        for y in range(1, g.height + 1)
        if g[(x, y)] == Cell.OBSTACLE
    }


def test_image_threshold_and_cell_size(tmp_path):
    png = tmp_path / "m.png"
    img = Image.new("L", (8, 4), 255)
    img.putpixel((5, 0), 100)  # mid grey, top row: obstacle only below a threshold > 100
    img.save(png)
    out = tmp_path / "c.toml"
    assert main(["import", str(png), "--out", str(out), "--start", "1,1"]) == 0
    assert obstacles(load_config(out)) == {(6, 4)}
    assert main(["import", str(png), "--out", str(out), "--threshold", "90"]) == 0
    assert obstacles(load_config(out)) == set()
    assert main(["import", str(png), "--out", str(out), "--cell-px", "2"]) == 0
    merged = load_config(out)
    assert (merged.grid.width, merged.grid.height) == (4, 2)
    assert obstacles(merged) == {(3, 2)}  # pixels 4-5 of rows 0-1: cell x 3 of the top row


def test_a_movingai_map_with_its_scenarios(tmp_path):
    (tmp_path / "small.map").write_text(MOVINGAI)
    (tmp_path / "small.map.scen").write_text(SCEN)
    out = tmp_path / "configs"
    assert (
        main(
            [
                "import",
                str(tmp_path / "small.map"),
                "--scen",
                str(tmp_path / "small.map.scen"),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    first, second = load_config(out / "small_1.toml"), load_config(out / "small_2.toml")
    assert obstacles(first) == {(2, 3), (3, 3), (4, 3), (2, 2), (4, 1)}  # @, T and W blocked
    assert (first.start, first.target) == ((1, 1), (6, 4))  # 0-based from the top-left
    assert (second.start, second.target) == ((1, 4), (5, 1))
    assert "optimal length 6.41421" in (out / "small_1.toml").read_text()
    assert simulate(first).reached


@pytest.mark.parametrize(
    ("files", "args", "message"),
    [
        ({"m.map": "type octile\nheight 2\nwidth 3\nmap\n...\n"}, ["m.map"], "header says 3 x 2"),
        ({"m.map": "height 2\nwidth 2\n..\n..\n"}, ["m.map"], "no 'map' line"),
        (
            {"m.map": MOVINGAI, "s.scen": "0\tm\t6\t4\t0\t0\t1\t1\t1\n"},
            ["m.map", "--scen", "s.scen"],
            "does not start with 'version'",
        ),
        (
            {"m.map": MOVINGAI, "s.scen": "version 1\n0\tm\t9\t9\t0\t0\t1\t1\t1\n"},
            ["m.map", "--scen", "s.scen"],
            "for a 9 x 9 map",
        ),
        ({"m.map": MOVINGAI}, ["m.map", "--start", "2,3"], "start [2, 3] is inside an obstacle"),
        ({"m.png": b"not a png"}, ["m.png"], "not an image Pillow can read"),
        ({}, ["none.png"], "no such file"),
        ({"m.map": MOVINGAI}, ["m.map", "--threshold", "300"], "--threshold must be 0 .. 256"),
    ],
)
def test_bad_sources_are_one_sentence(tmp_path, capsys, files, args, message):
    for name, text in files.items():
        path = tmp_path / name
        path.write_bytes(text) if isinstance(text, bytes) else path.write_text(text)
    argv = [
        "import",
        *[
            str(tmp_path / a) if i == 0 or args[i - 1] == "--scen" else a
            for i, a in enumerate(args)
        ],
        "--out",
        str(tmp_path / "o.toml"),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("coopnav: error: ") and message in err and "Traceback" not in err
    assert not (tmp_path / "o.toml").exists()


def test_a_map_without_a_path_is_refused(tmp_path, capsys):
    rows = ["..#..", "..#..", "..#.."]
    assert (
        main(["import", str(image(tmp_path / "wall.png", rows)), "--out", str(tmp_path / "o.toml")])
        == 2
    )
    assert "no feasible path" in capsys.readouterr().err
