"""Attacks on a mock vehicle from another process on 127.0.0.1, without and with a signing
key: a keyed mock behaves like ArduPilot (unsigned, wrongly signed and replayed frames are
dropped, a radio's status is not), and junk cannot push its ground station out. The owner
and the attacker are pymavlink ground stations on real sockets."""

from __future__ import annotations

import argparse
import hashlib
import socket

import pytest
from mockgcs import wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from coopnav_mav.mavlink.signing import SigningKeyError, read_key
from mock_vehicles import free_udp_port_block
from mock_vehicles.cli import main as mock_main
from mock_vehicles.links import MAX_PEERS, EndpointSpec, UdpEndpoint
from mock_vehicles.signing import read_key_file, wall_timestamp

KEY = hashlib.sha256(b"owner's passphrase").digest()
OTHER = hashlib.sha256(b"attacker's guess").digest()
FORCE = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2: arm or disarm regardless of checks


@pytest.fixture
def setup(make_fleet, gcs_factory):
    """`setup(keyed)`: one ArduPilot mock listening on udpin, its owner (signing with KEY if
    `keyed`) having heard its heartbeat, and an attacker on another socket (no key)."""

    def make(keyed: bool, **fleet_options):
        fleet = make_fleet(
            1,
            autopilot="ardupilot",
            speedup=2.0,
            link="udpin",
            base_port=free_udp_port_block(1),
            signing_key=KEY if keyed else None,
            **fleet_options,
        )
        owner = gcs_factory(fleet.client_urls[0])
        if keyed:
            owner.sign(KEY)
        owner.heartbeat(1)
        attacker = gcs_factory(fleet.client_urls[0])
        return fleet, fleet.vehicles[0], fleet.signing[0], owner, attacker

    return make


def arm(gcs) -> None:
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, FORCE) == (
        mavlink.MAV_RESULT_ACCEPTED
    )


def force_disarm_send(gcs) -> None:
    gcs.mav.command_long_send(
        1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, FORCE, 0, 0, 0, 0, 0
    )


@pytest.mark.parametrize("keyed", [False, True])
def test_forced_disarm_by_another_process(setup, keyed):
    _, vehicle, signing, owner, attacker = setup(keyed)
    arm(owner)
    force_disarm_send(attacker)
    if keyed:
        wait_until(lambda: signing.rejected["unsigned"] >= 1, 5.0)
        assert vehicle.armed
    else:
        wait_until(lambda: not vehicle.armed, 5.0)


@pytest.mark.parametrize("keyed", [False, True])
def test_injected_setpoints(setup, keyed):
    _, vehicle, signing, owner, attacker = setup(keyed)
    assert owner.set_mode(1, "ardupilot", "GUIDED") == mavlink.MAV_RESULT_ACCEPTED
    arm(owner)
    for _ in range(5):
        attacker.setpoint(1, 10.0, 0.0, -5.0)
    if keyed:
        wait_until(lambda: signing.rejected["unsigned"] >= 5, 5.0)
        assert vehicle.first_setpoint_s is None
    else:
        wait_until(lambda: vehicle.first_setpoint_s is not None, 5.0)


@pytest.mark.parametrize("keyed", [False, True])
def test_replayed_arm_command(setup, keyed):
    fleet, vehicle, signing, owner, _ = setup(keyed)
    captured = owner.mav.command_long_encode(
        1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, FORCE, 0, 0, 0, 0, 0
    ).pack(owner.mav)
    owner.conn.write(captured)
    wait_until(lambda: vehicle.armed, 5.0)
    assert owner.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE) == (
        mavlink.MAV_RESULT_ACCEPTED
    )
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as replayer:
        replayer.sendto(captured, ("127.0.0.1", fleet.specs[0].port))
    if keyed:
        wait_until(lambda: signing.rejected["replay"] >= 1, 5.0)
        assert not vehicle.armed
    else:
        wait_until(lambda: vehicle.armed, 5.0)


def test_a_wrong_key_is_refused_and_the_owners_stream_survives_it(setup):
    _, vehicle, signing, owner, attacker = setup(True)
    arm(owner)
    attacker.sign(OTHER)
    attacker.mav.signing.timestamp = 2**48 - 100  # and try to move the owner's stream ahead
    force_disarm_send(attacker)
    wait_until(lambda: signing.rejected["bad signature"] >= 1, 5.0)
    assert vehicle.armed
    assert owner.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE) == (
        mavlink.MAV_RESULT_ACCEPTED
    )


