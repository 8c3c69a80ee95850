"""Named generated maps and the evaluation families (dev / held-out seeds) built from them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from coopnav_mav.errors import UserError
from coopnav_mav.generate import generate

THESIS_MAPS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"
SPLITS = ("dev", "held-out")


@dataclass(frozen=True)
class Family:
    """A family of evaluation maps: development seeds to design on, held-out seeds to
    report, and the radii a benchmark flies them at."""

    name: str
    description: str
    dev: range
    held_out: range
    radii: tuple[int, ...] = (3, 5)

    def seeds(self, split: str) -> range:
        """The seeds of ``split`` (``dev`` or ``held-out``)."""
        if split not in SPLITS:
            raise UserError(f"unknown split {split!r}; choose dev or held-out")
        return self.dev if split == "dev" else self.held_out


def _thesis_names() -> list[str]:
    return sorted(p.stem for p in THESIS_MAPS.glob("*.toml"))


FAMILIES = {
    f.name: f
    for f in (
        Family(
            "boxes",
            "4-10 rectangles, sides 1-9, 16..32 square (issue 13's open maps)",
            range(0, 60),
            range(1000, 1060),
        ),
        Family(
            "uniform",
            "scattered 1 x 1 obstacles at 10-30 % density, 16..32 square",
            range(0, 60),
            range(1000, 1060),
        ),
        Family(
            "maze",
            "mazes, 3-cell corridors, dead ends up to 3 maze cells, 16..32",
            range(0, 30),
            range(1000, 1030),
        ),
        Family(
            "city",
            "city blocks, 2-cell streets, 25 % closed, 24..40",
            range(0, 30),
            range(1000, 1030),
        ),
        Family(
            "thesis",
            "the thesis's own maps (mission_configs/thesis), even / odd name order",
            range(0, 17, 2),
            range(1, 17, 2),
            radii=(3, 5, 8),
        ),
    )
}


class GeneratedMap(NamedTuple):
    """One generated map: the stem of the file it goes to, and its mission TOML text."""

    stem: str
    text: str


def generate_maps(
    kind: str, seed: int, count: int, size: int, **options: float
) -> list[GeneratedMap]:
    """Maps of ``kind`` for seeds seed .. seed + count - 1, named ``<kind>_<size>_s<seed>``."""
    return [
        GeneratedMap(f"{kind}_{size}_s{s:04d}", generate(kind, s, size, **options))
        for s in range(seed, seed + count)
    ]


def family_maps(family: str, split: str) -> list[GeneratedMap]:
    """Every map of one split (``dev`` or ``held-out``) of a family, in seed order."""
    return [family_map(family, s) for s in _family(family).seeds(split)]


def family_map(family: str, seed: int) -> GeneratedMap:
    """The map of ``seed`` in ``family`` (a file stem, mission TOML text). Sizes cycle
    with the seed; the thesis family's seed indexes its maps in name order."""
    _family(family)
    if family == "thesis":
        names = _thesis_names()
        if not 0 <= seed < len(names):
            raise UserError(f"the thesis family has seeds 0 .. {len(names) - 1}, not {seed}")
        return GeneratedMap(
            names[seed], (THESIS_MAPS / f"{names[seed]}.toml").read_text(encoding="utf-8")
        )
    sizes = {
        "boxes": (16, 20, 24, 28, 32),
        "uniform": (16, 20, 24, 28, 32),
        "maze": (16, 24, 32),
        "city": (24, 32, 40),
    }[family]
    size = sizes[seed % len(sizes)]
    return GeneratedMap(f"{family}_{size}_s{seed:04d}", generate(family, seed, size))


def _family(name: str) -> Family:
    """The family of that name, or one sentence naming the choices."""
    if name not in FAMILIES:
        raise UserError(f"unknown family {name!r}; choose one of {', '.join(FAMILIES)}")
    return FAMILIES[name]
