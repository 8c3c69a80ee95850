"""Flight off the happy path, one test per row of the fault table in docs/ground_station.md:
bad telemetry, refused or unanswered landings, stray ACKs, another ground station, a
blackout at mode entry, errors inside the step cycle. Each checks where the vehicles end
up (the mocks' own state), the exit status and what the logs say."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from flying import CONFIGS, Blackout, OnEvent, mission, run_argv, with_urls
from pymavlink import mavutil
from setpoint_audit import audit_run

from coopnav_mav.cli import main
from coopnav_mav.logs import (
    ConfigRecord,
    FenceEvent,
    MissionLog,
    SummaryRecord,
    TlogWriter,
    read_records,
)
from coopnav_mav.mavlink.guard import Fence
from coopnav_mav.mavlink.vehicle import wait_until
from coopnav_mav.mission.exits import EXIT_AIRBORNE, EXIT_ERROR, RunError
from coopnav_mav.mission.run import run_mission
from coopnav_mav.sim import simulate
from mock_vehicles import Faults, free_udp_port_block

pytestmark = pytest.mark.integration

LAND, RTL = 21, 20  # MAV_CMD_NAV_LAND, MAV_CMD_NAV_RETURN_TO_LAUNCH


def names(summary: dict) -> list[tuple[str, str | None]]:
    """(event, vehicle) pairs of a run summary."""
    return [(e["event"], e.get("vehicle")) for e in summary["events"]]


def all_down(fleet) -> bool:
    """Whether every mock stands on the ground, disarmed (its own state, not telemetry)."""
    return all(v.landed and not v.armed for v in fleet.vehicles)


def at_step(step: int, act):
    """A progress hook that calls ``act(fleet)`` after step ``step``."""

    def hook(fleet, record):
        if record.step == step:
            act(fleet)

    return hook


# -- telemetry ------------------------------------------------------------------------
@pytest.mark.timeout(90)
def test_a_short_burst_of_nan_positions_is_dropped_and_the_mission_completes(fly):
    # The burst ends when the ground station reports the first dropped sample: well inside
    # its 2 s telemetry timeout on its own clock, however slowly the fleet runs.
    config = mission("complex_01", 5)
    fleets = []

    def burst(fleet):
        fleets.append(fleet)
        fleet.vehicles[1].faults.nan_position = True
        end.arm()

    end = OnEvent(
        "telemetry_rejected",
        lambda: setattr(fleets[0].vehicles[1].faults, "nan_position", False),
        vehicle="high",
        armed=False,
    )
    summary, fleet = fly(config, progress=at_step(3, burst), observers=[end])
    assert end.fired.is_set() and not fleet.vehicles[1].faults.nan_position
    assert summary["reached"] and summary["path"] == simulate(config).to_json()["path"]
    rejected = [e for e in summary["events"] if e["event"] == "telemetry_rejected"]
    assert rejected and rejected[0]["vehicle"] == "high"
    assert "non-finite" in rejected[0]["reason"]
    assert all_down(fleet)


@pytest.mark.timeout(90)
@pytest.mark.parametrize("fault", ["nan_position", "position_offset"])
def test_telemetry_that_stays_unbelievable_aborts_and_lands_both(fly, tmp_path, fault):
    config = mission("complex_01", 5, link_grace_s=0.5)  # default 2 s telemetry timeout
    value = True if fault == "nan_position" else (40.0, 0.0, 0.0)  # a forged +40 m north

    with pytest.raises(RunError, match="no believable position") as raised:
        fly(config, progress=at_step(3, lambda f: setattr(f.vehicles[0].faults, fault, value)))
    assert raised.value.exit_status == EXIT_ERROR
    summary = raised.value.summary
    assert summary["status"] == "aborted" and not summary["reached"]
    assert summary["vehicles"] == {"high": {"state": "down"}, "low": {"state": "down"}}
    assert len(summary["path"]) == 5  # never "reached" on the forged position


@pytest.mark.timeout(60)
def test_an_absurd_global_position_before_take_off_never_becomes_a_setpoint(
    fleet_factory, tmp_path
):
    config = mission("simple_example", preflight_timeout_s=1.0)
    fleet = fleet_factory(config, faults=[Faults(), Faults(garbage_global=True)])
    with pytest.raises(RunError, match=r"high vehicle .* no position estimate") as raised:
        run_mission(
            with_urls(config, fleet.client_urls, "pymavlink"),
            log_dir=tmp_path,
            speedup=fleet.speedup,
        )
    assert not raised.value.summary.get("flight_time_s")
    assert not any(v.armed for v in fleet.vehicles)
    assert fleet.vehicles[1].first_setpoint_s is None  # nothing was ever sent to it


# -- landing --------------------------------------------------------------------------
@pytest.mark.timeout(90)
@pytest.mark.parametrize("how", ["deny_commands", "silent_commands"])
def test_a_refused_or_unanswered_land_falls_back_to_a_descent_on_the_setpoint(fly, how):
    # never RTL: the low vehicle's return would climb through the high one
    config = mission("simple_example", 3)
    summary, fleet = fly(config, faults=Faults(**{how: {LAND}}))
    assert summary["reached"]
    for role in ("low", "high"):
        mine = [e["event"] for e in summary["events"] if e.get("vehicle") == role]
        assert "refused" in mine and "rtl" not in mine
        if how == "deny_commands":  # unanswered, the wait lets the offboard-loss failsafe act first
            assert mine.index("refused") < mine.index("descend") < mine.index("landed")
    # the low vehicle's own failsafe (an unanswered LAND stops its setpoints) lands it too
    assert "RTL" not in [m for _, m in fleet.vehicles[0].mode_history]
    assert summary["vehicles"] == {"high": {"state": "down"}, "low": {"state": "down"}}
    assert summary["landed_apart_m"] >= config.ground_station.horizontal_separation_m - 0.5
    assert all_down(fleet)


@pytest.mark.timeout(90)
def test_a_vehicle_that_will_not_come_down_is_reported_airborne_exit_3(fleet_factory, tmp_path):
    # the high vehicle refuses LAND and, once a failsafe put it in Hold, its setpoint mode
    config = mission("simple_example", 3, landing_timeout_s=2.0)
    fleet = fleet_factory(config, faults=[Faults(), Faults(deny_commands={LAND, RTL})])
    high = fleet.vehicles[1]

    def hold_there(record) -> None:
        if record.step == 2:
            high.faults.deny_commands.add(mavutil.mavlink.MAV_CMD_DO_SET_MODE)
            high._set_mode(high.personality.mode("LOITER"))

    with pytest.raises(RunError) as raised:
        run_mission(
            with_urls(config, fleet.client_urls, "pymavlink"),
            log_dir=tmp_path,
            speedup=fleet.speedup,
            progress=hold_there,
        )
    assert raised.value.exit_status == EXIT_AIRBORNE
    summary = raised.value.summary
    assert summary["vehicles"]["low"] == {"state": "down"}
    high_state = summary["vehicles"]["high"]
    assert high_state["state"] == "airborne" and high_state["armed"]
    assert math.isclose(high_state["altitude_m"], summary["altitudes"]["high"], abs_tol=0.5)
    assert "the high vehicle may still be in the air (last altitude" in str(raised.value)
    assert fleet.vehicles[0].landed and not fleet.vehicles[1].landed


@pytest.mark.timeout(90)
def test_a_link_lost_past_the_grace_period_is_landed_once_it_returns(fly):
    # the autopilot's own failsafe left alone (Position hold), so it is still up when back
    config = mission("complex_01", 5, link_grace_s=0.5, configure_failsafes=False)
    cut = Blackout(until="abort")  # past the grace period: back to be landed
    with pytest.raises(RunError, match="lost the high vehicle") as raised:
        # PX4's data-link loss failsafe is off as shipped: its preflight check is overridden
        fly(config, progress=cut.progress, observers=[cut.end], skip_checks=["link_loss"])
    summary = raised.value.summary
    assert raised.value.exit_status == EXIT_ERROR
    assert summary["vehicles"] == {"high": {"state": "down"}, "low": {"state": "down"}}
    assert ("landed", "high") in names(summary)


@pytest.mark.timeout(90)
def test_a_link_that_never_returns_is_reported_as_unknown_exit_3(fly):
    config = mission("complex_01", 5, link_grace_s=0.5, landing_timeout_s=1.5)
    cut = at_step(3, lambda f: f.vehicles[1].faults.blackout_for(math.inf))
    with pytest.raises(RunError, match=r"high vehicle may still be in the air .*no link") as e:
        fly(config, progress=cut)
    assert e.value.exit_status == EXIT_AIRBORNE
    assert e.value.summary["vehicles"]["high"]["state"] == "unknown"
    assert e.value.summary["vehicles"]["low"] == {"state": "down"}


# -- commands and modes ---------------------------------------------------------------
@pytest.mark.timeout(90)
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_stray_acks_answer_nothing_and_the_mission_completes(fly, autopilot):
    config = mission("simple_example", 3)
    summary, fleet = fly(config, autopilot, faults=Faults(stray_acks=True))
    assert summary["reached"] and summary["path"] == simulate(config).to_json()["path"]
    assert ("stray_acks", "low") in names(summary)
    assert all_down(fleet)


@pytest.mark.timeout(90)
def test_a_failsafe_hidden_by_a_blackout_at_mode_entry_is_caught_at_once(fleet_factory, tmp_path):
    # No link from just after the high vehicle first enters OFFBOARD until PX4's offboard-loss
    # failsafe has taken it to POSCTL, a change the ground station never sees. The blackout
    # starts once that entry's ACK is out (a step later), so no retry of the mode command is
    # in flight to race the mock's wall-clock retry window; it ends on the vehicle's own
    # failover, which a 1 s COM_OF_LOSS_T (vehicle time) brings at once, instead of the
    # bundled mocks' jitter-tolerant 25 s, which a fleet behind its speedup stretched past
    # the ground station's wall-clock grace period. The tolerant value is back for the rest.
    # The failsafes the ground station would set are left alone: PX4's default holds.
    config = mission(
        "simple_example", 3, step_timeout_s=8.0, link_grace_s=5.0, configure_failsafes=False
    )
    fleet = fleet_factory(config)
    high = fleet.vehicles[1]

    def entered_and_acked() -> bool:
        entered_at, mode = high.mode_history[-1]
        return mode == "OFFBOARD" and fleet.sim_time > entered_at

    def once() -> None:  # the first entry only: the next ones keep their link
        if wait_until(entered_and_acked, 30.0, period_s=0.0005):
            tolerant = high.params.get("offboard_loss_timeout")
            high.params.set_role("offboard_loss_timeout", 1.0)
            high.faults.blackout_for(math.inf)
            wait_until(lambda: high.mode_name != "OFFBOARD", 30.0, period_s=0.0005)
            high.faults.blackout = None
            high.params.set_role("offboard_loss_timeout", tolerant)

    watcher = threading.Thread(target=once)
    watcher.start()
    try:
        summary = run_mission(
            with_urls(config, fleet.client_urls, "pymavlink"),
            log_dir=tmp_path,
            speedup=fleet.speedup,
            skip_checks=["link_loss"],  # PX4's data-link loss failsafe is off as shipped
        )
    finally:
        watcher.join()
    assert summary["reached"]
    failsafes = [e for e in summary["events"] if e["event"] == "failsafe"]
    assert failsafes and failsafes[0]["vehicle"] == "high"
    assert ("reengaged", "high") in names(summary)
    assert all_down(fleet)


# -- another ground station -----------------------------------------------------------
class OtherGcs:
    """A second ground station (sysid 200) on the vehicles' own ports, heartbeating."""

    def __init__(self, urls: list[str]) -> None:
        self.conns = [
            mavutil.mavlink_connection(u, source_system=200, source_component=190) for u in urls
        ]

    def beat(self) -> None:
        for c in self.conns:
            c.mav.heartbeat_send(6, 8, 0, 0, 4)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID

    def close(self) -> None:
        for c in self.conns:
            c.close()