def test_a_keyed_vehicle_signs_what_it_sends_and_takes_a_radios_status_unsigned(setup):
    _, vehicle, signing, owner, attacker = setup(True)
    assert owner.heartbeat(1).get_signed()  # pymavlink verified it with KEY
    received = vehicle.counters["received"]
    attacker.mav.radio_status_send(200, 190, 0, 0, 0, 0, 0)
    wait_until(lambda: vehicle.counters["received"] > received, 5.0)
    assert signing.rejected == {}


@pytest.mark.parametrize("keyed", [False, True])
def test_peer_flooding_cannot_push_the_ground_station_out(setup, keyed):
    _, _, _, owner, attacker = setup(keyed)
    port = int(owner.conn.destination_addr[1])
    floods = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(3 * MAX_PEERS)]
    try:
        for i, sock in enumerate(floods):
            if i < MAX_PEERS:  # junk
                sock.sendto(b"\x00", ("127.0.0.1", port))
            else:  # valid MAVLink, claiming to be ground stations
                sock.sendto(
                    attacker.mav.heartbeat_encode(
                        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
                    ).pack(attacker.mav),
                    ("127.0.0.1", port),
                )
        owner.drain()
        owner.recv("HEARTBEAT", 1, where=lambda m: m.get_srcComponent() == 1)
        owner.drain()
        owner.recv("HEARTBEAT", 1, where=lambda m: m.get_srcComponent() == 1)
    finally:
        for sock in floods:
            sock.close()


def test_setup_signing_keys_a_vehicle_for_its_lifetime_and_only_the_owner_rekeys(setup):
    _, vehicle, signing, owner, attacker = setup(False)
    owner.mav.setup_signing_send(1, 1, list(KEY), wall_timestamp())
    wait_until(lambda: signing.key == KEY, 5.0)
    owner.sign(KEY)
    assert owner.heartbeat(1).get_signed()
    attacker.mav.setup_signing_send(1, 1, list(OTHER), wall_timestamp())  # unsigned
    wait_until(lambda: signing.rejected["unsigned"] >= 1, 5.0)
    assert signing.key == KEY
    arm(owner)
    owner.mav.setup_signing_send(1, 1, list(OTHER), wall_timestamp())  # armed: not now
    assert owner.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE) == (
        mavlink.MAV_RESULT_ACCEPTED
    )  # handled after the SETUP_SIGNING, in the same order
    assert signing.key == KEY
    owner.mav.setup_signing_send(1, 1, [0] * 32, 0)  # the owner turns signing off
    wait_until(lambda: signing.key is None, 5.0)
    attacker.mav.command_long_send(
        1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, FORCE, 0, 0, 0, 0, 0
    )
    wait_until(lambda: vehicle.armed, 5.0)


def test_coopnav_mock_refuses_an_unusable_key_file_in_one_sentence(tmp_path, capsys):
    empty = tmp_path / "empty.key"
    empty.write_text("")
    with pytest.raises(SystemExit) as exit_:
        mock_main(["--signing-key", str(empty)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "is empty" in err and "Traceback" not in err


KEY_FILES = {
    "hex": b"00112233445566778899aabbccddeeff00112233445566778899AABBCCDDEEFF\n",
    "raw": bytes(range(200, 232)),
    "printable-32": b"a passphrase of exactly 32 bytes",
    "phrase": b"  correct horse battery staple  \nsecond line\n",
    "63-hex": b"0" * 63,
    "spaced-hex": b"00 11 22 33 44 55 66 77 88 99 aa bb cc dd ee ff 00 11 22 33 44 5",
}


@pytest.mark.parametrize("name", [*KEY_FILES, "empty", "missing"])
def test_the_mocks_read_a_key_file_as_the_ground_station_does(tmp_path, name):
    """The mocks keep their own key reader (they import nothing of coopnav_mav): both
    readers take the same files to the same key and refuse the same ones."""
    path = tmp_path / name
    if name != "missing":
        path.write_bytes(KEY_FILES.get(name, b" \n"))
    try:
        expected: bytes | None = read_key(path)
    except SigningKeyError:
        expected = None
    if expected is None:
        with pytest.raises(argparse.ArgumentTypeError, match=f"signing key .*{name}"):
            read_key_file(str(path))
    else:
        assert read_key_file(str(path)) == expected


def test_a_udpout_vehicle_binds_loopback_for_a_local_ground_station():
    port = free_udp_port_block(1)
    endpoint = UdpEndpoint(EndpointSpec("udpout", "127.0.0.1", port), 1, lambda _m, _o: None)
    try:
        assert endpoint.sock.getsockname()[0] == "127.0.0.1"
    finally:
        endpoint.close()
