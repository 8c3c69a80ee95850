"""From probability images to the known map: projection to the cells, log-odds fusion, belief.

A frame's probability image is warped onto a north-up raster of ``EVIDENCE_PX`` pixels a
cell over the cells its footprint can touch (the homography the estimated pose gives,
nearest-pixel sampling); each cell gets its mean probability ``p`` and the share of it in
view, its coverage ``c``. The inverse sensor model turns ``p`` into
``q = (1 - h) + (2h - 1) p`` (``h = hit_probability``), and the cell's log-odds moves by
``c * logit(q)``, clamped to ``+-logit(max_confidence)`` so that a cell can change its
mind in a few frames. A cell counts only in frames that cover ``min_coverage`` of it.
The region of interest (``[sensor] footprint``) masks the evidence: ``"frame"`` keeps the
whole image, ``"window"`` only the raster pixels whose ground point lies in the thesis's
window, half-width ``r + 1/2`` cells around the camera's nadir cell (``region``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from coopnav_mav.grid import GridMap
from coopnav_mav.perception.camera import Pose, footprint, ground_to_image, raster_to_ground
from coopnav_mav.perception.classify import check_frame, classify
from coopnav_mav.perception.settings import Classifier, SensorConfig

EVIDENCE_PX = 8
"""Raster pixels per cell side on which frames are averaged into cells."""
Cells = tuple[int, int, int, int]
"""A block of map cells ``[y0:y1, x0:x1]`` (0-based rows and columns) as (y0, y1, x0, x1)."""


@dataclass(frozen=True)
class Evidence:
    """What one frame says of the cells ``[y0:y1, x0:x1]`` (0-based rows and columns of
    the map): mean obstacle probability and coverage, each (y1 - y0) x (x1 - x0)."""

    y0: int
    y1: int
    x0: int
    x1: int
    probability: np.ndarray
    coverage: np.ndarray


def logit(p: float) -> float:
    """log(p / (1 - p))."""
    return math.log(p / (1 - p))


def region(s: SensorConfig, pose: Pose, radius: int, shape: tuple[int, int]) -> Cells:
    """The cells ``[y0:y1, x0:x1]`` (0-based) a frame may give evidence of on a map of
    ``shape`` (rows, columns): all of them (footprint ``"frame"``), or the window of
    half-width ``radius`` around the cell below the camera (``"window"``)."""
    height, width = shape
    if s.footprint == "frame":
        return 0, height, 0, width
    col, row = math.floor(pose.x), math.floor(pose.y)
    return (
        max(row - radius, 0),
        min(row + radius + 1, height),
        max(col - radius, 0),
        min(col + radius + 1, width),
    )


def evidence(prob: np.ndarray, s: SensorConfig, pose: Pose, roi: Cells) -> Evidence:
    """Project a probability image taken at ``pose`` onto the cells of ``roi`` that its
    footprint can touch; raster pixels outside ``roi`` are not in the evidence."""
    corners = footprint(s, pose)
    lo = np.floor(corners.min(axis=0)).astype(int)
    hi = np.ceil(corners.max(axis=0)).astype(int)
    x0, y0 = max(int(lo[0]), roi[2]), max(int(lo[1]), roi[0])
    x1, y1 = min(int(hi[0]), roi[3]), min(int(hi[1]), roi[1])
    if x1 <= x0 or y1 <= y0:
        empty = np.zeros((0, 0), dtype=np.float32)
        return Evidence(0, 0, 0, 0, empty, empty)
    nx, ny = x1 - x0, y1 - y0
    to_image = ground_to_image(s, pose) @ raster_to_ground(EVIDENCE_PX, x0, y1)
    raster = cv2.warpPerspective(
        prob,
        to_image / to_image[2, 2],
        (nx * EVIDENCE_PX, ny * EVIDENCE_PX),
        flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=-1.0,
    )
    valid = raster >= 0
    blocks = (ny, EVIDENCE_PX, nx, EVIDENCE_PX)
    count = valid.reshape(blocks).sum(axis=(1, 3), dtype=np.float32)
    total = np.where(valid, raster, 0).reshape(blocks).sum(axis=(1, 3), dtype=np.float32)
    mean = total / np.maximum(count, 1)
    # raster row 0 is the north edge: flip to map rows (y - 1 upward)
    return Evidence(y0, y1, x0, x1, mean[::-1], (count / EVIDENCE_PX**2)[::-1])


def fuse(log_odds: np.ndarray, ev: Evidence, s: SensorConfig) -> np.ndarray:
    """The log-odds map after one frame's evidence (a new array)."""
    out = log_odds.copy()
    if ev.probability.size == 0:
        return out
    h = s.hit_probability
    q = (1 - h) + (2 * h - 1) * ev.probability.astype(np.float64)
    step = np.where(ev.coverage >= s.min_coverage, ev.coverage * np.log(q / (1 - q)), 0.0)
    limit = logit(s.max_confidence)
    window = out[ev.y0 : ev.y1, ev.x0 : ev.x1]
    window[...] = np.clip(window + step, -limit, limit)
    return out


def seen_by(ev: Evidence, s: SensorConfig, shape: tuple[int, int]) -> np.ndarray:
    """The cells this frame counts as seen (coverage at least ``min_coverage``)."""
    mask = np.zeros(shape, dtype=bool)
    if ev.probability.size:
        mask[ev.y0 : ev.y1, ev.x0 : ev.x1] = ev.coverage >= s.min_coverage
    return mask


def fuse_frame(
    log_odds: np.ndarray,
    image: np.ndarray,
    pose: Pose,
    s: SensorConfig,
    classifier: Classifier,
    radius: int,
) -> tuple[np.ndarray, np.ndarray]:
    """One frame's whole processing: check, classify, project onto the region of interest
    (the window of half-width ``radius`` or the whole frame), fuse; the new log-odds and
    the cells the frame saw."""
    check_frame(image, s)
    roi = region(s, pose, radius, log_odds.shape)
    ev = evidence(classify(classifier, image, s), s, pose, roi)
    return fuse(log_odds, ev, s), seen_by(ev, s, log_odds.shape)


def probability(log_odds: np.ndarray) -> np.ndarray:
    """P(obstacle) of each cell."""
    p: np.ndarray = 1 / (1 + np.exp(-log_odds))
    return p


def belief(
    log_odds: np.ndarray, seen: np.ndarray, s: SensorConfig, blocked: np.ndarray | None = None
) -> tuple[GridMap, np.ndarray]:
    """The map the planners see and its known mask: a seen cell is a known obstacle above
    ``obstacle_above``, known free below ``free_below``, else unknown; ``blocked`` cells
    count as known obstacles; boundary rings follow the known obstacles."""
    p = probability(log_odds)
    obstacle = seen & (p > s.obstacle_above)
    if blocked is not None:
        obstacle |= blocked
    known = obstacle | (seen & (p < s.free_below))
    return GridMap.from_mask(obstacle), known
