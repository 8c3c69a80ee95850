"""``coopnav view RUN_DIR`` and the ``--view`` flags of ``coopnav run``."""

from __future__ import annotations

import argparse
import contextlib
import sys
import threading
from collections.abc import Iterator

from coopnav_mav.logs import MissionObserver
from coopnav_mav.view.server import DEFAULT_HOST, parse_address

DEFAULT_ADDRESS = f"{DEFAULT_HOST}:0"


def add_view_options(p: argparse.ArgumentParser, help_text: str) -> None:
    """``--view [HOST:PORT]`` (127.0.0.1 and a free port without a value) and
    ``--view-public``."""
    p.add_argument(
        "--view",
        nargs="?",
        const=DEFAULT_ADDRESS,
        metavar="HOST:PORT",
        help=f"{help_text} (default {DEFAULT_HOST}, a free port)",
    )
    p.add_argument(
        "--view-public",
        action="store_true",
        help="allow --view on an address other machines reach (no authentication)",
    )


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``coopnav view``."""
    p.add_argument("run_dir", help="a run directory written by coopnav run")
    add_view_options(p, "where to serve the page")
    p.set_defaults(func=cmd_view)


@contextlib.contextmanager
def live_view(args: argparse.Namespace) -> Iterator[list[MissionObserver]]:
    """The observers for ``run_mission``: a served live view if ``--view`` was given (its
    address printed on stderr), else none."""
    if args.view is None:
        yield []
        return
    from coopnav_mav.view.live import LiveView

    host, port = parse_address(args.view)
    view = LiveView(host, port, public=args.view_public)
    with view:
        print(f"live view: {view.url}", file=sys.stderr, flush=True)
        yield [view]


def cmd_view(args: argparse.Namespace) -> int:
    """Serve the replay of a run directory until Ctrl-C."""
    from coopnav_mav.view.live import replay_view

    host, port = parse_address(args.view or DEFAULT_ADDRESS)
    with replay_view(args.run_dir, host, port, public=args.view_public) as view:
        print(f"view of {args.run_dir}: {view.url} (Ctrl-C to stop)", file=sys.stderr, flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            threading.Event().wait()
    return 0
