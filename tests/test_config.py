"""Mission configs: every user error is one sentence naming file and field, exit 2."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from coopnav_mav.config import ConfigError, load_config
from coopnav_mav.sim import simulate

THESIS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"

GOOD = """
[map]
width = 8
height = 6
obstacles = [ { corner = [3, 2], length = 2, height = 2 } ]

[mission]
start = [1, 1]
target = [8, 6]
"""


def write(tmp_path: Path, text: str, name: str = "m.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_defaults_and_resolved_dict(tmp_path):
    c = load_config(write(tmp_path, GOOD))
    assert (c.radius, c.free_space_threshold, c.graph, c.planner) == (3, 4, "known", "thesis")
    assert c.step_cap == 20 * 8 * 6
    d = c.to_dict()
    assert d["map"]["rows"] == [
        "........",
        "........",
        ".++++...",
        ".+##+...",
        ".+##+...",
        ".++++...",
    ]
    assert d["mission"]["target"] == [8, 6]


BAD = [
    ("", "missing table [map]"),
    (GOOD + "\n[mission2]\n", "unknown key 'mission2'"),
    (
        GOOD.replace("length = 2", "length = 2, colour = 1"),
        "unknown key 'colour' in [map] obstacles[1]",
    ),
    (
        GOOD.replace("corner = [3, 2]", "corner = [8, 2]"),
        "[map] obstacle 1 at [8, 2] reaches cell (9, 2), outside",
    ),
    (
        GOOD.replace(
            "[ { corner = [3, 2], length = 2, height = 2 } ]",
            "[ { corner = [3, 2], length = 2, height = 2 }, { corner = [4, 3], length = 1, height = 1 } ]",
        ),
        "overlaps obstacle 1",
    ),
    (GOOD.replace("target = [8, 6]", "target = [9, 6]"), "[mission] target [9, 6] is outside"),
    (
        GOOD.replace("start = [1, 1]", "start = [3, 2]"),
        "[mission] start [3, 2] is inside an obstacle",
    ),
    (GOOD + "radius = 0\n", "[mission] radius must be an integer >= 1"),
    (GOOD + "free_space_threshold = 0\n", "[mission] free_space_threshold must be an integer >= 1"),
    (GOOD + "graph = 'both'\n", "[mission] graph must be one of known, true-map"),
    (
        GOOD + "[weights]\nboundary = -1\n",
        "[weights] boundary must be a finite number > 0 and <= 1000000000, not -1.0",
    ),
    (
        GOOD.replace(
            "[ { corner = [3, 2], length = 2, height = 2 } ]",
            "[ { corner = [1, 3], length = 8, height = 1 } ]",
        ),
        "no feasible path from start [1, 1] to target [8, 6]",
    ),
    ("[map\nwidth = 3", "not valid TOML"),
    (
        GOOD + "[vehicles.high]\nmax_lead_cells = 3\n",
        "[vehicles.high] max_lead_cells 3 must be at most [mission] radius - 1 = 2",
    ),
    (
        GOOD + "[vehicles.high]\nmax_lead_cells = -1\n",
        "[vehicles.high] max_lead_cells must be an integer >= 0, not -1",
    ),
    (
        GOOD + "[vehicles.high]\nmax_lead_cells = 1.5\n",
        "[vehicles.high] max_lead_cells must be an integer, not 1.5",
    ),
    (
        GOOD + "[vehicles.low]\nmax_lead_cells = 1\n",
        "[vehicles.low] max_lead_cells is the high vehicle's leash",
    ),
]


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_configs_name_file_and_field(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value).startswith(f"{path}: ")
    assert message in str(info.value)


def test_toml_error_carries_the_line(tmp_path):
    with pytest.raises(ConfigError, match="line 2"):
        load_config(write(tmp_path, "[map]\nwidth = = 3\n"))


def test_cli_prints_one_sentence_and_exits_2_without_traceback(tmp_path):
    path = write(tmp_path, GOOD.replace("target = [8, 6]", "target = [9, 6]"))
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00[map]")
    for argv in (
        ["sim", str(path)],
        ["sim", str(tmp_path / "missing.toml")],
        ["sim", str(write(tmp_path, GOOD, "good.toml")), "--radius", "0"],
        ["sim", str(binary)],
    ):
        proc = subprocess.run(
            [sys.executable, "-m", "coopnav_mav.cli", *argv], capture_output=True, text=True
        )
        assert proc.returncode == 2
        assert proc.stdout == ""
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("coopnav: error: ")
        assert "Traceback" not in proc.stderr


def test_a_mission_that_starts_on_its_target_is_reached_in_no_steps(tmp_path):
    path = write(tmp_path, GOOD.replace("target = [8, 6]", "target = [1, 1]"))
    proc = subprocess.run(
        [sys.executable, "-m", "coopnav_mav.cli", "sim", str(path)], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("m: reached in 0 steps, time 0.00 (minimum 0.00, ratio 1.000)")


def test_the_mission_planner_key_chooses_the_planner(tmp_path):
    # The thesis's oscillation scenario with [mission] planner set: it must fly
    # poi-lookahead's walk (no back-and-forth), not the thesis's.
    text = (THESIS / "optimization_issue.toml").read_text()
    assert "planner" not in text and text.rstrip().endswith('graph = "known"')
    config = load_config(write(tmp_path, text + 'planner = "poi-lookahead"\n'))
    assert config.planner == "poi-lookahead"
    result, thesis = simulate(config), simulate(config.replace(planner="thesis"))
    assert result.reached and result.back_and_forth == 0 < thesis.back_and_forth
    assert result.path != thesis.path


def test_a_capture_distance_of_half_a_cell_or_more_is_refused(thesis_configs):
    config = load_config(thesis_configs / "simple_example.toml")
    gs = dataclasses.replace(config.ground_station, capture_distance_m=1.0)
    with pytest.raises(
        ConfigError,
        match=r"capture_distance_m 1 must be below half of "
        r"\[world\] cell_size_m 2",
    ):
        config.replace(ground_station=gs)
