"""Helpers for mock-vehicle tests: a deadline wait, a pymavlink GCS, mode tables."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

GCS_SYSID = 255


def jitter_tolerant(speedup: float) -> dict[str, float]:
    """PX4 offboard-loss timeout of at least 0.5 s of wall time, for tests not about it.

    At speedup 25 the default 1 s is 40 ms of wall time: a busy CI host can pause a test's
    setpoint stream that long.
    """
    return {"COM_OF_LOSS_T": max(1.0, 0.5 * speedup)}


def wait_until(predicate: Callable[[], Any], timeout: float, interval: float = 0.005) -> Any:
    """Poll `predicate` until it is truthy and return its value; fail the test at the deadline."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f"condition not met within {timeout} s: {predicate}")
        time.sleep(interval)


class Gcs:
    """A pymavlink ground station on one socket, addressing vehicles by explicit sysid."""

    def __init__(self, url: str, sysid: int = GCS_SYSID) -> None:
        """Open `url` as GCS `sysid` (255 by default), component 190."""
        self.sysid = sysid
        self.conn = mavutil.mavlink_connection(url, source_system=sysid, source_component=190)
        # pymavlink's connection encodes MAVLink 1 (no extension fields such as mission_type);
        # messages that need them are packed here as MAVLink 2 (see `send2`).
        self.mav2 = mavlink.MAVLink(None, sysid, 190)

    @property
    def mav(self) -> mavlink.MAVLink:
        """The connection's encoder: pymavlink replaces it when the connection turns to
        MAVLink 2 (on the first v2 frame it reads, or in `sign`)."""
        return self.conn.mav

    def sign(self, key: bytes, link_id: int = 1) -> None:
        """Sign every frame from now on with `key`: MAVLink 2 first (only it is signed), as
        a connection of a process that has not read a v2 frame yet still encodes MAVLink 1."""
        self.conn.auto_mavlink_version(bytes([mavlink.PROTOCOL_MARKER_V2]))
        self.conn.setup_signing(key, sign_outgoing=True, link_id=link_id)

    def send2(self, msg: Any) -> None:
        """Send a message built with `self.mav2` (`..._encode`) as a MAVLink 2 frame."""
        self.conn.write(msg.pack(self.mav2))

    def close(self) -> None:
        """Close the socket."""
        self.conn.close()

    def recv(
        self,
        kind: str,
        sysid: int | None = None,
        timeout: float = 5.0,
        where: Callable[[Any], bool] = lambda _m: True,
    ) -> Any:
        """Next `kind` message from `sysid` (any if None) satisfying `where`; fail at deadline."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(type=kind, blocking=True, timeout=0.05)
            if msg is None:
                continue
            if (sysid is None or msg.get_srcSystem() == sysid) and where(msg):
                return msg
        pytest.fail(f"no {kind} from sysid {sysid} within {timeout} s")

    def texts_until(
        self, predicate: Callable[[], Any], timeout: float = 10.0
    ) -> list[tuple[str, int]]:
        """Read the socket until `predicate` holds (a full receive buffer drops datagrams);
        the (text, severity) of each STATUSTEXT that came meanwhile, up to the moment it held
        (the vehicle sends a text before it changes the state the text is about)."""
        texts: list[tuple[str, int]] = []

        def take(msg: Any) -> None:
            if msg is not None:
                texts.append((msg.text, msg.severity))

        def done() -> Any:
            take(self.conn.recv_match(type="STATUSTEXT", blocking=True, timeout=0.02))
            return predicate()

        wait_until(done, timeout, interval=0)
        while (msg := self.conn.recv_match(type="STATUSTEXT", blocking=False)) is not None:
            take(msg)
        return texts

    def drain(self) -> None:
        """Discard everything already received (e.g. ACKs provoked by a fuzzer using our ids)."""
        while self.conn.recv_match(blocking=False) is not None:
            pass

    def heartbeat(self, sysid: int | None = None, timeout: float = 5.0) -> Any:
        """Wait for a vehicle heartbeat (component 1); this also tells udpin vehicles where we are."""
        self.send_heartbeat()
        return self.recv("HEARTBEAT", sysid, timeout, lambda m: m.get_srcComponent() == 1)

    def send_heartbeat(self) -> None:
        """Send one GCS heartbeat."""
        self.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def command(self, sysid: int, command: int, *params: float, timeout: float = 5.0) -> int:
        """Send COMMAND_LONG to `sysid` and return the MAV_RESULT of its ACK."""
        p = [*params, *([0.0] * (7 - len(params)))]
        self.mav.command_long_send(sysid, 1, command, 0, *p)
        return self.recv("COMMAND_ACK", sysid, timeout, self.acks(command)).result

    def acks(self, command: int) -> Callable[[Any], bool]:
        """Whether a COMMAND_ACK answers `command` sent by this ground station."""
        return lambda m: m.command == command and m.target_system == self.sysid

    def set_mode(self, sysid: int, autopilot: str, mode: str) -> int:
        """DO_SET_MODE by name for either personality; returns the MAV_RESULT. PX4 ACKs an
        accepted one twice: the second ACK is taken here, so it cannot answer a later command."""
        flag = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if autopilot == "px4":
            main, sub = PX4_MODES[mode]
            result = self.command(sysid, mavlink.MAV_CMD_DO_SET_MODE, flag, main, sub)
            if result == mavlink.MAV_RESULT_ACCEPTED:
                self.recv("COMMAND_ACK", sysid, where=self.acks(mavlink.MAV_CMD_DO_SET_MODE))
            return result
        return self.command(sysid, mavlink.MAV_CMD_DO_SET_MODE, flag, ARDUPILOT_MODES[mode])

    def setpoint(
        self,
        sysid: int,
        n: float,
        e: float,
        d: float,
        mask: int = 0x0DF8,
        frame: int = mavlink.MAV_FRAME_LOCAL_NED,
    ) -> None:
        """SET_POSITION_TARGET_LOCAL_NED position setpoint."""
        self.mav.set_position_target_local_ned_send(
            0, sysid, 1, frame, mask, n, e, d, 0, 0, 0, 0, 0, 0, 0, 0
        )

    def stream_setpoint(
        self, sysid: int, point: tuple[float, float, float], count: int = 5
    ) -> None:
        """Send `count` setpoints paced by the vehicle's 10 Hz ATTITUDE: a > 2 Hz stream in sim time."""
        for _ in range(count):
            self.setpoint(sysid, *point)
            self.recv("ATTITUDE", sysid)

    def enter_offboard(
        self, sysid: int, point: tuple[float, float, float], attempts: int = 5
    ) -> int:
        """Stream setpoints to `point`, then ask for OFFBOARD; the MAV_RESULT. A
        TEMPORARILY_REJECTED (this process was descheduled long enough for the stream to go
        stale in simulated time) is retried on a fresh stream, as a ground station does."""
        for _ in range(attempts):
            self.stream_setpoint(sysid, point)
            self.setpoint(sysid, *point)  # the freshest setpoint right before the switch
            result = self.set_mode(sysid, "px4", "OFFBOARD")
            if result != mavlink.MAV_RESULT_TEMPORARILY_REJECTED:
                return result
        return result

    def local_position(self, sysid: int) -> tuple[float, float, float]:
        """Next LOCAL_POSITION_NED of `sysid` as (n, e, d)."""
        m = self.recv("LOCAL_POSITION_NED", sysid)
        return m.x, m.y, m.z


PX4_MODES = {
    "ALTCTL": (2, 0),
    "POSCTL": (3, 0),
    "LOITER": (4, 3),
    "MISSION": (4, 4),
    "OFFBOARD": (6, 0),
    "LAND": (4, 6),
    "RTL": (4, 5),
}
ARDUPILOT_MODES = {
    "STABILIZE": 0,
    "ALT_HOLD": 2,
    "AUTO": 3,
    "GUIDED": 4,
    "LOITER": 5,
    "RTL": 6,
    "LAND": 9,
    "POSHOLD": 16,
    "BRAKE": 17,
}


def near(a: tuple[float, ...], b: tuple[float, ...], tol: float = 0.05) -> bool:
    """Whether two points are within `tol` metres."""
    return math.dist(a, b) <= tol
