"""The link over a real socket: heartbeats, autopilot detection, the command protocol, our
GCS heartbeat, taps, and two vehicles behind one socket."""

from __future__ import annotations

import logging
import math
import os
import select
import threading
import time
import tty

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.mavlink import Autopilot, CommandResult, UrlError, normalize_url
from coopnav_mav.mavlink.link import GCS_SYSID, MavlinkLink, mavlink
from coopnav_mav.mavlink.pymavlink_vehicle import origin_of
from coopnav_mav.mavlink.vehicle import wait_until
from mock_vehicles import Faults, free_udp_port_block

pytestmark = pytest.mark.integration


@pytest.mark.parametrize(
    ("url", "device"),
    [
        ("udpin:0.0.0.0:14540", "udpin:0.0.0.0:14540"),
        ("tcp:127.0.0.1:5760", "tcp:127.0.0.1:5760"),
        ("udpin://0.0.0.0:14540", "udpin:0.0.0.0:14540"),
        ("udpout://127.0.0.1:14550", "udpout:127.0.0.1:14550"),
        ("udp://:14540", "udpin:0.0.0.0:14540"),
        ("udp://192.168.1.5:14550", "udpout:192.168.1.5:14550"),
        ("tcpout://127.0.0.1:5760", "tcp:127.0.0.1:5760"),
        ("serial:///dev/ttyUSB0:57600", "/dev/ttyUSB0,57600"),
        ("serial:///dev/ttyACM0", "/dev/ttyACM0,57600"),
        ("/dev/ttyUSB0", "/dev/ttyUSB0,57600"),
        ("/dev/ttyUSB0,115200", "/dev/ttyUSB0,115200"),
        ("COM3", "COM3,57600"),
        ("COM12,921600", "COM12,921600"),
    ],
)
def test_urls_in_pymavlink_and_mavsdk_forms(url, device):
    assert normalize_url(url) == device


@pytest.mark.parametrize("url", ["14540", "http://x:1", "udpin:host", "udpout://:14550", "COM"])
def test_bad_urls_are_one_clear_error(url):
    with pytest.raises(UrlError, match=r"connection URL .* (is not understood|needs a host)"):
        normalize_url(url)


@pytest.mark.parametrize("url", ["/dev/ttyUSB0,57601", "COM3,fast", "serial:///dev/ttyS0:0"])
def test_a_baud_rate_no_serial_port_offers_is_one_clear_error(url):
    with pytest.raises(UrlError, match=r"names baud rate \w+; use one of 9600, .*921600"):
        normalize_url(url)


def test_a_serial_device_opens_at_its_baud_rate_and_carries_mavlink_both_ways():
    """A pty pair: the link opens the device end through pymavlink; a peer on the other end
    sends a heartbeat and answers the link's SET_MESSAGE_INTERVAL with an ACK."""
    master, slave = os.openpty()
    tty.setraw(slave)
    peer = mavlink2.MAVLink(None, 1, 1)
    asked: list[float] = []
    link = MavlinkLink(f"{os.ttyname(slave)},115200", heartbeat=False)
    assert link.serial == (os.ttyname(slave), 115200)
    try:
        link.open()
        assert link._conn.port.baudrate == 115200
        parser = mavlink2.MAVLink(None)

        def answer() -> None:
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline:
                if not select.select([master], [], [], 0.1)[0]:
                    continue
                for msg in parser.parse_buffer(os.read(master, 4096)) or []:
                    if msg.get_type() == "COMMAND_LONG":
                        asked.append(msg.param2)
                        ack = peer.command_ack_encode(msg.command, 0, 0, 0, 255, 190)
                        os.write(master, ack.pack(peer))
                        return

        answering = threading.Thread(target=answer, daemon=True)
        answering.start()
        os.write(master, peer.heartbeat_encode(2, 12, 0, 0, 3).pack(peer))
        assert link.wait_vehicles(1, 5.0) == [1]
        rates = link.telemetry_rates({mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 50.0})
        assert rates[mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED] == 10.0
        assert rates[mavlink.MAVLINK_MSG_ID_ATTITUDE] == 0.0  # streamed unasked, unread
        result = link.set_message_interval(1, mavlink.MAVLINK_MSG_ID_ATTITUDE, 0.0)
        assert result is CommandResult.ACCEPTED
        assert asked == [-1]  # interval -1: stop the stream
        answering.join(timeout=5)
    finally:
        link.close()
        os.close(master)
        os.close(slave)


