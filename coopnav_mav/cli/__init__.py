"""``coopnav ...``: the command-line interface, one module per subcommand.

Each command is a function over parsed arguments returning an exit status; errors a user
can cause (``UserError``, and an ``OSError`` naming a path the OS refused) print one
sentence and exit 2, without a traceback. Only the
parser of the command asked for is built (``COMMANDS`` names its module), so
``coopnav --help`` imports no subcommand and none of the numeric or MAVLink libraries.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from coopnav_mav.errors import UserError

COMMANDS: dict[str, tuple[str, str]] = {
    "sim": ("sim", "run a mission on the grid (no vehicles)"),
    "pois": ("pois", "points of interest of one planning step"),
    "generate": ("generate", "write seeded random maps as mission configs"),
    "sweep": ("sweep", "run configs x radii x options, in parallel, to CSV"),
    "plot": ("plot", "draw the thesis's step pictures of a mission"),
    "run": ("run", "fly a mission with two vehicles (bundled mocks by default)"),
    "check": ("check", "preflight checks of both vehicles, as a table (bundled mocks by default)"),
    "report": ("report", "summarise a flown mission from its run directory"),
    "view": ("view", "replay a run in the browser (follows a run still flying)"),
    "signing": ("signing", "MAVLink 2 signing keys (docs/signing.md)"),
    "import": (
        "import_map",
        "mission configs from an occupancy image or a MovingAI .map (+ .scen)",
    ),
}
"""Subcommand -> (its module in ``coopnav_mav.cli``, its one-line help), in help order.
Each module has ``add_arguments(parser)``, which sets ``func`` to the command."""


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``coopnav`` argument parser: every subcommand listed, the flags of ``command``
    alone added (None: of none, enough for ``coopnav --help``)."""
    parser = argparse.ArgumentParser(
        prog="coopnav",
        description="Plan, simulate and fly cooperative two-vehicle missions "
        "(the thesis planner, MAVLink vehicles, bundled mocks).",
    )
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        dest="log_verbose",
        help="log more: -v link errors and pymavlink's retries, -vv debug "
        "detail (dropped frames) and the libraries' own records",
    )
    parser.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        dest="log_quiet",
        help="log errors only (no warnings, no progress bar)",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text)
        if name == command:
            importlib.import_module(f"coopnav_mav.cli.{module}").add_arguments(p)
    return parser


def command_of(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names (its first word that is not an option: ``coopnav``'s own
    options take no value), or None."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``coopnav`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(command_of(argv)).parse_args(argv)
    from coopnav_mav.cli.common import check_flags  # after parsing: not for --help
    from coopnav_mav.cli.log import setup_logging

    setup_logging(args.log_verbose, args.log_quiet)
    try:
        check_flags(args)
        return int(args.func(args))
    except UserError as exc:
        print(f"coopnav: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("coopnav: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `coopnav sim ... | head`: the reader left, nothing to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:
        if exc.filename is None:
            raise
        # The OS refused a path the user named (too long, a loop of links, a file where a
        # folder must be, no permission) where the command first touched it: one sentence.
        print(f"coopnav: error: {exc.filename}: {exc.strerror or exc}", file=sys.stderr)
        return 2
