"""Flown equals simulated: the path of ``coopnav run`` is the path of ``coopnav sim``, for
both personalities and both backends; the logs read back and rebuild the summary."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from flying import mission
from pymavlink import mavutil

from coopnav_mav.cli import main
from coopnav_mav.config import MissionConfig
from coopnav_mav.logs import read_tlog
from coopnav_mav.mavlink.flavour import PX4
from coopnav_mav.mission.report import build_report, load_run
from coopnav_mav.sim import simulate
from mock_vehicles import Fleet

pytestmark = pytest.mark.integration

# (config, radius, autopilot, backend, speedup): MAVSDK streams setpoints at 20 Hz of wall
# time and so flies the mocks at a lower speedup (docs/ground_station.md).
MATRIX = [
    ("complex_01", 5, "px4", "pymavlink", 50.0),
    ("complex_01", 8, "ardupilot", "pymavlink", 50.0),
    ("fig3_1", 3, "ardupilot", "pymavlink", 50.0),
    ("simple_ref_01", 4, "ardupilot", "mavsdk", 5.0),
]
SHARED = [("pymavlink", 50.0), ("mavsdk", 5.0)]
"""The rest of the matrix: simple_example at r = 3 on PX4 with each backend, flights that
other tests of this module read too, so each is flown once (``fly_once``) for all of them."""


def assert_flown_as_simulated(config: MissionConfig, summary: dict[str, Any], fleet: Fleet) -> None:
    """The flown path and time are the simulated ones, both vehicles are down, and the
    report rebuilt from the logs matches the summary."""
    expected = simulate(config).to_json()
    assert summary["path"] == expected["path"]
    assert summary["time"] == expected["time"]
    assert summary["reached"] is expected["reached"] is True
    assert all(v.landed and not v.armed for v in fleet.vehicles)
    report = build_report(summary["run_dir"])
    assert report["matches_summary"] is True
    assert report["path"] == summary["path"]


@pytest.mark.timeout(120)
@pytest.mark.parametrize(("name", "radius", "autopilot", "backend", "speedup"), MATRIX)
def test_flown_path_equals_simulated_path(fly, name, radius, autopilot, backend, speedup):
    config = mission(name, radius)
    assert_flown_as_simulated(config, *fly(config, autopilot, backend, speedup))


@pytest.mark.timeout(120)
@pytest.mark.parametrize(("backend", "speedup"), SHARED)
def test_flown_path_equals_simulated_path_of_simple_example_on_px4(fly_once, backend, speedup):
    config = mission("simple_example", 3)
    assert_flown_as_simulated(config, *fly_once(config, "px4", backend, speedup))


@pytest.mark.timeout(120)
def test_tlogs_hold_the_setpoints_sent_and_the_positions_received(fly_once):
    summary, _ = fly_once(mission("simple_example", 3))
    run = Path(summary["run_dir"])
    log, warning = load_run(run)
    assert warning is None
    steps = log.steps
    for role, sysid in (("low", 1), ("high", 2)):
        messages = read_tlog(run / f"{role}.tlog")
        sent = {
            (round(m.x, 3), round(m.y, 3), round(m.z, 3))
            for m in messages
            if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" and m.target_system == sysid
        }
        for step in steps:
            assert step.setpoints[role] in sent
        positions = [m for m in messages if m.get_type() == "LOCAL_POSITION_NED"]
        assert positions and all(m.get_srcSystem() == sysid for m in positions)
        assert any(m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 255 for m in messages)
        # from before the vehicle's system id was known: its heartbeat, then our requests
        kinds = [(m.get_type(), m.get_srcSystem()) for m in messages]
        first_request = kinds.index(("COMMAND_LONG", 255))
        assert ("HEARTBEAT", sysid) in kinds[:first_request]
        assert messages[first_request].command == 511  # SET_MESSAGE_INTERVAL comes first
        stamps = [m._timestamp for m in messages]
        assert stamps == sorted(stamps)
    assert log.summary is not None and log.summary.path is not None
    assert [list(c) for c in log.summary.path] == summary["path"]


@pytest.mark.timeout(120)
def test_report_command_rebuilds_the_summary_and_draws_the_picture(fly, tmp_path, capsys):
    summary, _ = fly(mission("fig3_1", 3))
    picture = tmp_path / "flown.png"
    status = main(["report", summary["run_dir"], "--plot", str(picture), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert status == 0
    assert report["matches_summary"] is True
    assert {k: report[k] for k in ("reached", "steps", "time", "path")} == {
        k: summary[k] for k in ("reached", "steps", "time", "path")
    }
    assert report["ratio"] == pytest.approx(summary["time"] / summary["optimal_time"])
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.timeout(120)
def test_default_run_starts_the_bundled_mocks_and_prints_the_summary(tmp_path, capsys):
    config = Path(__file__).resolve().parents[2] / "mission_configs/thesis/complex_01.toml"
    status = main(["run", str(config), "--json", "--log-dir", str(tmp_path)])
    out = json.loads(capsys.readouterr().out)
    assert status == 0
    assert {"reached", "steps", "time", "path", "flight_time_s", "run_dir", "events"} <= set(out)
    assert out["path"] == simulate(mission("complex_01")).to_json()["path"]
    done = {(e["event"], e.get("vehicle")) for e in out["events"]}
    for role in ("low", "high"):
        assert {("armed", role), ("takeoff", role), ("landed", role)} <= done
    order = [e["vehicle"] for e in out["events"] if e["event"] == "takeoff"]
    assert order == ["high", "low"]
    assert out["flight_time_s"] > 0


@pytest.mark.timeout(120)
@pytest.mark.parametrize("planner", ["poi-lookahead", "dstar-lite"])
def test_run_flies_the_planner_named_on_the_command_line(tmp_path, capsys, planner):
    config = Path(__file__).resolve().parents[2] / "mission_configs/thesis/optimization_issue.toml"
    status = main(
        [
            "run",
            str(config),
            "--planner",
            planner,
            "--radius",
            "4",
            "--json",
            "--log-dir",
            str(tmp_path),
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert status == 0
    expected = simulate(mission("optimization_issue", 4).replace(planner=planner)).to_json()
    assert out["path"] == expected["path"]
    assert out["path"] != simulate(mission("optimization_issue", 4)).to_json()["path"]


@pytest.mark.timeout(120)
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_every_mode_and_arming_change_is_logged_from_preflight_to_the_last_disarm(
    fly_once, autopilot
):
    summary, fleet = fly_once(mission("simple_example", 3), autopilot)
    for role in ("low", "high"):
        mine = [e for e in summary["events"] if e.get("vehicle") == role]
        kinds = [e["event"] for e in mine]
        assert kinds[0] == "position_ok"
        assert kinds.index("position_ok") < kinds.index("armed") < kinds.index("takeoff")
        assert kinds.count("armed") == kinds.count("disarmed") == 1
        assert kinds.index("land") < kinds.index("disarmed")
        changes = [e for e in mine if e["event"] == "mode"]
        modes = [e["mode"] for e in changes]
        setpoint_mode = "OFFBOARD" if autopilot == "px4" else "GUIDED"
        assert setpoint_mode in modes and "LAND" in modes[modes.index(setpoint_mode) :]
        # PX4 goes back to the last mode a user chose once it disarmed; ArduPilot stays
        assert modes[-1] == ("OFFBOARD" if autopilot == "px4" else "LAND")
        assert [e["previous"] for e in changes[1:]] == modes[:-1]  # no change missed
    assert all(v.landed and not v.armed for v in fleet.vehicles)


@pytest.mark.timeout(120)
@pytest.mark.parametrize("backend", ["pymavlink", "mavsdk"])
def test_px4_setpoints_stream_for_the_lead_in_before_offboard(fly_once, backend):
    speedup = 5.0
    summary, fleet = fly_once(mission("simple_example", 3), "px4", backend, speedup)
    offboard = PX4.set_mode_params("OFFBOARD")
    for role in ("low", "high"):  # the ground station's own send times, from its tlog
        frames = read_tlog(Path(summary["run_dir"]) / f"{role}.tlog")
        vehicle = next(m.get_srcSystem() for m in frames if m.get_type() == "LOCAL_POSITION_NED")
        sent = [m for m in frames if m.get_srcSystem() != vehicle]  # MAVSDK's id is its own
        first_setpoint = next(
            m._timestamp for m in sent if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED"
        )
        mode_request = next(
            m._timestamp
            for m in sent
            if m.get_type() == "COMMAND_LONG"
            and m.command == mavutil.mavlink.MAV_CMD_DO_SET_MODE
            and (m.param2, m.param3) == tuple(offboard[1:])
        )
        assert (mode_request - first_setpoint) * speedup >= 0.9 * PX4.setpoint_lead_in_s
    for mock in fleet.vehicles:  # and the vehicle saw setpoints before the switch
        offboard_at = next(t for t, mode in mock.mode_history if mode == "OFFBOARD")
        assert mock.first_setpoint_s <= offboard_at  # one select batch may stamp both


@pytest.mark.timeout(120)
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_a_scouting_high_vehicle_flies_its_own_plan_as_simulated(fly, autopilot):
    config = mission("complex_01", 5).replace(planner="scout-thesis")
    expected = simulate(config).to_json()
    assert expected["high_path"] != expected["path"]  # it does scout ahead here
    summary, fleet = fly(config, autopilot)
    assert summary["path"] == expected["path"]
    assert summary["high_path"] == expected["high_path"]
    assert all(v.landed and not v.armed for v in fleet.vehicles)
