"""The flavour tables: pymavlink's mode numbers and mask bits give the values the autopilots
document (docs/ground_station.md, /work/shared/reference/mavlink-facts.md), and every mode
the ground station names is in its autopilot's table."""

from __future__ import annotations

import pytest

from coopnav_mav.config.schema import AUTOPILOTS
from coopnav_mav.mavlink import ARDUPILOT, PX4, Autopilot, flavour_of
from coopnav_mav.mavlink.guard import POSITION_IGNORED
from coopnav_mav.mavlink.link import mavlink
from coopnav_mav.mission.mocks import mock_params

FLAVOURS = [PX4, ARDUPILOT]


@pytest.mark.parametrize("flavour", FLAVOURS, ids=str)
def test_every_mode_the_ground_station_names_is_in_the_autopilots_table(flavour):
    named = {flavour.setpoint_mode, flavour.arming_mode, *flavour.landing_modes}
    assert named <= set(flavour.modes), named - set(flavour.modes)
    for name, number in flavour.modes.items():
        assert flavour.mode_name(number) == name


def test_px4_mode_numbers_are_the_documented_custom_modes():
    # main << 16 | sub << 24; PX4's Hold is AUTO sub mode LOITER, named as pymavlink does.
    assert {m: PX4.modes[m] for m in ("OFFBOARD", "TAKEOFF", "LOITER", "RTL", "LAND")} == {
        "OFFBOARD": 393216,
        "TAKEOFF": 33816576,
        "LOITER": 50593792,
        "RTL": 84148224,
        "LAND": 100925440,
    }
    assert PX4.arming_mode == "LOITER" and "HOLD" not in PX4.modes
    assert PX4.set_mode_params("LOITER") == [1.0, 4.0, 3.0]
    assert PX4.set_mode_params("OFFBOARD") == [1.0, 6.0, 0.0]


def test_px4_mode_names_ignore_the_sub_mode_outside_auto():
    assert PX4.mode_name(PX4.modes["OFFBOARD"] | (7 << 24)) == "OFFBOARD"
    assert PX4.mode_name(PX4.modes["LOITER"]) != PX4.mode_name(PX4.modes["MISSION"])
    assert PX4.mode_name(99 << 16) == f"MODE_{99 << 16}"


def test_ardupilot_mode_numbers_are_copters():
    assert {
        m: ARDUPILOT.modes[m]
        for m in ("STABILIZE", "GUIDED", "LOITER", "RTL", "LAND", "BRAKE", "SMART_RTL")
    } == {
        "STABILIZE": 0,
        "GUIDED": 4,
        "LOITER": 5,
        "RTL": 6,
        "LAND": 9,
        "BRAKE": 17,
        "SMART_RTL": 21,
    }
    assert ARDUPILOT.set_mode_params("GUIDED") == [1.0, 4.0, 0.0]
    assert ARDUPILOT.mode_name(250) == "MODE_250"


def test_setpoint_masks_are_the_documented_numbers_and_never_drop_the_position():
    assert (PX4.position_type_mask, PX4.position_velocity_type_mask) == (0x09F8, 0x09C0)
    assert (ARDUPILOT.position_type_mask, ARDUPILOT.position_velocity_type_mask) == (0x0DF8, 0x0DC0)
    velocity = (
        mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE
    )
    for f in FLAVOURS:
        assert f.position_type_mask & POSITION_IGNORED == 0
        assert f.position_type_mask & velocity == velocity
        assert f.position_velocity_type_mask & velocity == 0
    yaw = mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    assert not PX4.position_type_mask & yaw and ARDUPILOT.position_type_mask & yaw


def test_only_ardupilot_is_asked_for_its_ekf_status():
    assert ARDUPILOT.extra_telemetry_hz == {mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 2.0}
    assert PX4.extra_telemetry_hz == {}


def test_fence_parameters_enable_last_with_each_autopilots_types():
    px4, ardupilot = PX4.fence_params(30.0), ARDUPILOT.fence_params(30.0)
    assert px4 == [
        ("GF_MAX_VER_DIST", 30.0, mavlink.MAV_PARAM_TYPE_REAL32),
        ("GF_ACTION", 2, mavlink.MAV_PARAM_TYPE_INT32),
    ]
    assert ardupilot[-1] == ("FENCE_ENABLE", 1, mavlink.MAV_PARAM_TYPE_INT8)
    assert ("FENCE_ALT_MAX", 30.0, mavlink.MAV_PARAM_TYPE_REAL32) in ardupilot
    assert PX4.bytewise_params and not ARDUPILOT.bytewise_params


@pytest.mark.parametrize(
    ("autopilot", "speedup", "params"),
    [
        ("px4", 1.0, {"COM_OF_LOSS_T": 1.0, "COM_DISARM_PRFLT": 10.0}),
        ("px4", 50.0, {"COM_OF_LOSS_T": 25.0, "COM_DISARM_PRFLT": 100.0}),
        ("ardupilot", 1.0, {"FS_GCS_TIMEOUT": 5.0, "DISARM_DELAY": 10.0}),
        ("ardupilot", 50.0, {"FS_GCS_TIMEOUT": 25.0, "DISARM_DELAY": 100.0}),
        ("ardupilot", 100.0, {"FS_GCS_TIMEOUT": 50.0, "DISARM_DELAY": 127.0}),  # an INT8
    ],
)
def test_mock_failsafes_stretch_with_the_speedup_but_never_below_the_defaults(
    autopilot, speedup, params
):
    assert mock_params(autopilot, speedup) == params


def test_the_config_names_the_autopilot_families_there_are():
    assert tuple(Autopilot) == AUTOPILOTS
    assert [flavour_of(Autopilot(a)).autopilot for a in AUTOPILOTS] == list(Autopilot)
