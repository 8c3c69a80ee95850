"""Property: every subcommand, driven with generated bad flags, values and files, answers
within bounded time without a traceback (a ``UserError`` sentence, an argparse usage error,
or success), and leaves every file it reads as it was.

The commands run in-process (``coopnav_mav.cli.main``); ``coopnav view`` serves until
Ctrl-C, so it is left to its own tests. Flights and heartbeat waits are kept short by the
generated values (URLs to closed UDP ports and absent serial devices, a 0.2 s heartbeat
timeout in the configs; a refused TCP URL retries for seconds and has its own test)."""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from PIL import Image
from simulated_log import simulated_log, write_log
from test_config import GOOD

from coopnav_mav.cli import main
from coopnav_mav.config import load_config

FAST = "\n[ground_station]\nheartbeat_timeout_s = 0.2\npreflight_timeout_s = 0.5\n"
EXAMPLES = "COOPNAV_PROPERTY_EXAMPLES"
"""Set it (say to 200) to search longer than the suite's 12 examples a command."""
SECONDS_PER_CALL = 20.0
"""A command that takes longer than this hangs (the slowest legitimate call here is a
sweep or a GIF of an 8 x 6 map: about a second)."""

NUMBERS = ["nan", "inf", "-inf", "-1", "0", "1", "3", "1e309", "1e-9", "70000", "2000", "2.5"]
WORDS = ["", "x", "3:1", "3:16:0", "1,2", "1,,2", "-3", "known", "thesis", "a" * 300, "é"]
BAD = st.one_of(
    st.sampled_from(NUMBERS + WORDS),
    st.integers(-(10**12), 10**12).map(str),
    st.floats().map(repr),
    st.text(st.characters(blacklist_categories=["Cs"]), max_size=12),
)
"""Values a careless user types: numbers out of range, not numbers, odd text."""
LONG = "n" * 300
"""A file name longer than the OS takes (ENAMETOOLONG)."""
URLS = st.sampled_from(
    [
        "udpin:127.0.0.1:1",
        "udpin:127.0.0.1:70000",
        "/dev/ttyUSB0",
        "/dev/null",
        "COM3",
        "COM3,57601",
        "serial:///dev/ttyS99:57600",
        "http://x:1",
        "garbage",
    ]
)


