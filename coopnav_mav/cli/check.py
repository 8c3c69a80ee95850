"""``coopnav check CONFIG``: the preflight checks of both vehicles, as a table per vehicle
(the bundled mocks by default), without arming anything."""

from __future__ import annotations

import argparse
import sys

from coopnav_mav.cli.common import print_json
from coopnav_mav.cli.run import add_vehicle_options, run_config


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav check``: the vehicle flags of ``coopnav run``, and ``--json``."""
    add_vehicle_options(p)
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.set_defaults(func=cmd_check)


def table(who: str, rows: list[tuple[str, str, str, str]]) -> str:
    """One vehicle's results as an aligned text table (check, status, value, why)."""
    head = ("check", "status", "value", "")
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(3)]
    lines = [who]
    for row in [head, *rows]:
        cells = [c.ljust(w) for c, w in zip(row[:3], widths, strict=True)]
        lines.append(("  " + "  ".join(cells) + "  " + row[3]).rstrip())
    return "\n".join(lines)


def cmd_check(args: argparse.Namespace) -> int:
    """Print each vehicle's preflight table; 0 when nothing failed, 2 otherwise (the failed
    items then follow on stderr, one sentence each, as ``coopnav run`` says them)."""
    from coopnav_mav.mission.checkup import as_json, refusal
    from coopnav_mav.mission.run import check_mission

    config = run_config(args)
    speedup = args.speedup if config.vehicles.low.url is not None else None
    results = check_mission(config, speedup=speedup, skip=args.skip_check)
    if args.json:
        print_json({role: [as_json(r) for r in rs] for role, (_, rs) in results.items()})
    else:
        for who, rs in results.values():
            print(table(who, [(r.name, str(r.status), r.value, r.reason) for r in rs]))
    sentences = [s for who, rs in results.values() for s in refusal(who, rs)]
    for sentence in sentences:
        print(f"coopnav: check failed: {sentence}", file=sys.stderr)
    return 2 if sentences else 0
