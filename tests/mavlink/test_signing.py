"""MAVLink 2 signing in the ground station's link: frames we sign verify in pymavlink, frames
pymavlink signs verify in ours, and a keyed link believes only its key; a udpin link answers
only its vehicles. Real sockets on 127.0.0.1, pymavlink as the vehicle's peer and attacker."""

from __future__ import annotations

import hashlib
import select
import socket
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.mavlink import PX4, MavlinkLink
from coopnav_mav.mavlink.pymavlink_vehicle import PymavlinkVehicle
from coopnav_mav.mavlink.signing import (
    EPOCH_2015,
    Signing,
    SigningKeyError,
    is_signed,
    now_timestamp,
    passphrase_key,
    read_key,
)
from mock_vehicles import Fleet, free_udp_port_block

KEY = passphrase_key("correct horse battery staple")
OTHER = passphrase_key("a stranger's key")
mav = mavlink2


def encoder(
    sysid: int = 1, compid: int = 1, key: bytes | None = None, link_id: int = 0
) -> mavlink2.MAVLink:
    """A pymavlink encoder, signing with ``key`` when given (pymavlink's own signing)."""
    m = mavlink2.MAVLink(None, sysid, compid)
    if key is not None:
        m.signing.secret_key, m.signing.sign_outgoing = key, True
        m.signing.link_id, m.signing.timestamp = link_id, now_timestamp()
    return m


def heartbeat(m: mavlink2.MAVLink, kind: int = mav.MAV_TYPE_QUADROTOR) -> bytes:
    return m.heartbeat_encode(kind, mav.MAV_AUTOPILOT_PX4, 0, 0, mav.MAV_STATE_ACTIVE).pack(m)


@pytest.fixture
def opened() -> Iterator[Callable[..., Any]]:
    """``opened(thing)``: start a Fleet or open a MavlinkLink, closed again at teardown."""
    things: list[Any] = []

    def add(thing: Any) -> Any:
        things.append(thing)
        return thing.start() if isinstance(thing, Fleet) else thing.open()

    yield add
    for thing in reversed(things):
        (thing.stop if isinstance(thing, Fleet) else thing.close)()


def mock(opened: Callable[..., Any], key: bytes | None, port: int | None = None) -> Fleet:
    """One started PX4 mock at speedup 20, keyed with ``key``, sending to ``port``."""
    where = {"base_port": port or free_udp_port_block(1)}
    return opened(Fleet(count=1, speedup=20.0, signing_key=key, **where))


def pymavlink_accepts(frame: bytes, key: bytes) -> bool:
    """Whether pymavlink's own decoder, keyed, accepts ``frame``."""
    rx = mavlink2.MAVLink(None, 200, 1)
    rx.robust_parsing = True
    rx.signing.secret_key, rx.signing.timestamp = key, now_timestamp()
    out = rx.parse_buffer(frame) or []
    return len(out) == 1 and out[0].get_type() != "BAD_DATA" and out[0].get_signed()


def test_our_signatures_verify_in_pymavlink_with_the_link_id_and_a_2015_timestamp():
    signing = Signing(KEY, link_id=7)
    frames = [signing.sign(heartbeat(encoder(255, 190))) for _ in range(3)]
    assert all(pymavlink_accepts(f, KEY) for f in frames)
    assert not pymavlink_accepts(frames[0], OTHER)
    assert {f[-13] for f in frames} == {7}
    stamps = [int.from_bytes(f[-12:-6], "little") for f in frames]
    assert stamps == sorted(set(stamps))  # strictly increasing
    assert abs(stamps[0] / 1e5 + EPOCH_2015 - time.time()) < 60


def test_links_get_their_own_link_ids():
    assert Signing(KEY).link_id != Signing(KEY).link_id


