"""``coopnav generate KIND --seed N --out DIR``: seeded random maps (``coopnav_mav.generate``,
``coopnav_mav.families``) written as mission config files."""

from __future__ import annotations

import argparse

from coopnav_mav.cli.common import output_path, save_maps
from coopnav_mav.errors import UserError
from coopnav_mav.families import FAMILIES, SPLITS, family_maps, generate_maps

DEFAULT_SIZES = {"simple": 10, "rects": 32, "boxes": 32, "uniform": 32, "maze": 33, "city": 34}
KIND_HELP = {
    "simple": "the thesis's rule: 10 x 10, five 1 x 1 obstacles",
    "rects": "random rectangles at a chosen density",
    "boxes": "4-10 rectangles with sides 1-9 (open maps)",
    "uniform": "scattered 1 x 1 obstacles at 10-30 %% density",
    "maze": "a maze with dead ends of chosen depth",
    "city": "a city-block street grid",
}
OPTIONS = ("density", "depth", "corridor", "block", "street", "closed")
"""Flags (by dest) of some kinds only, passed on to ``generate_maps`` when given."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The kinds of ``coopnav generate`` (and ``family``), each with its flags."""
    kinds = p.add_subparsers(dest="kind", required=True)
    for kind, helptext in KIND_HELP.items():
        k = kinds.add_parser(kind, help=helptext)
        k.add_argument("--seed", type=int, required=True, help="first seed")
        k.add_argument("--count", type=int, default=1, help="maps (seeds seed .. seed+N-1)")
        k.add_argument(
            "--size",
            type=int,
            default=DEFAULT_SIZES[kind],
            help=f"map width = height (default {DEFAULT_SIZES[kind]})",
        )
        k.add_argument("--out", type=output_path, required=True, help="folder for the TOML files")
        if kind == "rects":
            k.add_argument(
                "--density", type=float, default=0.2, help="obstacle cover fraction (default 0.2)"
            )
        if kind == "maze":
            k.add_argument(
                "--depth",
                type=int,
                default=3,
                help="dead-end branch length in maze cells (default 3)",
            )
            k.add_argument(
                "--corridor", type=int, default=3, help="corridor width in cells (default 3)"
            )
        if kind == "city":
            k.add_argument("--block", type=int, default=6, help="block side (default 6)")
            k.add_argument("--street", type=int, default=2, help="street width (default 2)")
            k.add_argument(
                "--closed",
                type=float,
                default=0.25,
                help="fraction of street segments built over (default 0.25)",
            )
        k.set_defaults(func=cmd_generate)
    k = kinds.add_parser(
        "family", help="one split of an evaluation family (development or held-out seeds)"
    )
    k.add_argument("name", choices=list(FAMILIES), help="the family")
    k.add_argument("--split", choices=SPLITS, required=True, help="which seeds")
    k.add_argument("--out", type=output_path, required=True, help="folder for the TOML files")
    k.set_defaults(func=cmd_family)


def cmd_generate(args: argparse.Namespace) -> int:
    """Write the requested maps and print where they went."""
    if args.count < 1:
        raise UserError(f"--count must be >= 1, not {args.count}")
    options = {k: getattr(args, k) for k in OPTIONS if hasattr(args, k)}
    paths = save_maps(
        generate_maps(args.kind, args.seed, args.count, args.size, **options), args.out
    )
    print(f"wrote {len(paths)} {args.kind} map(s) to {args.out}")
    return 0


def cmd_family(args: argparse.Namespace) -> int:
    """Write one split of a family and print where it went."""
    paths = save_maps(family_maps(args.name, args.split), args.out)
    print(f"wrote {len(paths)} {args.name} {args.split} map(s) to {args.out}")
    return 0
