"""Run MAVSDK-Python's official examples against the mock vehicles; print a result table.

Each example runs unmodified but for its connection URL, with the Python interpreter given
(one that has the MAVSDK package to test: 3.x gRPC or 4.x native), against a fresh
`coopnav-mock` vehicle of each personality, with a timeout:

    .venv/bin/python benchmarks/official_examples.py --examples DIR --python PY \\
        [--autopilot px4 ardupilot] [--speedup 1] [--timeout 120] [--home LAT,LON,ALT] [NAME ...]

DIR is a folder of example scripts (e.g. the `examples/` of MAVSDK-Python or the
`py/mavsdk/examples/` of MAVSDK, checked out anywhere outside this repository); it is copied
to a temporary folder and the copies are run there (examples read files beside them). A URL
literal such as "udpin://0.0.0.0:14540" is replaced by the mock's; an example that reads its
URL from the command line gets it as its first argument (plus ARGUMENTS below). Results:
`ok` (exit 0), `runs` (still running at the timeout with no traceback: the examples that
stream forever), or `FAIL` with the last line of the traceback or output. Both personalities
start at PX4 SITL's home by default, because the examples hard-code points near it (goto,
do_orbit, mission, geofence); ArduPilot SITL starts anywhere with `-L`, so does the mock with
`--home`. Nothing here is part of the test suite: it needs the examples and the MAVSDK
packages.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

# The examples issue 11 lists, where they exist (MAVSDK-Python 3.x names; 4.x has fewer).
DEFAULT_EXAMPLES = (
    "takeoff_and_land",
    "telemetry",
    "telemetry_flight_mode",
    "telemetry_is_armed_is_in_air",
    "firmware_version",
    "offboard_position_ned",
    "offboard_velocity_body",
    "offboard_velocity_ned",
    "offboard_position_velocity_ned",
    "offboard_attitude",
    "goto",
    "do_orbit",
    "mission",
    "mission_raw",
    "mission_import",
    "geofence",
    "all_params",
    "params",
    "failure_injection",
    "follow_me_example",
    "highres_imu",
    "calibration",
    "manual_control",
)
ARGUMENTS = {"params": ["get_all"]}  # after the URL, for examples that read it from argv
STREAMING = {  # examples that print telemetry until stopped: a short budget is enough
    "telemetry",
    "telemetry_flight_mode",
    "telemetry_is_armed_is_in_air",
    "highres_imu",
}
STREAMING_TIMEOUT_S = 20.0
URL_LITERAL = re.compile(r"""(["'])(?:udpin|udpout|udp|tcpin|tcpout|tcp|serial)://[^"']*\1""")
MOCK = Path(sys.executable).with_name("coopnav-mock")
PX4_SITL_HOME = "47.397742,8.545594,488.0"


@dataclass(frozen=True)
class Result:
    """One example's run against one personality."""

    example: str
    autopilot: str
    outcome: str  # ok, runs, FAIL
    detail: str
    seconds: float


def free_udp_port() -> int:
    """A UDP port free on 127.0.0.1 right now."""
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def prepare(source: Path, url: str) -> tuple[list[str], bool]:
    """Rewrite the URL literals of the copied example `source` in place; its extra command
    line (the URL first if it reads one from argv) and whether it had a URL at all."""
    text = source.read_text()
    rewritten, count = URL_LITERAL.subn(lambda m: f"{m.group(1)}{url}{m.group(1)}", text)
    source.write_text(rewritten)
    if "sys.argv[1]" in text:
        return [url, *ARGUMENTS.get(source.stem, [])], True
    return [], count > 0


def last_words(output: str) -> str:
    """The line that best says how a run ended: the exception, else the last output line."""
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    errors = [line for line in lines if re.match(r"^[\w.]+(Error|Exception)\b", line)]
    chosen = errors[-1] if errors else (lines[-1] if lines else "(no output)")
    return chosen if len(chosen) <= 90 else chosen[:87] + "..."


def run_one(
    folder: Path, name: str, python: str, autopilot: str, mock_args: list[str], timeout: float
) -> Result:
    """Start a mock, run example `name` from `folder` against it, stop both; the result."""
    port = free_udp_port()
    args, has_url = prepare(folder / f"{name}.py", f"udpin://127.0.0.1:{port}")
    if not has_url:
        return Result(name, autopilot, "FAIL", "no connection URL to rewrite", 0.0)
    mock = subprocess.Popen(
        [
            str(MOCK),
            "--count",
            "1",
            "--autopilot",
            autopilot,
            *mock_args,
            "--out",
            f"udpout:127.0.0.1:{port}",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    started = time.monotonic()
    try:
        assert mock.stdout is not None
        for _ in range(2):  # its URL lines: it is up
            mock.stdout.readline()
        example = subprocess.Popen(
            [python, "-u", f"{name}.py", *args],
            cwd=folder,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        budget = STREAMING_TIMEOUT_S if name in STREAMING else timeout
        try:
            output, _ = example.communicate(timeout=budget)
            code: int | None = example.returncode
        except subprocess.TimeoutExpired:
            os.killpg(example.pid, signal.SIGKILL)  # the example and its mavsdk_server
            output, _ = example.communicate()
            code = None
    finally:
        mock.send_signal(signal.SIGINT)
        try:
            mock.wait(10)
        except subprocess.TimeoutExpired:
            mock.kill()
            mock.wait()
    seconds = time.monotonic() - started
    traceback = "Traceback (most recent call last)" in output
    if code == 0 and not traceback:
        outcome = "ok"
    elif code is None and not traceback:
        outcome = "runs"
    else:
        outcome = "FAIL"
    return Result(name, autopilot, outcome, last_words(output), seconds)


def main(argv: list[str] | None = None) -> int:
    """Run the examples and print the table; 2 on bad arguments."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=Path, required=True, help="folder of example .py")
    parser.add_argument("--python", required=True, help="interpreter with the MAVSDK package")
    parser.add_argument(
        "--autopilot",
        nargs="+",
        choices=("px4", "ardupilot"),
        default=["px4", "ardupilot"],
        help="personalities (put the example names before this option)",
    )
    parser.add_argument("--speedup", type=float, default=1.0)
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per example")
    parser.add_argument("--home", default=PX4_SITL_HOME, help="the mock's home LAT,LON,ALT")
    parser.add_argument("names", nargs="*", help="examples to run (default: issue 11's list)")
    options = parser.parse_args(argv)
    if not options.examples.is_dir():
        print(f"official_examples: {options.examples} is not a folder.", file=sys.stderr)
        return 2
    found = shutil.which(options.python)
    if found is None:
        print(f"official_examples: no interpreter {options.python}.", file=sys.stderr)
        return 2
    options.python = os.path.abspath(found)  # the examples run in their own folder
    names = options.names or [
        n for n in DEFAULT_EXAMPLES if (options.examples / f"{n}.py").is_file()
    ]
    version = (
        subprocess.run(
            [options.python, "-c", "import importlib.metadata as m; print(m.version('mavsdk'))"],
            capture_output=True,
            text=True,
            check=False,
        ).stdout.strip()
        or "unknown"
    )
    print(
        f"mavsdk {version}, speedup {options.speedup:g}, timeout {options.timeout:g} s, "
        f"home {options.home}"
    )
    mock_args = ["--speedup", str(options.speedup), "--home", options.home]
    print("| example | autopilot | result | s | last words |")
    print("|---|---|---|---|---|")
    for name in names:
        for autopilot in options.autopilot:
            with tempfile.TemporaryDirectory() as tmp:
                folder = Path(tmp) / "examples"
                shutil.copytree(options.examples, folder)
                r = run_one(folder, name, options.python, autopilot, mock_args, options.timeout)
            detail = r.detail.replace("|", "/")
            print(
                f"| {r.example} | {r.autopilot} | {r.outcome} | {r.seconds:.0f} | {detail} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
