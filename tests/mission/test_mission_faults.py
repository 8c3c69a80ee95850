"""Scripted failures: no heartbeat, arm denied, link blackouts, packet loss, Ctrl-C."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from flying import CONFIGS, Blackout, mission, run_argv, with_urls
from pymavlink import mavutil
from udp_proxy import UdpRelay, first_ack_of

from coopnav_mav.cli import main
from coopnav_mav.logs import SummaryRecord, read_records, read_tlog
from coopnav_mav.mission.exits import RunError
from coopnav_mav.mission.run import run_mission
from coopnav_mav.sim import simulate
from mock_vehicles import Faults, free_udp_port_block

pytestmark = pytest.mark.integration

DENY_ARM = 400  # MAV_CMD_COMPONENT_ARM_DISARM


def config_file(tmp_path: Path, name: str, **ground_station: float) -> Path:
    """A copy of a bundled config with a ``[ground_station]`` table appended."""
    text = (CONFIGS / f"{name}.toml").read_text()
    table = "\n".join(f"{k} = {v}" for k, v in ground_station.items())
    path = tmp_path / f"{name}.toml"
    path.write_text(f"{text}\n[ground_station]\n{table}\n")
    return path


def events(summary: dict) -> list[tuple[str, str | None]]:
    """(event, vehicle) pairs of a run summary."""
    return [(e["event"], e.get("vehicle")) for e in summary["events"]]


def last_summary(log_dir: Path) -> dict:
    """The summary record of the one run under ``log_dir``."""
    (run,) = log_dir.iterdir()
    records, warning = read_records(run / "mission.jsonl")
    assert warning is None
    assert isinstance(records[-1], SummaryRecord)
    return records[-1].to_json(with_type=False)


@pytest.mark.timeout(60)
def test_no_heartbeat_is_one_clear_error_and_a_nonzero_exit(fleet_factory, tmp_path, capsys):
    config = mission("simple_example")
    fleet = fleet_factory(config, faults=Faults(no_heartbeat=True))
    low, high = fleet.client_urls
    path = config_file(tmp_path, "simple_example", heartbeat_timeout_s=1.0)
    status = main(
        ["run", str(path), "--low", low, "--high", high, "--log-dir", str(tmp_path / "runs")]
    )
    err = capsys.readouterr().err
    assert status == 2
    assert err.strip().splitlines() == [
        f"coopnav: error: no heartbeat from the low vehicle at {low} within 1 s"
    ]
    assert not any(v.armed for v in fleet.vehicles)


@pytest.mark.timeout(60)
def test_arm_denied_aborts_with_its_reason_and_leaves_nothing_armed(fly):
    with pytest.raises(RunError, match=r"low vehicle \(sysid 1, .*\) refused to arm: DENIED"):
        fly(mission("simple_example"), faults=[Faults(deny_commands={DENY_ARM}), Faults()])


@pytest.mark.timeout(60)
@pytest.mark.parametrize("action", ["land", "rtl"])
def test_arm_denied_after_the_high_vehicle_took_off_brings_it_down(fleet_factory, tmp_path, action):
    config = mission("simple_example", abort_action=action)
    fleet = fleet_factory(config, faults=[Faults(deny_commands={DENY_ARM}), Faults()])
    with pytest.raises(RunError, match="refused to arm: DENIED"):
        run_mission(
            with_urls(config, fleet.client_urls, "pymavlink"),
            log_dir=tmp_path,
            speedup=fleet.speedup,
        )
    summary = last_summary(tmp_path)
    assert summary["status"] == "aborted"
    assert ("takeoff", "high") in events(summary) and ("landed", "high") in events(summary)
    # nothing is known yet, so the high vehicle comes down where it took off, by LAND
    assert ("land", "high") in events(summary)
    high = fleet.vehicles[1]
    assert "LAND" in [name for _, name in high.mode_history]
    assert "RTL" not in [name for _, name in high.mode_history]
    assert high.landed and not high.armed
    assert math.hypot(*high.position_ned[:2]) < 1.0


@pytest.mark.timeout(60)
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_vehicles_booting_without_a_position_are_waited_for_then_flown(fly, autopilot):
    # 100 s of vehicle time without a position (2 wall seconds at speedup 50): longer than
    # the heartbeat timeout, well within the pre-flight timeout.
    config = mission("simple_example", 3, heartbeat_timeout_s=1.0, preflight_timeout_s=30.0)
    summary, fleet = fly(config, autopilot, faults=Faults(position_delay_s=100.0))
    assert summary["reached"] and summary["path"] == simulate(config).to_json()["path"]
    ready = [e for e in summary["events"] if e["event"] == "position_ok"]
    assert [e["vehicle"] for e in ready] == ["high", "low"]
    first_arming = next(e["t"] for e in summary["events"] if e["event"] == "armed")
    assert ready[-1]["t"] <= first_arming
    assert all(v.landed and not v.armed for v in fleet.vehicles)
    # ArduPilot sends GLOBAL_POSITION_INT at (0, 0) before its fix: that must neither seed
    # the frames nor make the real positions look like a 17,000 km jump
    frames = next(e for e in summary["events"] if e["event"] == "frames")
    (ln, le, _), (hn, he, _) = frames["origins"]["low"], frames["origins"]["high"]
    assert abs(hn - ln) < 0.1 and abs(he - le - 5.0) < 0.1  # the mocks stand 5 m apart
    assert not [
        e for e in summary["events"] if e["event"] == "telemetry_rejected" and "jump" in e["reason"]
    ]


@pytest.mark.timeout(60)
def test_no_position_within_the_preflight_timeout_is_one_clear_error(
    fleet_factory, tmp_path, capsys
):
    config = mission("simple_example")
    fleet = fleet_factory(config, faults=Faults(position_delay_s=10_000.0))
    low, high = fleet.client_urls
    path = config_file(tmp_path, "simple_example", preflight_timeout_s=0.5)
    # the preflight checks see it first (estimator health, no home), waited for as long
    status = main(run_argv(path, [low, high], tmp_path / "runs"))
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith(
        f"coopnav: error: preflight checks failed: the low vehicle (sysid 1 at {low}) reports "
        "estimator sensors unhealthy (SYS_STATUS 0x20) (check estimator)."
    )
    assert f"the high vehicle (sysid 2 at {high}) has no home position" in err[0]
    assert last_summary(tmp_path / "runs")["status"] == "failed"
    # past them, the pre-flight wait for a position estimate says it
    skips = ["--skip-check", "estimator", "--skip-check", "home"]
    status = main(run_argv(path, [low, high], tmp_path / "again", *skips))
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and err[0].startswith(
        "coopnav: error: mission aborted before take-off: high vehicle (sysid 2"
    )
    assert (
        "has no position estimate after the pre-flight timeout of 0.5 s; both vehicles are "
        "on the ground and disarmed (logs in"
    ) in err[0]
    assert not any(v.armed for v in fleet.vehicles)
    assert last_summary(tmp_path / "again")["status"] == "aborted"


# The blackout ends as soon as the ground station reports the loss (after its default 2 s
# link-loss timeout), well inside the 4 s grace period. A shorter loss timeout is no test of
# the pause: the vehicles heartbeat once a second of vehicle time, 20 ms of wall time at
# speedup 50 only while the fleet keeps up, and a loaded machine stretches that gap past
# 0.3 s, pausing the mission again and again until a take-off times out. Both fly with the
# failsafes the ground station would set left alone (they would return or land the vehicle)
# and ArduPilot's GCS failsafe off: the ground station's own pause and resume are under test.
@pytest.mark.timeout(90)
@pytest.mark.parametrize(
    ("autopilot", "params"), [("px4", None), ("ardupilot", {"FS_GCS_ENABLE": 0})]
)
def test_blackout_shorter_than_the_grace_period_pauses_and_completes(fly, autopilot, params):
    config = mission("complex_01", 5, link_grace_s=4.0, configure_failsafes=False)
    cut = Blackout(until="heartbeat_lost", vehicle="high")
    summary, fleet = fly(
        config,
        autopilot,
        progress=cut.progress,
        observers=[cut.end],
        params=params,
        skip_checks=["link_loss"],  # the autopilots' link-loss failsafes are off here
    )
    assert cut.end.fired.is_set()
    assert summary["path"] == simulate(config).to_json()["path"]
    assert ("heartbeat_lost", "high") in events(summary)
    assert ("heartbeat_back", "high") in events(summary)
    assert all(v.landed and not v.armed for v in fleet.vehicles)


@pytest.mark.timeout(90)
def test_blackout_longer_than_the_grace_period_aborts_and_lands_the_other(fly, tmp_path):
    config = mission("complex_01", 5, link_grace_s=1.0)
    cut = Blackout(until="abort")  # the grace period ran out: the link comes back to land
    with pytest.raises(RunError, match=r"lost the high vehicle .* 1 s grace period"):
        fly(config, progress=cut.progress, observers=[cut.end])
    low = cut.fleets[0].vehicles[0]
    assert low.landed and not low.armed
    summary = last_summary(tmp_path)
    assert ("abort", None) in events(summary) and ("landed", "low") in events(summary)


@pytest.mark.timeout(90)
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_ten_percent_packet_loss_both_ways_completes(fly, autopilot):
    config = mission("complex_01", 5)
    lossy = Faults(loss_in=0.1, loss_out=0.1)
    summary, fleet = fly(config, autopilot, faults=lossy, seed=7)
    assert summary["path"] == simulate(config).to_json()["path"]
    assert all(
        v.counters["dropped_in"] > 0 and v.counters["dropped_out"] > 0 for v in fleet.vehicles
    )
    assert all(v.landed and not v.armed for v in fleet.vehicles)


@pytest.mark.timeout(120)
def test_sigint_mid_mission_lands_both_and_leaves_complete_logs(fleet_factory, tmp_path):
    config = mission("complex_01", 5)
    fleet = fleet_factory(config, speedup=10.0)
    low, high = fleet.client_urls
    log_dir = tmp_path / "runs"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "coopnav_mav.cli",
            *run_argv(CONFIGS / "complex_01.toml", [low, high], log_dir, "--json", speedup=10),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            logs = list(log_dir.glob("*/mission.jsonl"))
            if logs and logs[0].read_text().count('"type":"step"') >= 3:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the mission never reached its third step")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 2
    assert "interrupted (Ctrl-C)" in err and "Traceback" not in err
    assert all(v.landed and not v.armed for v in fleet.vehicles)
    summary = last_summary(log_dir)
    assert summary["status"] == "aborted"
    assert {("landed", "low"), ("landed", "high")} <= set(events(summary))


@pytest.mark.parametrize("speedup", ["0", "-5", "nan", "fast"])
def test_a_speedup_that_is_not_a_positive_number_is_refused_before_anything_flies(
    tmp_path, speedup
):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "coopnav_mav.cli",
            "run",
            str(CONFIGS / "simple_example.toml"),
            "--low",
            "udpin:127.0.0.1:9",
            "--high",
            "udpin:127.0.0.1:9",
            "--speedup",
            speedup,
            "--log-dir",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1] == (
        f"coopnav run: error: argument --speedup: expected a number > 0, not '{speedup}'"
    )
    assert not any(tmp_path.iterdir())


@pytest.mark.timeout(90)
@pytest.mark.parametrize(("backend", "speedup"), [("pymavlink", 50.0), ("mavsdk", 5.0)])
def test_a_take_off_whose_ack_was_lost_is_not_taken_for_a_refusal(
    fleet_factory, tmp_path, backend, speedup
):
    # ArduPilot answers the retry FAILED: it is already climbing on the first try
    config = mission("simple_example", 3)
    ground = free_udp_port_block(2)
    takeoff = mavutil.mavlink.MAV_CMD_NAV_TAKEOFF
    with UdpRelay(ground + 1, first_ack_of(takeoff)) as relay:
        fleet = fleet_factory(
            config,
            "ardupilot",
            speedup,
            endpoints=[f"udpout:127.0.0.1:{ground}", f"udpout:127.0.0.1:{relay.port}"],
        )
        urls = [f"udpin:127.0.0.1:{ground}", f"udpin:127.0.0.1:{ground + 1}"]
        summary = run_mission(with_urls(config, urls, backend), log_dir=tmp_path, speedup=speedup)
    assert [m.result for m in relay.dropped] == [mavutil.mavlink.MAV_RESULT_ACCEPTED]
    answers = [
        m.result
        for m in read_tlog(Path(summary["run_dir"]) / "high.tlog")
        if m.get_type() == "COMMAND_ACK" and m.command == takeoff
    ]
    assert mavutil.mavlink.MAV_RESULT_FAILED in answers  # the retry, refused in the air
    assert summary["reached"] and summary["path"] == simulate(config).to_json()["path"]
    assert all(v.landed and not v.armed for v in fleet.vehicles)