def test_pymavlink_signatures_verify_here_once_per_stream():
    signing = Signing(KEY)
    frame = heartbeat(encoder(key=KEY))
    assert signing.check(frame).ok
    replay = signing.check(frame)
    assert not replay.ok and replay.reason == "a replayed timestamp"
    wrong = Signing(OTHER).check(heartbeat(encoder(key=KEY)))
    assert not wrong.ok and "bad signature" in wrong.reason


def test_unsigned_frames_fail_when_required_but_a_radios_status():
    plain = encoder()
    assert not Signing(KEY).check(heartbeat(plain)).ok
    assert Signing(KEY, require_signed=False).check(heartbeat(plain)).ok
    radio = plain.radio_status_encode(200, 190, 0, 0, 0, 0, 0).pack(plain)
    assert Signing(KEY).check(radio).ok


def test_a_stale_new_stream_fails_and_a_forged_frame_moves_no_stream():
    signing = Signing(KEY)
    old = encoder(key=KEY)
    old.signing.timestamp = now_timestamp() - 2 * 6_000_000  # two minutes ago
    assert signing.check(heartbeat(old)).reason == "a stale timestamp"
    forger = encoder(key=OTHER)
    forger.signing.timestamp = 2**48 - 10  # far future, same stream as the genuine sender
    assert not signing.check(heartbeat(forger)).ok
    assert signing.check(heartbeat(encoder(key=KEY))).ok


def test_key_files_hex_raw_or_a_passphrase_as_mavproxy_hashes_it(tmp_path):
    (tmp_path / "hex").write_text(KEY.hex() + "\n")
    (tmp_path / "raw").write_bytes(KEY)
    (tmp_path / "phrase").write_text("correct horse battery staple\n")
    assert read_key(tmp_path / "hex") == read_key(tmp_path / "raw") == KEY
    assert read_key(tmp_path / "phrase") == hashlib.sha256(b"correct horse battery staple").digest()
    (tmp_path / "empty").write_text("\n")
    for name in ("empty", "missing"):
        with pytest.raises(SigningKeyError, match=f"signing key .*{name}"):
            read_key(tmp_path / name)


def test_a_keyed_link_flies_a_keyed_mock_and_signs_every_frame_it_sends(opened):
    fleet = mock(opened, KEY)
    link = opened(MavlinkLink(fleet.client_urls[0], time_scale=fleet.speedup, signing=Signing(KEY)))
    sent: list[bytes] = []

    class Tap:
        def write_frame(self, frame: bytes, usec: int | None = None) -> None:
            if frame[5] in (255, 245):
                sent.append(frame)

    assert link.wait_vehicles(1, 5.0) == [1]
    link.add_tap(1, Tap())
    result = link.set_message_interval(1, mav.MAVLINK_MSG_ID_ATTITUDE, 5.0)
    assert result.name == "ACCEPTED"
    # MAVSDK's frames come unsigned through send_raw; the link signs them on the way.
    mavsdk = encoder(245, 190)
    link.send_raw(
        mavsdk.command_long_encode(
            1,
            1,
            mav.MAV_CMD_REQUEST_MESSAGE,
            0,
            mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
            0,
            0,
            0,
            0,
            0,
            0,
        ).pack(mavsdk)
    )
    assert link.wait_for(lambda: mav.MAV_CMD_REQUEST_MESSAGE in link.state(1).acks, 5.0)
    assert sent and all(pymavlink_accepts(f, KEY) for f in sent)
    assert {f[5] for f in sent} == {255, 245}
    assert fleet.signing[0].rejected == {}


@pytest.mark.parametrize("require", [True, False])
def test_unsigned_vehicle_frames_are_counted_and_dropped_when_required(opened, require):
    fleet = mock(opened, None)
    link = opened(
        MavlinkLink(
            fleet.client_urls[0],
            time_scale=fleet.speedup,
            signing=Signing(KEY, require_signed=require),
        )
    )
    start = fleet.sim_time
    # 3 s of vehicle time: the 1 Hz heartbeat has gone out, not only the faster streams
    assert link.wait_for(
        lambda: link.state(1).unsigned >= 20 and fleet.sim_time - start >= 3.0, 5.0
    )
    assert (link.state(1).heartbeat is not None) is not require
    assert ("frames without a valid signature were dropped" in link.dropped_note()) is require
    report = PymavlinkVehicle("low", link, 1, PX4, time_scale=fleet.speedup).link_report()
    assert report.unsigned >= 20 and report.signing_reason == "unsigned"


