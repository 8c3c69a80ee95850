"""``coopnav import SOURCE --out PATH``: mission configs from an occupancy image or a
MovingAI ``.map`` (+ ``.scen``); the reading is ``coopnav_mav.importers``."""

from __future__ import annotations

import argparse

from coopnav_mav.cli.common import output_path, parse_cell, save_maps
from coopnav_mav.importers import (
    DEFAULT_SCENARIOS,
    DEFAULT_THRESHOLD,
    MapImportError,
    import_configs,
)
from coopnav_mav.outputs import output_file, writing


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav import``."""
    p.add_argument("source", help="occupancy image (PNG, ...) or MovingAI .map file")
    p.add_argument(
        "--out",
        type=output_path,
        required=True,
        metavar="PATH",
        help="the config file (a folder with --scen)",
    )
    p.add_argument("--scen", metavar="FILE", help="MovingAI .scen: one config per scenario")
    p.add_argument(
        "--count",
        type=int,
        default=DEFAULT_SCENARIOS,
        metavar="N",
        help=f"scenarios to import (default {DEFAULT_SCENARIOS})",
    )
    p.add_argument(
        "--threshold",
        type=int,
        default=DEFAULT_THRESHOLD,
        metavar="T",
        help="grey level (0-255) below which a pixel is an obstacle (default 128)",
    )
    p.add_argument(
        "--cell-px", type=int, default=1, metavar="N", help="image pixels per cell side (default 1)"
    )
    p.add_argument("--start", type=parse_cell, metavar="X,Y", help="start cell (default 1,1)")
    p.add_argument(
        "--target",
        type=parse_cell,
        metavar="X,Y",
        help="target cell (default: the top-right corner)",
    )
    p.set_defaults(func=cmd_import)


def cmd_import(args: argparse.Namespace) -> int:
    """Write the configs and name them."""
    if not 0 <= args.threshold <= 256:
        raise MapImportError(f"--threshold must be 0 .. 256, not {args.threshold}")
    if args.cell_px < 1 or args.count < 1:
        raise MapImportError("--cell-px and --count must be at least 1")
    if args.scen and (args.start or args.target):
        raise MapImportError("--start / --target take no --scen: the scenarios give them")
    configs = import_configs(
        args.source,
        scen=args.scen,
        count=args.count,
        threshold=args.threshold,
        cell_px=args.cell_px,
        start=args.start,
        target=args.target,
    )
    if args.scen:
        paths = save_maps(configs, args.out)
    else:
        (config,) = configs
        path = output_file(args.out, "--out")
        with writing(path, "--out"):
            path.write_text(config.text, encoding="utf-8")
        paths = [path]
    for path in paths:
        print(path)
    return 0
