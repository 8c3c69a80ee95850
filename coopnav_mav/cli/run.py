"""``coopnav run CONFIG``: fly a mission with two vehicles (the bundled mocks by default)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import TYPE_CHECKING

from coopnav_mav.cli.common import add_mission_options, mission_config, positive_float, print_json
from coopnav_mav.cli.view import add_view_options, live_view
from coopnav_mav.config import MissionConfig, check_ceiling
from coopnav_mav.config.schema import AUTOPILOTS, BACKENDS
from coopnav_mav.errors import UserError
from coopnav_mav.mission.preflight import CHECKS

if TYPE_CHECKING:
    from coopnav_mav.logs import FlownStepRecord


def add_vehicle_options(p: argparse.ArgumentParser) -> None:
    """The flags that pick and reach the vehicles, and the checks to skip (``coopnav run``
    and ``coopnav check``)."""
    add_mission_options(p)
    p.add_argument("--low", metavar="URL", help="low vehicle's connection URL")
    p.add_argument("--high", metavar="URL", help="high vehicle's connection URL")
    p.add_argument("--autopilot", choices=AUTOPILOTS, help="personality of the bundled mocks")
    p.add_argument("--backend", choices=BACKENDS, help="vehicle backend for both vehicles")
    p.add_argument(
        "--speedup",
        type=positive_float,
        help="simulation speedup (bundled mocks, or the SITL's own speedup)",
    )
    p.add_argument(
        "--gcs-sysid", type=int, metavar="ID", help="our MAVLink system id (default 255)"
    )
    p.add_argument(
        "--allow-other-gcs",
        action="store_true",
        help="fly even though another ground station commands the vehicles",
    )
    p.add_argument(
        "--signing-key", metavar="FILE", help="sign MAVLink with this key file (docs/signing.md)"
    )
    p.add_argument(
        "--skip-check",
        action="append",
        default=[],
        choices=CHECKS,
        metavar="NAME",
        help=f"override one preflight check (logged; repeatable): {', '.join(CHECKS)}",
    )


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav run``."""
    add_vehicle_options(p)
    p.add_argument("--log-dir", metavar="DIR", help="parent of the run directory (runs/)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_view_options(p, "serve a live view of the mission in the browser")
    p.set_defaults(func=cmd_run)


def run_config(args: argparse.Namespace) -> MissionConfig:
    """The config with the ``coopnav run`` flags applied."""
    config = mission_config(args)
    v = config.vehicles
    low = dataclasses.replace(
        v.low, url=args.low or v.low.url, backend=args.backend or v.low.backend
    )
    high = dataclasses.replace(
        v.high, url=args.high or v.high.url, backend=args.backend or v.high.backend
    )
    vehicles = dataclasses.replace(v, autopilot=args.autopilot or v.autopilot, low=low, high=high)
    gs = config.ground_station
    if args.speedup is not None and low.url is None:
        gs = dataclasses.replace(gs, speedup=args.speedup)
    if args.gcs_sysid is not None:
        gs = dataclasses.replace(gs, gcs_sysid=args.gcs_sysid)
    if args.allow_other_gcs:
        gs = dataclasses.replace(gs, allow_other_gcs=True)
    if args.signing_key is not None:
        gs = dataclasses.replace(gs, signing_key=args.signing_key)
    return config.replace(vehicles=vehicles, ground_station=gs)


def _progress(record: FlownStepRecord) -> None:
    """One line per flown step."""
    arrival = max(record.arrival_s.values())
    print(
        f"step {record.step + 1:3d}  {record.cell} -> {record.reached}"
        f"  known {record.known_cells:4d}  POIs {len(record.pois):2d}"
        f"  chosen {record.chosen or '-'}  arrived in {arrival:.2f} s",
        flush=True,
    )


def cmd_run(args: argparse.Namespace) -> int:
    """Fly a mission and print its summary; the exit status says how it ended (``run.EXIT_*``:
    0 reached, 1 stopped short, 2 error or abort with both vehicles down, 3 a vehicle may
    still be in the air), and ``--json`` prints the summary in every case."""
    from coopnav_mav.logs import SummaryRecord
    from coopnav_mav.mission.exits import EXIT_REACHED, EXIT_STOPPED, RunError
    from coopnav_mav.mission.run import run_mission

    config = run_config(args)
    if config.sensor.kind != "window":
        raise UserError(
            f'{args.config}: [sensor] kind = "{config.sensor.kind}" runs in coopnav sim, '
            "sweep and plot; coopnav run flies with the window until the camera is on the "
            "vehicles"
        )
    check_ceiling(config, "--radius" if args.radius is not None else "[mission] radius")
    speedup = args.speedup if config.vehicles.low.url is not None else None
    try:
        with live_view(args) as observers:
            summary = run_mission(
                config,
                log_dir=args.log_dir,
                speedup=speedup,
                progress=None if args.json else _progress,
                observers=observers,
                skip_checks=args.skip_check,
            )
    except RunError as exc:
        if args.json and exc.summary is not None:
            print_json(exc.summary)
        print(f"coopnav: error: {exc}", file=sys.stderr)
        return exc.exit_status
    if args.json:
        print_json(summary)
    else:
        s = SummaryRecord.from_summary(summary)
        assert s.path_length_m is not None and s.phases is not None
        ideal, steps_s = s.path_length_m / config.world.speed_m_s, s.phases.steps_s
        versus = f" ({steps_s / ideal:.2f} x ideal)" if ideal else ""
        print(
            f"{config.name}: {s.status} in {s.steps} steps, grid time {s.time:.2f} (minimum "
            f"{s.optimal_time:.2f}), flight {s.flight_time_s:.1f} s of wall time, steps "
            f"{steps_s:.1f} s of vehicle time{versus}; logs in {summary['run_dir']}"
        )
    return EXIT_REACHED if summary["reached"] else EXIT_STOPPED
