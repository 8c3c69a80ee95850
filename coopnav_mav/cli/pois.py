"""``coopnav pois CONFIG --at X,Y``: the points of interest of one planning step."""

from __future__ import annotations

import argparse

from coopnav_mav.cli.common import (
    add_mission_options,
    mission_config,
    parse_cell,
    print_json,
    render,
)
from coopnav_mav.errors import UserError
from coopnav_mav.grid import KnownMap
from coopnav_mav.planning import make_planner
from coopnav_mav.sim import problem_of


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav pois``."""
    add_mission_options(p)
    p.add_argument("--at", type=parse_cell, required=True, metavar="X,Y", help="the vehicles' cell")
    p.add_argument("--json", action="store_true", help="print the POIs as JSON")
    p.set_defaults(func=cmd_pois)


def cmd_pois(args: argparse.Namespace) -> int:
    """Print the points of interest of a first planning step at ``--at``."""
    config = mission_config(args)
    at = args.at
    if not config.grid.in_bounds(at):
        raise UserError(
            f"--at {at[0]},{at[1]} is outside the {config.grid.width} x {config.grid.height} map"
        )
    known = KnownMap(config.grid.width, config.grid.height)
    known.reveal(at, config.radius)
    decision = make_planner(config.planner, problem_of(config, at)).plan(known, at)
    if args.json:
        print_json({"pois": [list(p) for p in decision.pois]})
        return 0
    print(
        f"{len(decision.pois)} points of interest at {at} (r = {config.radius}, "
        f"threshold {config.free_space_threshold}): "
        + " ".join(f"({x},{y})" for x, y in decision.pois)
    )
    if decision.chosen:
        print(
            f"chosen {decision.chosen} (J = {decision.chosen_cost:.2f}), next cell "
            f"{decision.next_cell}"
        )
    marks = dict.fromkeys(decision.pois, "P")
    marks[at] = "@"
    print(render(config.grid, known, marks))
    return 0
