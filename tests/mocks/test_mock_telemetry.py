"""AUTOPILOT_VERSION per personality, VFR_HUD, and a battery that drains into its failsafe."""

from __future__ import annotations

import itertools
import math

import pytest
from mockgcs import wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.telemetry import StreamSchedule

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM


@pytest.mark.parametrize(("autopilot", "version"), [("px4", (1, 15, 0)), ("ardupilot", (4, 6, 2))])
def test_autopilot_version_per_personality(one_vehicle, autopilot, version):
    _, _, gcs = one_vehicle(autopilot=autopilot, speedup=10.0)
    request = (mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert gcs.command(1, *request) == ACCEPTED
    sw = gcs.recv("AUTOPILOT_VERSION", 1).flight_sw_version
    assert (sw >> 24, (sw >> 16) & 0xFF, (sw >> 8) & 0xFF) == version
    assert sw & 0xFF == mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL


def test_vfr_hud_reports_speed_heading_altitude_and_climb(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0, max_speed_h=4.0)
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 5) == ACCEPTED
    climbing = gcs.recv("VFR_HUD", 1, where=lambda m: m.climb > 0)
    assert climbing.climb == pytest.approx(2.5)  # WPNAV_SPEED_UP
    wait_until(lambda: vehicle.position_ned[2] == pytest.approx(-5.0), 10)
    gcs.mav.set_position_target_local_ned_send(  # east, heading 90 deg
        0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0x09F8, 0, 40, -5, 0, 0, 0, 0, 0, 0, math.pi / 2, 0
    )
    hud = gcs.recv("VFR_HUD", 1, where=lambda m: m.groundspeed > 3)
    assert (hud.groundspeed, hud.heading, hud.climb) == pytest.approx((4.0, 90, 0.0))
    assert hud.alt == pytest.approx(vehicle.home.alt + 5.0)
    assert hud.throttle > 0


@pytest.mark.parametrize(
    ("autopilot", "params", "action", "text"),
    [
        (
            "px4",
            {"SIM_BAT_DRAIN": 10.0, "SIM_BAT_MIN_PCT": 0.0, "COM_LOW_BAT_ACT": 2},
            "LAND",
            "Low battery level! Return advised",
        ),
        ("ardupilot", {"BATT_CAPACITY": 30, "BATT_FS_LOW_ACT": 2}, "RTL", "Battery 1 is low"),
    ],
)
def test_battery_drains_while_armed_into_the_low_battery_failsafe(
    one_vehicle, autopilot, params, action, text
):
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=10.0, params=params)
    full = gcs.recv("BATTERY_STATUS", 1)
    assert full.battery_remaining == 100 and full.voltages[:4] == [4200, 4200, 4200, 65535]
    if autopilot == "ardupilot":
        assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    takeoff = 5.0 + (vehicle.home.alt if autopilot == "px4" else 0.0)
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, takeoff) == ACCEPTED
    warning = gcs.recv("STATUSTEXT", 1, timeout=20)
    assert warning.text.startswith(text) and warning.severity == mavlink.MAV_SEVERITY_WARNING
    wait_until(lambda: vehicle.mode_name == action, 5)
    status = gcs.recv("SYS_STATUS", 1)
    low = 15 if autopilot == "px4" else 30  # BAT_LOW_THR; BATT_LOW_VOLT 10.5 V of a 3S pack
    assert status.battery_remaining <= low + 1 and status.voltage_battery < 12600
    drained = gcs.recv("BATTERY_STATUS", 1)
    assert drained.current_consumed > 0 and drained.current_battery == 1000  # 10 A armed


@pytest.mark.parametrize("hz", [50.0, 25.0, 10.0])
def test_stream_schedule_never_skips_a_step(hz):
    # 5000 steps of 20 ms: float sums of intervals once made a 50 Hz stream miss steps.
    schedule = StreamSchedule()
    schedule.set_rate(mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, hz, 0.0)
    sent = [
        k
        for k in range(1, 5001)
        if mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED in list(schedule.due(k * 0.02))
    ]
    every = round(50 / hz)  # steps between two
    assert all(b - a == every for a, b in itertools.pairwise(sent[1:]))  # after the first
    assert sent[-1] > 5000 - every
