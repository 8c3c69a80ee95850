"""Figure files: the formats a figure or an animation is written in, and saving one."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.figure import Figure

from coopnav_mav.outputs import output_file, writing

FIGURE_FORMATS = frozenset(FigureCanvasBase.get_supported_filetypes()) - {"pgf"}
"""File suffixes a figure can be saved as (pgf would need a LaTeX installation)."""
ANIMATION_FORMATS = frozenset({"gif", "png", "apng", "webp"})
"""File suffixes an animation can be saved as (Pillow's multi-frame writers)."""


def figure_file(out: str | Path, flag: str) -> Path:
    """An output file for a figure, checked up front (see ``output_file``): its suffix
    must name one of ``FIGURE_FORMATS``."""
    return output_file(out, flag, FIGURE_FORMATS)


def save(fig: Figure, out: Path) -> None:
    """Write a figure in the format its suffix names, creating the folder; a PNG carries
    no matplotlib version, so equal figures give equal bytes."""
    fmt = out.suffix.lower().lstrip(".")
    out.parent.mkdir(parents=True, exist_ok=True)
    with writing(out):
        fig.savefig(out, dpi=110, format=fmt, metadata={"Software": None} if fmt == "png" else None)