@pytest.mark.timeout(30)
@pytest.mark.parametrize(
    ("autopilot", "expected"), [("px4", Autopilot.PX4), ("ardupilot", Autopilot.ARDUPILOT)]
)
def test_heartbeat_identifies_the_autopilot(connect, autopilot, expected):
    _, link = connect(autopilot=autopilot)
    assert link.wait_vehicles(1, 5.0) == [1]
    assert Autopilot.from_heartbeat(link.state(1).autopilot_id) is expected


@pytest.mark.timeout(30)
def test_no_heartbeat_times_out_empty(connect):
    _, link = connect(faults=Faults(no_heartbeat=True))
    assert link.wait_vehicles(1, 0.5) == []


@pytest.mark.timeout(30)
def test_command_results_accepted_denied_unsupported_and_timeout(connect):
    fleet, link = connect()
    link.wait_vehicles(1, 5.0)
    interval = mavlink.MAV_CMD_SET_MESSAGE_INTERVAL
    assert (
        link.set_message_interval(1, mavlink.MAVLINK_MSG_ID_ATTITUDE, 5.0) is CommandResult.ACCEPTED
    )
    fleet.vehicles[0].faults.deny_commands.add(interval)
    assert link.command_long(1, interval, [30, 1e5]) is CommandResult.DENIED
    assert (
        link.command_long(1, mavlink.MAV_CMD_DO_SET_SERVO, [1, 1500]) is CommandResult.UNSUPPORTED
    )
    fleet.vehicles[0].faults.blackout_for(1e6)
    assert (
        link.command_long(1, interval, [31, 1e5], timeout_s=0.05, retries=3)
        is CommandResult.TIMEOUT
    )


@pytest.mark.timeout(30)
def test_retries_count_up_the_confirmation_field_until_the_ack(connect):
    fleet, link = connect()
    link.wait_vehicles(1, 5.0)
    sent: list[int] = []
    faults = fleet.vehicles[0].faults

    def count_and_heal(m):  # the vehicle hears from the third try on
        if m.get_type() == "COMMAND_LONG":
            sent.append(m.confirmation)
            if len(sent) == 3:
                faults.loss_in = 0.0

    link.add_tap(1, _Collect(count_and_heal))
    faults.loss_in = 1.0
    result = link.command_long(
        1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, [30, 1e5], timeout_s=0.1, retries=10
    )
    assert result is CommandResult.ACCEPTED
    assert len(sent) >= 3 and sent == list(range(len(sent)))


@pytest.mark.timeout(30)
def test_gcs_heartbeat_goes_out_at_one_hertz_of_vehicle_time(connect):
    _, link = connect(speedup=20.0)
    link.wait_vehicles(1, 5.0)
    beats: list[float] = []
    link.add_tap(
        1,
        _Collect(
            lambda m: (
                m.get_type() == "HEARTBEAT" and m.get_srcSystem() == GCS_SYSID and beats.append(1.0)
            )
        ),
    )
    assert wait_until(lambda: len(beats) >= 10, 10.0)  # 20 per wall second at speedup 20


@pytest.mark.timeout(30)
def test_two_vehicles_behind_one_socket_keep_their_own_state(connect):
    port = free_udp_port_block(1)
    fleet, link = connect(
        count=2, url=f"udpin:127.0.0.1:{port}", endpoints=[f"udpout:127.0.0.1:{port}"] * 2
    )
    assert link.wait_vehicles(2, 5.0) == [1, 2]
    assert wait_until(lambda: origin_of(link, 1) and origin_of(link, 2), 5.0)
    east = (
        (origin_of(link, 2).lon - origin_of(link, 1).lon)
        * math.pi
        / 180
        * 6378137.0
        * math.cos(math.radians(origin_of(link, 1).lat))
    )
    assert east == pytest.approx(5.0, abs=0.05)  # the fleet spaces homes 5 m east
    link.set_message_interval(2, mavlink.MAVLINK_MSG_ID_ATTITUDE, 5.0)
    result = link.command_long(2, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1])
    assert result is CommandResult.ACCEPTED
    assert wait_until(lambda: fleet.vehicles[1].armed, 2.0)
    assert not fleet.vehicles[0].armed


