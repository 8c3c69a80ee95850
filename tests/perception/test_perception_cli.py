"""``--sensor`` and ``--sensor-noise`` on sim, sweep and plot."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from perception_helpers import camera_config

from coopnav_mav.cli import main
from coopnav_mav.perception.plot import perception_figure
from coopnav_mav.sweep import COLUMNS

ROOT = Path(__file__).resolve().parents[2]
SIMPLE = ROOT / "mission_configs" / "thesis" / "simple_example.toml"
WALL = ROOT / "mission_configs" / "perception" / "appearing_wall.toml"


def test_sim_json_reports_collisions_and_map_accuracy_only_for_the_camera(capsys):
    assert main(["sim", str(SIMPLE), "--json"]) == 0
    window = json.loads(capsys.readouterr().out)
    assert "collisions" not in window
    assert main(["sim", str(SIMPLE), "--json", "--sensor", "camera", "--sensor-noise", "low"]) == 0
    camera = json.loads(capsys.readouterr().out)
    assert camera["reached"] and camera["collisions"] == []
    assert (
        0.9 < camera["map_accuracy"] <= 1
        and camera["frames"] == camera["steps"] + 1 + camera["holds"]
    )


def test_a_flag_the_config_cannot_take_is_named(capsys):
    assert main(["sim", str(SIMPLE), "--sensor", "camera", "--graph", "true-map"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coopnav: error: --graph true-map --sensor camera does not fit")
    assert main(["sim", str(WALL), "--sensor", "window"]) == 2
    assert '[map] changes needs [sensor] kind = "camera"' in capsys.readouterr().err


def test_a_sweep_with_a_camera_run_has_the_sensor_columns_and_one_without_keeps_its_own(
    tmp_path: Path, capsys
):
    plain, seen = tmp_path / "plain.csv", tmp_path / "seen.csv"
    assert main(["sweep", str(SIMPLE), "--radius", "3", "--jobs", "1", "--out", str(plain)]) == 0
    assert plain.read_text().splitlines()[0] == ",".join(COLUMNS)
    args = ["sweep", str(SIMPLE), "--radius", "3", "--jobs", "1", "--sensor", "window,camera"]
    assert main([*args, "--sensor-noise", "high", "--out", str(seen)]) == 0
    rows = list(csv.DictReader(seen.open()))
    assert [(r["sensor"], r["sensor_noise"], r["collisions"]) for r in rows] == [
        ("window", "high", "0"),
        ("camera", "high", "0"),
    ]
    assert rows[0]["map_accuracy"] == "1.0" and float(rows[1]["map_accuracy"]) > 0.85
    before = seen.read_bytes()
    assert main([*args, "--sensor-noise", "high", "--out", str(seen)]) == 0  # resumed: nothing runs
    assert "nothing ran" in capsys.readouterr().out and seen.read_bytes() == before


def test_plot_of_a_camera_mission_draws_confidence_and_footprints(tmp_path: Path, capsys):
    out = tmp_path / "simple.png"
    assert main(["plot", str(SIMPLE), "--sensor", "camera", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fig = perception_figure(camera_config())
    left, right, _bar = fig.axes
    assert left.images and "fused confidence" in left.get_title()
    assert len(right.patches) > len(left.patches)  # the footprints
    assert "camera footprints" in right.get_title()


def test_plot_refuses_the_windows_step_pictures_for_a_camera_mission(tmp_path: Path, capsys):
    out = tmp_path / "x.gif"
    assert main(["plot", str(SIMPLE), "--sensor", "camera", "--animate", str(out)]) == 2
    assert capsys.readouterr().err.startswith("coopnav: error: --animate draws the window's")
    assert not out.exists()
