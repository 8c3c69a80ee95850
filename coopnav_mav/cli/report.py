"""``coopnav report RUN_DIR``: summarise a flown mission, draw it, export it."""

from __future__ import annotations

import argparse

from coopnav_mav.cli.common import output_path, print_json


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav report``."""
    p.add_argument("run_dir", help="a run directory written by coopnav run")
    p.add_argument(
        "--plot",
        type=output_path,
        metavar="PNG",
        help="draw the true map, known map, POIs and path",
    )
    p.add_argument(
        "--kml",
        type=output_path,
        metavar="FILE",
        help="write the flown mission as KML (Google Earth)",
    )
    p.add_argument(
        "--geojson", type=output_path, metavar="FILE", help="write the flown mission as GeoJSON"
    )
    p.add_argument(
        "--plan",
        type=output_path,
        metavar="FILE",
        help="write the flown path and fence as a QGroundControl .plan",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=cmd_report)


def cmd_report(args: argparse.Namespace) -> int:
    """Summarise a run directory (draw it with ``--plot``, export it with ``--kml``,
    ``--geojson``, ``--plan``)."""
    from coopnav_mav.mission.report import build_report, format_report, plot_report

    report = build_report(args.run_dir)
    if args.plot:
        plot_report(args.run_dir, args.plot)
    if args.kml or args.geojson or args.plan:
        from coopnav_mav.mission.exports import export_run

        export_run(args.run_dir, kml=args.kml, geojson=args.geojson, plan=args.plan)
    if args.json:
        print_json(report)
    else:
        print(format_report(report))
    return 0
