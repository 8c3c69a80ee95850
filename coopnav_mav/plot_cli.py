"""`coopnav plot`: the thesis's step pictures and flown paths of one config.

Kept apart from ``plotting`` so that building the CLI parser does not import matplotlib.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from coopnav_mav.errors import UserError
from coopnav_mav.sweep import parse_radii


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``coopnav plot`` to the CLI."""
    from coopnav_mav.cli import add_mission_options

    p = sub.add_parser("plot", help="draw the thesis's step pictures of a mission")
    add_mission_options(p)
    p.add_argument("--compare", metavar="R,R,...",
                   help="instead of step panels, one flown-path panel per radius "
                        "(Figs. 6.2, 6.3); same syntax as sweep --radius")
    p.add_argument("--step", type=int, default=0,
                   help="planning step drawn in the step panels (default 0)")
    p.add_argument("--out", type=Path, help="write the picture here (PNG)")
    p.add_argument("--animate", type=Path, metavar="OUT.gif",
                   help="also write a GIF of the whole mission")
    p.set_defaults(func=cmd_plot)


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw step pictures (one radius) or flown paths (several radii) of a config."""
    from coopnav_mav.cli import mission_config
    from coopnav_mav.plotting import animate, paths_figure, save, step_figure

    if args.out is None and args.animate is None:
        raise UserError("nothing to do: give --out FIG.png and/or --animate OUT.gif")
    config = mission_config(args)
    if args.animate is not None:
        n = animate(config, args.animate)
        print(f"wrote {args.animate} ({n} frames)")
    if args.out is not None:
        if args.compare:
            fig = paths_figure([config.replace(radius=r) for r in parse_radii(args.compare)])
        else:
            fig = step_figure(config, args.step)
        save(fig, args.out)
        print(f"wrote {args.out}")
    return 0
