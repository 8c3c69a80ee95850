"""``coopnav check`` and the preflight checks of ``coopnav run`` against mock fleets on
127.0.0.1: both personalities pass; a weak battery, no GPS fix and a disabled failsafe
show in the table, and the run refuses with one sentence per failed item, its results
logged, nothing armed."""

from __future__ import annotations

import json

import pytest
from flying import CONFIGS, mission, run_argv

from coopnav_mav.cli import main
from coopnav_mav.logs import EventRecord, SummaryRecord, read_records
from coopnav_mav.mission.exits import EXIT_ERROR
from coopnav_mav.mission.preflight import CHECKS
from mock_vehicles import Faults

SIMPLE = CONFIGS / "simple_example.toml"


def config_with(tmp_path, **ground_station) -> str:
    """simple_example with ``[ground_station]`` keys added, as a file."""
    lines = [f"{k} = {json.dumps(v)}" for k, v in ground_station.items()]
    path = tmp_path / "preflight.toml"
    path.write_text(SIMPLE.read_text() + "\n[ground_station]\n" + "\n".join(lines) + "\n")
    return str(path)


def check_argv(config, urls, *flags: str) -> list[str]:
    low, high = urls
    return ["check", str(config), "--low", low, "--high", high, "--speedup", "50", *flags]


def rows(out: str) -> dict[tuple[str, str], str]:
    """(vehicle role, check) -> status, from the printed tables."""
    found, role = {}, ""
    for line in out.splitlines():
        if line.startswith("the "):
            role = line.split()[1]
        elif line.startswith("  ") and line.split()[0] in CHECKS:
            found[role, line.split()[0]] = line.split()[1]
    return found


def preflight_events(log_dir) -> dict[str, EventRecord]:
    records, _ = read_records(next(log_dir.glob("*/mission.jsonl")))
    return {r.vehicle: r for r in records if isinstance(r, EventRecord) and r.event == "preflight"}


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_check_passes_against_the_mocks_with_a_table_per_vehicle(fleet_factory, capsys, autopilot):
    fleet = fleet_factory(mission("simple_example"), autopilot)
    assert main(check_argv(SIMPLE, fleet.client_urls)) == 0
    out = capsys.readouterr().out
    table = rows(out)
    names = [n for n in CHECKS if autopilot == "px4" or n != "offboard_loss"]
    assert sorted(table) == sorted((role, n) for role in ("low", "high") for n in names)
    assert {s for (_, n), s in table.items() if n not in ("battery_failsafe", "signing")} == {
        "pass"
    }
    assert "(set before arming)" in out  # the failsafes the ground station installs
    assert main(check_argv(SIMPLE, fleet.client_urls, "--json")) == 0
    as_json = json.loads(capsys.readouterr().out)
    assert {(role, r["name"]): r["status"] for role, rs in as_json.items() for r in rs} == table
    assert not any(v.armed for v in fleet.vehicles)


def test_a_weak_battery_shows_in_the_table_and_the_run_refuses(fleet_factory, tmp_path, capsys):
    config = mission("simple_example")
    fleet = fleet_factory(config, faults=[Faults(battery_remaining=0.2), Faults()])
    assert main(check_argv(SIMPLE, fleet.client_urls)) == EXIT_ERROR
    captured = capsys.readouterr()
    assert rows(captured.out)["low", "battery"] == "fail"
    assert rows(captured.out)["high", "battery"] == "pass"
    status = main(run_argv(SIMPLE, fleet.client_urls, tmp_path))
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_ERROR and len(err) == 1
    low = fleet.client_urls[0]
    assert (
        f"the low vehicle (sysid 1 at {low}) has 20 % battery, below the 50 % a take-off "
        "needs (check battery)." in err[0]
    )
    assert "high vehicle" not in err[0]
    assert not any(v.armed for v in fleet.vehicles) and all(
        v.first_setpoint_s is None for v in fleet.vehicles
    )
    events = preflight_events(tmp_path)
    assert events["low"].detail["passed"] is False and events["high"].detail["passed"] is True
    battery = next(c for c in events["low"].detail["checks"] if c["name"] == "battery")
    assert battery == {
        "name": "battery",
        "status": "fail",
        "value": "20 %",
        "reason": "has 20 % battery, below the 50 % a take-off needs",
    }
    records, _ = read_records(next(tmp_path.glob("*/mission.jsonl")))
    assert isinstance(records[-1], SummaryRecord) and records[-1].status == "failed"


def test_no_gps_fix_is_waited_for_then_refused(fleet_factory, tmp_path, capsys):
    config = config_with(tmp_path, preflight_timeout_s=1.0)
    fleet = fleet_factory(
        mission("simple_example"),
        "ardupilot",
        faults=[Faults(), Faults(no_gps_fix=True)],
    )
    assert main(check_argv(config, fleet.client_urls)) == EXIT_ERROR
    captured = capsys.readouterr()
    assert rows(captured.out)["high", "gps"] == "fail" and "no fix, 0 satellites" in captured.out
    status = main(run_argv(config, fleet.client_urls, tmp_path / "runs"))
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_ERROR and len(err) == 1
    assert (
        "has no good GPS fix (fix type 1 below 3 and 0 satellites, fewer than 6) (check gps)."
        in err[0]
    )
    assert not any(v.armed for v in fleet.vehicles)


@pytest.mark.parametrize(
    ("autopilot", "param"), [("px4", "NAV_DLL_ACT"), ("ardupilot", "FS_GCS_ENABLE")]
)
def test_a_disabled_failsafe_fails_unless_the_ground_station_sets_it(
    fleet_factory, tmp_path, capsys, autopilot, param
):
    fleet = fleet_factory(mission("simple_example"), autopilot, params={param: 0})
    assert main(check_argv(SIMPLE, fleet.client_urls)) == 0  # configure_failsafes sets it
    capsys.readouterr()
    config = config_with(tmp_path, configure_failsafes=False)
    assert main(check_argv(config, fleet.client_urls)) == EXIT_ERROR
    assert rows(capsys.readouterr().out)["low", "link_loss"] == "fail"
    status = main(run_argv(config, fleet.client_urls, tmp_path / "runs"))
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_ERROR and len(err) == 1
    assert (
        f"the low vehicle (sysid 1 at {fleet.client_urls[0]}) has its link-loss failsafe at {param} 0"
        in err[0]
    )
    assert (
        f"the high vehicle (sysid 2 at {fleet.client_urls[1]}) has its link-loss failsafe at {param} 0"
        in err[0]
    )
    assert not any(v.armed for v in fleet.vehicles)


def test_a_skipped_check_is_logged_and_the_mission_flies(fleet_factory, tmp_path, capsys):
    config = mission("simple_example")
    fleet = fleet_factory(config, faults=[Faults(battery_remaining=0.3), Faults()])
    argv = run_argv(SIMPLE, fleet.client_urls, tmp_path, "--skip-check", "battery")
    assert main(argv) == 0, capsys.readouterr().err
    events = preflight_events(tmp_path)
    assert events["low"].detail["skipped"] == ["battery"] and events["low"].detail["passed"]
    battery = next(c for c in events["low"].detail["checks"] if c["name"] == "battery")
    assert battery["status"] == "skipped" and battery["value"] == "30 %"


def test_an_unknown_check_name_is_refused_by_the_parser(capsys):
    with pytest.raises(SystemExit) as info:
        main(["check", str(SIMPLE), "--skip-check", "compass"])
    assert info.value.code == 2 and "invalid choice: 'compass'" in capsys.readouterr().err
