"""The ``[sensor]`` table and ``[map] changes``: their fields, ranges and the rules between them.

The dataclasses are the schema (``coopnav_mav.config`` reads them as every table, by
their fields' types and defaults); ``SENSOR_RANGES`` gives each number its range, and
:func:`check_perception` the rules between fields. Nothing here imports numpy or OpenCV:
a config with the default window sensor loads as fast as before.
"""

from __future__ import annotations

import importlib
import math
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from coopnav_mav.errors import UserError

if TYPE_CHECKING:
    from coopnav_mav.config import MissionConfig

SENSOR_KINDS = ("window", "camera")
NOISE_LEVELS = ("none", "low", "high")
FOOTPRINTS = ("window", "frame")
CHANGE_KINDS = ("obstacle", "free")
MIN_DEPRESSION_DEG = 10.0
"""Every corner of the image must look at least this far below the horizon (level flight),
so that each pixel meets the ground in front of the camera."""


class SettingsError(UserError):
    """A ``[sensor]`` or ``[map] changes`` setting that cannot be used (one sentence)."""


@dataclass(frozen=True)
class SensorConfig:
    """How the known map is made (``[sensor]``): the true-map window, or a camera.

    The camera: pinhole, ``hfov_deg`` across ``width_px`` x ``height_px`` square pixels,
    mounted at ``mount_*_deg`` from straight down; ``footprint`` is the region of interest
    (``"window"``: the pixels on the thesis's window around the cell below the camera;
    ``"frame"``: the whole image); ``noise`` names the synthetic world's noise level,
    ``seed`` its random draws; ``classifier`` is ``"package.module:function"``
    (image in, probability image out; empty: the synthetic world's own). Fusion: a frame
    that sees a cell whole moves its log-odds by ``logit(hit_probability)``, clamped at
    ``logit(max_confidence)``; a cell is known free below ``free_below``, a known obstacle
    above ``obstacle_above``; the low vehicle never enters a cell above
    ``max_step_probability``; a cell counts as seen by a frame that covers ``min_coverage``
    of it; with no safe move the pair look again up to ``max_holds`` times.
    """

    kind: str = "window"
    hfov_deg: float = 90.0
    width_px: int = 640
    height_px: int = 480
    mount_roll_deg: float = 0.0
    mount_pitch_deg: float = 0.0
    mount_yaw_deg: float = 0.0
    footprint: str = "window"
    noise: str = "none"
    seed: int = 0
    classifier: str = ""
    hit_probability: float = 0.85
    max_confidence: float = 0.97
    free_below: float = 0.2
    obstacle_above: float = 0.8
    max_step_probability: float = 0.1
    min_coverage: float = 0.25
    max_holds: int = 3


@dataclass(frozen=True)
class MapChange:
    """One ``[map] changes`` entry: from ``step`` (the low vehicle's move count) on, the
    rectangle at ``corner`` (``length`` x ``height`` cells) ``becomes`` obstacle or free."""

    step: int
    corner: tuple[int, int]
    length: int = 1
    height: int = 1
    becomes: str = "obstacle"


_OPEN_UNIT = (0.0, 1.0, False, True, True)
SENSOR_RANGES: dict[type, dict[str, tuple[float, float, bool, bool, bool]]] = {
    SensorConfig: {
        "hfov_deg": (10.0, 150.0, False, False, False),
        "width_px": (16, 4096, True, False, False),
        "height_px": (16, 4096, True, False, False),
        "mount_roll_deg": (-45.0, 45.0, False, False, False),
        "mount_pitch_deg": (-45.0, 45.0, False, False, False),
        "mount_yaw_deg": (-180.0, 180.0, False, False, False),
        "seed": (0, 2**32 - 1, True, False, False),
        "hit_probability": (0.5, 1.0, False, True, True),
        "max_confidence": (0.5, 1.0, False, True, True),
        "free_below": _OPEN_UNIT,
        "obstacle_above": _OPEN_UNIT,
        "max_step_probability": _OPEN_UNIT,
        "min_coverage": (0.0, 1.0, False, True, False),
        "max_holds": (0, 100, True, False, False),
    },
    MapChange: {
        "step": (1, math.inf, True, False, False),
        "length": (1, math.inf, True, False, False),
        "height": (1, math.inf, True, False, False),
    },
}
"""Each number's range as (low, high, integer, low open, high open): ``config.RANGES``
turns these into its ``Range`` rules."""

