"""The thesis's picture style: cell colours, line and marker styles, the frame layout."""

from __future__ import annotations

from typing import Literal, TypedDict

import numpy as np
from matplotlib import patheffects
from matplotlib.patheffects import AbstractPathEffect

from coopnav_mav.grid import Cell


class LineStyle(TypedDict, total=False):
    """Keyword arguments that style a line (``Axes.plot``, ``Line2D``)."""

    color: str
    linewidth: float
    linestyle: Literal["-", "none"] | tuple[float, tuple[float, ...]]
    dash_joinstyle: Literal["miter", "round", "bevel"]
    path_effects: list[AbstractPathEffect]
    marker: str
    markersize: float
    markerfacecolor: str
    markeredgecolor: str


CELL_COLOURS = {Cell.FREE: "#4caf50", Cell.BOUNDARY: "#2f6fd6", Cell.OBSTACLE: "#d83a34"}
CELL_NAMES = {Cell.FREE: "free", Cell.BOUNDARY: "boundary", Cell.OBSTACLE: "obstacle"}
UNKNOWN_SHADE = 0.35
EDGE_STYLE: LineStyle = {
    "color": "black",
    "linewidth": 2.0,
    "linestyle": (0, (4, 2)),
    "dash_joinstyle": "miter",
}
PATH_STYLE: LineStyle = {
    "color": "black",
    "linewidth": 2.4,
    "path_effects": [patheffects.withStroke(linewidth=5, foreground="white")],
}
TRAJECTORY_COLOUR = "#ffb300"
CHOSEN_COLOUR = "#ff00d4"
POI_STYLE: LineStyle = {
    "marker": "o",
    "markersize": 7,
    "markerfacecolor": "white",
    "markeredgecolor": "black",
    "linestyle": "none",
}
START_STYLE: LineStyle = {
    "marker": "s",
    "markersize": 9,
    "color": "white",
    "markeredgecolor": "black",
    "linestyle": "none",
}
VEHICLE_STYLE: LineStyle = {"marker": "o", "markersize": 10, "color": "black", "linestyle": "none"}
TARGET_STYLE: LineStyle = {
    "marker": "*",
    "markersize": 16,
    "color": "gold",
    "markeredgecolor": "black",
    "linestyle": "none",
}
RADIUS_LABEL = "radius of view r (cells)"
FRAME_MAP_BOX = (0.07, 0.08, 0.62, 0.82)
"""Where an animation frame's map sits (left, bottom, width, height; figure fractions):
the same in every frame, whatever its title and legend hold."""


def rgb(hex_colour: str) -> np.ndarray:
    """``#rrggbb`` as an RGB array of floats in 0 .. 1."""
    return np.array([int(hex_colour[i : i + 2], 16) / 255 for i in (1, 3, 5)])


def line_colours(n: int) -> list[tuple[float, float, float, float]]:
    """``n`` line colours (RGBA) apart from each other: tab10, or tab20 beyond ten."""
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(n)]