def _attacker(port: int) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setblocking(False)
    sock.connect(("127.0.0.1", port))
    return sock


def _received(sock: socket.socket) -> list[bytes]:
    got = []
    while True:
        try:
            got.append(sock.recv(65535))
        except BlockingIOError:
            return got


def _heard_after(link: MavlinkLink, frames: int) -> None:
    """Wait until the link has sent ``frames`` more GCS heartbeats (counted by a tap)."""
    count = [0]

    class Tap:
        def write_frame(self, frame: bytes, usec: int | None = None) -> None:
            count[0] += frame[5] == 255

    link.add_tap(1, Tap())
    start = count[0]
    assert link.wait_for(lambda: count[0] >= start + frames, 5.0)


def udpin_pair(opened: Callable[..., Any], keyed: bool) -> tuple[MavlinkLink, int]:
    """A mock sending to a udpin link (both keyed, or neither) that has heard it."""
    port = free_udp_port_block(1)
    fleet = mock(opened, KEY if keyed else None, port)
    link = opened(
        MavlinkLink(
            f"udpin:127.0.0.1:{port}",
            time_scale=fleet.speedup,
            signing=Signing(KEY) if keyed else None,
        )
    )
    assert link.wait_vehicles(1, 5.0) == [1]
    return link, port


@pytest.mark.parametrize("keyed", [False, True])
def test_udpin_answers_only_its_vehicle_not_a_listener(opened, keyed):
    link, port = udpin_pair(opened, keyed)
    spy = _attacker(port)
    try:
        spy.send(b"\x00")
        spy.send(heartbeat(encoder(77, 190), mav.MAV_TYPE_GCS))  # a ground station's hello
        assert link.wait_for(
            lambda: (
                77 in link.other_gcs_heartbeats  # read (or dropped)
                or link.state(77).unsigned > 0
            ),
            5.0,
        )
        _heard_after(link, 3)
        assert _received(spy) == []
    finally:
        spy.close()


def test_a_forged_vehicle_heartbeat_redirects_an_unsigned_udpin(opened):
    _link, port = udpin_pair(opened, keyed=False)
    spy, forger = _attacker(port), encoder(1, 1)
    got: list[bytes] = []
    deadline = time.monotonic() + 5.0
    try:
        while not got and time.monotonic() < deadline:
            spy.send(heartbeat(forger))  # "I am vehicle 1"
            select.select([spy], [], [], 0.05)
            got = _received(spy)
    finally:
        spy.close()
    assert got


def test_a_forged_vehicle_heartbeat_cannot_redirect_a_signed_udpin(opened):
    link, port = udpin_pair(opened, keyed=True)
    spy, forger = _attacker(port), encoder(1, 1)
    try:
        for _ in range(20):
            spy.send(heartbeat(forger))
        assert link.wait_for(lambda: link.state(1).unsigned >= 20, 5.0)
        _heard_after(link, 3)
        assert _received(spy) == []
    finally:
        spy.close()


def test_mavutil_udpin_would_have_answered_the_listener():
    """Why the link reads udpin itself: pymavlink's udpin sends to every address it heard."""
    port = free_udp_port_block(1)
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
    spy = _attacker(port)
    try:
        spy.send(b"\x00")
        conn.recv_msg()
        conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        deadline = time.monotonic() + 5.0
        got: list[bytes] = []
        while not got and time.monotonic() < deadline:
            got = _received(spy)
    finally:
        spy.close()
        conn.close()
    assert got and is_signed(got[0]) is False