Classifier = Callable[[Any], Any]
"""An obstacle classifier: an RGB ``uint8`` image (height x width x 3) in, an array of
per-pixel obstacle probabilities in [0, 1] (height x width) out."""


def load_classifier(spec: str) -> Classifier:
    """The function ``"package.module:function"`` names; SettingsError naming the field if it
    does not import or is not callable."""
    where = f"[sensor] classifier {spec!r}"
    module_name, sep, attr = spec.partition(":")
    if not (sep and module_name and attr):
        raise SettingsError(f"{where} must be written package.module:function")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # any error importing a user's module is theirs to fix
        raise SettingsError(f"{where} does not import: {type(exc).__name__}: {exc}") from None
    func = getattr(module, attr, None)
    if not callable(func):
        raise SettingsError(f"{where}: module {module_name} has no function {attr}")
    return typing.cast(Classifier, func)


def check_perception(c: MissionConfig) -> None:
    """The rules between ``[sensor]`` fields, ``[map] changes`` and the mission; raise
    SettingsError naming the first field that breaks one."""
    s = c.sensor
    for value, choices, name in (
        (s.kind, SENSOR_KINDS, "kind"),
        (s.noise, NOISE_LEVELS, "noise"),
        (s.footprint, FOOTPRINTS, "footprint"),
    ):
        if value not in choices:
            raise SettingsError(
                f"[sensor] {name} must be one of {', '.join(choices)}, not {value!r}"
            )
    _check_changes(c)
    if s.kind == "window":
        if c.changes:
            raise SettingsError(
                '[map] changes needs [sensor] kind = "camera": the window reads the fixed true map'
            )
        return
    if c.graph != "known":
        raise SettingsError(
            '[sensor] kind = "camera" needs [mission] graph = "known": "true-map" reads '
            "the true map the camera is there to replace"
        )
    _check_thresholds(s)
    from coopnav_mav.perception.camera import depression_deg

    if (low := depression_deg(s)) < MIN_DEPRESSION_DEG:
        raise SettingsError(
            f"[sensor] hfov_deg {s.hfov_deg:g} with the mount angles puts a corner of the image "
            f"{low:.1f} degrees below the horizon; it must look at least "
            f"{MIN_DEPRESSION_DEG:g} degrees down"
        )
    if s.classifier:
        load_classifier(s.classifier)


def _check_thresholds(s: SensorConfig) -> None:
    """Thresholds that do not cross, and that a cell can reach."""
    if not s.free_below < 0.5 < s.obstacle_above:
        raise SettingsError(
            f"[sensor] free_below {s.free_below:g} and obstacle_above {s.obstacle_above:g} "
            "must lie either side of 0.5 (an unseen cell is neither free nor obstacle)"
        )
    if not 1 - s.max_confidence < s.free_below or not s.obstacle_above < s.max_confidence:
        raise SettingsError(
            f"[sensor] max_confidence {s.max_confidence:g} must exceed obstacle_above and "
            "1 - free_below, or no cell could ever be known"
        )
    if s.max_step_probability >= 0.5:
        raise SettingsError(
            f"[sensor] max_step_probability {s.max_step_probability:g} must be below 0.5, "
            "so that the low vehicle never enters a cell nobody has seen"
        )


def _check_changes(c: MissionConfig) -> None:
    """Each change inside the map, of a known kind, never over the start or the target."""
    for i, ch in enumerate(c.changes):
        where = f"[map] changes[{i + 1}]"
        if ch.becomes not in CHANGE_KINDS:
            raise SettingsError(
                f"{where} becomes must be one of {', '.join(CHANGE_KINDS)}, not {ch.becomes!r}"
            )
        x0, y0 = ch.corner
        x1, y1 = x0 + ch.length - 1, y0 + ch.height - 1
        if not (c.grid.in_bounds((x0, y0)) and c.grid.in_bounds((x1, y1))):
            raise SettingsError(
                f"{where} at {list(ch.corner)} reaches outside the "
                f"{c.grid.width} x {c.grid.height} map"
            )
        for label, (x, y) in (("start", c.start), ("target", c.target)):
            if x0 <= x <= x1 and y0 <= y <= y1:
                raise SettingsError(f"{where} covers the {label} cell {[x, y]}")
