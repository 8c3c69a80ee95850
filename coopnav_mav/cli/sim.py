"""``coopnav sim CONFIG``: run a mission on the grid (no vehicles) and print its result."""

from __future__ import annotations

import argparse

from coopnav_mav.cli.common import (
    add_mission_options,
    add_sensor_options,
    mission_config,
    print_json,
    render,
)
from coopnav_mav.grid import KnownMap
from coopnav_mav.perception.world import world_at
from coopnav_mav.sim import simulate


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav sim``."""
    add_mission_options(p)
    add_sensor_options(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=cmd_sim)


def cmd_sim(args: argparse.Namespace) -> int:
    """Run a mission on the grid and print its result."""
    config = mission_config(args)
    result = simulate(config)
    if args.json:
        print_json(result.to_json())
        return 0
    ref = result.reference
    print(
        f"{config.name}: {result.status} in {result.steps} steps, time {result.time:.2f} "
        f"(minimum {ref.optimal_time:.2f}, ratio {result.ratio:.3f}), "
        f"cost {result.cost:.2f}"
    )
    print(
        f"radius {config.radius}, threshold {config.free_space_threshold}, graph "
        f"{config.graph}, planner {config.planner}"
    )
    if (seen := result.perception) is not None:
        print(
            f"camera, noise {config.sensor.noise}: {len(seen.collisions)} collisions, map "
            f"accuracy {seen.map_accuracy:.3f} of {seen.seen_cells} seen cells, "
            f"{seen.frames} frames, {seen.holds} looks again, {seen.blocked} moves refused"
        )
    known = KnownMap(config.grid.width, config.grid.height)
    for cell in result.path:
        known.reveal(cell, config.radius)
    marks = dict.fromkeys(result.path, "*")
    marks[config.start], marks[config.target] = "S", "T"
    print(render(world_at(config.grid, config.changes, result.steps), known, marks))
    return 0
