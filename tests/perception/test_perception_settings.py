"""Bad ``[sensor]`` and ``[map] changes`` settings: one sentence naming the field, exit 2."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from perception_helpers import SMALL, camera_config

from coopnav_mav.cli import main
from coopnav_mav.config import ConfigError
from coopnav_mav.errors import UserError
from coopnav_mav.perception.camera import Pose
from coopnav_mav.perception.mission import CameraMission
from coopnav_mav.perception.settings import MapChange, SensorConfig
from coopnav_mav.sim import simulate

TOML = """[map]
width = 8
height = 8
{changes}
[mission]
start = [1, 1]
target = [8, 8]
radius = 3
[sensor]
kind = "camera"
width_px = 64
height_px = 48
{sensor}
"""


@pytest.mark.parametrize(
    ("sensor", "message"),
    [
        (
            {"hfov_deg": 170.0},
            "[sensor] hfov_deg must be a finite number >= 10 and <= 150, not 170.0",
        ),
        ({"width_px": 8}, "[sensor] width_px must be an integer >= 16 and <= 4096, not 8"),
        ({"kind": "lidar"}, "[sensor] kind must be one of window, camera, not 'lidar'"),
        ({"noise": "loud"}, "[sensor] noise must be one of none, low, high, not 'loud'"),
        (
            {"footprint": "disc"},
            "[sensor] footprint must be one of window, frame, not 'disc'",
        ),
        (
            {"free_below": 0.7, "obstacle_above": 0.6},
            "[sensor] free_below 0.7 and obstacle_above 0.6 must lie either side of 0.5",
        ),
        ({"max_confidence": 0.75}, "[sensor] max_confidence 0.75 must exceed obstacle_above"),
        ({"max_step_probability": 0.6}, "[sensor] max_step_probability 0.6 must be below 0.5"),
        (
            {"mount_pitch_deg": 45.0, "hfov_deg": 120.0},
            "[sensor] hfov_deg 120 with the mount angles puts a corner",
        ),
        (
            {"classifier": "no_such_module_xyz:f"},
            "[sensor] classifier 'no_such_module_xyz:f' does not import: ModuleNotFoundError",
        ),
        (
            {"classifier": "math:no_such"},
            "[sensor] classifier 'math:no_such': module math has no function no_such",
        ),
        (
            {"classifier": "math"},
            "[sensor] classifier 'math' must be written package.module:function",
        ),
    ],
)
def test_a_bad_sensor_setting_names_its_field(sensor, message):
    with pytest.raises(ConfigError) as info:
        camera_config(sensor)
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("{ step = 0, corner = [3, 3] }", "[map] changes[1] step must be an integer >= 1, not 0"),
        (
            "{ step = 2, corner = [7, 7], length = 3 }",
            "[map] changes[1] at [7, 7] reaches outside the 8 x 8 map",
        ),
        ("{ step = 2, corner = [8, 8] }", "[map] changes[1] covers the target cell [8, 8]"),
        (
            "{ step = 2, corner = [3, 3], becomes = 'water' }",
            "[map] changes[1] becomes must be one of obstacle, free",
        ),
        ("{ step = 2, corner = [3, 3], colour = 1 }", "unknown key 'colour' in [map] changes[1]"),
        ("7", "[map] changes must be a list of tables"),
    ],
)
def test_a_bad_change_names_its_entry(tmp_path: Path, capsys, change, message):
    path = tmp_path / "m.toml"
    path.write_text(
        TOML.format(changes=f"changes = [{change}]" if change != "7" else "changes = 7", sensor="")
    )
    assert main(["sim", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"coopnav: error: {path}: {message}"), err
    assert err.count("\n") == 1


def test_a_bad_footprint_is_one_sentence_and_exit_2(tmp_path: Path, capsys):
    path = tmp_path / "m.toml"
    path.write_text(TOML.format(changes="", sensor='footprint = "disc"'))
    assert main(["sim", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"coopnav: error: {path}: [sensor] footprint must be one of window, frame, not 'disc'\n"
    )


def test_changes_and_the_true_map_graph_need_the_camera():
    with pytest.raises(ConfigError, match=r'\[map\] changes needs \[sensor\] kind = "camera"'):
        camera_config({"kind": "window"}).replace(changes=(MapChange(step=2, corner=(6, 6)),))
    with pytest.raises(ConfigError, match=r'needs \[mission\] graph = "known"'):
        camera_config(graph="true-map")


PLUGIN = """
import numpy as np

def everything(image):
    return np.ones(image.shape[:2], np.float32)

def broken(image):
    raise RuntimeError("model weights missing")

def wrong_shape(image):
    return np.zeros((3, 3))
"""


@pytest.mark.parametrize(
    ("function", "code", "message"),
    [
        ("everything", 0, ""),
        (
            "broken",
            2,
            "[sensor] classifier 'my_model:broken' raised RuntimeError: model weights missing",
        ),
        (
            "wrong_shape",
            2,
            "[sensor] classifier 'my_model:wrong_shape' returned an array of shape (3, 3) for a frame of 64 x 48 pixels",
        ),
    ],
)
def test_a_plug_in_classifier_is_used_and_its_failures_are_one_sentence(
    tmp_path: Path, capsys, monkeypatch, function, code, message
):
    (tmp_path / "my_model.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "my_model", raising=False)
    path = tmp_path / "m.toml"
    path.write_text(TOML.format(changes="", sensor=f'classifier = "my_model:{function}"'))
    assert main(["sim", str(path)]) == code
    out = capsys.readouterr()
    if code:
        assert out.err.startswith(f"coopnav: error: {message}"), out.err
        assert out.err.count("\n") == 1
    else:  # a world all obstacle to this model: nowhere safe to go
        assert out.out.startswith("m: unreachable in 0 steps"), out.out


def test_a_frame_of_the_wrong_shape_names_the_resolution_fields():
    mission = CameraMission(camera_config())
    with pytest.raises(UserError) as info:
        mission.process(np.zeros((48, 64, 3), np.uint8), Pose(6, 6, 5))
    assert str(info.value) == (
        "a frame of shape (48, 64, 3) (uint8) does not fit [sensor] width_px 160 and "
        "height_px 120: frames must be (120, 160, 3) uint8 RGB"
    )


def test_the_sensor_table_keys_are_the_dataclass_fields():
    config = camera_config({"seed": 5, "noise": "low"})
    assert config.sensor == SensorConfig(**{**SMALL, "seed": 5, "noise": "low"})
    with pytest.raises(ConfigError, match=r"unknown key 'fov' in \[sensor\]"):
        camera_config({"fov": 3})
    with pytest.raises(ConfigError, match=r"\[sensor\] seed must be an integer, not 1.5"):
        camera_config({"seed": 1.5})
    assert simulate(config).perception is not None
