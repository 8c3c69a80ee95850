"""The preflight checks as pure functions: a snapshot of plain data in, a result with an
explicit status out (no sockets, no clock)."""

from __future__ import annotations

import dataclasses

import pytest

from coopnav_mav.mission.preflight import (
    CHECKS,
    Limits,
    Snapshot,
    Status,
    check_battery,
    check_battery_failsafe,
    check_estimator,
    check_geofence,
    check_gps,
    check_heartbeat,
    check_home,
    check_link_loss,
    check_offboard_loss,
    check_signing,
    check_version,
    failed,
    run_checks,
    worth_waiting,
)

LIMITS = Limits(min_fix_type=3, min_satellites=6, min_battery=0.5, heartbeat_timeout_s=2.0)
SENSORS = 0x1 | 0x2 | 0x4 | 0x8 | 0x20 | 0x200000 | 0x2000000  # estimator sensors + battery
PX4 = Snapshot(
    autopilot="px4",
    heartbeat_age_s=0.2,
    messages={
        "AUTOPILOT_VERSION": {"flight_sw_version": (1 << 24) | (15 << 16) | (0 << 8) | 255},
        "GPS_RAW_INT": {"fix_type": 3, "satellites_visible": 14},
        "SYS_STATUS": {
            "onboard_control_sensors_present": SENSORS,
            "onboard_control_sensors_enabled": SENSORS,
            "onboard_control_sensors_health": SENSORS,
            "battery_remaining": 90,
        },
        "HOME_POSITION": {"latitude": 369990000, "longitude": -1220600000},
    },
    params={
        "NAV_DLL_ACT": 3,
        "COM_DL_LOSS_T": 10,
        "COM_OBL_RC_ACT": 4,
        "COM_OF_LOSS_T": 1.0,
        "GF_ACTION": 2,
        "COM_LOW_BAT_ACT": 2,
    },
    signing="signed",
)
ARDUPILOT = dataclasses.replace(
    PX4,
    autopilot="ardupilot",
    messages={**PX4.messages, "EKF_STATUS_REPORT": {"flags": 0x33F}},
    params={
        "FS_GCS_ENABLE": 5,
        "FS_GCS_TIMEOUT": 5.0,
        "FENCE_ENABLE": 1,
        "FENCE_ACTION": 4,
        "BATT_FS_LOW_ACT": 1,
    },
)


def with_message(s: Snapshot, kind: str, **fields: object) -> Snapshot:
    """``s`` with one message's fields changed (None: the message never came)."""
    messages = dict(s.messages)
    if fields.get("absent"):
        messages.pop(kind, None)
    else:
        messages[kind] = {**messages.get(kind, {}), **fields}
    return dataclasses.replace(s, messages=messages)


def with_params(s: Snapshot, **params: float | None) -> Snapshot:
    return dataclasses.replace(s, params={**s.params, **params})


@pytest.mark.parametrize("snapshot", [PX4, ARDUPILOT], ids=["px4", "ardupilot"])
def test_a_healthy_vehicle_passes_every_check(snapshot):
    results = run_checks(snapshot, LIMITS)
    assert [r.status for r in results] == [Status.PASS] * len(results)
    names = [r.name for r in results]
    assert names == [n for n in CHECKS if snapshot.autopilot == "px4" or n != "offboard_loss"]
    assert not failed(results) and not worth_waiting(results)


def test_the_version_is_read_from_autopilot_version_and_unknown_only_warns():
    assert check_version(PX4, LIMITS).value == "1.15.0"
    r = check_version(with_message(PX4, "AUTOPILOT_VERSION", absent=True), LIMITS)
    assert r.status is Status.WARN and "AUTOPILOT_VERSION" in r.reason


def test_a_late_heartbeat_fails():
    r = check_heartbeat(dataclasses.replace(PX4, heartbeat_age_s=2.5), LIMITS)
    assert r.status is Status.FAIL and r.reason == "has not sent a heartbeat lately"


@pytest.mark.parametrize(
    ("fix", "sats", "status"),
    [(3, 6, Status.PASS), (2, 14, Status.FAIL), (3, 5, Status.FAIL), (1, 0, Status.FAIL),
     (6, 20, Status.PASS), (3, 255, Status.FAIL)],
)  # fmt: skip
def test_gps_needs_the_fix_type_and_satellites_the_limits_ask(fix, sats, status):
    r = check_gps(with_message(PX4, "GPS_RAW_INT", fix_type=fix, satellites_visible=sats), LIMITS)
    assert r.status is status


def test_no_gps_fix_says_what_is_missing_and_may_settle():
    s = with_message(PX4, "GPS_RAW_INT", fix_type=1, satellites_visible=0)
    r = check_gps(s, LIMITS)
    assert r.value == "no fix, 0 satellites"
    assert r.reason == "has no good GPS fix (fix type 1 below 3 and 0 satellites, fewer than 6)"
    assert worth_waiting(run_checks(s, LIMITS))
    assert check_gps(with_message(PX4, "GPS_RAW_INT", absent=True), LIMITS).status is Status.FAIL


