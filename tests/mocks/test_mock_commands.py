"""Goto (DO_REPOSITION), DO_CHANGE_SPEED, GET_MESSAGE_INTERVAL and stick input (MANUAL_CONTROL)."""

from __future__ import annotations

import math
import struct
import time
from collections.abc import Callable
from typing import Any

import pytest
from mockgcs import Gcs, near, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
REPOSITION = mavlink.MAV_CMD_DO_REPOSITION
CHANGE_MODE = mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE


def _airborne(gcs, vehicle, autopilot: str, altitude: float = 5.0) -> None:
    """Armed and hovering `altitude` m above home (PX4 in LOITER, ArduPilot in GUIDED)."""
    if autopilot == "ardupilot":
        assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    amsl = vehicle.home.alt if autopilot == "px4" else 0.0  # PX4 reads param7 as AMSL
    takeoff = (mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, altitude + amsl)
    assert gcs.command(1, *takeoff) == ACCEPTED
    hovering = ("LOITER" if autopilot == "px4" else "GUIDED", (0.0, 0.0, 0.0))
    wait_until(
        lambda: (
            (vehicle.mode_name, vehicle.velocity_ned) == hovering
            and near(vehicle.position_ned, (0, 0, -altitude), 1e-6)
        ),
        20,
    )


def _goto(
    gcs,
    vehicle,
    north: float,
    east: float,
    up: float,
    speed: float = -1.0,
    flags: int = CHANGE_MODE,
) -> int:
    """DO_REPOSITION as COMMAND_INT in GLOBAL_INT (AMSL), as MAVSDK's goto_location sends it."""
    lat, lon, alt = vehicle.home.to_global((north, east, -up))
    gcs.mav.command_int_send(
        1,
        1,
        mavlink.MAV_FRAME_GLOBAL_INT,
        REPOSITION,
        0,
        0,
        speed,
        flags,
        0,
        math.nan,
        round(lat * 1e7),
        round(lon * 1e7),
        alt,
    )
    return gcs.recv("COMMAND_ACK", 1, where=gcs.acks(REPOSITION)).result


def test_px4_goto_flies_there_in_hold_at_the_asked_speed(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=10.0)
    assert _goto(gcs, vehicle, 5, 0, 5) == ACCEPTED  # disarmed: Hold, no point taken
    assert vehicle.mode_name == "LOITER" and vehicle.position_ned == (0, 0, 0)
    _airborne(gcs, vehicle, "px4")
    assert _goto(gcs, vehicle, 20.0, -10.0, 8.0, speed=2.0) == ACCEPTED
    moving = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: math.hypot(m.vx, m.vy) > 0)
    assert math.hypot(moving.vx, moving.vy) == pytest.approx(2.0)
    wait_until(lambda: near(vehicle.position_ned, (20, -10, -8), 0.02), 30)  # degE7: ~1 cm
    assert vehicle.mode_name == "LOITER"


def test_ardupilot_goto_switches_to_guided_only_when_asked(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0)
    _airborne(gcs, vehicle, "ardupilot")
    assert gcs.set_mode(1, "ardupilot", "LOITER") == ACCEPTED
    assert _goto(gcs, vehicle, 6.0, 6.0, 5.0, flags=0) == DENIED  # not in GUIDED, no flag
    assert _goto(gcs, vehicle, 6.0, 6.0, 5.0) == ACCEPTED
    assert vehicle.mode_name == "GUIDED"
    wait_until(lambda: near(vehicle.position_ned, (6, 6, -5), 0.02), 20)
    gcs.mav.command_int_send(  # 95 deg north: no such latitude
        1,
        1,
        mavlink.MAV_FRAME_GLOBAL_INT,
        REPOSITION,
        0,
        0,
        -1,
        CHANGE_MODE,
        0,
        math.nan,
        950_000_000,
        0,
        600.0,
    )
    assert gcs.recv("COMMAND_ACK", 1, where=gcs.acks(REPOSITION)).result == DENIED


def test_change_speed_until_the_next_mode_change(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0)
    _airborne(gcs, vehicle, "ardupilot")
    assert gcs.command(1, mavlink.MAV_CMD_DO_CHANGE_SPEED, 1, 3.0, -1) == ACCEPTED
    gcs.setpoint(1, 30.0, 0.0, -5.0)
    moving = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: m.vx > 0)
    assert moving.vx == pytest.approx(3.0)
    assert gcs.command(1, mavlink.MAV_CMD_DO_CHANGE_SPEED, 9, 3.0) == DENIED  # no such type
    assert gcs.command(1, mavlink.MAV_CMD_DO_CHANGE_SPEED, 1, -1) == ACCEPTED  # the default
    fast = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: m.vx > 3.5)
    assert fast.vx == pytest.approx(10.0)  # WPNAV_SPEED


