"""``coopnav signing setup URL --key FILE``: give vehicles a MAVLink 2 signing key.

As MAVProxy's ``signing setup`` and QGroundControl do, SETUP_SIGNING goes once over a link
the user trusts (a cable, loopback to a SITL); then the vehicles' heartbeats must verify
with the new key, or the command fails (run it again: SETUP_SIGNING has no answer).
"""

from __future__ import annotations

import argparse

from coopnav_mav.errors import UserError
from coopnav_mav.mavlink.link import MavlinkLink
from coopnav_mav.mavlink.signing import Signing, SigningKeyError, now_timestamp, read_key
from coopnav_mav.mavlink.urls import UrlError


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The actions of ``coopnav signing`` (``setup``)."""
    actions = p.add_subparsers(dest="action", required=True)
    s = actions.add_parser("setup", help="send a signing key to the vehicles at URL")
    s.add_argument("url", help="a link you trust (cable, or loopback to a SITL)")
    s.add_argument("--key", required=True, metavar="FILE", help="the new key file")
    s.add_argument(
        "--current-key", metavar="FILE", help="the key the vehicles have now (to replace it)"
    )
    s.add_argument(
        "--sysid",
        type=_sysid,
        action="append",
        default=[],
        help="only this vehicle (repeatable; default: every vehicle heard)",
    )
    s.add_argument(
        "--timeout",
        type=float,
        default=5.0,
        metavar="S",
        help="seconds to wait for heartbeats (default 5)",
    )
    s.set_defaults(func=cmd_setup)


def _sysid(text: str) -> int:
    """A MAVLink system id, 1..255."""
    if not (text.isdigit() and 1 <= int(text) <= 255):
        raise argparse.ArgumentTypeError(f"expected a system id 1..255, not {text!r}")
    return int(text)


def _key(path: str, flag: str) -> bytes:
    try:
        return read_key(path)
    except SigningKeyError as exc:
        raise UserError(f"{flag}: {exc}") from None


def cmd_setup(args: argparse.Namespace) -> int:
    """Send SETUP_SIGNING to each vehicle, then check its heartbeats verify with the key."""
    key = _key(args.key, "--key")
    current = _key(args.current_key, "--current-key") if args.current_key else None
    try:
        link = MavlinkLink(args.url, signing=Signing(current) if current else None)
    except UrlError as exc:
        raise UserError(str(exc)) from None
    try:
        link.open()
    except OSError as exc:
        raise UserError(f"cannot open {args.url}: {exc.strerror or exc}") from None
    try:
        heard = link.wait_vehicles(max(1, len(args.sysid)), args.timeout, args.sysid)
        sysids = args.sysid or heard
        missing = sorted(set(sysids) - set(heard))
        if missing or not sysids:
            which = f" from sysid {', '.join(map(str, missing))}" if missing else ""
            raise UserError(
                f"no vehicle heartbeat{which} at {args.url} within "
                f"{args.timeout:g} s{link.dropped_note()}"
            )
        for sysid in sysids:
            link.send(link.encoder().setup_signing_encode(sysid, 1, key, now_timestamp()))
        link.signing = Signing(key)
        before = {s: link.state(s).heartbeats for s in sysids}
        for sysid in sysids:

            def signed_heartbeat(s: int = sysid) -> bool:
                return link.state(s).heartbeats > before[s]

            if not link.wait_for(signed_heartbeat, args.timeout):
                raise UserError(
                    f"sysid {sysid} at {args.url} sent no heartbeat signed with "
                    f"the new key within {args.timeout:g} s; is this a link it "
                    "trusts, or does it need --current-key?"
                )
            print(f"sysid {sysid} at {args.url}: signing key set; its heartbeats verify with it")
    finally:
        link.close()
    return 0