def test_the_estimator_is_read_from_ekf_flags_or_px4_sys_status_health():
    booting = with_message(ARDUPILOT, "EKF_STATUS_REPORT", flags=0x81)  # attitude, const pos
    r = check_estimator(booting, LIMITS)
    assert r.status is Status.FAIL and "missing 0x36, bad 0x80" in r.reason
    no_ekf = with_message(ARDUPILOT, "EKF_STATUS_REPORT", absent=True)
    assert check_estimator(no_ekf, LIMITS).reason == "sent no EKF_STATUS_REPORT"
    sick = with_message(PX4, "SYS_STATUS", onboard_control_sensors_health=SENSORS & ~0x20)
    assert "SYS_STATUS 0x20" in check_estimator(sick, LIMITS).reason
    px4_estimator = with_message(PX4, "ESTIMATOR_STATUS", flags=0x01)
    assert check_estimator(px4_estimator, LIMITS).status is Status.FAIL


def test_home_must_have_come():
    assert check_home(PX4, LIMITS).value == "36.999000, -122.060000"
    r = check_home(with_message(PX4, "HOME_POSITION", absent=True), LIMITS)
    assert r.status is Status.FAIL and "HOME_POSITION" in r.reason


def test_the_battery_must_be_present_and_charged_above_the_threshold():
    weak = with_message(PX4, "SYS_STATUS", battery_remaining=20)
    assert check_battery(weak, LIMITS).reason == "has 20 % battery, below the 50 % a take-off needs"
    assert check_battery(with_message(PX4, "SYS_STATUS", battery_remaining=50), LIMITS).status is (
        Status.PASS
    )
    unknown = with_message(PX4, "SYS_STATUS", battery_remaining=-1)
    assert check_battery(unknown, LIMITS).status is Status.FAIL
    none = with_message(PX4, "SYS_STATUS", onboard_control_sensors_present=SENSORS & ~0x2000000)
    assert check_battery(none, LIMITS).reason == "reports no battery"
    status_wins = with_message(weak, "BATTERY_STATUS", battery_remaining=80)
    assert check_battery(status_wins, LIMITS).status is Status.PASS
    assert not worth_waiting(run_checks(weak, LIMITS))  # a battery does not charge itself


@pytest.mark.parametrize(
    ("snapshot", "params", "check"),
    [
        (PX4, {"NAV_DLL_ACT": 0}, check_link_loss),
        (PX4, {"COM_DL_LOSS_T": 0}, check_link_loss),
        (PX4, {"COM_OBL_RC_ACT": 2}, check_offboard_loss),  # manual: nobody holds the sticks
        (PX4, {"COM_OF_LOSS_T": None}, check_offboard_loss),  # not answered
        (PX4, {"GF_ACTION": 0}, check_geofence),
        (ARDUPILOT, {"FS_GCS_ENABLE": 0}, check_link_loss),
        (ARDUPILOT, {"FS_GCS_TIMEOUT": 500.0}, check_link_loss),
        (ARDUPILOT, {"FENCE_ENABLE": 0}, check_geofence),
        (ARDUPILOT, {"FENCE_ACTION": 0}, check_geofence),
        (ARDUPILOT, {"BATT_FS_LOW_ACT": 5}, check_battery_failsafe),  # terminate
    ],
)
def test_a_disabled_or_unsafe_failsafe_fails(snapshot, params, check):
    r = check(with_params(snapshot, **params), LIMITS)
    assert r.status is Status.FAIL and r.reason.startswith(("has ", "did not answer "))
    assert not worth_waiting([r])  # a parameter does not change by itself


def test_a_parameter_that_does_not_answer_is_named():
    r = check_link_loss(with_params(ARDUPILOT, FS_GCS_ENABLE=None, FS_GCS_TIMEOUT=None), LIMITS)
    assert r.reason == "did not answer FS_GCS_ENABLE or FS_GCS_TIMEOUT"
    assert r.value == "FS_GCS_ENABLE no answer, FS_GCS_TIMEOUT no answer"


def test_a_failsafe_the_ground_station_will_set_counts_as_set():
    off = with_params(PX4, NAV_DLL_ACT=0, COM_DL_LOSS_T=0)
    planned = dataclasses.replace(off, planned={"NAV_DLL_ACT": 3, "COM_DL_LOSS_T": 300})
    r = check_link_loss(planned, LIMITS)
    assert r.status is Status.PASS
    assert r.value == "NAV_DLL_ACT 3, COM_DL_LOSS_T 300 s (set before arming)"


def test_a_battery_failsafe_that_only_warns_is_a_warning():
    r = check_battery_failsafe(with_params(ARDUPILOT, BATT_FS_LOW_ACT=0), LIMITS)
    assert r.status is Status.WARN and "only warns (BATT_FS_LOW_ACT 0)" in r.reason
    assert check_battery_failsafe(with_params(PX4, COM_LOW_BAT_ACT=0), LIMITS).status is (
        Status.WARN
    )


def test_signing_off_or_a_vehicle_that_does_not_sign_warns():
    assert check_signing(dataclasses.replace(PX4, signing="off"), LIMITS).status is Status.WARN
    assert check_signing(dataclasses.replace(PX4, signing="unsigned"), LIMITS).status is (
        Status.WARN
    )


def test_a_skipped_check_keeps_what_it_read_and_fails_nothing():
    weak = with_message(PX4, "SYS_STATUS", battery_remaining=20)
    results = {r.name: r for r in run_checks(weak, LIMITS, skip={"battery"})}
    assert results["battery"].status is Status.SKIPPED and results["battery"].value == "20 %"
    assert not failed(results.values())


def test_waiting_helps_only_when_everything_that_failed_may_settle():
    booting = with_message(
        with_message(PX4, "HOME_POSITION", absent=True), "GPS_RAW_INT", fix_type=0
    )
    assert worth_waiting(run_checks(booting, LIMITS))
    assert not worth_waiting(run_checks(with_params(booting, GF_ACTION=0), LIMITS))
