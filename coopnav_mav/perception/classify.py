"""Per-pixel obstacle probability: the synthetic world's classifier and the plug-in point.

A classifier is any function from an RGB ``uint8`` image (height x width x 3) to an array
of obstacle probabilities in [0, 1] (height x width). ``[sensor] classifier =
"package.module:function"`` names a user's own; :func:`classify` calls it and checks what
it gives back, so a broken model is one sentence naming the field, not a traceback.
"""

from __future__ import annotations

import numpy as np

from coopnav_mav.perception.settings import Classifier, SensorConfig, SettingsError

_LEVELS = np.arange(-255, 256, dtype=np.float32)
REDNESS_LUT = (1 / (1 + np.exp(-(_LEVELS - 40) / 12))).astype(np.float32)
"""P(obstacle) by red minus green: roofs are red (R - G about +110), ground green (about
-25); a difference, so an exposure change moves both sides but not across 40."""


def synthetic_classifier(image: np.ndarray) -> np.ndarray:
    """The bundled synthetic world's classifier: a roof is redder than it is green."""
    red = image[..., 0].astype(np.int16)
    green = image[..., 1].astype(np.int16)
    prob: np.ndarray = REDNESS_LUT[red - green + 255]
    return prob


def check_frame(image: np.ndarray, s: SensorConfig) -> None:
    """SettingsError naming the fields unless ``image`` is a height_px x width_px RGB
    ``uint8`` frame."""
    want = (s.height_px, s.width_px, 3)
    if image.shape != want or image.dtype != np.uint8:
        raise SettingsError(
            f"a frame of shape {image.shape} ({image.dtype}) does not fit [sensor] width_px "
            f"{s.width_px} and height_px {s.height_px}: frames must be {want} uint8 RGB"
        )


def classify(classifier: Classifier, image: np.ndarray, s: SensorConfig) -> np.ndarray:
    """The classifier's probability image of ``image`` as float32; SettingsError naming
    ``[sensor] classifier`` if it raises or returns something else."""
    where = f"[sensor] classifier {s.classifier or 'synthetic'!r}"
    try:
        prob = np.asarray(classifier(image), dtype=np.float32)
    except Exception as exc:  # a user's model failing is the user's error, named as such
        raise SettingsError(f"{where} raised {type(exc).__name__}: {exc}") from None
    if prob.shape != image.shape[:2]:
        raise SettingsError(
            f"{where} returned an array of shape {prob.shape} for a frame of "
            f"{image.shape[1]} x {image.shape[0]} pixels; it must return one probability a pixel"
        )
    if not (np.isfinite(prob).all() and prob.min() >= 0 and prob.max() <= 1):
        raise SettingsError(f"{where} returned values outside [0, 1]")
    return prob
