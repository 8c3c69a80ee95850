"""The synthetic world camera: what a downward camera sees of a mission's world, with noise.

The world is drawn flat, as an orthophoto of ``TEXTURE_PX`` texels per cell: textured
ground, and obstacle roofs in another colour with a darker rim. A frame is that picture
seen through the camera (one homography, OpenCV's ``warpPerspective``), then degraded by a
named noise level. Every random draw comes from a numpy generator seeded by the
``[sensor] seed`` and the frame's number, so a frame is the same on every run.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from coopnav_mav.perception.camera import Pose, ground_to_image, raster_to_ground
from coopnav_mav.perception.settings import SensorConfig

TEXTURE_PX = 16
"""Texels per cell side of the world's picture."""
GROUND_RGB = (95, 120, 85)
ROOF_RGB = (180, 72, 60)
RIM_RGB = (120, 50, 45)
OFF_MAP_RGB = (40, 40, 40)


@dataclass(frozen=True)
class Noise:
    """One noise level of the synthetic camera.

    ``pixel_sigma`` (grey levels), ``blur_px`` (Gaussian kernel, 0 none), ``exposure``
    (largest relative gain change), ``patches`` (misleading patches per frame, about a
    cell each, painted roof-coloured on ground or ground-coloured on roofs),
    ``position_sigma`` (cells) and ``attitude_sigma`` (degrees) of the pose the pipeline
    is told, ``wobble_deg`` the vehicle's own tilt (known to it), ``latency`` the share
    of the last move between the exposure and the pose it is stamped with.
    """

    pixel_sigma: float = 0.0
    blur_px: int = 0
    exposure: float = 0.0
    patches: int = 0
    position_sigma: float = 0.0
    attitude_sigma: float = 0.0
    wobble_deg: float = 0.0
    latency: float = 0.0


NOISE = {
    "none": Noise(),
    "low": Noise(4.0, 3, 0.1, 1, 0.03, 0.2, 2.0, 0.05),
    "high": Noise(12.0, 5, 0.3, 4, 0.15, 1.0, 5.0, 0.3),
}


def world_texture(obstacle: np.ndarray, seed: int) -> np.ndarray:
    """The world seen from straight above: an RGB image, north up, ``TEXTURE_PX`` texels a
    cell, of the obstacle mask ``obstacle[y - 1, x - 1]``."""
    h, w = obstacle.shape
    rng = np.random.default_rng([seed, h, w])
    roof = np.kron(obstacle[::-1], np.ones((TEXTURE_PX, TEXTURE_PX), dtype=bool))
    rim = roof & ~cv2.erode(roof.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    img = np.where(roof[..., None], np.array(ROOF_RGB), np.array(GROUND_RGB)).astype(np.int16)
    img[rim] = RIM_RGB
    grain = rng.integers(-15, 16, size=(h * TEXTURE_PX, w * TEXTURE_PX, 1), dtype=np.int16)
    texture: np.ndarray = np.clip(img + grain, 0, 255).astype(np.uint8)
    return texture


def render(texture: np.ndarray, s: SensorConfig, pose: Pose) -> np.ndarray:
    """The clean frame (height_px x width_px x 3, RGB) the camera takes at ``pose``."""
    h = ground_to_image(s, pose) @ raster_to_ground(TEXTURE_PX, 0.0, texture.shape[0] / TEXTURE_PX)
    return cv2.warpPerspective(
        texture,
        h / h[2, 2],
        (s.width_px, s.height_px),
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=OFF_MAP_RGB,
    )


def degrade(image: np.ndarray, noise: Noise, rng: np.random.Generator) -> np.ndarray:
    """``image`` with the noise level's patches, exposure change, blur and pixel noise."""
    if noise == NOISE["none"]:
        return image
    out = image.copy()
    h, w = out.shape[:2]
    side = max(2, w // 24)
    for _ in range(noise.patches):
        x, y = int(rng.integers(0, w - side)), int(rng.integers(0, h - side))
        colour = ROOF_RGB if rng.random() < 0.5 else GROUND_RGB
        out[y : y + side, x : x + side] = colour
    gain = 1.0 + noise.exposure * (2 * rng.random() - 1)
    if noise.blur_px:
        out = cv2.GaussianBlur(out, (noise.blur_px, noise.blur_px), 0)
    grain = rng.standard_normal(out.shape, dtype=np.float32) * np.float32(noise.pixel_sigma)
    noisy: np.ndarray = np.clip(out * np.float32(gain) + grain, 0, 255).astype(np.uint8)
    return noisy
