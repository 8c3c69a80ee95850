"""Random, mutated and hostile input is counted and dropped; the vehicle keeps answering."""

from __future__ import annotations

import random
import select
import socket

import pytest
from mockgcs import wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles import free_port_block

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]


def _valid_frames(sysid: int) -> list[bytes]:
    """A spread of well-formed frames to mutate, including absurd values."""
    mav = mavlink.MAVLink(None, 255, 190)
    nan = float("nan")
    msgs = [
        mav.command_long_encode(sysid, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
        mav.command_long_encode(sysid, 1, 22, 0, nan, nan, nan, nan, nan, nan, 1e30),
        mav.command_int_encode(sysid, 1, 6, 176, 0, 0, 1, 2**31, nan, 0, 2**31 - 1, -(2**31), nan),
        mav.set_position_target_local_ned_encode(0, sysid, 1, 1, 0, nan, 1e38, -1e38, *[nan] * 8),
        mav.set_position_target_local_ned_encode(0, sysid, 1, 77, 0xFFFF, *[0.0] * 11),
        mav.set_position_target_global_int_encode(
            0, sysid, 1, 6, 0, 2**31 - 1, -(2**31), nan, *[0.0] * 8
        ),
        mav.param_set_encode(sysid, 1, b"MPC_XY_VEL_MAX", nan, 9),
        mav.param_set_encode(sysid, 1, b"\xff" * 16, 1.0, 200),
        mav.param_request_read_encode(sysid, 1, b"", 30000),
        mav.request_data_stream_encode(sysid, 1, 255, 65535, 1),
        mav.set_mode_encode(sysid, 255, 0xFFFFFFFF),
        mav.mission_request_list_encode(sysid, 1, 255),
        mav.heartbeat_encode(6, 8, 0, 0, 0),
    ]
    return [bytes(m.pack(mav)) for m in msgs]


def _mutate(rng: random.Random, frame: bytes) -> bytes:
    data = bytearray(frame)
    choice = rng.randrange(5)
    if choice == 0:  # bit flips (bad CRC, or a corrupt header)
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
    elif choice == 1:  # truncated
        data = data[: rng.randrange(1, len(data))]
    elif choice == 2:  # unknown message id with a plausible header
        data[7:10] = rng.randrange(60000, 2**24).to_bytes(3, "little")
    elif choice == 3:  # several frames and garbage glued together
        data = data + bytes(rng.randrange(256) for _ in range(rng.randrange(40))) + data
    else:  # length field lies
        data[1] = rng.randrange(256)
    return bytes(data)


def _hostile_datagrams(rng: random.Random, sysid: int, n: int) -> list[bytes]:
    frames = _valid_frames(sysid)
    out = []
    for i in range(n):
        if i % 3 == 0:
            out.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))))
        elif i % 3 == 1:
            out.append(_mutate(rng, rng.choice(frames)))
        else:
            out.append(rng.choice(frames))
    return out


def test_udp_fuzz_leaves_vehicle_responsive(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="px4", speedup=10.0, seed=7)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    # Where the vehicle sends from = where it listens; the socket is non-blocking, and on a
    # busy machine the vehicle's next datagram may not be there yet.
    assert select.select([gcs.conn.port], [], [], 10.0)[0], "no datagram from the vehicle"
    _, addr = gcs.conn.port.recvfrom(512)
    rng = random.Random(1234)
    datagrams = _hostile_datagrams(rng, 1, 5000)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as attacker:
        # In bursts the kernel's receive buffer holds; every datagram bumps some counter.
        for start in range(0, len(datagrams), 100):
            for datagram in datagrams[start : start + 100]:
                attacker.sendto(datagram, addr)
            wait_until(lambda n=start + 100: sum(vehicle.counters.values()) >= n, 10)
    counters = vehicle.counters
    assert counters["bad_data"] > 500 and counters["unknown_message"] > 50
    assert counters["rejected_setpoints"] > 100
    assert fleet.running

    # Still itself: heartbeats keep coming and commands are answered.
    gcs.drain()
    gcs.recv("HEARTBEAT", 1)
    assert (
        gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
        == mavlink.MAV_RESULT_ACCEPTED
    )
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    assert vehicle.armed
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0) == mavlink.MAV_RESULT_ACCEPTED
    for speed in ("speed_h", "speed_up", "speed_down"):
        assert 0 < vehicle.params.get(speed) < 100  # NaN PARAM_SETs were refused


def test_tcp_stream_resynchronises_after_garbage(make_fleet, gcs_factory):
    base = free_port_block(1, tcp=True)
    fleet = make_fleet(1, autopilot="ardupilot", speedup=10.0, link="tcp", base_port=base)
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    rng = random.Random(99)
    for datagram in _hostile_datagrams(rng, 1, 500):
        gcs.conn.write(datagram)
    gcs.conn.write(bytes(rng.randrange(256) for _ in range(300)))
    wait_until(lambda: fleet.vehicles[0].counters["bad_data"] > 50, 10)
    # A valid command after the garbage is found and answered (sent twice: the first may be
    # swallowed by a half frame left in the stream, as on any MAVLink byte stream).
    for _ in range(2):
        gcs.mav.command_long_send(
            1,
            1,
            mavlink.MAV_CMD_REQUEST_MESSAGE,
            0,
            mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
            0,
            0,
            0,
            0,
            0,
            0,
        )
    assert gcs.recv("AUTOPILOT_VERSION", 1).uid == 1
    assert fleet.running
