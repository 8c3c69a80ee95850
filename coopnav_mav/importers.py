"""Real maps in, mission configs out (``coopnav import``).

Two sources: an occupancy image (PNG or any format Pillow reads; dark pixels, grey level
below ``threshold``, are obstacles; ``cell_px`` x ``cell_px`` pixels make one cell, an
obstacle if any of its pixels is dark) and the MovingAI grid benchmark format (a ``.map``:
``type``, ``height``, ``width``, ``map``, then the rows, ``.`` / ``G`` / ``S`` passable,
anything else (``@``, ``O``, ``T``, ``W``) blocked; a ``.scen``: ``version 1``, then one
scenario a line: bucket, map, width, height, start x, start y, goal x, goal y, optimal
length, 0-based from the top-left corner). Each config is checked as ``coopnav sim``
would load it (start and target free, a feasible path between them) before it is written.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from coopnav_mav.config import ConfigError, parse_config
from coopnav_mav.config.ranges import MAX_MAP_SIDE
from coopnav_mav.errors import UserError
from coopnav_mav.families import GeneratedMap
from coopnav_mav.grid import Coord

MOVINGAI_FREE = frozenset(".GS")
DEFAULT_THRESHOLD = 128
DEFAULT_SCENARIOS = 10


class MapImportError(UserError):
    """A source map that cannot be turned into a mission config; one sentence."""


@dataclass(frozen=True)
class Scenario:
    """One start / target pair in the config's coordinates (1-based, y up)."""

    start: Coord
    target: Coord
    optimal: float | None = None
    """The scenario file's optimal length (octile, sqrt 2 per diagonal), if it has one."""


