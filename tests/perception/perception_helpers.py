"""Small camera missions for the perception tests: low resolution, small maps, fast."""

from __future__ import annotations

from typing import Any

from coopnav_mav.config import MissionConfig, parse_config

SMALL = {"kind": "camera", "width_px": 160, "height_px": 120}
"""A camera small enough for a test: 160 x 120 pixels."""


def camera_config(sensor: dict[str, Any] | None = None, **mission: Any) -> MissionConfig:
    """A 12 x 12 map with two obstacles, seen by the small camera (``sensor`` keys override)."""
    data: dict[str, Any] = {
        "map": {
            "width": 12,
            "height": 12,
            "obstacles": [
                {"corner": [4, 3], "length": 2, "height": 5},
                {"corner": [7, 8], "length": 4, "height": 1},
            ],
        },
        "mission": {"start": [1, 1], "target": [12, 12], "radius": 4, **mission},
        "sensor": {**SMALL, **(sensor or {})},
    }
    return parse_config(data, name="small")