def test_get_message_interval(one_vehicle):
    _, _, gcs = one_vehicle(autopilot="px4", speedup=10.0)
    local = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED

    def interval(msg_id: int) -> int:
        assert gcs.command(1, mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, msg_id) == ACCEPTED
        return gcs.recv("MESSAGE_INTERVAL", 1, where=lambda m: m.message_id == msg_id).interval_us

    assert interval(local) == 100_000  # 10 Hz
    assert gcs.command(1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, local, -1) == ACCEPTED
    assert interval(local) == -1  # not streamed
    assert interval(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == -1  # only on request
    assert interval(9999) == 0  # not available


def stick_response(gcs: Gcs) -> Callable[[tuple[int, int, int], tuple[float, ...]], None]:
    """`sticks(xyz, velocity)`: hold the sticks at x, y, z (MANUAL_CONTROL, resent with each
    position read) until the vehicle reports `velocity` (NED m/s); fail after 5 s of wall
    time with the last report. Each report is judged, not only the first after a command:
    that one may have left the vehicle before the command reached it."""

    def sticks(xyz: tuple[int, int, int], velocity: tuple[float, ...]) -> None:
        seen: list[tuple[float, float, float]] = []

        def reports() -> bool:
            gcs.mav.manual_control_send(1, *xyz, 0, 0)
            m = gcs.recv("LOCAL_POSITION_NED", 1)
            seen.append((m.vx, m.vy, m.vz))
            return seen[-1] == pytest.approx(velocity, abs=1e-4)

        deadline = time.monotonic() + 5.0
        while not reports():
            assert time.monotonic() < deadline, f"sticks {xyz}: reported {seen[-1]}, not {velocity}"

    return sticks


@pytest.mark.parametrize(
    ("autopilot", "stick_mode", "speed"),
    [("px4", "POSCTL", 10.0), ("ardupilot", "LOITER", 12.5), ("ardupilot", "POSHOLD", 12.5)],
)
def test_manual_control_moves_the_vehicle_in_its_stick_mode(
    one_vehicle, autopilot, stick_mode, speed
):
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=5.0)
    _airborne(gcs, vehicle, autopilot)
    if autopilot == "px4":
        gcs.mav.manual_control_send(1, 500, 0, 500, 0, 0)  # LOITER: sticks do nothing
        gcs.recv("ATTITUDE", 1)
        assert vehicle.velocity_ned == (0.0, 0.0, 0.0)
    assert gcs.set_mode(1, autopilot, stick_mode) == ACCEPTED
    sticks = stick_response(gcs)
    sticks((500, -1000, 500), (speed / 2, -speed, 0.0))  # half forward (north), full left
    sticks((0, 0, 1000), (0.0, 0.0, -vehicle.params.get("speed_up")))  # full throttle: climb
    wait_until(lambda: vehicle.velocity_ned == (0.0, 0.0, 0.0), 5)  # sticks stopped: it holds
    held, since = vehicle.position_ned, vehicle.sim_time
    wait_until(lambda: vehicle.sim_time > since + 1.0, 5)
    assert vehicle.position_ned == held


@pytest.mark.parametrize(("autopilot", "mode"), [("px4", "ALTCTL"), ("ardupilot", "ALT_HOLD")])
def test_altitude_modes_take_only_the_throttle_stick(one_vehicle, autopilot, mode):
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=5.0)
    _airborne(gcs, vehicle, autopilot)
    assert gcs.set_mode(1, autopilot, mode) == ACCEPTED
    sticks = stick_response(gcs)
    sticks((1000, 1000, 1000), (0.0, 0.0, -vehicle.params.get("speed_up")))  # only the climb
    sticks((1000, 0, 0), (0.0, 0.0, vehicle.params.get("speed_down")))  # descend, no drift
    assert vehicle.position_ned[:2] == pytest.approx((0.0, 0.0))


def _quaternion(pitch: float, yaw: float) -> list[float]:
    """[w, x, y, z] of a zero-roll attitude (radians)."""
    cp, sp, cy, sy = math.cos(pitch / 2), math.sin(pitch / 2), math.cos(yaw / 2), math.sin(yaw / 2)
    return [cp * cy, -sp * sy, sp * cy, cp * sy]


