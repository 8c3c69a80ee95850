"""pymavlink flies both personalities through the full command, setpoint and parameter surface."""

from __future__ import annotations

import math
import struct

import pytest
from mockgcs import GCS_SYSID, jitter_tolerant, near, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles import Faults

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
NAN = math.nan
SPEEDUP = 25.0
FLIGHT_MODE = {"px4": "OFFBOARD", "ardupilot": "GUIDED"}
# PX4 returns to the last mode the user chose on disarm; ArduPilot stays in LAND.
AFTER_LANDING_MODE = {"px4": "OFFBOARD", "ardupilot": "LAND"}


def _fly_mode(gcs, autopilot: str) -> None:
    """Enter the setpoint mode; PX4 wants a setpoint stream first, as real PX4 does."""
    if autopilot == "px4":
        assert gcs.enter_offboard(1, (0, 0, -4)) == ACCEPTED
    else:
        assert gcs.set_mode(1, autopilot, "GUIDED") == ACCEPTED


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_full_flight(make_fleet, gcs_factory, autopilot):
    fleet = make_fleet(
        1,
        autopilot=autopilot,
        speedup=SPEEDUP,
        params=jitter_tolerant(SPEEDUP) if autopilot == "px4" else {},
    )
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    hb = gcs.heartbeat(1)
    assert hb.type == mavlink.MAV_TYPE_QUADROTOR
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mavlink.MAV_STATE_STANDBY

    if autopilot == "ardupilot":
        assert gcs.set_mode(1, autopilot, "GUIDED") == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    gcs.recv(
        "HEARTBEAT",
        1,
        where=lambda m: (
            m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
            and m.system_status == mavlink.MAV_STATE_ACTIVE
        ),
    )
    takeoff_alt = 4.0 + (vehicle.home.alt if autopilot == "px4" else 0.0)  # PX4 takes AMSL
    assert (
        gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, takeoff_alt) == ACCEPTED
    )
    wait_until(lambda: near(vehicle.position_ned, (0, 0, -4)), 10)
    if autopilot == "px4":
        wait_until(lambda: vehicle.mode_name == "LOITER", 5)
        assert [m for _, m in vehicle.mode_history][-2:] == ["TAKEOFF", "LOITER"]

    _fly_mode(gcs, autopilot)
    target = (12.0, -7.0, -6.0)
    # Stream the setpoint at the telemetry rate, as PX4 offboard requires.
    wait_until(lambda: gcs.setpoint(1, *target) or near(gcs.local_position(1), target), 10)
    assert vehicle.mode_name == FLIGHT_MODE[autopilot]
    ext = gcs.recv("EXTENDED_SYS_STATE", 1)
    assert ext.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR
    gpos = gcs.recv("GLOBAL_POSITION_INT", 1)
    assert gpos.relative_alt == pytest.approx(6000, abs=60)
    assert (gpos.lat, gpos.lon) == pytest.approx(
        [round(v * 1e7) for v in vehicle.home.to_global(target)[:2]], abs=2
    )

    assert gcs.command(1, mavlink.MAV_CMD_NAV_LAND) == ACCEPTED
    gcs.recv(
        "EXTENDED_SYS_STATE", 1, where=lambda m: m.landed_state == mavlink.MAV_LANDED_STATE_LANDING
    )
    wait_until(lambda: vehicle.landed and not vehicle.armed, 20)
    assert near(vehicle.position_ned, (12, -7, 0))
    assert vehicle.mode_name == AFTER_LANDING_MODE[autopilot]
    gcs.recv("HEARTBEAT", 1, where=lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_refusals(make_fleet, gcs_factory, autopilot):
    fleet = make_fleet(1, autopilot=autopilot, speedup=SPEEDUP)
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    arm = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 5) == DENIED  # disarmed
    assert gcs.set_mode(1, autopilot, "RTL") == ACCEPTED
    assert gcs.command(1, arm, 1) == DENIED  # RTL forbids arming on both autopilots
    assert not fleet.vehicles[0].armed
    assert gcs.command(1, arm, 1, 21196) == ACCEPTED  # forced arming skips the mode check
    assert gcs.command(1, arm, 0) == ACCEPTED
    # PX4 has no fence switch; ArduPilot's sets FENCE_ENABLE (0 / 1 / 2)
    fence_enable = gcs.command(1, mavlink.MAV_CMD_DO_FENCE_ENABLE, 1)
    if autopilot == "px4":
        assert fence_enable == mavlink.MAV_RESULT_UNSUPPORTED
    else:
        assert fence_enable == ACCEPTED and fleet.vehicles[0].params.get("fence_enable") == 1
        assert gcs.command(1, mavlink.MAV_CMD_DO_FENCE_ENABLE, 3) == DENIED
    if autopilot == "ardupilot":
        assert gcs.set_mode(1, autopilot, "LOITER") == ACCEPTED
        assert gcs.command(1, arm, 1) == ACCEPTED
        assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 5) == DENIED  # not GUIDED
    assert fleet.vehicles[0].counters["denied"] >= 2