def rows_from_image(
    path: str | Path, threshold: int = DEFAULT_THRESHOLD, cell_px: int = 1
) -> list[str]:
    """The rows (top first, ``#`` obstacle, ``.`` free) of an occupancy image."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            grey = image.convert("L")
    except FileNotFoundError:
        raise MapImportError(f"{path}: no such file") from None
    except (UnidentifiedImageError, OSError) as exc:
        raise MapImportError(f"{path}: not an image Pillow can read ({exc})") from None
    width, height = math.ceil(grey.width / cell_px), math.ceil(grey.height / cell_px)
    _check_size(path, width, height)
    levels = grey.tobytes()  # mode L: one grey level (0-255) a pixel, row by row
    rows = []
    for cy in range(height):
        row = []
        for cx in range(width):
            dark = any(
                levels[y * grey.width + x] < threshold
                for y in range(cy * cell_px, min((cy + 1) * cell_px, grey.height))
                for x in range(cx * cell_px, min((cx + 1) * cell_px, grey.width))
            )
            row.append("#" if dark else ".")
        rows.append("".join(row))
    return rows


def _check_size(path: str | Path, width: int, height: int) -> None:
    if not (1 <= width <= MAX_MAP_SIDE and 1 <= height <= MAX_MAP_SIDE):
        raise MapImportError(
            f"{path}: {width} x {height} cells; maps are at most "
            f"{MAX_MAP_SIDE} x {MAX_MAP_SIDE} (use --cell-px to merge pixels)"
        )


def _lines(path: str | Path) -> list[str]:
    try:
        return Path(path).read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise MapImportError(f"{path}: no such file") from None
    except (UnicodeDecodeError, OSError) as exc:
        raise MapImportError(f"{path}: cannot be read as text ({exc})") from None


def rows_from_movingai(path: str | Path) -> list[str]:
    """The rows (top first) of a MovingAI ``.map`` file."""
    lines = _lines(path)
    header: dict[str, str] = {}
    for i, line in enumerate(lines):
        if line.strip() == "map":
            body = lines[i + 1 :]
            break
        key, _, value = line.strip().partition(" ")
        header[key] = value.strip()
    else:
        raise MapImportError(f"{path}: no 'map' line, so not a MovingAI .map file")
    try:
        width, height = int(header["width"]), int(header["height"])
    except (KeyError, ValueError):
        raise MapImportError(f"{path}: the header must give 'height N' and 'width N'") from None
    _check_size(path, width, height)
    body = [r.rstrip("\r") for r in body if r.strip()]
    if len(body) != height or any(len(r) != width for r in body):
        raise MapImportError(
            f"{path}: the header says {width} x {height} but the map has "
            f"{len(body)} rows of lengths {sorted({len(r) for r in body})}"
        )
    return ["".join("." if ch in MOVINGAI_FREE else "#" for ch in r) for r in body]


def scenarios(path: str | Path, width: int, height: int) -> list[Scenario]:
    """The start / target pairs of a MovingAI ``.scen`` file for a ``width`` x ``height``
    map, turned into 1-based cells with y up."""
    lines = [line for line in _lines(path) if line.strip()]
    if not lines or not lines[0].lower().startswith("version"):
        raise MapImportError(f"{path}: does not start with 'version', so not a .scen file")
    out = []
    for n, line in enumerate(lines[1:], start=2):
        fields = line.split("\t") if "\t" in line else line.split()
        try:
            w, h, sx, sy, gx, gy = (int(v) for v in fields[2:8])
            optimal = float(fields[8]) if len(fields) > 8 else None
        except (ValueError, IndexError):
            raise MapImportError(
                f"{path}: line {n} is not 'bucket map width height sx sy gx gy length'"
            ) from None
        if (w, h) != (width, height):
            raise MapImportError(f"{path}: line {n} is for a {w} x {h} map, not {width} x {height}")
        out.append(Scenario((sx + 1, height - sy), (gx + 1, height - gy), optimal))
    return out


def config_text(rows: list[str], scenario: Scenario, description: str, threshold: int = 1) -> str:
    """A mission config (TOML) of the map ``rows`` flown from the scenario's start to its
    target; ``ConfigError`` if the core would reject it."""
    body = "\n".join(f'  "{r}",' for r in rows)
    (sx, sy), (tx, ty) = scenario.start, scenario.target
    text = (
        f'description = "{description}"\n\n[map]\nrows = [\n{body}\n]\n\n[mission]\n'
        f"start = [{sx}, {sy}]\ntarget = [{tx}, {ty}]\nradius = 3\n"
        f'free_space_threshold = {threshold}\ngraph = "known"\n'
    )
    parse_config(tomllib.loads(text))
    return text


def import_configs(
    source: str | Path,
    *,
    scen: str | Path | None = None,
    count: int = DEFAULT_SCENARIOS,
    threshold: int = DEFAULT_THRESHOLD,
    cell_px: int = 1,
    start: Coord | None = None,
    target: Coord | None = None,
) -> list[GeneratedMap]:
    """The mission configs of ``source`` (an image, or a MovingAI ``.map``): one, named
    after the source (start and target given, or the corners (1, 1) and (width, height)),
    or, with a ``.scen``, one per scenario of its first ``count``, ``<map stem>_<k>``."""
    source = Path(source)
    movingai = source.suffix.lower() == ".map"
    rows = rows_from_movingai(source) if movingai else rows_from_image(source, threshold, cell_px)
    width, height = len(rows[0]), len(rows)
    what = "MovingAI map" if movingai else f"occupancy image (threshold {threshold})"
    if scen is None:
        jobs = [(source.stem, Scenario(start or (1, 1), target or (width, height)))]
    else:
        jobs = [
            (f"{source.stem}_{k + 1}", s)
            for k, s in enumerate(scenarios(scen, width, height)[:count])
        ]
    configs = []
    for stem, s in jobs:
        try:
            text = config_text(
                rows,
                s,
                f"{source.name} ({what}), {width} x {height}"
                + (f", optimal length {s.optimal:g}" if s.optimal else ""),
            )
        except ConfigError as exc:
            raise MapImportError(f"{source}: {exc}") from None
        configs.append(GeneratedMap(stem, text))
    return configs
