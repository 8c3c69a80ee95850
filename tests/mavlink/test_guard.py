"""The safety layer at the link: believed telemetry, fenced setpoints, ACKs matched to the
command that waits for them, other ground stations noticed. A scripted vehicle (pymavlink
over a real UDP socket on 127.0.0.1) sends exactly the frames each case needs."""

from __future__ import annotations

import math
import socket
import threading
from collections.abc import Iterator

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from coopnav_mav.mavlink import CommandResult, Ned
from coopnav_mav.mavlink.guard import Fence, Plausibility, TelemetryGuard, setpoint_refusal
from coopnav_mav.mavlink.link import MavlinkLink
from coopnav_mav.mavlink.vehicle import wait_until
from mock_vehicles import free_udp_port_block

pytestmark = pytest.mark.integration

ENC = mavlink.MAVLink(None, 1, 1)
AREA = Fence((-10.0, 10.0), (-10.0, 10.0), (-30.0, 1.0))


def local(x: float, y: float = 0.0, z: float = -2.0) -> mavlink.MAVLink_message:
    return ENC.local_position_ned_encode(0, x, y, z, 0.0, 0.0, 0.0)


def glob(lat: float, lon: float = 8.5, alt_m: float = 500.0) -> mavlink.MAVLink_message:
    return ENC.global_position_int_encode(
        0, int(lat * 1e7), int(lon * 1e7), int(alt_m * 1000), 0, 0, 0, 0, 0
    )


def setpoint(n: float, e: float, d: float) -> mavlink.MAVLink_message:
    return ENC.set_position_target_local_ned_encode(
        0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0x09F8, n, e, d, 0, 0, 0, 0, 0, 0, 0, 0
    )


# -- the guard and the fence as functions ---------------------------------------------
def test_non_finite_and_out_of_range_samples_are_dropped_with_their_reason():
    guard = TelemetryGuard(Plausibility())
    assert guard.admit(1, local(0.0), 0.0)
    assert not guard.admit(1, local(math.nan), 0.1)
    assert not guard.admit(1, glob(91.0), 0.1)
    assert guard.admit(1, glob(47.0), 0.1)
    state = guard.state(1)
    assert state.rejected == 2
    assert state.reasons == {
        "non-finite field": 1,
        "latitude, longitude or altitude out of range": 1,
    }


def test_a_jump_faster_than_the_vehicle_flies_is_never_believed_however_long_it_lasts():
    guard = TelemetryGuard(Plausibility(max_speed_m_s=15.0, margin_m=3.0), time_scale=1.0)
    assert guard.admit(1, local(0.0), 0.0)
    assert guard.admit(1, local(1.0), 0.1)  # 10 m/s: believable
    # +40 m: rejected at once, and still after 10 s (the allowed jump stops growing at 1 s)
    assert not any(guard.admit(1, local(41.0), t) for t in (0.12, 0.5, 2.0, 10.0))
    # the glitch ends: back near the last believed position, believed again
    assert guard.admit(1, local(3.0), 10.5)


def test_on_the_ground_a_position_may_jump_but_no_fix_is_never_believed():
    guard = TelemetryGuard(Plausibility(max_speed_m_s=15.0, margin_m=3.0))
    # ArduPilot before its GPS fix: (0, 0); then the real position, 17,000 km away
    assert not guard.admit(1, glob(0.0, 0.0), 0.0, armed=False)
    assert guard.admit(1, glob(-35.36, 149.16), 0.1, armed=False)
    assert guard.admit(1, local(0.0), 0.1, armed=False)
    assert guard.admit(1, local(30.0), 0.2, armed=False)  # an estimator converging
    assert not guard.admit(1, local(60.0), 0.3, armed=True)  # in flight: a jump
    assert guard.state(1).reasons == {"no fix (latitude = longitude = 0)": 1, "jump of 30.0 m": 1}