def test_disarm_in_air_needs_force(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="px4", speedup=SPEEDUP)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    arm = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
    assert gcs.command(1, arm, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[NAN] * 7) == ACCEPTED
    wait_until(lambda: vehicle.position_ned[2] < -1.0, 5)
    assert gcs.command(1, arm, 0) == DENIED
    assert gcs.command(1, arm, 0, 21196) == ACCEPTED
    wait_until(lambda: vehicle.landed, 10)  # motors off: it drops
    assert not vehicle.armed


def test_ardupilot_runs_a_retried_command_afresh(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="ardupilot", speedup=SPEEDUP)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    takeoff = (mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10.0)
    assert gcs.command(1, *takeoff) == ACCEPTED
    wait_until(lambda: vehicle.position_ned[2] < -1.0, 5)
    # The same COMMAND_LONG again (a retry: confirmation 1) is a take-off in the air to
    # ArduCopter, which refuses it: a ground station must not take that for a refusal
    gcs.mav.command_long_send(1, 1, takeoff[0], 1, *takeoff[1:])
    ack = gcs.recv("COMMAND_ACK", 1, where=lambda m: m.command == takeoff[0])
    assert ack.result == mavlink.MAV_RESULT_FAILED
    assert vehicle.counters["retries"] == 0


def test_px4_answers_a_retry_from_memory(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="px4", speedup=SPEEDUP)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    land = (mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, NAN, NAN, NAN, NAN)
    first = gcs.command(1, *land)
    gcs.mav.command_long_send(1, 1, land[0], 1, *land[1:])  # the retry (confirmation 1)
    ack = gcs.recv("COMMAND_ACK", 1, where=lambda m: m.command == land[0])
    assert ack.result == first
    assert vehicle.counters["retries"] == 1


def test_setpoint_frames_masks_and_global(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="ardupilot", speedup=SPEEDUP, max_speed_h=20.0)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 5) == ACCEPTED
    wait_until(lambda: near(vehicle.position_ned, (0, 0, -5)), 5)

    gcs.setpoint(1, 10, 0, -5, mask=0x09F8)  # MAVSDK's position mask
    wait_until(lambda: near(vehicle.position_ned, (10, 0, -5)), 5)
    gcs.setpoint(1, 0, 5, 0, frame=mavlink.MAV_FRAME_LOCAL_OFFSET_NED)
    wait_until(lambda: near(vehicle.position_ned, (10, 5, -5)), 5)
    # Heading 90 deg (east): body forward 3 m is 3 m east.
    gcs.mav.set_position_target_local_ned_send(
        0,
        1,
        1,
        mavlink.MAV_FRAME_LOCAL_OFFSET_NED,
        0x09F8,
        0,
        0,
        0,
        0,
        0,
        0,
        0,
        0,
        0,
        math.pi / 2,
        0,
    )
    wait_until(lambda: abs(vehicle.yaw - math.pi / 2) < 1e-6, 5)
    gcs.setpoint(1, 3, 0, 0, mask=0x0DF8, frame=mavlink.MAV_FRAME_BODY_OFFSET_NED)
    wait_until(lambda: near(vehicle.position_ned, (10, 8, -5)), 5)

    gcs.mav.set_position_target_local_ned_send(  # velocity north 2 m/s
        0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0x0DC7, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0
    )
    wait_until(lambda: vehicle.velocity_ned == pytest.approx((2, 0, 0)), 5)
    wait_until(lambda: vehicle.velocity_ned == (0, 0, 0), 10)  # GUIDED velocity timeout (3 s)

    lat, lon, _ = vehicle.home.to_global((-4, -6, 0))
    gcs.mav.set_position_target_global_int_send(
        0,
        1,
        1,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        0x0DF8,
        round(lat * 1e7),
        round(lon * 1e7),
        7.0,
        0,
        0,
        0,
        0,
        0,
        0,
        0,
        0,
    )
    wait_until(lambda: near(vehicle.position_ned, (-4, -6, -7), tol=0.1), 5)

    before = vehicle.counters["rejected_setpoints"]
    for bad in [(NAN, 0, -5), (1e9, 0, -5), (0, math.inf, -5)]:
        gcs.setpoint(1, *bad)
    gcs.setpoint(1, 0, 0, -5, mask=0x0DFB)  # only part of the position: meaningless
    wait_until(lambda: vehicle.counters["rejected_setpoints"] == before + 4, 5)
    assert near(vehicle.position_ned, (-4, -6, -7), tol=0.1)