class Workspace:
    """A fresh folder of files a careless user would hand the commands."""

    def __init__(self, root: Path, mutated: str) -> None:
        self.root = root
        self.good = root / "good.toml"
        self.good.write_text(GOOD + FAST)
        self.bad = root / "bad.toml"
        self.bad.write_text(mutated)
        self.image = root / "occ.png"
        Image.new("L", (6, 5), 255).save(self.image)
        self.movingai = root / "m.map"
        self.movingai.write_text("type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
        self.scen = root / "m.scen"
        self.scen.write_text("version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t5.0\n")
        self.key = root / "k.key"
        self.key.write_text("a passphrase\n")
        self.run = root / "run"
        self.run.mkdir()
        write_log(self.run / "mission.jsonl", simulated_log(load_config(self.good)))
        self.junk_run = root / "junk"
        self.junk_run.mkdir()
        (self.junk_run / "mission.jsonl").write_bytes(b"\x00\xff{not json\n")

    def files(self) -> list[Path]:
        return [self.good, self.bad, self.image, self.movingai, self.scen, self.key]

    def outputs(self) -> list[str]:
        r = self.root
        return [
            str(p)
            for p in (
                r / "out.png",
                r / "out.csv",
                r / "out.gif",
                r / "new" / "x.kml",
                r / "x.geojson",
                r / "x.plan",
                r / "gen",
                self.good,
                self.image,
                self.run / "mission.jsonl",
                self.run,
                r,
            )
        ] + ["/proc/version", "", LONG + ".png", str(r / LONG / "x.csv")]


def mutations() -> st.SearchStrategy[str]:
    """GOOD with one value replaced, cut short, or with a line of junk added."""
    values = ["nan", "inf", "-1", "0", "1e309", '"x"', "[]", "{}", "[1, 2, 3]", "true", "9" * 40]
    lines = GOOD.strip().splitlines()

    @st.composite
    def mutate(draw: st.DrawFn) -> str:
        kind = draw(st.sampled_from(["value", "cut", "junk", "table"]))
        if kind == "cut":
            text = GOOD + FAST
            return text[: draw(st.integers(0, len(text)))]
        if kind == "junk":
            return GOOD + draw(st.text(max_size=30)) + "\n"
        if kind == "table":
            table = draw(st.sampled_from(["world", "ground_station", "vehicles.low", "weights"]))
            key = draw(
                st.sampled_from(
                    [
                        *("home", "speed_m_s", "link_loss_timeout_s", "url", "speedup"),
                        *("free", "cell_size_m", "sysid", "backend", "altitude_m"),
                    ]
                )
            )
            return GOOD + f"\n[{table}]\n{key} = {draw(st.sampled_from([*values, '[90, 0, 0]']))}\n"
        i = draw(st.integers(0, len(lines) - 1))
        if "=" in lines[i]:
            key = lines[i].split("=")[0]
            lines_ = [*lines]
            lines_[i] = f"{key}= {draw(st.sampled_from(values))}"
            return "\n".join(lines_) + "\n"
        return GOOD

    return mutate()


Argv = Callable[[st.DrawFn, Workspace], list[str]]


def flags(draw: st.DrawFn, options: dict[str, st.SearchStrategy[str] | None]) -> list[str]:
    """A random subset of ``options`` (flag -> its values; None: a switch), in random order."""
    chosen = draw(st.lists(st.sampled_from(sorted(options)), unique=True, max_size=4))
    argv: list[str] = []
    for flag in chosen:
        values = options[flag]
        argv += [flag] if values is None else [flag, draw(values)]
    return argv


def config(draw: st.DrawFn, ws: Workspace) -> str:
    return draw(
        st.sampled_from([str(ws.good), str(ws.bad), str(ws.image), str(ws.run), "nope", LONG])
    )


def mission_flags(ws: Workspace) -> dict[str, st.SearchStrategy[str] | None]:
    return {
        "--radius": BAD,
        "--free-space-threshold": BAD,
        "--graph": st.sampled_from(["known", "true-map", "x"]),
        "--planner": st.sampled_from(["thesis", "dstar-lite", "nope"]),
        "--json": None,
    }


def out(ws: Workspace) -> st.SearchStrategy[str]:
    return st.sampled_from(ws.outputs())


COMMANDS: dict[str, Argv] = {
    "sim": lambda d, ws: ["sim", config(d, ws), *flags(d, mission_flags(ws))],
    "pois": lambda d, ws: [
        "pois",
        config(d, ws),
        "--at",
        d(st.sampled_from(["1,1", "0,0", "9,9", "x", "1,1,1", "-1,2", "8,6"])),
        *flags(d, mission_flags(ws)),
    ],
    "plot": lambda d, ws: [
        "plot",
        config(d, ws),
        "--out",
        d(out(ws)),
        *flags(d, {"--step": BAD, "--compare": BAD, "--animate": out(ws), "--radius": BAD}),
    ],
    "sweep": lambda d, ws: [
        "sweep",
        config(d, ws),
        "--radius",
        d(BAD),
        "--out",
        d(out(ws)),
        "--quiet",
        *flags(
            d,
            {
                "--jobs": st.sampled_from(["0", "1", "2", "-1", "x", "300"]),
                "--max-steps": BAD,
                "--planner": BAD,
                "--graph": BAD,
                "--free-space-threshold": BAD,
                "--scheduler": st.sampled_from(["garbage", "tcp://h:70000", ":1", "tcp://"]),
                "--plot": out(ws),
                "--timing": None,
            },
        ),
    ],
    "generate": lambda d, ws: [
        "generate",
        d(st.sampled_from(["simple", "rects", "boxes", "uniform", "maze", "city"])),
        "--seed",
        d(st.sampled_from(["1", "-5", "x", "99999999999999999999"])),
        "--out",
        d(out(ws)),
        *flags(
            d,
            {
                "--size": st.sampled_from(["0", "1", "2", "3", "-4", "2000", "x", "12"]),
                "--count": st.sampled_from(["0", "-1", "2", "x"]),
            },
        ),
    ],
    "import": lambda d, ws: [
        "import",
        d(st.sampled_from([str(p) for p in ws.files()] + [str(ws.run), "nope.png"])),
        "--out",
        d(out(ws)),
        *flags(
            d,
            {
                "--scen": st.sampled_from([str(ws.scen), str(ws.good), "nope.scen"]),
                "--count": BAD,
                "--threshold": BAD,
                "--cell-px": BAD,
                "--start": st.sampled_from(["1,1", "0,0", "x", "99,99"]),
                "--target": st.sampled_from(["6,5", "7,7", "1,1", "a,b"]),
            },
        ),
    ],
    "report": lambda d, ws: [
        "report",
        d(st.sampled_from([str(ws.run), str(ws.junk_run), str(ws.good), str(ws.root), "nope"])),
        *flags(
            d,
            {"--plot": out(ws), "--kml": out(ws), "--geojson": out(ws), "--plan": out(ws)}
            | {"--json": None},
        ),
    ],
    "run": lambda d, ws: [
        "run",
        config(d, ws),
        "--low",
        d(URLS),
        "--high",
        d(URLS),
        "--log-dir",
        d(st.sampled_from([str(ws.root / "runs"), str(ws.good), "/proc/runs"])),
        *flags(
            d,
            {
                "--speedup": BAD,
                "--gcs-sysid": BAD,
                "--radius": BAD,
                "--autopilot": st.sampled_from(["px4", "ardupilot", "x"]),
                "--signing-key": st.sampled_from([str(ws.key), str(ws.good), "nope"]),
            },
        ),
    ],
    "check": lambda d, ws: [
        "check",
        config(d, ws),
        "--low",
        d(URLS),
        "--high",
        d(URLS),
        *flags(
            d,
            {
                "--speedup": BAD,
                "--radius": BAD,
                "--skip-check": st.sampled_from(["gps", "battery", "compass"]),
                "--signing-key": st.sampled_from([str(ws.key), str(ws.good), "nope"]),
            },
        ),
    ],
    "signing": lambda d, ws: [
        "signing",
        "setup",
        d(URLS),
        "--key",
        d(st.sampled_from([str(ws.key), str(ws.good), str(ws.image), "nope"])),
        "--timeout",
        d(st.sampled_from(["nan", "-1", "0", "inf", "0.05", "x", "1e309", "86401"])),
        *flags(d, {"--sysid": BAD, "--current-key": st.sampled_from([str(ws.key), "nope"])}),
    ],
}


def read_by(argv: list[str], ws: Workspace) -> list[Path]:
    """The workspace files ``argv`` has the command read: every file of the workspace named
    other than as an output flag's value, and every file in a folder so named."""
    outputs = {"--out", "--plot", "--kml", "--geojson", "--plan", "--animate", "--log-dir"}
    named = [Path(a) for i, a in enumerate(argv) if i == 0 or argv[i - 1] not in outputs]
    found: list[Path] = []
    for p in named:
        with contextlib.suppress(OSError):  # a name too long, say: not a file
            if not p.is_absolute() or ws.root not in p.parents:
                continue  # not a workspace file (a flag's value, "", the workspace itself)
            if p.is_file():
                found.append(p)
            elif p.is_dir():
                found += [f for f in p.rglob("*") if f.is_file()]
    return found


@pytest.mark.parametrize("command", sorted(COMMANDS))
@settings(
    max_examples=int(os.environ.get(EXAMPLES, "12")),
    deadline=None,
    phases=[Phase.explicit, Phase.generate],
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data(), mutated=mutations())
def test_any_command_line_is_answered_in_time_without_a_traceback(command, data, mutated):
    with tempfile.TemporaryDirectory() as tmp:
        ws = Workspace(Path(tmp), mutated)
        argv = COMMANDS[command](data.draw, ws)
        inputs = {p: hashlib.sha256(p.read_bytes()).digest() for p in read_by(argv, ws)}
        stdout, stderr = io.StringIO(), io.StringIO()
        t0 = time.monotonic()
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                status = main(argv)
            except SystemExit as exc:  # argparse: a usage error, exit status 2
                status = exc.code if isinstance(exc.code, int) else 2
        took = time.monotonic() - t0
        err = stderr.getvalue()
        assert took < SECONDS_PER_CALL, f"{argv} took {took:.1f} s"
        assert status in (0, 1, 2), (argv, status, err)
        assert "Traceback" not in err, (argv, err)
        if status == 2:
            errors = [line for line in err.splitlines() if "error: " in line]
            assert len(errors) == 1, (argv, err)
        changed = [p for p, h in inputs.items() if hashlib.sha256(p.read_bytes()).digest() != h]
        assert not changed, (argv, changed)