def test_attitude_targets_fly_offboard_as_velocity_approximations(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=5.0, params={"COM_OF_LOSS_T": 5.0})
    _airborne(gcs, vehicle, "px4")

    def attitude(pitch_deg: float, yaw_deg: float, thrust: float) -> None:
        q = _quaternion(math.radians(pitch_deg), math.radians(yaw_deg))
        gcs.mav.set_attitude_target_send(0, 1, 1, 0x07, q, 0, 0, 0, thrust)  # rates ignored

    attitude(0, 0, 0.5)  # level at hover thrust: an offboard signal that holds
    assert gcs.set_mode(1, "px4", "OFFBOARD") == ACCEPTED
    gcs.recv("ATTITUDE", 1)
    assert vehicle.velocity_ned == pytest.approx((0, 0, 0), abs=1e-9)
    attitude(-10, 90, 0.75)  # nose down 10 deg facing east, more thrust
    m = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: m.vy > 0)
    assert (m.vx, m.vy, m.vz) == pytest.approx(
        (0, 9.81 * math.tan(math.radians(10)), -1.5), abs=1e-3
    )
    assert vehicle.yaw == pytest.approx(math.pi / 2)
    before = vehicle.counters["rejected_setpoints"]
    gcs.mav.set_attitude_target_send(0, 1, 1, 0x07, [0, 0, 0, 0], 0, 0, 0, 0.5)  # no rotation
    wait_until(lambda: vehicle.counters["rejected_setpoints"] == before + 1, 5)


def _orbit(
    gcs,
    vehicle,
    centre_ned: tuple[float, float, float],
    radius: float,
    speed: float,
    yaw_behaviour: int = 0,
) -> int:
    """DO_ORBIT as COMMAND_INT (lat / lon degE7, AMSL z), as MAVSDK's do_orbit sends it."""
    lat, lon, alt = vehicle.home.to_global(centre_ned)
    gcs.mav.command_int_send(
        1,
        1,
        mavlink.MAV_FRAME_GLOBAL_INT,
        mavlink.MAV_CMD_DO_ORBIT,
        0,
        0,
        radius,
        speed,
        yaw_behaviour,
        math.nan,
        round(lat * 1e7),
        round(lon * 1e7),
        alt,
    )
    return gcs.recv("COMMAND_ACK", 1, where=gcs.acks(mavlink.MAV_CMD_DO_ORBIT)).result


def test_px4_orbit_flies_the_circle(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=10.0)
    _airborne(gcs, vehicle, "px4")
    centre = (20.0, 0.0, -8.0)
    assert _orbit(gcs, vehicle, centre, 10.0, 2.0) == ACCEPTED
    assert vehicle.mode_name == "ORBIT"
    heartbeat = gcs.recv("HEARTBEAT", 1, where=lambda m: m.custom_mode == (3 << 16 | 1 << 24))
    assert heartbeat.custom_mode == 0x01030000  # POSCTL, sub mode ORBIT

    def offset() -> tuple[float, float]:
        n, e, _ = vehicle.position_ned
        return n - centre[0], e - centre[1]

    # straight to the nearest point of the circle (10 m south of the centre), then around it:
    # judged from the vehicle's reports, on its own clock (within 6 cm of that point for 3 ms
    # of wall time at speedup 10, a window that polling from a busy machine misses)
    def on_the_circle() -> Any:
        m = gcs.recv("LOCAL_POSITION_NED", 1)
        return m if math.hypot(m.x - centre[0], m.y - centre[1]) <= 10.05 else None

    joined = wait_until(on_the_circle, 20)
    assert near((joined.x, joined.y, joined.z), (10.0, 0.0, -8.0), 0.25)
    start = vehicle.sim_time
    bearings = []
    while vehicle.sim_time < start + 10.0:  # 20 m of the 63 m circle at 2 m/s
        dn, de = offset()
        assert math.hypot(dn, de) == pytest.approx(10.0, abs=0.1)
        assert vehicle.position_ned[2] == pytest.approx(-8.0, abs=1e-3)
        bearings.append(math.atan2(de, dn))
        # front to the centre (ORBIT_YAW_BEHAVIOUR 0)
        assert math.cos(vehicle.yaw - math.atan2(-de, -dn)) == pytest.approx(1.0, abs=1e-3)
        # read while waiting: a full receive buffer would drop the next ACK
        wait_until(lambda t=vehicle.sim_time: gcs.drain() or vehicle.sim_time > t + 0.5, 5)
    turned = math.remainder(bearings[-1] - bearings[0], 2 * math.pi)
    # clockwise seen from above: the bearing from the centre grows, from south toward west
    assert turned == pytest.approx(2.0, abs=0.15)
    assert math.hypot(*vehicle.velocity_ned[:2]) == pytest.approx(2.0, abs=0.05)

    # a negative radius turns the other way; the centre and altitude are kept when unset
    gcs.mav.command_long_send(
        1,
        1,
        mavlink.MAV_CMD_DO_ORBIT,
        0,
        -10.0,
        math.nan,
        math.nan,
        math.nan,
        math.nan,
        math.nan,
        math.nan,
    )
    assert gcs.recv("COMMAND_ACK", 1, where=gcs.acks(mavlink.MAV_CMD_DO_ORBIT)).result == ACCEPTED
    before = math.atan2(*reversed(offset()))
    wait_until(lambda t=vehicle.sim_time: gcs.drain() or vehicle.sim_time > t + 3.0, 10)
    assert math.remainder(math.atan2(*reversed(offset())) - before, 2 * math.pi) < -0.4
    assert math.hypot(*offset()) == pytest.approx(10.0, abs=0.1)