def test_parameters(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="px4", speedup=SPEEDUP, max_speed_h=4.0)
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    gcs.mav.param_request_list_send(1, 1)
    first = gcs.recv("PARAM_VALUE", 1)
    names = {first.param_id: first}
    while len(names) < first.param_count:
        m = gcs.recv("PARAM_VALUE", 1)
        names[m.param_id] = m
    assert names["MPC_XY_VEL_MAX"].param_value == pytest.approx(4.0)
    assert {m.param_index for m in names.values()} == set(range(first.param_count))

    gcs.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 7.5, mavlink.MAV_PARAM_TYPE_REAL32)
    gcs.recv(
        "PARAM_VALUE",
        1,
        where=lambda m: m.param_id == "MIS_TAKEOFF_ALT" and m.param_value == pytest.approx(7.5),
    )
    gcs.mav.param_set_send(1, 1, b"MPC_XY_VEL_MAX", -3.0, mavlink.MAV_PARAM_TYPE_REAL32)
    refused = gcs.recv("PARAM_VALUE", 1, where=lambda m: m.param_id == "MPC_XY_VEL_MAX")
    assert refused.param_value == pytest.approx(4.0)  # out of range: the old value comes back
    gcs.mav.param_request_read_send(1, 1, b"COM_OF_LOSS_T", -1)
    assert (
        gcs.recv("PARAM_VALUE", 1, where=lambda m: m.param_id == "COM_OF_LOSS_T").param_value == 1.0
    )
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[NAN] * 7) == ACCEPTED
    wait_until(lambda: fleet.vehicles[0].mode_name == "LOITER", 10)
    assert fleet.vehicles[0].position_ned[2] == pytest.approx(-7.5)