@pytest.mark.timeout(60)
@pytest.mark.parametrize("allowed", [False, True])
def test_another_ground_station_is_an_error_before_take_off_unless_allowed(
    fleet_factory, tmp_path, capsys, allowed
):
    config = mission("simple_example")
    fleet = fleet_factory(config, link="udpin")  # the mocks listen; ground stations dial in
    low, high = fleet.client_urls
    other = OtherGcs([low, high])
    flags = ["--allow-other-gcs"] if allowed else []
    beating = threading.Event()

    def beat() -> None:
        while not beating.wait(0.05):
            other.beat()

    beater = threading.Thread(target=beat)
    beater.start()
    try:
        status = main(run_argv(CONFIGS / "simple_example.toml", [low, high], tmp_path, *flags))
    finally:
        beating.set()
        beater.join()
        other.close()
    err = capsys.readouterr().err.strip().splitlines()
    if allowed:
        assert status == 0 and all_down(fleet)
        return
    assert status == EXIT_ERROR and len(err) == 1
    assert "another ground station (sysid 200) is on the link of the" in err[0]
    assert "before take-off" in err[0]
    assert not any(v.armed for v in fleet.vehicles)


# -- the step cycle and the command line ---------------------------------------------
@pytest.mark.timeout(60)
def test_an_unexpected_error_inside_the_step_cycle_lands_both_and_keeps_its_traceback(fly, caplog):
    def broken(fleet, record):
        if record.step == 2:
            raise ZeroDivisionError("a bug")

    with pytest.raises(RunError, match="internal error: ZeroDivisionError: a bug") as raised:
        fly(mission("simple_example", 3), progress=broken)
    assert raised.value.summary["vehicles"] == {"high": {"state": "down"}, "low": {"state": "down"}}
    abort = next(e for e in raised.value.summary["events"] if e["event"] == "abort")
    assert "in broken" in abort["traceback"] and "ZeroDivisionError: a bug" in abort["traceback"]
    assert any("in broken" in r.getMessage() for r in caplog.records if r.levelname == "ERROR")


