"""`coopnav-mock`: run mock vehicles until Ctrl-C and print where clients connect."""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from collections.abc import Sequence

from mock_vehicles.faults import Faults
from mock_vehicles.fleet import Fleet
from mock_vehicles.links import LOOPBACK_NOTE, EndpointSpec
from mock_vehicles.signing import read_key_file


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad argument as one sentence and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print one clear sentence and exit 2."""
        self.exit(2, f"coopnav-mock: {message[0].upper()}{message[1:].rstrip('.')}.\n")


def _floats(text: str, n: int, what: str) -> tuple[float, ...]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != n:
        raise argparse.ArgumentTypeError(
            f"{what} must be {n} comma-separated numbers, got {text!r}"
        )
    return values


def _home(text: str) -> tuple[float, ...]:
    return _floats(text, 3, "--home")


def _interval(text: str) -> tuple[float, ...]:
    return _floats(text, 2, "--blackout")


def _offset(text: str) -> tuple[float, ...]:
    return _floats(text, 3, "--position-offset")


def _mode_blackout(text: str) -> tuple[str, float]:
    mode, _, seconds = text.partition(",")
    try:
        value = float(seconds)
    except ValueError:
        value = math.nan
    if not mode or not value >= 0:
        raise argparse.ArgumentTypeError(f"--blackout-on-mode must be MODE,SECONDS, got {text!r}")
    return mode.upper(), value


def _endpoint(text: str) -> EndpointSpec:
    try:
        return EndpointSpec.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).rstrip(".")) from None


def _param(text: str) -> tuple[str, float]:
    name, _, value = text.partition("=")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--param must be NAME=NUMBER, got {text!r}") from None


def build_parser() -> argparse.ArgumentParser:
    """The command line of `coopnav-mock`."""
    p = _Parser(prog="coopnav-mock", description="Mock MAVLink multirotors for ground stations.")
    p.add_argument("--count", type=int, default=2, help="number of vehicles (sysids 1..N)")
    p.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4")
    p.add_argument("--speedup", type=float, default=1.0, help="simulated seconds per wall second")
    p.add_argument("--home", type=_home, help="LAT,LON,ALT of vehicle 1 (others spaced east)")
    p.add_argument("--spacing", type=float, default=5.0, help="metres between vehicle homes")
    p.add_argument(
        "--accel", type=float, metavar="A", help="acceleration limit, m/s^2 (default: first order)"
    )
    p.add_argument(
        "--position-noise",
        type=float,
        default=0.0,
        metavar="M",
        help="hover wander of about M metres around a held position (period ~10 s)",
    )
    p.add_argument("--seed", type=int, help="seeds the loss and wander random generators")
    p.add_argument(
        "--out",
        type=_endpoint,
        action="append",
        default=[],
        help="udpout:HOST:PORT | udpin:HOST:PORT | tcp:HOST:PORT, once (vehicle i adds i, or "
        "10 i for tcp) or once per vehicle; default udpout:127.0.0.1:14540",
    )
    p.add_argument("--param", type=_param, action="append", default=[], help="NAME=VALUE")
    p.add_argument("--loss-in", type=float, default=0.0, help="inbound loss probability")
    p.add_argument("--loss-out", type=float, default=0.0, help="outbound loss probability")
    p.add_argument("--latency", type=float, default=0.0, help="added latency, simulated s")
    p.add_argument("--blackout", type=_interval, help="START,END link blackout, simulated s")
    p.add_argument("--deny", type=int, action="append", default=[], help="MAV_CMD id to deny")
    p.add_argument(
        "--no-heartbeat",
        type=int,
        action="append",
        default=[],
        metavar="SYSID",
        help="this vehicle never sends HEARTBEAT",
    )
    p.add_argument(
        "--position-delay",
        type=float,
        default=0.0,
        metavar="S",
        help="no position estimate for the first S simulated s (a booting EKF)",
    )
    p.add_argument("--nan-position", action="store_true", help="LOCAL_POSITION_NED all NaN")
    p.add_argument("--no-gps-fix", action="store_true", help="GPS_RAW_INT: no fix, 0 satellites")
    p.add_argument(
        "--battery-remaining",
        type=float,
        default=1.0,
        metavar="F",
        help="charge the battery starts with, 0 to 1 (a weak battery: 0.2)",
    )
    p.add_argument(
        "--position-offset",
        type=_offset,
        default=(0.0, 0.0, 0.0),
        metavar="N,E,D",
        help="metres added to every reported position (a forged or glitching fix)",
    )
    p.add_argument(
        "--garbage-global", action="store_true", help="GLOBAL_POSITION_INT lat/lon out of range"
    )
    p.add_argument(
        "--silent", type=int, action="append", default=[], help="MAV_CMD id never executed or ACKed"
    )
    p.add_argument("--stray-acks", action="store_true", help="unsolicited ACCEPTED COMMAND_ACKs")
    p.add_argument(
        "--blackout-on-mode",
        type=_mode_blackout,
        metavar="MODE,S",
        help="a blackout of S simulated s each time the vehicle enters MODE (e.g. OFFBOARD,50)",
    )
    p.add_argument(
        "--signing-key",
        type=read_key_file,
        metavar="FILE",
        help="MAVLink 2 signing key (64 hex digits, or a passphrase hashed with SHA-256)",
    )
    return p


def _fleet(args: argparse.Namespace) -> Fleet:
    outs: list[EndpointSpec] = args.out or [EndpointSpec("udpout", "127.0.0.1", 14540)]
    if len(outs) not in (1, args.count):
        raise ValueError(f"Give --out once or {args.count} times, not {len(outs)} times.")
    faults = [
        Faults(
            loss_in=args.loss_in,
            loss_out=args.loss_out,
            latency_s=args.latency,
            blackout=args.blackout,
            deny_commands=set(args.deny),
            no_heartbeat=sysid in args.no_heartbeat,
            position_delay_s=args.position_delay,
            nan_position=args.nan_position,
            position_offset=args.position_offset,
            garbage_global=args.garbage_global,
            silent_commands=set(args.silent),
            stray_acks=args.stray_acks,
            blackout_on_mode=args.blackout_on_mode,
            no_gps_fix=args.no_gps_fix,
            battery_remaining=args.battery_remaining,
        )
        for sysid in range(1, args.count + 1)
    ]
    common = dict(
        count=args.count,
        autopilot=args.autopilot,
        speedup=args.speedup,
        home=args.home,
        spacing_m=args.spacing,
        faults=faults,
        params=dict(args.param),
        accel_m_s2=args.accel,
        position_noise_m=args.position_noise,
        seed=args.seed,
        signing_key=args.signing_key,
    )
    if len(outs) == 1:
        return Fleet(link=outs[0].kind, host=outs[0].host, base_port=outs[0].port, **common)
    return Fleet(endpoints=[f"{o.kind}:{o.host}:{o.port}" for o in outs], **common)


def _say(text: str) -> None:
    """Print a line; once the reader of stdout has gone (``coopnav-mock | head -3``), the
    rest goes nowhere and the vehicles fly on."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