def test_the_jump_allowance_is_in_vehicle_time():
    fast = TelemetryGuard(Plausibility(max_speed_m_s=10.0, margin_m=0.0), time_scale=50.0)
    slow = TelemetryGuard(Plausibility(max_speed_m_s=10.0, margin_m=0.0), time_scale=1.0)
    for guard in (fast, slow):
        guard.admit(1, local(0.0), 0.0)
    # 5 m in 20 ms of wall time: 1 s of vehicle time at speedup 50, 250 m/s at speedup 1
    assert fast.admit(1, local(5.0), 0.02)
    assert not slow.admit(1, local(5.0), 0.02)


def test_the_fence_passes_finite_setpoints_inside_it_only():
    assert setpoint_refusal(AREA, setpoint(1.0, -2.0, -5.0)) is None
    assert "outside the mission fence" in setpoint_refusal(AREA, setpoint(11.0, 0.0, -5.0))
    assert "outside the mission fence" in setpoint_refusal(AREA, setpoint(0.0, 0.0, -31.0))
    assert setpoint_refusal(AREA, setpoint(math.nan, 0.0, -5.0)) == "a non-finite field"
    assert setpoint_refusal(AREA, setpoint(0.0, math.inf, -5.0)) == "a non-finite field"
    moved = AREA.shifted(Ned(5.0, -1.0, 0.5))
    assert (moved.north, moved.east, moved.down) == ((-5.0, 15.0), (-11.0, 9.0), (-29.5, 1.5))


