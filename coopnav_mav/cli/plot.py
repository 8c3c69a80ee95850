"""``coopnav plot CONFIG``: the thesis's step pictures and flown paths of one config
(``plotting``, and with it matplotlib, is imported only when the command runs)."""

from __future__ import annotations

import argparse
from pathlib import Path

from coopnav_mav.cli.common import (
    add_mission_options,
    add_sensor_options,
    mission_config,
    output_path,
    parse_radii,
)
from coopnav_mav.errors import UserError
from coopnav_mav.outputs import output_file

MAX_PANELS = 16
"""Most flown-path panels ``--compare`` draws in one picture."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav plot``."""
    add_mission_options(p)
    add_sensor_options(p)
    p.add_argument(
        "--compare",
        metavar="R,R,...",
        help="instead of step panels, one flown-path panel per radius "
        "(Figs. 6.2, 6.3); same syntax as sweep --radius",
    )
    p.add_argument("--step", type=int, help="planning step drawn in the step panels (default 0)")
    p.add_argument(
        "--out",
        type=output_path,
        help="write the picture here (PNG, or the format the suffix names: PDF, "
        "SVG, JPEG, ...); when neither --out nor --animate "
        "is given: <config stem>_r<R>.png in the current folder "
        "(<stem>_r<R>_s<K>.png with --step, <stem>_r<R1>-<R2>.png "
        "with --compare R1,R2)",
    )
    p.add_argument(
        "--animate",
        type=output_path,
        metavar="OUT.gif",
        help="also write a GIF of the whole mission",
    )
    p.set_defaults(func=cmd_plot)


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw step pictures (one radius) or flown paths (several radii) of a config."""
    from coopnav_mav.plotting.files import ANIMATION_FORMATS, figure_file, save
    from coopnav_mav.plotting.missions import animate, paths_figure, step_figure

    config = mission_config(args)
    radii = parse_radii(args.compare, "--compare") if args.compare else None
    if radii and len(radii) > MAX_PANELS:
        raise UserError(
            f"--compare {args.compare} names {len(radii)} radii; one picture "
            f"draws at most {MAX_PANELS}"
        )
    if config.sensor.kind == "camera" and (args.step is not None or args.animate is not None):
        flag = "--step" if args.step is not None else "--animate"
        raise UserError(
            f"{flag} draws the window's known map step by step; a camera mission's picture "
            "is its fused confidence and footprints (--out) or its flown paths (--compare)"
        )
    out = args.out
    if out is None and args.animate is None:
        out = _default_out(
            Path(args.config), radii or [config.radius], None if radii else args.step
        )
    if out is not None:
        figure_file(out, "--out")
    if args.animate is not None:
        output_file(args.animate, "--animate", ANIMATION_FORMATS)
    if args.animate is not None:
        n = animate(config, args.animate)
        print(f"wrote {args.animate} ({n} frames)")
    if out is not None:
        if radii:
            fig = paths_figure([config.replace(radius=r) for r in radii])
        elif config.sensor.kind == "camera":
            from coopnav_mav.perception.plot import perception_figure

            fig = perception_figure(config)
        else:
            fig = step_figure(config, args.step or 0)
        save(fig, out)
        print(f"wrote {out}")
    return 0


def _default_out(config: Path, radii: list[int], step: int | None) -> Path:
    """``<config stem>_r<R>[-<R>...][_s<K>].png`` in the current folder."""
    suffix = "" if step is None else f"_s{step}"
    return Path(f"{config.stem}_r{'-'.join(map(str, radii))}{suffix}.png")