class _Stop(Exception):
    """A stop signal arrived (SIGINT or SIGTERM)."""


def _raise_stop(signum: int, _frame: object) -> None:
    raise _Stop(signal.Signals(signum).name)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the fleet until SIGINT (Ctrl-C) or SIGTERM: 0 on a clean stop, 2 on bad arguments,
    1 on a taken port or an internal failure."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        fleet = _fleet(args)
    except ValueError as exc:
        parser.error(str(exc))
    # Installed explicitly: a background job of a non-interactive shell starts with SIGINT
    # ignored, and SIGTERM would end the process without stopping the fleet.
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _raise_stop)
    try:
        try:
            fleet.start()
        except OSError as exc:
            reason = exc.strerror or exc
            print(f"coopnav-mock: cannot open a vehicle link: {reason}.", file=sys.stderr)
            return 1
        _say(
            f"{args.count} {args.autopilot} mock vehicle(s) at speedup {args.speedup:g};"
            " Ctrl-C or SIGTERM stops."
        )
        for vehicle, url, mavsdk_url in zip(
            fleet.vehicles, fleet.client_urls, fleet.mavsdk_urls, strict=True
        ):
            _say(f"  sysid {vehicle.sysid}: pymavlink {url}   MAVSDK {mavsdk_url}")
        _say(LOOPBACK_NOTE + (" Signing on." if args.signing_key else ""))
        fleet.wait()
    except _Stop as stop:
        _say(f"coopnav-mock: {stop}: stopping the vehicles.")
    finally:
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, signal.SIG_IGN)  # the stop below is not interrupted again
    try:
        fleet.stop()
    except RuntimeError as exc:
        print(
            f"coopnav-mock: the fleet stopped on an internal error: {exc.__cause__!r}.",
            file=sys.stderr,
        )
        return 1
    _say("coopnav-mock: stopped.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