@pytest.mark.timeout(60)
def test_json_prints_the_summary_of_an_abort(fleet_factory, tmp_path, capsys):
    config = mission("simple_example")
    fleet = fleet_factory(config, faults=Faults(deny_commands={400}))
    low, high = fleet.client_urls
    status = main(run_argv(CONFIGS / "simple_example.toml", [low, high], tmp_path, "--json"))
    out = json.loads(capsys.readouterr().out)
    assert status == EXIT_ERROR
    assert out["status"] == "aborted" and "refused to arm: DENIED" in out["reason"]
    assert out["run_dir"].startswith(str(tmp_path))


@pytest.mark.timeout(60)
def test_ctrl_c_while_waiting_for_heartbeats_exits_2_with_a_summary(tmp_path):
    port = free_udp_port_block(2)
    config, urls = CONFIGS / "simple_example.toml", [f"udpin:127.0.0.1:{port + i}" for i in (0, 1)]
    log_dir = tmp_path / "runs"
    proc = subprocess.Popen(
        [sys.executable, "-m", "coopnav_mav.cli", *run_argv(config, urls, log_dir, "--json")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 30
        while (
            not list(log_dir.glob("*/mission.jsonl"))
            or '"config"' not in next(log_dir.glob("*/mission.jsonl")).read_text()
        ):
            assert time.monotonic() < deadline, "coopnav run never started"
            time.sleep(0.05)
        proc.send_signal(2)  # SIGINT
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 2 and "Traceback" not in err
    assert json.loads(out)["reason"] == "interrupted (Ctrl-C) before take-off"
    records, _ = read_records(next(log_dir.glob("*/mission.jsonl")))
    assert isinstance(records[-1], SummaryRecord) and records[-1].status == "failed"


def test_a_taken_port_is_one_clear_error(tmp_path, capsys):
    port = free_udp_port_block(2)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", port))
        urls = [f"udpin:127.0.0.1:{port + i}" for i in (0, 1)]
        status = main(run_argv(CONFIGS / "simple_example.toml", urls, tmp_path))
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_ERROR and len(err) == 1
    assert f"cannot open udpin:127.0.0.1:{port} for the low vehicle" in err[0]
    assert "another ground station" in err[0]


@pytest.mark.parametrize("where", ["logs", "logs/runs"])
def test_a_log_folder_that_cannot_be_written_is_one_clear_error(tmp_path, capsys, where):
    (tmp_path / "logs").write_text("a file, not a folder")
    status = main(["run", str(CONFIGS / "simple_example.toml"), "--log-dir", str(tmp_path / where)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_ERROR and len(err) == 1
    assert err[0].startswith(f"coopnav: error: cannot write the mission logs under {tmp_path}")


# -- the audit itself ----------------------------------------------------------------
def test_the_setpoint_audit_flags_what_should_never_have_left(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("fabricated")  # not a run the suite-wide audit reads
    log = MissionLog(tmp_path / "mission.jsonl")
    log.write(ConfigRecord(config=mission("simple_example").to_dict(), urls={}, time_scale=1.0))
    box = Fence((-5.0, 5.0), (-5.0, 5.0), (-20.0, 1.0))
    log.write(FenceEvent(mission=box, local={"low": box, "high": box}))
    log.close()
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    enc = mavlink.MAVLink(None, 255, 190)
    tlog = TlogWriter(tmp_path / "low.tlog")
    for n in (1.0, 50.0, math.nan):
        tlog.write_frame(
            enc.set_position_target_local_ned_encode(
                0, 1, 1, 1, 0x09F8, n, 0, -2, 0, 0, 0, 0, 0, 0, 0, 0
            ).pack(enc)
        )
    tlog.close()
    bad = audit_run(Path(tmp_path))
    assert len(bad) == 2
    assert "outside the mission fence" in bad[0] and "non-finite" in bad[1]


@pytest.mark.timeout(90)
def test_a_bug_in_a_link_thread_aborts_as_an_internal_error_and_lands_both(fly, monkeypatch):
    # the high vehicle's tlog tap raises once, mid-mission: a bug, not a lost vehicle
    from coopnav_mav.logs import TlogWriter

    write = TlogWriter.write_frame
    broken = threading.Event()

    def write_frame(self, frame, usec=None):
        if self.path.name == "high.tlog" and broken.is_set():
            broken.clear()
            raise RuntimeError("a bug in a tap")
        return write(self, frame, usec)

    monkeypatch.setattr(TlogWriter, "write_frame", write_frame)
    # in the link's ticker thread, or in the step cycle's own send: an internal error either way
    with pytest.raises(RunError, match="internal error") as raised:
        fly(mission("simple_example", 3), progress=at_step(1, lambda f: broken.set()))
    summary = raised.value.summary
    assert summary["vehicles"] == {"high": {"state": "down"}, "low": {"state": "down"}}
    assert not any(e["event"] == "heartbeat_lost" for e in summary["events"])


@pytest.mark.timeout(90)
def test_a_bug_in_the_landing_still_brings_both_down_apart(fly, monkeypatch):
    # the landing state machine breaks at its first look: the last resort lands each
    # vehicle where it is, the high one only where that is beside the low one
    from coopnav_mav.mission.landing import Landing

    def broken(self):
        raise RuntimeError("a bug in the landing")

    monkeypatch.setattr(Landing, "settle", broken)
    config = mission("simple_example", 3, landing_timeout_s=10.0)
    summary, fleet = fly(config, progress=at_step(2, lambda f: None))
    assert summary["vehicles"] == {"high": {"state": "down"}, "low": {"state": "down"}}
    assert ("landing_failed", None) in names(summary)
    assert summary["landed_apart_m"] >= config.ground_station.horizontal_separation_m
    assert all_down(fleet)
