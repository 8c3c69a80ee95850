"""Issue 22, case by case: every input a user can give is answered in one sentence with
exit status 2 (or made to work), in bounded time, and no output replaces a file the
command reads."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image
from simulated_log import simulated_log, write_log
from test_config import GOOD, THESIS, write
from test_inputs import refused

from coopnav_mav.cli import main
from coopnav_mav.config import load_config
from mock_vehicles import free_udp_port_block
from mock_vehicles.cli import main as mock_main

MOCK_CLI = Path(sys.executable).parent / "coopnav-mock"


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def with_tables(tmp_path: Path, extra: str, name: str = "m.toml") -> Path:
    """GOOD with ``extra`` TOML tables appended."""
    return write(tmp_path, GOOD + extra, name)


# --- tracebacks --------------------------------------------------------------------


@pytest.mark.parametrize("device", ["/dev/ttyUSB0", "COM3", "/dev/ttyUSB0,115200"])
def test_a_serial_device_that_is_not_there_is_one_sentence(tmp_path, capsys, device):
    cfg = with_tables(tmp_path, "")
    argv = ["run", str(cfg), "--low", device, "--high", device, "--log-dir", str(tmp_path)]
    message = refused(argv, capsys)
    assert message.startswith(f"cannot open {device} for the low vehicle: No such file")
    assert "is the radio plugged in" in message


def test_a_baud_rate_no_port_offers_names_the_flag(tmp_path, capsys):
    cfg = with_tables(tmp_path, "")
    argv = ["run", str(cfg), "--low", "/dev/ttyUSB0,1234", "--high", "COM3"]
    assert refused(argv, capsys).startswith("--low: connection URL '/dev/ttyUSB0,1234' names baud")


def test_a_home_at_a_pole_is_refused_before_anything_flies(tmp_path, capsys):
    cfg = with_tables(tmp_path, "\n[world]\nhome = [90, 0, 0]\n")
    t0 = time.monotonic()
    message = refused(["run", str(cfg), "--log-dir", str(tmp_path / "runs")], capsys)
    assert message.startswith(f"{cfg}: [world] home latitude must be a finite number >= -89")
    assert time.monotonic() - t0 < 5 and not (tmp_path / "runs").exists()


def test_the_mock_cli_refuses_a_home_at_a_pole(capsys):
    with pytest.raises(SystemExit) as exit_:
        mock_main(["--home", "90,0,0"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.startswith("coopnav-mock: Home must be LAT,LON,ALT")


@pytest.mark.parametrize(
    ("autopilot", "param"), [("px4", "MPC_XY_VEL_MAX = 0.001"), ("ardupilot", "WPNAV_SPEED = 0.1")]
)
def test_a_speed_the_mocks_parameter_table_refuses_names_the_field(
    tmp_path, capsys, autopilot, param
):
    extra = f'\n[world]\nspeed_m_s = 0.001\n[vehicles]\nautopilot = "{autopilot}"\n'
    cfg = with_tables(tmp_path, extra)
    message = refused(["run", str(cfg), "--log-dir", str(tmp_path / "runs")], capsys)
    assert message.startswith(
        f"{cfg}: [world] speed_m_s 0.001 is outside what the bundled {autopilot} mock "
        f"vehicles take: {param} is out of its range"
    )
    (log,) = (tmp_path / "runs").glob("*/mission.jsonl")  # the run's log says why
    assert json.loads(log.read_text().splitlines()[-1])["reason"] == message


def test_a_config_nested_too_deeply_is_one_sentence(tmp_path, capsys):
    cfg = write(tmp_path, "a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    assert (
        refused(["sim", str(cfg)], capsys)
        == f"{cfg}: nests its lists or tables too deeply to be read"
    )


def test_a_mission_log_nested_too_deeply_is_one_sentence(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    log = write_log(run / "mission.jsonl", simulated_log(load_config(write(tmp_path, GOOD))))
    with log.open("a") as f:
        f.write("[" * 100_000 + "]" * 100_000 + "\n{}\n")
    assert "nests its lists or tables too deeply to be read" in refused(
        ["report", str(run)], capsys
    )


@pytest.mark.parametrize("address", ["garbage", "tcp://h:70000", "http://h:8786", "h:"])
def test_a_scheduler_that_is_not_an_address_is_one_sentence(tmp_path, capsys, address):
    out = tmp_path / "s.csv"
    argv = ["sweep", str(write(tmp_path, GOOD)), "--radius", "3", "--scheduler", address]
    message = refused([*argv, "--out", str(out)], capsys)
    assert message.startswith(f"--scheduler {address!r} is not a scheduler address")
    assert not out.exists()


def test_the_mock_cli_refuses_a_port_above_65535(capsys):
    with pytest.raises(SystemExit) as exit_:
        mock_main(["--out", "udpin:127.0.0.1:70000"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "names port 70000; ports are 1..65535" in err


def test_the_mock_cli_flies_on_when_its_reader_leaves():
    """``coopnav-mock | head -3``: the reader closes the pipe; no BrokenPipeError, and the
    mocks stop cleanly on SIGINT."""
    read, write_end = os.pipe()
    port = free_udp_port_block(2)
    with subprocess.Popen(
        [str(MOCK_CLI), "--out", f"udpout:127.0.0.1:{port}"],
        stdout=write_end,
        stderr=subprocess.PIPE,
        text=True,
    ) as proc:
        os.close(write_end)
        with os.fdopen(read) as reader:
            assert reader.readline().startswith("2 px4 mock vehicle(s)")
        # Whichever line comes next (the URLs, or the one saying it stops) meets a closed
        # pipe; the signal handlers are in place, since the first line was printed.
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0 and err == ""


@pytest.mark.parametrize(
    "argv",
    [
        ["sim", "n" * 300 + ".toml"],
        ["report", "n" * 300],
        ["sweep", "CFG", "--radius", "3", "--out", "n" * 300 + ".csv"],
        ["plot", "CFG", "--out", "n" * 300 + ".png"],
        ["generate", "simple", "--seed", "1", "--out", "n" * 300],
    ],
)
def test_a_path_the_os_refuses_is_one_sentence_naming_it(tmp_path, capsys, argv):
    cfg = str(write(tmp_path, GOOD))
    message = refused([cfg if a == "CFG" else a for a in argv], capsys)
    assert message.endswith(": File name too long") and "n" * 300 in message


@pytest.mark.parametrize(
    "argv",
    [
        ["generate", "simple", "--seed", "1", "--out", ""],
        ["sweep", "CFG", "--radius", "3", "--out", " "],
        ["plot", "CFG", "--out", ""],
        ["report", "RUN", "--kml", ""],
        ["import", "CFG", "--out", ""],
    ],
)
def test_an_empty_output_flag_is_refused_not_taken_for_the_current_folder(
    tmp_path, capsys, monkeypatch, argv
):
    monkeypatch.chdir(tmp_path)  # where an empty --out would have written
    cfg = str(write(tmp_path, GOOD))
    with pytest.raises(SystemExit) as exit_:
        main([{"CFG": cfg, "RUN": str(tmp_path)}.get(a, a) for a in argv])
    assert exit_.value.code == 2
    assert (
        capsys.readouterr()
        .err.splitlines()[-1]
        .endswith(": is empty; name a file (or a folder) to write")
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.toml"]


# --- hangs and wrong outcomes ---------------------------------------------------------


@pytest.mark.parametrize("timeout", ["nan", "-1", "inf", "0"])
def test_a_signing_timeout_out_of_range_names_the_flag(tmp_path, capsys, timeout):
    key = write(tmp_path, "passphrase\n", "k.key")
    argv = ["signing", "setup", "udpin:127.0.0.1:14550", "--key", str(key), "--timeout", timeout]
    t0 = time.monotonic()
    assert refused(argv, capsys).startswith("--timeout must be a finite number > 0")
    assert time.monotonic() - t0 < 5


@pytest.mark.parametrize("key", ["link_loss_timeout_s", "telemetry_timeout_s"])
def test_a_liveness_timeout_shorter_than_two_heartbeats_is_refused_at_once(tmp_path, capsys, key):
    cfg = with_tables(tmp_path, f"\n[ground_station]\n{key} = 1e-9\n")
    t0 = time.monotonic()
    message = refused(["run", str(cfg), "--log-dir", str(tmp_path)], capsys)
    assert message == (
        f"{cfg}: [ground_station] {key} 1e-09 is shorter than 2 heartbeat periods of the "
        "vehicles (0.04 s at speedup 50), so every healthy link would count as lost"
    )
    assert time.monotonic() - t0 < 5


@pytest.mark.parametrize("kind", ["uniform", "rects", "simple", "boxes", "maze", "city"])
def test_a_map_size_over_the_limit_is_refused_before_drawing(tmp_path, capsys, kind):
    t0 = time.monotonic()
    argv = ["generate", kind, "--seed", "1", "--size", "2000", "--out", str(tmp_path / "g")]
    assert refused(argv, capsys) == (
        "--size must be an integer >= 1 and <= 1024 (maps are at most 1024 x 1024 cells), not 2000"
    )
    assert time.monotonic() - t0 < 2 and not (tmp_path / "g").exists()


# --- files lost -------------------------------------------------------------------------


def test_import_never_writes_over_its_own_image(tmp_path, capsys):
    image = tmp_path / "occ.png"
    Image.new("L", (8, 8), 255).save(image)
    before = digest(image)
    for out in (image, tmp_path / "sub" / ".." / "occ.png"):
        message = refused(["import", str(image), "--out", str(out)], capsys)
        assert message == (
            f"--out {out} is the map SOURCE, which this command reads; name another file so "
            "that it is not replaced"
        )
    assert digest(image) == before


def test_report_never_writes_over_the_logs_of_its_run(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    log = write_log(run / "mission.jsonl", simulated_log(load_config(write(tmp_path, GOOD))))
    before = digest(log)
    for flag in ("--kml", "--geojson", "--plan"):
        message = refused(["report", str(run), flag, str(log)], capsys)
        assert message.startswith(f"{flag} {log} lies in RUN_DIR {run} among the .jsonl/.tlog")
    assert digest(log) == before
    assert main(["report", str(run)]) == 0  # the run still reads


def test_no_output_names_the_config_or_another_output(tmp_path, capsys):
    cfg = write(tmp_path, GOOD)
    before = digest(cfg)
    message = refused(["sweep", str(cfg), "--radius", "3", "--out", str(cfg)], capsys)
    assert message.startswith(f"--out {cfg} is the config {cfg}, which this command reads")
    out = tmp_path / "a.png"
    message = refused(["plot", str(cfg), "--out", str(out), "--animate", str(out)], capsys)
    assert message == f"--out and --animate both name {out}; name two files"
    assert digest(cfg) == before


def test_a_resumed_sweep_reruns_the_row_a_killed_sweep_cut_off(tmp_path, capsys):
    configs = [str(THESIS / "fig3_1.toml"), str(THESIS / "simple_example.toml")]
    fresh, resumed = tmp_path / "fresh.csv", tmp_path / "resumed.csv"
    assert main(["sweep", *configs, "--radius", "3:5", "--out", str(fresh), "--quiet"]) == 0
    text = fresh.read_text()
    cut = text[: text.rindex(",", 0, len(text) - 1)]  # the last row, without its last field
    resumed.write_text(cut)
    capsys.readouterr()
    assert main(["sweep", *configs, "--radius", "3:5", "--out", str(resumed), "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert "1 ran" in out and "5 were already in" in out
    assert (
        err
        == f"coopnav: warning: {resumed}: its last row was cut off (a killed sweep?); it runs again\n"
    )
    assert resumed.read_text() == text


def test_a_resumed_sweep_refuses_a_row_no_sweep_wrote(tmp_path, capsys):
    cfg = str(THESIS / "fig3_1.toml")
    out = tmp_path / "s.csv"
    assert main(["sweep", cfg, "--radius", "3:4", "--out", str(out), "--quiet"]) == 0
    lines = out.read_text().splitlines(keepends=True)
    lines[1] = lines[1].replace(",known,", ",sideways,")
    out.write_text("".join(lines))
    before = digest(out)
    capsys.readouterr()
    message = refused(["sweep", cfg, "--radius", "3:4", "--out", str(out)], capsys)
    assert message.startswith(f"{out} line 2 is not a row a sweep wrote (its graph 'sideways'")
    assert digest(out) == before


# --- made to work -----------------------------------------------------------------------


@pytest.mark.integration
@pytest.mark.timeout(120)
def test_a_mission_flies_near_a_pole_and_across_the_antimeridian(tmp_path, capsys):
    cfg = write(
        tmp_path, (THESIS / "simple_example.toml").read_text() + "\n[world]\nhome = [89, 180, 0]\n"
    )
    assert main(["run", str(cfg), "--log-dir", str(tmp_path), "--json"]) == 0
    assert '"reached": true' in capsys.readouterr().out
