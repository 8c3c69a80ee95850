"""The pinhole camera under the high vehicle: where each pixel meets the ground.

Frames: the ground is the plane z = 0 of the mission frame in cell units, x east (cell x
spans [x - 1, x]), y north, z up. A body rotation is ``Rz(yaw) Ry(pitch) Rx(roll)``
(degrees; yaw counter-clockwise from +x). The camera looks straight down with the image's
top to the north, then turned by its mount angles and the vehicle's attitude. Pixel
(u, v) is column u, row v, pixel centres at integers (OpenCV's convention).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coopnav_mav.perception.settings import SensorConfig

NADIR = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
"""Camera axes (columns: image right, image down, optical axis) in the ground frame when
the camera looks straight down with north up."""


@dataclass(frozen=True)
class Pose:
    """The vehicle: ground position and altitude (cells), attitude (degrees)."""

    x: float
    y: float
    z: float
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` of angles in degrees."""
    r, p, y = (math.radians(a) for a in (roll, pitch, yaw))
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    out: np.ndarray = rz @ ry @ rx
    return out


def intrinsics(s: SensorConfig) -> np.ndarray:
    """K of the camera: focal length from the horizontal field of view, centre in the middle."""
    f = (s.width_px / 2) / math.tan(math.radians(s.hfov_deg) / 2)
    return np.array([[f, 0, (s.width_px - 1) / 2], [0, f, (s.height_px - 1) / 2], [0, 0, 1]])


def camera_axes(s: SensorConfig, pose: Pose) -> np.ndarray:
    """The camera's axes in the ground frame (columns), for a vehicle at ``pose``."""
    mount = rotation(s.mount_roll_deg, s.mount_pitch_deg, s.mount_yaw_deg)
    axes: np.ndarray = rotation(pose.roll, pose.pitch, pose.yaw) @ mount @ NADIR
    return axes


def ground_to_image(s: SensorConfig, pose: Pose) -> np.ndarray:
    """The homography from ground points (x, y, 1) to pixels (u, v, 1) up to scale."""
    r_cw = camera_axes(s, pose).T
    centre = np.array([pose.x, pose.y, pose.z])
    h: np.ndarray = intrinsics(s) @ np.column_stack([r_cw[:, 0], r_cw[:, 1], -r_cw @ centre])
    return h


def raster_to_ground(px: int, x0: float, y1: float) -> np.ndarray:
    """Raster pixel (u, v, 1) -> ground (x, y, 1) for a north-up raster of ``px`` pixels a
    cell whose top-left corner is ground (x0, y1): pixel centres at half-pixel offsets."""
    return np.array([[1 / px, 0, x0 + 0.5 / px], [0, -1 / px, y1 - 0.5 / px], [0, 0, 1]])


def footprint(s: SensorConfig, pose: Pose) -> np.ndarray:
    """The ground quadrilateral the image covers: its corners (4 x 2, cells), clockwise
    from the image's top-left."""
    w, h = s.width_px - 0.5, s.height_px - 0.5
    corners = np.array([[-0.5, -0.5, 1], [w, -0.5, 1], [w, h, 1], [-0.5, h, 1]]).T
    g = np.linalg.solve(ground_to_image(s, pose), corners)
    corners_xy: np.ndarray = (g[:2] / g[2]).T
    return corners_xy


def depression_deg(s: SensorConfig) -> float:
    """How far below the horizon the image's highest-looking corner looks, in level flight
    (the mount angles alone)."""
    k_inv = np.linalg.inv(intrinsics(s))
    w, h = s.width_px - 0.5, s.height_px - 0.5
    rays = (
        camera_axes(s, Pose(0, 0, 1))
        @ k_inv
        @ np.array([[-0.5, w, w, -0.5], [-0.5] * 2 + [h] * 2, [1] * 4])
    )
    rays /= np.linalg.norm(rays, axis=0)
    return float(math.degrees(math.asin(min(1.0, float(-rays[2].max())))))


def altitude_cells(s: SensorConfig, radius: int) -> float:
    """The height (cells) at which a level, straight-down camera's narrower field of view
    spans the thesis's window: half-width r + 1/2 cells either side of the centre cell."""
    narrow = min(s.width_px, s.height_px) / 2 / intrinsics(s)[0, 0]
    return float((radius + 0.5) / narrow)
