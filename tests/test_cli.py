"""The ``coopnav`` command as a whole: one module per subcommand built only when asked for,
what start-up imports, logging with ``-v`` / ``-q``, and what a new user is told (a flag a
config rejects, a resumed sweep, the MAVSDK speedup cap, pymavlink's retry chatter)."""

from __future__ import annotations

import logging
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from coopnav_mav.cli import COMMANDS, main
from coopnav_mav.cli.log import setup_logging
from coopnav_mav.mavlink.link import MavlinkLink

ROOT = Path(__file__).resolve().parent.parent
THESIS = ROOT / "mission_configs" / "thesis"
COMPLEX = str(THESIS / "complex_01.toml")
HEAVY = ("numpy", "scipy", "matplotlib", "networkx", "pymavlink", "mavsdk", "PIL", "tqdm")


@pytest.fixture(autouse=True)
def default_logging() -> Iterator[None]:
    """Leave the log level as a plain ``coopnav`` sets it, whatever ``-v`` a test gave."""
    yield
    setup_logging()


def imported_after(code: str) -> set[str]:
    """Top-level module names (and ``coopnav_mav`` modules) a fresh interpreter has
    imported after running ``code``."""
    probe = (
        f"import sys\n{code}\n"
        "print(' '.join(sorted({m.split('.')[0] for m in sys.modules}"
        " | {m for m in sys.modules if m.startswith('coopnav_mav')})))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return set(proc.stdout.strip().splitlines()[-1].split())


def test_help_lists_every_command_and_imports_no_subcommand_or_heavy_library() -> None:
    seen = imported_after(
        "from coopnav_mav.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass"
    )
    assert not seen & set(HEAVY)
    assert not {m for m in seen if m.startswith("coopnav_mav.")} - {
        "coopnav_mav.cli",
        "coopnav_mav.errors",
    }
    out = subprocess.run(
        [sys.executable, "-m", "coopnav_mav.cli", "--help"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for name in COMMANDS:
        assert f"    {name} " in out


def test_sim_of_a_small_map_imports_only_numpy() -> None:
    seen = imported_after(f"from coopnav_mav.cli import main\nmain(['sim', {COMPLEX!r}])")
    assert "numpy" in seen
    assert not seen & {"scipy", "matplotlib", "networkx", "pymavlink", "mavsdk", "PIL", "tqdm"}


def test_library_modules_never_import_the_cli() -> None:
    seen = imported_after(
        "import coopnav_mav.sweep, coopnav_mav.generate, coopnav_mav.families, "
        "coopnav_mav.importers, coopnav_mav.plotting.missions, coopnav_mav.plotting.sweeps, "
        "coopnav_mav.mission.run, coopnav_mav.mission.connect, coopnav_mav.mission.mocks, "
        "coopnav_mav.mission.exits, coopnav_mav.mission.report"
    )
    assert not {m for m in seen if m.startswith("coopnav_mav.cli")}


@pytest.mark.parametrize("name", COMMANDS)
def test_every_subcommand_has_its_own_help(name: str, capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([name, "--help"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: coopnav {name} ")


def test_a_flag_the_config_rejects_is_named_as_the_flag(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    config = tmp_path / "leash.toml"
    config.write_text(
        "[map]\nwidth = 16\nheight = 16\n[mission]\nstart = [1, 1]\n"
        "target = [16, 16]\nradius = 5\n[vehicles.high]\nmax_lead_cells = 3\n"
    )
    for argv in (["sim", str(config)], ["pois", str(config), "--at", "1,1"]):
        assert main([*argv, "--radius", "2"]) == 2
        out, err = capsys.readouterr()
        assert out == ""
        assert err.startswith(
            f"coopnav: error: --radius 2 does not fit {config}: "
            "[vehicles.high] max_lead_cells 3 must be at most"
        )
        assert err.count("\n") == 1


def test_a_resumed_sweep_says_what_ran_and_what_was_already_there(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "s.csv"
    sweep = ["sweep", COMPLEX, "--jobs", "1", "--quiet", "--out", str(out), "--radius"]
    assert main([*sweep, "3"]) == 0
    assert capsys.readouterr().out.startswith("1 runs (1 reached the target) in ")
    assert main([*sweep, "3,4"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("2 runs (2 reached the target): 1 ran in ")
    assert first.endswith(f" s, 1 was already in {out}")
    assert main([*sweep, "3,4"]) == 0
    assert capsys.readouterr().out.strip() == (
        f"all 2 runs were already in {out}, so nothing ran (2 reached the target)"
    )


def test_the_mavsdk_speedup_cap_is_said_once_and_quiet_hides_it(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    # A missing signing key stops the run right after the bundled mocks start.
    argv = [
        "run",
        str(THESIS / "simple_example.toml"),
        "--backend",
        "mavsdk",
        "--signing-key",
        str(tmp_path / "missing.key"),
        "--log-dir",
        str(tmp_path / "r"),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0] == (
        "coopnav: warning: the bundled mocks fly at speedup 5, not 50: the "
        "MAVSDK backend streams its setpoints at 20 Hz of wall time, too slowly "
        "for faster mocks"
    )
    assert len(err) == 2 and err[1].startswith("coopnav: error: signing key ")
    assert main(["-q", *argv]) == 2
    assert capsys.readouterr().err.splitlines() == err[1:]
    assert main([*argv, "--speedup", "5"]) == 2
    assert capsys.readouterr().err.splitlines() == err[1:]


def closed_tcp_port() -> int:
    """A loopback TCP port nothing listens on (just freed)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_pymavlink_retry_chatter_stays_off_the_terminal_unless_verbose(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    url = f"tcp:127.0.0.1:{closed_tcp_port()}"
    argv = [
        "run",
        str(THESIS / "simple_example.toml"),
        "--low",
        url,
        "--high",
        url,
        "--log-dir",
        str(tmp_path / "r"),
    ]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == [
        f"coopnav: error: cannot open {url} for the low vehicle: "
        "Connection refused (is another ground station using it?)"
    ]
    assert main(["-v", *argv]) == 2
    out, verbose = capsys.readouterr()
    assert out == ""
    retries = verbose.splitlines()[:-1]
    assert retries and all(
        line == "coopnav: info: [Errno 111] Connection refused sleeping" for line in retries
    )
    assert verbose.splitlines()[-1] == err.strip()


def test_the_link_logs_a_frame_it_drops(caplog: pytest.LogCaptureFixture) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    caplog.set_level(logging.DEBUG, logger="coopnav_mav.mavlink")
    link = MavlinkLink(f"udpin:127.0.0.1:{port}", heartbeat=False)
    with link, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vehicle:
        # A HEARTBEAT frame (MAVLink 2) with a wrong checksum.
        frame = bytes([0xFD, 9, 0, 0, 0, 1, 1, 0, 0, 0]) + bytes(9) + b"\x00\x00"

        def dropped() -> bool:
            return any("that does not parse" in r.getMessage() for r in caplog.records)

        for _ in range(50):  # one datagram may be lost before the reader binds; resend
            vehicle.sendto(frame, ("127.0.0.1", port))
            if link.wait_for(dropped, 0.1):
                break
    assert dropped()
    record = next(r for r in caplog.records if "that does not parse" in r.getMessage())
    assert record.levelno == logging.DEBUG
    assert record.getMessage().startswith(f"udpin:127.0.0.1:{port}: dropped a frame from ")
