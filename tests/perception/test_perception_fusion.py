"""Log-odds fusion: clamped, thresholded, healing a misclassified cell, noticing a change;
the synthetic camera: seeded and deterministic."""

from __future__ import annotations

import numpy as np
import pytest

from coopnav_mav.grid import Cell
from coopnav_mav.perception.camera import Pose
from coopnav_mav.perception.fusion import Evidence, belief, fuse, logit, probability
from coopnav_mav.perception.render import NOISE, degrade, render, world_texture
from coopnav_mav.perception.settings import SensorConfig

S = SensorConfig(kind="camera", width_px=160, height_px=120)


def frame(p: float, coverage: float = 1.0) -> Evidence:
    """Evidence that a 3 x 3 map is all obstacle (p = 1) or all free (p = 0)."""
    return Evidence(0, 3, 0, 3, np.full((3, 3), p), np.full((3, 3), coverage))


def test_one_clear_frame_decides_a_cell_and_the_log_odds_stay_clamped():
    lo = np.zeros((3, 3))
    lo = fuse(lo, frame(1.0), S)
    assert probability(lo) == pytest.approx(np.full((3, 3), 0.85))
    for _ in range(20):
        lo = fuse(lo, frame(1.0), S)
    assert lo.max() == pytest.approx(logit(S.max_confidence))
    grid, known = belief(lo, np.ones((3, 3), bool), S)
    assert known.all() and (grid.types == Cell.OBSTACLE).all()


def test_a_partly_seen_cell_moves_in_proportion_and_a_glimpse_does_not_count():
    half = fuse(np.zeros((3, 3)), frame(1.0, 0.5), S)
    assert half == pytest.approx(np.full((3, 3), 0.5 * logit(0.85)))
    glimpse = fuse(np.zeros((3, 3)), frame(1.0, 0.2), S)
    assert (glimpse == 0).all()


def test_re_observation_heals_a_misclassified_cell_and_notices_a_changed_one():
    seen = np.ones((3, 3), bool)
    lo = np.zeros((3, 3))
    for _ in range(10):  # long known free
        lo = fuse(lo, frame(0.0), S)
    lo = fuse(lo, frame(1.0), S)  # one misclassified frame: still free, no longer safe
    assert belief(lo, seen, S)[1].all()
    assert (probability(lo) > S.max_step_probability).all()
    lo = fuse(lo, frame(0.0), S)  # healed by the next look
    assert (probability(lo) < S.max_step_probability).all()
    frames = 0
    while (belief(lo, seen, S)[0].types != Cell.OBSTACLE).any():  # an obstacle appears
        lo = fuse(lo, frame(1.0), S)
        frames += 1
    assert frames == 3  # clamped at logit(0.97): three frames turn a sure cell round


def test_boundary_rings_follow_the_known_obstacles_and_unseen_cells_stay_unknown():
    lo = np.zeros((5, 5))
    lo[2, 2] = 3.0
    lo[lo == 0] = -3.0
    seen = np.ones((5, 5), bool)
    seen[0, 0] = False
    grid, known = belief(lo, seen, S)
    assert grid.types[2, 2] == Cell.OBSTACLE
    assert (grid.types[1:4, 1:4] == Cell.BOUNDARY).sum() == 8
    assert not known[0, 0] and known.sum() == 24


def test_the_synthetic_camera_is_seeded_and_deterministic():
    truth = np.zeros((8, 8), bool)
    truth[3:5, 2:6] = True
    pose = Pose(4.0, 4.0, 6.0, roll=2)
    clean = render(world_texture(truth, 7), S, pose)
    assert np.array_equal(clean, render(world_texture(truth, 7), S, pose))
    assert np.array_equal(degrade(clean, NOISE["none"], np.random.default_rng(1)), clean)
    a = degrade(clean, NOISE["high"], np.random.default_rng([7, 3]))
    b = degrade(clean, NOISE["high"], np.random.default_rng([7, 3]))
    c = degrade(clean, NOISE["high"], np.random.default_rng([7, 4]))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.shape == (120, 160, 3) and a.dtype == np.uint8