@pytest.mark.timeout(30)
def test_a_removed_listener_is_never_called_again(connect):
    # The reader is held inside a tap, between taking a frame and dispatching it; a
    # listener removed meanwhile must not get that frame (its owner may be freed by then:
    # a destroyed MAVSDK instance fed a frame crashes the process).
    _, link = connect()
    in_tap, release, removed = threading.Event(), threading.Event(), threading.Event()
    late_calls: list[bytes] = []

    def listener(frame: bytes) -> None:
        if removed.is_set():
            late_calls.append(frame)

    def hold(msg) -> None:
        if msg.get_srcSystem() == 1 and not in_tap.is_set():
            in_tap.set()
            release.wait(5.0)

    link.add_listener(1, listener)
    link.add_tap(1, _Collect(hold))
    assert in_tap.wait(5.0)
    link.remove_listener(1, listener)
    removed.set()
    release.set()
    beat = link.state(1).last_heartbeat
    assert wait_until(lambda: link.state(1).last_heartbeat > beat, 5.0)  # frames flow on
    assert late_calls == []


@pytest.mark.timeout(30)
def test_a_bug_handling_a_frame_is_an_internal_error_and_the_reader_goes_on(connect, caplog):
    _, link = connect()
    link.wait_vehicles(1, 5.0)
    calls: list[bytes] = []

    def broken(frame: bytes) -> None:
        calls.append(frame)
        raise ZeroDivisionError("a listener's bug")

    with caplog.at_level(logging.DEBUG, logger="coopnav_mav.mavlink"):
        link.add_listener(1, broken)
        assert wait_until(lambda: len(calls) >= 20, 5.0)  # every frame still reaches it
        beats = link.state(1).heartbeats
        assert wait_until(lambda: link.state(1).heartbeats > beats, 5.0)  # the link is alive
    assert link.internal_error(1) == (
        "internal error in the link's reader thread: ZeroDivisionError: a listener's bug"
    )
    assert link.internal_error(2) is None and link.thread_failure is None
    logged = [r for r in caplog.records if r.levelno == logging.ERROR]
    assert len(logged) == 1  # the traceback once, the repeats at debug level
    assert logged[0].exc_info is not None and "a listener's bug" in logged[0].getMessage()
    assert "Traceback" in caplog.text and "in broken" in caplog.text


@pytest.mark.timeout(30)
def test_a_bug_in_one_setpoint_stream_keeps_the_heartbeat_going(connect):
    fleet, link = connect()
    link.wait_vehicles(1, 5.0)
    link.stream(1, lambda: 1 / 0)
    received = fleet.vehicles[0].counters["received"]
    assert wait_until(lambda: fleet.vehicles[0].counters["received"] > received + 3, 5.0)
    assert wait_until(lambda: link.internal_error(1) is not None, 5.0)
    assert link.internal_error(1) == (
        "internal error in the link's ticker thread: ZeroDivisionError: division by zero"
    )


@pytest.mark.timeout(30)
def test_a_link_thread_that_dies_is_reported_as_an_internal_error(connect, caplog):
    _, link = connect()
    link.wait_vehicles(1, 5.0)

    def parse_buffer(_data: bytes) -> None:
        raise TypeError("parse_buffer() broke")

    link._conn.mav.parse_buffer = parse_buffer  # the reader's loop, outside any one frame
    assert wait_until(lambda: link.thread_failure is not None, 5.0)
    assert link.internal_error(1) == (
        "internal error: the link's reader thread stopped (TypeError: parse_buffer() broke)"
    )
    assert "Traceback" in caplog.text and "parse_buffer() broke" in caplog.text


def test_closing_twice_is_harmless():
    link = MavlinkLink(f"udpin:127.0.0.1:{free_udp_port_block(1)}").open()
    link.close()
    link.close()


class _Collect:
    """A frame tap that decodes live frames (not the replayed backlog) and hands each
    message to ``on_message``."""

    def __init__(self, on_message) -> None:
        self.on_message = on_message
        self.parser = mavlink.MAVLink(None)

    def write_frame(self, frame: bytes, usec: int | None = None) -> None:
        if usec is None:
            for msg in self.parser.parse_buffer(frame) or []:
                self.on_message(msg)
