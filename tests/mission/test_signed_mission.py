"""Signed missions end to end: `coopnav run` with a key flies keyed mocks (both
personalities, both backends) with every frame it sends signed; without the key, or with
another, it stops before take-off with one sentence; `coopnav signing setup` keys a mock."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from flying import CONFIGS, mission, run_argv, with_urls
from pymavlink import mavutil

from coopnav_mav.cli import main
from coopnav_mav.config import ConfigError, load_config
from coopnav_mav.mavlink.signing import is_signed
from coopnav_mav.mission.exits import EXIT_ERROR, RunError
from coopnav_mav.mission.run import run_mission

pytestmark = pytest.mark.integration

PASSPHRASE = "two multirotors, one key"
KEY = hashlib.sha256(PASSPHRASE.encode()).digest()


@pytest.fixture
def key_file(tmp_path: Path) -> Path:
    path = tmp_path / "fleet.key"
    path.write_text(PASSPHRASE + "\n")
    return path


def frames_we_sent(tlog: Path) -> list[bytes]:
    """Every frame of ours (system 255, or MAVSDK's own id) in a tlog."""
    log = mavutil.mavlink_connection(str(tlog))
    frames = []
    while (msg := log.recv_msg()) is not None:
        if msg.get_srcSystem() not in (1, 2):
            frames.append(bytes(msg.get_msgbuf()))
    return frames


@pytest.mark.timeout(120)
@pytest.mark.parametrize(
    ("autopilot", "backend", "speedup"),
    [("px4", "pymavlink", 50.0), ("ardupilot", "pymavlink", 50.0), ("px4", "mavsdk", 5.0)],
)
def test_a_signed_mission_flies_keyed_mocks(fly, key_file, autopilot, backend, speedup):
    config = mission("simple_example", 3, signing_key=str(key_file))
    summary, fleet = fly(config, autopilot, backend, speedup, signing_key=KEY)
    assert summary["reached"]
    assert all(s.rejected == {} for s in fleet.signing)  # nothing of ours was refused
    for role in ("low", "high"):
        sent = frames_we_sent(Path(summary["run_dir"]) / f"{role}.tlog")
        assert sent and all(is_signed(f) for f in sent)
    assert all(v.landed and not v.armed for v in fleet.vehicles)


def _run(fleet, tmp_path: Path, *flags: str) -> int:
    low, high = fleet.client_urls
    return main(
        run_argv(
            CONFIGS / "simple_example.toml", [low, high], tmp_path, *flags, speedup=fleet.speedup
        )
    )


@pytest.mark.timeout(60)
def test_a_keyed_mock_without_the_key_fails_before_take_off(fleet_factory, tmp_path, capsys):
    fleet = fleet_factory(mission("simple_example"), signing_key=KEY)
    assert _run(fleet, tmp_path) == EXIT_ERROR
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "signs its MAVLink messages" in err[0]
    assert "--signing-key" in err[0]
    assert not any(v.arming_history for v in fleet.vehicles)


@pytest.mark.timeout(60)
def test_another_key_fails_before_take_off(fleet_factory, tmp_path):
    other = tmp_path / "other.key"
    other.write_text("not the fleet's passphrase\n")
    config = mission("simple_example", signing_key=str(other), heartbeat_timeout_s=2.0)
    fleet = fleet_factory(config, signing_key=KEY)
    with pytest.raises(RunError) as raised:
        run_mission(
            with_urls(config, fleet.client_urls, "pymavlink"),
            log_dir=tmp_path,
            speedup=fleet.speedup,
        )
    message = str(raised.value)
    assert "\n" not in message and message.startswith("no heartbeat from the low vehicle")
    assert "a bad signature (another key?)" in message
    assert not any(v.arming_history for v in fleet.vehicles)


@pytest.mark.timeout(60)
def test_signing_setup_keys_a_mock_and_checks_it_took(fleet_factory, key_file, capsys):
    fleet = fleet_factory(mission("simple_example"))
    assert main(["signing", "setup", fleet.client_urls[0], "--key", str(key_file)]) == 0
    assert "sysid 1" in capsys.readouterr().out
    assert fleet.signing[0].key == KEY and fleet.signing[1].key is None


@pytest.mark.timeout(60)
def test_signing_setup_over_a_keyed_link_needs_the_current_key(
    fleet_factory, key_file, tmp_path, capsys
):
    fleet = fleet_factory(mission("simple_example"), signing_key=KEY)
    new = tmp_path / "new.key"
    new.write_text("a fresh passphrase\n")
    url = fleet.client_urls[0]
    args = ["signing", "setup", url, "--key", str(new), "--timeout", "2"]
    assert main(args) == 2
    assert "is this a link it trusts" in capsys.readouterr().err
    assert fleet.signing[0].key == KEY
    assert main([*args, "--current-key", str(key_file)]) == 0
    assert fleet.signing[0].key == hashlib.sha256(b"a fresh passphrase").digest()


def test_an_unreadable_key_file_is_one_sentence_before_anything_flies(tmp_path, capsys):
    missing = tmp_path / "nope.key"
    status = main(
        [
            "run",
            str(CONFIGS / "simple_example.toml"),
            "--signing-key",
            str(missing),
            "--log-dir",
            str(tmp_path),
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_ERROR and len(err) == 1
    assert f"signing key {missing} cannot be read" in err[0]


def test_the_config_takes_a_key_file_and_require_signed(tmp_path):
    text = (CONFIGS / "simple_example.toml").read_text()
    good = tmp_path / "good.toml"
    good.write_text(
        text + '\n[ground_station]\nsigning_key = "fleet.key"\nrequire_signed = false\n'
    )
    gs = load_config(good).ground_station
    assert (gs.signing_key, gs.require_signed) == ("fleet.key", False)
    bad = tmp_path / "bad.toml"
    bad.write_text(text + '\n[ground_station]\nrequire_signed = "yes"\n')
    with pytest.raises(ConfigError, match="require_signed must be true or false"):
        load_config(bad)


@pytest.mark.timeout(90)
def test_unsigned_vehicles_flown_with_signatures_optional_are_logged(fly, key_file):
    # our frames are signed, the unkeyed mocks' are not: believed, and said so in the log
    config = mission("simple_example", 3, signing_key=str(key_file), require_signed=False)
    summary, fleet = fly(config)
    assert summary["reached"]
    warned = [e for e in summary["events"] if e["event"] == "signature_rejected"]
    assert {e["vehicle"] for e in warned} == {"low", "high"}
    assert all(e["count"] > 0 and e["reason"] for e in warned)
    assert all(v.landed and not v.armed for v in fleet.vehicles)