# -- the link, with a scripted vehicle on the other end of a UDP socket -----------------
class ScriptedVehicle:
    """sysid 1 / compid 1 talking to a ground station's udpin port; it says only what the
    test tells it to, and collects what it receives."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", source_system=1, source_component=1
        )

    def heartbeat(self, custom_mode: int = 0, armed: bool = False) -> None:
        flags = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0
        )
        self.send(
            ENC.heartbeat_encode(
                mavlink.MAV_TYPE_QUADROTOR,
                mavlink.MAV_AUTOPILOT_PX4,
                flags,
                custom_mode,
                mavlink.MAV_STATE_STANDBY,
            )
        )

    def send(self, msg: mavlink.MAVLink_message, encoder: mavlink.MAVLink = ENC) -> None:
        self.conn.write(msg.pack(encoder))

    def ack(
        self,
        command: int,
        result: int = mavlink.MAV_RESULT_ACCEPTED,
        target: int = 255,
        compid: int = 1,
    ) -> None:
        encoder = mavlink.MAVLink(None, 1, compid)
        self.send(encoder.command_ack_encode(command, result, 0, 0, target, 190), encoder)

    def first(self, kind: str, timeout_s: float = 2.0) -> mavlink.MAVLink_message | None:
        return self.conn.recv_match(type=kind, blocking=True, timeout=timeout_s)

    def received(self, kind: str, timeout_s: float = 0.3) -> list[mavlink.MAVLink_message]:
        got = []
        while m := self.conn.recv_match(type=kind, blocking=True, timeout=timeout_s):
            got.append(m)
        return got

    def close(self) -> None:
        self.conn.close()


@pytest.fixture
def scripted() -> Iterator[tuple[MavlinkLink, ScriptedVehicle]]:
    port = free_udp_port_block(1)
    link = MavlinkLink(f"udpin:127.0.0.1:{port}", heartbeat=False).open()
    vehicle = ScriptedVehicle(port)
    vehicle.heartbeat()
    assert link.wait_vehicles(1, 5.0) == [1]
    yield link, vehicle
    vehicle.close()
    link.close()


@pytest.mark.timeout(30)
def test_the_link_keeps_no_unbelievable_sample_and_counts_it(scripted):
    link, vehicle = scripted
    vehicle.heartbeat(armed=True)  # in flight: jumps count
    assert link.wait_for(lambda: link.state(1).heartbeats >= 2, 10.0)
    vehicle.send(local(1.0))
    assert link.wait_for(lambda: "LOCAL_POSITION_NED" in link.state(1).messages, 10.0)
    vehicle.send(local(math.nan))
    vehicle.send(local(1.0, 41.0))
    assert wait_until(lambda: link.guard.state(1).rejected == 2, 10.0)
    assert link.last(1, "LOCAL_POSITION_NED").x == 1.0
    assert link.last(1, "LOCAL_POSITION_NED").y == 0.0


@pytest.mark.timeout(30)
def test_no_setpoint_leaves_without_a_fence_or_outside_it(scripted):
    link, vehicle = scripted
    assert not link.send(setpoint(1.0, 1.0, -3.0))  # no fence yet: nothing leaves
    link.set_fence(1, AREA)
    assert link.send(setpoint(2.0, 2.0, -3.0))
    assert not link.send(setpoint(500.0, 2.0, -3.0))
    assert not link.send(setpoint(math.nan, 2.0, -3.0))
    link.send_raw(setpoint(3.0, 3.0, -3.0).pack(ENC) + setpoint(3.0, 3e6, -3.0).pack(ENC))
    got = [(m.x, m.y) for m in vehicle.received("SET_POSITION_TARGET_LOCAL_NED")]
    assert got == [(2.0, 2.0), (3.0, 3.0)]
    assert link.state(1).blocked == 4
    assert "outside the mission fence" in link.state(1).blocked_reason


@pytest.mark.timeout(30)
def test_a_duplicate_ack_never_answers_the_next_command(scripted):
    link, vehicle = scripted
    mode = mavlink.MAV_CMD_DO_SET_MODE

    # first command: answered twice (as PX4 does); the second ACK arrives after the answer
    def answer_twice() -> None:
        assert vehicle.first("COMMAND_LONG")
        vehicle.ack(mode)
        vehicle.ack(mode)

    t = threading.Thread(target=answer_twice)
    t.start()
    assert link.command_long(1, mode, [1, 6, 0], timeout_s=1.0, retries=1) is CommandResult.ACCEPTED
    t.join()
    # the next command of that id goes unanswered: the duplicate must not answer it
    assert link.command_long(1, mode, [1, 4, 3], timeout_s=0.2, retries=2) is CommandResult.TIMEOUT
    assert link.state(1).stray_acks == 1


@pytest.mark.timeout(30)
def test_unsolicited_and_wrong_component_acks_are_strays(scripted):
    link, vehicle = scripted
    land = mavlink.MAV_CMD_NAV_LAND
    vehicle.ack(land)  # nobody asked
    assert wait_until(lambda: link.state(1).stray_acks == 1, 10.0)

    def answer_from_the_camera() -> None:
        assert vehicle.first("COMMAND_LONG")
        vehicle.ack(land, compid=100)

    t = threading.Thread(target=answer_from_the_camera)
    t.start()
    assert link.command_long(1, land, [], timeout_s=0.3, retries=1) is CommandResult.TIMEOUT
    t.join()
    assert link.state(1).stray_acks == 2


@pytest.mark.timeout(30)
def test_another_ground_station_is_noticed(scripted):
    link, vehicle = scripted
    vehicle.ack(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, target=200)  # it answered sysid 200
    assert wait_until(lambda: link.state(1).other_gcs == {200}, 10.0)
    other = mavutil.mavlink_connection(
        link.device.replace("udpin", "udpout"), source_system=254, source_component=190
    )
    try:
        gcs = mavlink.MAVLink(None, 254, 190)
        other.write(
            gcs.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(
                gcs
            )
        )
        assert wait_until(lambda: link.other_gcs_heartbeats == {254}, 10.0)
    finally:
        other.close()


def test_a_udpin_port_in_use_is_refused():
    port = free_udp_port_block(1)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", port))
        with pytest.raises(OSError):
            MavlinkLink(f"udpin:127.0.0.1:{port}").open()
