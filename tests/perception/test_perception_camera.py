"""The pinhole camera: footprints, homographies, edge cells partly seen."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coopnav_mav.grid import GridMap
from coopnav_mav.perception.camera import (
    Pose,
    altitude_cells,
    depression_deg,
    footprint,
    ground_to_image,
)
from coopnav_mav.perception.classify import synthetic_classifier
from coopnav_mav.perception.fusion import evidence
from coopnav_mav.perception.render import render, world_texture
from coopnav_mav.perception.settings import SensorConfig

CAMERA = SensorConfig(kind="camera", width_px=160, height_px=120)


def test_straight_down_the_footprint_is_the_window_widened_to_the_image_aspect():
    z = altitude_cells(CAMERA, 4)
    corners = footprint(CAMERA, Pose(5.5, 5.5, z))
    xs, ys = corners[:, 0], corners[:, 1]
    # the narrower side (rows) spans r + 1/2 either side of the centre; 4:3 wider across
    assert ys.max() - ys.min() == pytest.approx(9.0)
    assert xs.max() - xs.min() == pytest.approx(12.0)
    assert corners[0] == pytest.approx([5.5 - 6, 5.5 + 4.5])  # top-left is north-west


def test_a_tilted_yawed_camera_sees_a_quadrilateral_that_is_not_a_rectangle():
    corners = footprint(CAMERA, Pose(5.5, 5.5, 10, roll=8, pitch=-6, yaw=20))
    sides = [np.linalg.norm(corners[i] - corners[(i + 1) % 4]) for i in range(4)]
    assert not math.isclose(sides[0], sides[2], rel_tol=1e-3)  # perspective: a trapezoid
    edge = corners[1] - corners[0]
    assert abs(edge[1]) > 0.5  # yawed: the image's top edge is not east-west


def test_the_homography_maps_the_point_below_a_level_camera_to_the_image_centre():
    h = ground_to_image(CAMERA, Pose(3.0, 4.0, 7.0))
    u, v, w = h @ [3.0, 4.0, 1.0]
    assert (u / w, v / w) == pytest.approx(((160 - 1) / 2, (120 - 1) / 2))


def test_cells_at_the_footprints_edge_are_partly_seen_and_projection_registers_cells():
    rows = ["........", "..##....", "..##....", "........", "......#.", "........"]
    grid = GridMap.from_rows(rows)
    truth = grid.types == 2
    pose = Pose(4.2, 3.1, 4.0, roll=3, pitch=2, yaw=10)
    frame = render(world_texture(truth, 0), CAMERA, pose)
    ev = evidence(synthetic_classifier(frame), CAMERA, pose, (0, grid.height, 0, grid.width))
    cover = ev.coverage
    assert ((cover > 0.05) & (cover < 0.95)).any()  # partly seen edge cells
    whole = cover > 0.99
    assert whole.sum() >= 12
    seen_truth = truth[ev.y0 : ev.y1, ev.x0 : ev.x1]
    assert np.abs(ev.probability - seen_truth)[whole].max() < 0.05


def test_depression_is_how_far_below_the_horizon_the_image_looks():
    assert depression_deg(CAMERA) == pytest.approx(90 - math.degrees(math.atan(5 / 4)), abs=0.1)
    tilted = SensorConfig(kind="camera", hfov_deg=120, mount_pitch_deg=40)
    assert depression_deg(tilted) < 10