def test_ardupilot_has_no_orbit_command(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0)
    _airborne(gcs, vehicle, "ardupilot")
    assert _orbit(gcs, vehicle, (20.0, 0.0, -5.0), 10.0, 2.0) == mavlink.MAV_RESULT_UNSUPPORTED
    assert vehicle.mode_name == "GUIDED"


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_gps_failure_injection(one_vehicle, autopilot):
    # PX4 SITL: DENIED until SYS_FAILURE_EN = 1, then the GPS goes off and on; ArduPilot has
    # no MAV_CMD_INJECT_FAILURE.
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=10.0)
    inject = (mavlink.MAV_CMD_INJECT_FAILURE, mavlink.FAILURE_UNIT_SENSOR_GPS)
    off, ok = mavlink.FAILURE_TYPE_OFF, mavlink.FAILURE_TYPE_OK
    if autopilot == "ardupilot":
        assert gcs.command(1, *inject, off) == mavlink.MAV_RESULT_UNSUPPORTED
        return
    assert gcs.command(1, *inject, off) == DENIED
    one = struct.unpack("<f", struct.pack("<i", 1))[0]  # PX4 encodes integers bytewise
    gcs.mav.param_set_send(1, 1, b"SYS_FAILURE_EN", one, mavlink.MAV_PARAM_TYPE_INT32)
    wait_until(lambda: vehicle.params.get("failure_injection") == 1, 5)
    assert (
        gcs.command(1, mavlink.MAV_CMD_INJECT_FAILURE, mavlink.FAILURE_UNIT_SENSOR_BARO, off)
        == mavlink.MAV_RESULT_UNSUPPORTED
    )
    assert gcs.command(1, *inject, off) == ACCEPTED
    lost = gcs.recv("GPS_RAW_INT", 1, where=lambda m: m.fix_type == mavlink.GPS_FIX_TYPE_NO_FIX)
    assert lost.satellites_visible == 0
    assert gcs.command(1, *inject, ok) == ACCEPTED
    gcs.recv("GPS_RAW_INT", 1, where=lambda m: m.fix_type == mavlink.GPS_FIX_TYPE_3D_FIX)


def test_px4_follow_me_holds_behind_the_target(one_vehicle):
    # As MAVSDK's FollowMe: FLW_TGT_* parameters, AUTO / FOLLOW_TARGET, FOLLOW_TARGET messages.
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=10.0)
    _airborne(gcs, vehicle, "px4")
    flag = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert gcs.command(1, mavlink.MAV_CMD_DO_SET_MODE, flag, 4, 8) == ACCEPTED
    assert vehicle.mode_name == "FOLLOW_TARGET"
    target = (20.0, 10.0, 0.0)
    lat, lon, alt = vehicle.home.to_global(target)

    def followed() -> bool:
        gcs.mav.follow_target_send(
            0,
            0,
            round(lat * 1e7),
            round(lon * 1e7),
            alt,
            [0] * 3,
            [0] * 3,
            [1, 0, 0, 0],
            [0] * 3,
            [0] * 3,
            0,
        )
        gcs.recv("ATTITUDE", 1)
        # FLW_TGT_DST 8 m at FLW_TGT_FA 180 deg (south of it), FLW_TGT_HT 8 m above home
        return near(vehicle.position_ned, (12.0, 10.0, -8.0), 0.05)

    wait_until(followed, 20)
    assert math.hypot(*vehicle.velocity_ned[:2]) <= 5.0 + 1e-9  # FLW_TGT_MAX_VEL
