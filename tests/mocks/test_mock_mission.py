"""The mission protocol (mission, fence, rally) and flying a mission in PX4 Mission / ArduPilot
AUTO, with pymavlink as a ground station uploads and downloads."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import pytest
from mockgcs import near, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles import ARDUPILOT, Faults, Home
from mock_vehicles.fence import KINDS, Limits, breached, describe
from mock_vehicles.mission import Item

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
FENCE, RALLY = mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY
POLYGON_IN = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION


def _item(
    vehicle,
    command: int,
    ned: tuple[float, float, float] | None = None,
    params: tuple[float, float, float, float] = (0, 0, 0, 0),
) -> tuple:
    """(frame, command, params, x, y, z) of an item at local NED `ned` (None: no position)."""
    if ned is None:
        return (REL, command, params, 0, 0, 0.0)
    lat, lon, _ = vehicle.home.to_global(ned)
    return (REL, command, params, round(lat * 1e7), round(lon * 1e7), -ned[2])


def upload(gcs, items: list[tuple], kind: int = 0, as_int: bool = True) -> int:
    """MISSION_COUNT, answer each MISSION_REQUEST_INT; the MISSION_ACK result."""
    gcs.send2(gcs.mav2.mission_count_encode(1, 1, len(items), kind))
    while True:
        msg = gcs.recv(["MISSION_REQUEST_INT", "MISSION_ACK"], 1)
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        frame, command, params, x, y, z = items[msg.seq]
        if as_int:
            gcs.send2(
                gcs.mav2.mission_item_int_encode(
                    1, 1, msg.seq, frame, command, 0, 1, *params, x, y, z, kind
                )
            )
        else:  # as MAVProxy and QGC WPL files do: degrees as floats
            gcs.send2(
                gcs.mav2.mission_item_encode(
                    1, 1, msg.seq, frame, command, 0, 1, *params, x / 1e7, y / 1e7, z, kind
                )
            )


def download(gcs, kind: int = 0) -> list:
    """MISSION_REQUEST_LIST, then each item by MISSION_REQUEST_INT; the items."""
    gcs.send2(gcs.mav2.mission_request_list_encode(1, 1, kind))
    count = gcs.recv("MISSION_COUNT", 1, where=lambda m: m.mission_type == kind).count
    items = []
    for seq in range(count):
        gcs.send2(gcs.mav2.mission_request_int_encode(1, 1, seq, kind))
        items.append(gcs.recv("MISSION_ITEM_INT", 1, where=lambda m, s=seq: m.seq == s))
    gcs.send2(gcs.mav2.mission_ack_encode(1, 1, mavlink.MAV_MISSION_ACCEPTED, kind))
    return items


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_upload_download_clear_for_mission_fence_and_rally(one_vehicle, autopilot):
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=10.0)
    home_item = autopilot == "ardupilot"  # ArduPilot's mission starts with home
    mission = [_item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (0, 0, 0))] if home_item else []
    mission += [
        _item(vehicle, mavlink.MAV_CMD_NAV_TAKEOFF, (0, 0, -5)),
        _item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (30, 20, -8), (2.0, 1.5, 0, math.nan)),
        _item(vehicle, mavlink.MAV_CMD_NAV_LAND, (30, 20, 0)),
    ]
    assert upload(gcs, mission) == mavlink.MAV_MISSION_ACCEPTED
    back = download(gcs)
    assert [(m.command, m.x, m.y, m.z) for m in back][home_item:] == [
        (c, x, y, z) for _, c, _, x, y, z in mission
    ][home_item:]
    assert back[1 + home_item].param1 == 2.0 and math.isnan(back[1 + home_item].param4)
    if home_item:
        assert (back[0].x, back[0].z) == (round(vehicle.home.lat * 1e7), vehicle.home.alt)
    fence = [
        (
            REL,
            mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
            (100, 0, 0, 0),
            *_item(vehicle, 0, (0, 0, 0))[3:],
        )
    ]
    rally = [_item(vehicle, mavlink.MAV_CMD_NAV_RALLY_POINT, (10, 10, -10))]
    assert upload(gcs, fence, FENCE, as_int=False) == mavlink.MAV_MISSION_ACCEPTED
    assert upload(gcs, rally, RALLY) == mavlink.MAV_MISSION_ACCEPTED
    assert download(gcs, FENCE)[0].param1 == 100
    assert download(gcs, RALLY)[0].command == mavlink.MAV_CMD_NAV_RALLY_POINT
    gcs.send2(gcs.mav2.mission_count_encode(1, 1, 1000, 0))  # more than it holds
    assert gcs.recv("MISSION_ACK", 1).type == mavlink.MAV_MISSION_NO_SPACE
    gcs.send2(gcs.mav2.mission_clear_all_encode(1, 1, mavlink.MAV_MISSION_TYPE_ALL))
    assert gcs.recv("MISSION_ACK", 1).type == mavlink.MAV_MISSION_ACCEPTED
    assert [len(download(gcs, k)) for k in (0, FENCE, RALLY)] == [int(home_item), 0, 0]


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_ardupilot_refuses_an_item_with_a_nan_where_its_command_takes_none(one_vehicle, autopilot):
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=10.0)
    kept = [_item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (0, 0, 0))] * 2
    assert upload(gcs, kept) == mavlink.MAV_MISSION_ACCEPTED
    nan = math.nan
    rtl = _item(vehicle, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, None, (nan, nan, nan, nan))
    answer = upload(gcs, [*kept, rtl])  # MAVSDK's mission ends so on ArduPilot
    if autopilot == "px4":
        assert answer == mavlink.MAV_MISSION_ACCEPTED
        assert len(download(gcs)) == 3
    else:  # AP_Mission::sanity_check_params; the upload ends, the old mission stays
        assert answer == mavlink.MAV_MISSION_INVALID_PARAM1
        assert len(download(gcs)) == 2
        inf_speed = _item(vehicle, mavlink.MAV_CMD_DO_CHANGE_SPEED, None, (1, math.inf, -1, 0))
        assert upload(gcs, [kept[0], inf_speed]) == mavlink.MAV_MISSION_INVALID_PARAM2


def test_px4_flies_a_mission(one_vehicle):
    params = {"MPC_LAND_SPEED": 3.0, "NAV_ACC_RAD": 0.5}
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=10.0, params=params)
    mission = [
        _item(vehicle, mavlink.MAV_CMD_NAV_TAKEOFF, (0, 0, -5)),
        _item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (20, 0, -5), (1.0, 0, 0, math.nan)),
        _item(vehicle, mavlink.MAV_CMD_DO_CHANGE_SPEED, None, (1, 2.0, -1, 0)),
        _item(vehicle, mavlink.MAV_CMD_NAV_LOITER_TIME, (20, 10, -6), (2.0, 0, 0, 0)),
        _item(vehicle, mavlink.MAV_CMD_NAV_LAND, (20, 10, 0)),
    ]
    assert upload(gcs, mission) == mavlink.MAV_MISSION_ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_MISSION_START, 0, 0) == ACCEPTED
    assert vehicle.mode_name == "MISSION"
    assert gcs.command(1, ARM, 1) == ACCEPTED
    reached, slow_leg = [], []

    def watch() -> bool:
        msg = gcs.recv(["MISSION_ITEM_REACHED", "LOCAL_POSITION_NED"], 1)
        if msg.get_type() == "MISSION_ITEM_REACHED":
            reached.append(msg.seq)
        elif len(reached) == 3 and math.hypot(msg.vx, msg.vy) > 0:  # after the speed change
            slow_leg.append(math.hypot(msg.vx, msg.vy))
        return len(reached) == 5

    wait_until(watch, 30)
    assert reached == [0, 1, 2, 3, 4]  # PX4 reports its DO_ items reached too
    assert max(slow_leg) == pytest.approx(2.0)
    wait_until(lambda: not vehicle.armed, 10)  # COM_DISARM_LAND after touchdown
    assert near(vehicle.position_ned, (20, 10, 0), 0.02)
    assert "LOITER" in [m for _, m in vehicle.mode_history][-2:]  # Hold once the mission ended


def test_ardupilot_flies_a_mission_uploaded_as_mission_items(one_vehicle):
    params = {"LAND_SPEED": 300, "WPNAV_RADIUS": 50}
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0, params=params)
    mission = [
        _item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (0, 0, 0)),  # home
        _item(vehicle, mavlink.MAV_CMD_NAV_TAKEOFF, (0, 0, -6)),
        _item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (-15, 12, -6)),
        _item(vehicle, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH),
    ]
    assert gcs.set_mode(1, "ardupilot", "AUTO") == mavlink.MAV_RESULT_FAILED  # no mission
    assert upload(gcs, mission, as_int=False) == mavlink.MAV_MISSION_ACCEPTED
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    assert gcs.set_mode(1, "ardupilot", "AUTO") == ACCEPTED
    current = gcs.recv("MISSION_CURRENT", 1, where=lambda m: m.seq == 2, timeout=20)
    assert current.total == 4
    gcs.recv("MISSION_ITEM_REACHED", 1, where=lambda m: m.seq == 2, timeout=20)
    wait_until(lambda: vehicle.mode_name == "RTL", 20)
    wait_until(lambda: vehicle.landed and not vehicle.armed, 30)
    assert near(vehicle.position_ned, (0, 0, 0), 0.02)
    assert [m for _, m in vehicle.mode_history] == ["STABILIZE", "GUIDED", "AUTO", "RTL"]


def test_set_current(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=10.0)
    items = [_item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (n, 0, -5)) for n in (5, 10, 15)]
    assert upload(gcs, items) == mavlink.MAV_MISSION_ACCEPTED
    gcs.mav.mission_set_current_send(1, 1, 2)
    assert gcs.recv("MISSION_CURRENT", 1, where=lambda m: m.seq == 2).total == 3
    assert gcs.command(1, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 7) == mavlink.MAV_RESULT_DENIED
    gcs.mav.mission_request_int_send(1, 1, 1, 0)
    assert gcs.recv("MISSION_ITEM_INT", 1).current == 1


def test_fence_geometry():
    home = Home(47.0, 8.0, 400.0)

    def vertex(command: int, n: float, e: float, count: int = 0) -> Item:
        lat, lon, _ = home.to_global((n, e, 0.0))
        return Item(REL, command, 1, (count, 0, 0, 0), round(lat * 1e7), round(lon * 1e7), 0.0)

    square = [vertex(POLYGON_IN, n, e, 4) for n, e in ((-10, -10), (-10, 10), (10, 10), (10, -10))]
    hole = [vertex(mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 5, 5, 2)]  # radius 2 m
    fence = [*square, *hole]
    for pos, out in [
        ((0, 0, -5), False),
        ((11, 0, -5), True),
        ((5, 5, -5), True),
        ((5, 7.5, -5), False),
        ((-9.9, 9.9, 0), False),
    ]:
        assert breached(pos, home, fence, Limits(), True) == ({"zones"} if out else set()), pos
    assert not breached((50, 0, -5), home, fence, Limits(), False)  # zones off
    assert breached((0, 0, -31), home, [], Limits(max_alt=30.0), True) == {"alt"}
    assert breached((30, 40, -31), home, [], Limits(30.0, 49.0), True) == {"alt", "distance"}
    assert breached((30, 40, -1), home, [], Limits(max_distance=49.0), True) == {"distance"}
    assert not breached((30, 40, -1), home, [], Limits(max_distance=51.0), True)
    names = ARDUPILOT.fence_names
    assert describe(frozenset({"zones"}), names) == "Polygon fence"
    assert describe(frozenset({"zones", "alt"}), names) == "Max Alt and Polygon fences"
    assert describe(frozenset(KINDS), names) == "Max Alt, Circle and Polygon fences"


def test_ardupilot_inclusion_circle_breach_lands(one_vehicle):
    params = {"FENCE_ENABLE": 1, "FENCE_TYPE": 4, "FENCE_ACTION": 2}
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0, params=params)
    center = _item(vehicle, 0, (0, 0, 0))
    circle = [(REL, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, (15, 0, 0, 0), *center[3:])]
    assert upload(gcs, circle, FENCE) == mavlink.MAV_MISSION_ACCEPTED
    fenced = gcs.recv("SYS_STATUS", 1)
    geofence = mavlink.MAV_SYS_STATUS_GEOFENCE
    assert fenced.onboard_control_sensors_present & fenced.onboard_control_sensors_health & geofence
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 5) == ACCEPTED
    wait_until(lambda: vehicle.position_ned[2] == pytest.approx(-5.0), 10)
    gcs.setpoint(1, 30.0, 0.0, -5.0)
    texts = gcs.texts_until(lambda: vehicle.mode_name == "LAND")  # FENCE_ACTION 2
    assert vehicle.position_ned[0] == pytest.approx(15.0, abs=0.25)  # one step past the edge
    # AC_Fence's words: a fence item (circle or polygon) belongs to its "Polygon" fence
    assert texts == [("Polygon fence breached", mavlink.MAV_SEVERITY_NOTICE)]
    breach = gcs.recv(
        "SYS_STATUS", 1, where=lambda m: not m.onboard_control_sensors_health & geofence
    )
    assert breach.onboard_control_sensors_enabled & geofence


def test_px4_altitude_limit_breach_returns(one_vehicle):
    params = {"GF_MAX_VER_DIST": 8.0, "GF_ACTION": 3, "COM_OF_LOSS_T": 5.0}
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=10.0, params=params)
    assert gcs.command(1, ARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[math.nan] * 7) == ACCEPTED
    wait_until(lambda: vehicle.mode_name == "LOITER", 10)
    assert gcs.enter_offboard(1, (0, 0, -12)) == ACCEPTED
    texts = gcs.texts_until(lambda: vehicle.mode_name == "RTL")  # GF_ACTION 3 above 8 m
    assert [m for _, m in vehicle.mode_history][-2:] == ["OFFBOARD", "RTL"]
    assert texts == [("Failsafe activated", mavlink.MAV_SEVERITY_CRITICAL)]


def test_ardupilot_breach_and_clear_texts(one_vehicle):
    # FENCE_ACTION 0 (report only): ArduPilot still names the breach, then its clearing.
    params = {"FENCE_ENABLE": 1, "FENCE_TYPE": 3, "FENCE_ACTION": 0, "FENCE_ALT_MAX": 10}
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0, params=params)
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 5) == ACCEPTED
    wait_until(lambda: vehicle.position_ned[2] == pytest.approx(-5.0), 10)
    gcs.setpoint(1, 0.0, 0.0, -12.0)
    texts = gcs.texts_until(lambda: vehicle.fence_breached)
    gcs.setpoint(1, 0.0, 0.0, -5.0)
    texts += gcs.texts_until(lambda: not vehicle.fence_breached)
    texts += gcs.texts_until(lambda: vehicle.position_ned[2] > -6.0)
    notice = mavlink.MAV_SEVERITY_NOTICE
    assert texts == [("Max Alt fence breached", notice), ("Fence breach cleared", notice)]
    assert vehicle.mode_name == "GUIDED"


def answer_requests(
    gcs,
    items: list[tuple],
    kind: int,
    skip: set[int],
    until_s: float,
    done: Callable[[], bool] = lambda: False,
) -> Any:
    """Answer MISSION_REQUEST_INTs with `items`, never resending by ourselves and leaving the
    first request for each seq in `skip` unanswered (as if that item were lost); the
    MISSION_ACK, or None if none came within `until_s` wall seconds or `done()` holds."""
    skipped: set[int] = set()
    deadline = time.monotonic() + until_s
    while time.monotonic() < deadline and not done():
        msg = gcs.conn.recv_match(
            type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=0.05
        )
        if msg is None or msg.get_srcSystem() != 1:
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg
        if msg.seq in skip and msg.seq not in skipped:
            skipped.add(msg.seq)
            continue
        frame, command, params, x, y, z = items[msg.seq]
        gcs.send2(
            gcs.mav2.mission_item_int_encode(
                1, 1, msg.seq, frame, command, 0, 1, *params, x, y, z, kind
            )
        )
    return None


@pytest.mark.parametrize(("autopilot", "retry_s"), [("px4", 0.25), ("ardupilot", 1.0)])
def test_a_lost_item_is_requested_again(one_vehicle, autopilot, retry_s):
    # The ground station answers requests only: without the vehicle's re-request the upload
    # would stall at the item that was lost.
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=5.0)
    items = [_item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (10.0 * i, 0, -5)) for i in range(5)]
    gcs.send2(gcs.mav2.mission_count_encode(1, 1, len(items), 0))
    ack = answer_requests(gcs, items, 0, skip={0, 2, 4}, until_s=20)
    assert ack is not None and ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert vehicle.counters["mission_retries"] >= 3
    back = download(gcs)
    assert [m.x for m in back][-4:] == [x for _, _, _, x, _, _ in items][-4:]


def test_an_upload_under_packet_loss_completes(one_vehicle):
    # 30 % of the frames lost each way; the ground station repeats only its MISSION_COUNT
    # until the first request comes, then answers requests: the vehicle's re-requests do
    # the rest.
    faults = Faults(loss_in=0.3, loss_out=0.3)
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=5.0, faults=faults, seed=7)
    items = [_item(vehicle, mavlink.MAV_CMD_NAV_WAYPOINT, (5.0 * i, 0, -5)) for i in range(20)]
    gcs.conn.recv_match(type="MISSION_REQUEST_INT", blocking=False)

    def requested() -> bool:
        gcs.send2(gcs.mav2.mission_count_encode(1, 1, len(items), 0))
        return gcs.conn.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=0.2)

    first_request = wait_until(requested, 20)
    frame, command, params, x, y, z = items[first_request.seq]
    gcs.send2(
        gcs.mav2.mission_item_int_encode(
            1, 1, first_request.seq, frame, command, 0, 1, *params, x, y, z, 0
        )
    )
    # Judged by the vehicle's own state: its one MISSION_ACK may be among the 30 % lost.
    ack = answer_requests(gcs, items, 0, skip=set(), until_s=30, done=vehicle.has_mission)
    assert vehicle.has_mission()  # stored once the last item came
    assert ack is None or ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert vehicle.counters["mission_retries"] > 0 and vehicle.counters["dropped_in"] > 0


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_an_upload_left_unanswered_is_given_up(one_vehicle, autopilot):
    # PX4: "Operation timeout" after 5 s without an item; ArduPilot: OPERATION_CANCELLED after 8 s.
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=10.0)
    gcs.send2(gcs.mav2.mission_count_encode(1, 1, 3, 0))
    gcs.recv("MISSION_REQUEST_INT", 1)
    if autopilot == "px4":
        text = gcs.recv("STATUSTEXT", 1, timeout=10, where=lambda m: "timeout" in m.text)
        assert (text.text, text.severity) == ("Operation timeout", mavlink.MAV_SEVERITY_CRITICAL)
        assert vehicle.sim_time >= 5.0
    else:
        ack = gcs.recv("MISSION_ACK", 1, timeout=10)
        assert ack.type == mavlink.MAV_MISSION_OPERATION_CANCELLED and vehicle.sim_time >= 8.0
    retries = vehicle.counters["mission_retries"]
    idle_until = vehicle.sim_time + 2.0
    wait_until(lambda: gcs.drain() or vehicle.sim_time >= idle_until, 10)
    assert vehicle.counters["mission_retries"] == retries  # no more requests once given up
    assert not vehicle.has_mission()