def test_requested_messages_and_rates(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="ardupilot", speedup=5.0)
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    assert (
        gcs.command(1, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
        == ACCEPTED
    )
    home = gcs.recv("HOME_POSITION", 1)
    assert home.latitude == round(fleet.vehicles[0].home.lat * 1e7)
    assert (
        gcs.command(1, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        == ACCEPTED
    )
    version = gcs.recv("AUTOPILOT_VERSION", 1)
    assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert gcs.command(1, mavlink.MAV_CMD_REQUEST_MESSAGE, 9999) == DENIED

    gps = mavlink.MAVLINK_MSG_ID_GPS_RAW_INT
    assert gcs.command(1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, gps, -1) == ACCEPTED
    gcs.recv("ATTITUDE", 1)
    gcs.conn.recv_match(type="GPS_RAW_INT", blocking=False)  # flush one in flight
    ticks = [gcs.recv("ATTITUDE", 1).time_boot_ms for _ in range(20)]
    assert gcs.conn.recv_match(type="GPS_RAW_INT", blocking=False) is None
    assert 1000 * 19 / (ticks[-1] - ticks[0]) == pytest.approx(10.0, rel=0.1)  # default 10 Hz
    assert gcs.command(1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, gps, 50_000) == ACCEPTED
    stamps = [gcs.recv("GPS_RAW_INT", 1).time_usec for _ in range(11)]
    assert 1e6 * 10 / (stamps[-1] - stamps[0]) == pytest.approx(20.0, rel=0.1)
    gcs.mav.request_data_stream_send(1, 1, mavlink.MAV_DATA_STREAM_POSITION, 2, 1)
    stamps = [gcs.recv("GLOBAL_POSITION_INT", 1).time_boot_ms for _ in range(6)]
    assert 1000 * 4 / (stamps[-1] - stamps[1]) == pytest.approx(2.0, rel=0.1)

    gcs.mav.mission_request_list_send(1, 1)
    count = gcs.recv("MISSION_COUNT", 1)
    assert (count.count, count.target_system) == (1, GCS_SYSID)  # ArduPilot: home, item 0
    sys_status = gcs.recv("SYS_STATUS", 1)
    for bit in (mavlink.MAV_SYS_STATUS_SENSOR_GPS, mavlink.MAV_SYS_STATUS_PREARM_CHECK):
        assert sys_status.onboard_control_sensors_health & bit
    fence = mavlink.MAV_SYS_STATUS_GEOFENCE  # no fence, not breached: MAVProxy says nothing
    assert sys_status.onboard_control_sensors_health & fence
    assert not sys_status.onboard_control_sensors_present & fence


def test_denied_commands_fault(make_fleet, gcs_factory):
    faults = Faults(deny_commands={mavlink.MAV_CMD_COMPONENT_ARM_DISARM})
    fleet = make_fleet(1, autopilot="px4", speedup=SPEEDUP, faults=faults)
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == DENIED
    fleet.vehicles[0].faults.deny_commands.clear()
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED


@pytest.mark.parametrize("link", ["udpin", "tcp"])
def test_other_links(make_fleet, gcs_factory, link):
    from mock_vehicles import free_port_block

    base = free_port_block(2, tcp=link == "tcp", stride=10 if link == "tcp" else 1)
    fleet = make_fleet(2, autopilot="ardupilot", speedup=SPEEDUP, link=link, base_port=base)
    assert fleet.client_urls[1].endswith(str(base + (10 if link == "tcp" else 1)))
    gcs = gcs_factory(fleet.client_urls[1])
    assert gcs.heartbeat(2).autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert gcs.command(2, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    assert fleet.vehicles[1].armed and not fleet.vehicles[0].armed


def test_command_int_and_set_mode(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="px4", speedup=SPEEDUP)
    one = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    gcs.mav.command_int_send(
        1,
        1,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        mavlink.MAV_CMD_NAV_TAKEOFF,
        0,
        0,
        NAN,
        0,
        0,
        NAN,
        0,
        0,
        6.0,
    )
    ack = gcs.recv("COMMAND_ACK", 1, where=lambda m: m.command == mavlink.MAV_CMD_NAV_TAKEOFF)
    assert (ack.result, ack.target_system) == (ACCEPTED, GCS_SYSID)
    wait_until(lambda: one.mode_name == "LOITER", 10)
    assert one.position_ned[2] == pytest.approx(-6.0)  # relative frame: 6 m above home
    gcs.mav.set_mode_send(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, (4 << 16) | (6 << 24))
    wait_until(lambda: one.mode_name == "LAND", 5)

    ap = make_fleet(1, autopilot="ardupilot", speedup=SPEEDUP)
    ap_gcs = gcs_factory(ap.client_urls[0])
    ap_gcs.heartbeat(1)
    ap_gcs.mav.set_mode_send(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 16)  # POSHOLD
    ack = ap_gcs.recv(
        "COMMAND_ACK", 1, where=lambda m: m.command == mavlink.MAVLINK_MSG_ID_SET_MODE
    )
    assert ack.result == ACCEPTED and ap.vehicles[0].mode_name == "POSHOLD"
    ap_gcs.mav.set_mode_send(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 99)
    ack = ap_gcs.recv(
        "COMMAND_ACK", 1, where=lambda m: m.command == mavlink.MAVLINK_MSG_ID_SET_MODE
    )
    assert ack.result == mavlink.MAV_RESULT_FAILED


def _all_params(gcs) -> dict[str, object]:
    """Every PARAM_VALUE a PARAM_REQUEST_LIST brings, by name."""
    gcs.mav.param_request_list_send(1, 1)
    first = gcs.recv("PARAM_VALUE", 1)
    names = {first.param_id: first}
    while len(names) < first.param_count:
        m = gcs.recv("PARAM_VALUE", 1)
        names[m.param_id] = m
    return names


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_a_realistic_parameter_table(one_vehicle, autopilot):
    _, _, gcs = one_vehicle(autopilot=autopilot, speedup=SPEEDUP)
    params = _all_params(gcs)
    assert len(params) >= 50
    types = {name: m.param_type for name, m in params.items()}
    if autopilot == "ardupilot":  # as ArduCopter SITL declares them (mavlink-facts.md)
        assert types["RTL_ALT"] == mavlink.MAV_PARAM_TYPE_INT32
        assert types["LAND_SPEED"] == mavlink.MAV_PARAM_TYPE_INT16
        assert types["DISARM_DELAY"] == types["FENCE_ENABLE"] == mavlink.MAV_PARAM_TYPE_INT8
        for name in ("WPNAV_SPEED", "WPNAV_ACCEL", "FS_GCS_TIMEOUT"):
            assert types[name] == mavlink.MAV_PARAM_TYPE_REAL32
        assert (params["RTL_ALT"].param_value, params["WPNAV_ACCEL"].param_value) == (1500, 250)
        assert "ARMING_CHECK" not in params and "RTL_ALT_M" not in params
    else:  # PX4 declares only INT32 and FLOAT, and sends integers bytewise
        assert set(types.values()) == {mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_REAL32}
        sys_id = params["MAV_SYS_ID"]
        assert sys_id.param_type == mavlink.MAV_PARAM_TYPE_INT32
        assert struct.unpack("<i", struct.pack("<f", sys_id.param_value))[0] == 1
        assert params["MIS_TAKEOFF_ALT"].param_value == pytest.approx(2.5)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_unknown_parameters_are_answered_as_the_firmware_does(one_vehicle, autopilot):
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=SPEEDUP)
    gcs.mav.param_request_read_send(1, 1, b"RTL_ALT_M", -1)  # MAVSDK 4.1 asks for it first
    gcs.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1.0, mavlink.MAV_PARAM_TYPE_REAL32)
    seen = []
    for _ in range(10):  # 1 s of vehicle time
        gcs.recv("ATTITUDE", 1)
        seen += [m for m in [gcs.conn.messages.get("PARAM_VALUE")] if m is not None]
    assert not seen  # neither autopilot answers an unknown name with a PARAM_VALUE
    assert vehicle.counters["unknown_params"] == 2
    text = gcs.conn.messages.get("STATUSTEXT")
    if autopilot == "px4":
        assert (text.severity, text.text) == (
            mavlink.MAV_SEVERITY_INFO,
            "[pm] unknown param: NO_SUCH_PARAM",
        )
    else:
        assert text is None


def _bytewise(value: int) -> float:
    """An integer as PX4 carries it in PARAM_VALUE / PARAM_SET: its bytes read as a float."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


@pytest.mark.parametrize(
    ("autopilot", "name", "wire", "ptype"),
    [
        ("px4", "NAV_DLL_ACT", _bytewise(2), mavlink.MAV_PARAM_TYPE_INT32),
        ("ardupilot", "DISARM_DELAY", 2.0, mavlink.MAV_PARAM_TYPE_INT8),  # C cast
    ],
)
def test_integer_parameters_in_each_autopilots_encoding(one_vehicle, autopilot, name, wire, ptype):
    _, _, gcs = one_vehicle(autopilot=autopilot, speedup=SPEEDUP)
    gcs.mav.param_set_send(1, 1, name.encode(), wire, ptype)
    echoed = gcs.recv("PARAM_VALUE", 1, where=lambda m: m.param_id == name)
    assert (echoed.param_value, echoed.param_type) == (pytest.approx(wire), ptype)
    gcs.mav.param_request_read_send(1, 1, name.encode(), -1)
    assert gcs.recv("PARAM_VALUE", 1, where=lambda m: m.param_id == name).param_value == (
        pytest.approx(wire)
    )
