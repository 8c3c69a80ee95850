"""One MAVLink socket behind a small typed class: per-system state, commands, streams, taps.

pymavlink's ``mavutil`` stays inside this module. One link may carry several vehicles
(one UDP port behind MAVProxy, say): everything is keyed by the sender's system id.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from typing import Any, Protocol

from pymavlink import mavutil

from coopnav_mav.mavlink.types import CommandResult
from coopnav_mav.mavlink.urls import normalize_url

mavlink = mavutil.mavlink

GCS_SYSID = 255
GCS_COMPID = mavlink.MAV_COMP_ID_MISSIONPLANNER

MIN_STREAM_PERIOD_S = 0.002
BACKLOG_FRAMES = 2000
"""Frames kept per system until it gets a tap (so a tlog starts with the first heartbeat)."""

Message = Any
"""A pymavlink message object (``MAVLink_*_message``)."""


class FrameTap(Protocol):
    """Receives every raw frame in and out for one system (a tlog writer, say)."""

    def write_frame(self, frame: bytes, usec: int | None = None) -> None:
        """Record one raw MAVLink frame, seen at ``usec`` (Unix microseconds; None: now)."""


@dataclass
class SystemState:
    """What one remote system (a vehicle) reported last, keyed by message type."""

    sysid: int
    last_heartbeat: float = -1.0
    autopilot_id: int = 0
    heartbeat: Message | None = None
    messages: dict[str, Message] = field(default_factory=dict)
    acks: dict[int, tuple[int, int]] = field(default_factory=dict)
    """command id -> (ack counter, MAV_RESULT) of the last COMMAND_ACK for us."""

    def heartbeat_age(self) -> float:
        """Seconds since the last heartbeat (infinite if none yet)."""
        return time.monotonic() - self.last_heartbeat if self.last_heartbeat >= 0 else float("inf")


def _is_vehicle_heartbeat(msg: Message) -> bool:
    return (msg.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1
            and msg.type != mavlink.MAV_TYPE_GCS
            and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID)


class MavlinkLink:
    """A MAVLink connection from a URL, read by a background thread.

    It keeps a :class:`SystemState` per system id, sends our GCS heartbeat at 1 Hz
    (``heartbeat=True``), streams registered setpoints at ``stream_hz``, copies every frame
    to the taps of the system it comes from or goes to, and runs the command protocol.
    ``time_scale`` is how much faster than real time the vehicles run (a SITL or mock
    speedup): heartbeat and stream rates are scaled by it, so the vehicles see the same
    rates in their own time (the stream is capped at 1 / MIN_STREAM_PERIOD_S).
    """

    def __init__(self, url: str, *, heartbeat: bool = True, stream_hz: float = 20.0,
                 time_scale: float = 1.0) -> None:
        self.url = url
        self.device = normalize_url(url)
        self._heartbeat = heartbeat
        self._heartbeat_period = 1.0 / time_scale
        self._stream_period = max(1.0 / (stream_hz * time_scale), MIN_STREAM_PERIOD_S)
        self._conn: Any = None
        self._states: dict[int, SystemState] = {}
        self._taps: dict[int, list[FrameTap]] = {}
        self._backlog: dict[int, deque[tuple[int, bytes]]] = {}
        self._listeners: dict[int, list[Callable[[bytes], None]]] = {}
        self._streams: dict[int, Callable[[], Message | None]] = {}
        self._cond = threading.Condition()
        self._send_lock = threading.Lock()
        self._dispatch_lock = threading.Lock()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._parser = mavlink.MAVLink(None, srcSystem=GCS_SYSID, srcComponent=GCS_COMPID)
        self._parser.robust_parsing = True

    # -- life cycle -------------------------------------------------------------------
    def open(self) -> MavlinkLink:
        """Open the socket and start the reader and ticker threads."""
        self._conn = mavutil.mavlink_connection(
            self.device, source_system=GCS_SYSID, source_component=GCS_COMPID,
            autoreconnect=True)
        for target in (self._read_loop, self._tick_loop):
            thread = threading.Thread(target=target, name=f"mavlink-{target.__name__}",
                                      daemon=True)
            thread.start()
            self._threads.append(thread)
        return self

    def close(self) -> None:
        """Stop the threads and close the socket (idempotent)."""
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self._threads.clear()
        if self._conn is not None:
            with contextlib.suppress(OSError):
                self._conn.close()
            self._conn = None

    def __enter__(self) -> MavlinkLink:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- registration -----------------------------------------------------------------
    def add_tap(self, sysid: int, tap: FrameTap) -> None:
        """Copy every frame from and to ``sysid`` (broadcasts included) to ``tap``, starting
        with the ones the link kept from before (the last ``BACKLOG_FRAMES``)."""
        with self._cond:
            before = sorted([*self._backlog.pop(sysid, ()), *self._backlog.get(0, ())])
            for usec, frame in before:
                tap.write_frame(frame, usec)
            self._taps.setdefault(sysid, []).append(tap)

    def add_listener(self, sysid: int, listener: Callable[[bytes], None]) -> None:
        """Call ``listener(frame)`` with every raw frame received from ``sysid``."""
        with self._cond:
            self._listeners.setdefault(sysid, []).append(listener)

    def remove_listener(self, sysid: int, listener: Callable[[bytes], None]) -> None:
        """Stop calling ``listener``: once this returns, no call to it runs or will run,
        so the listener's owner may free what the listener uses (a MAVSDK instance)."""
        with self._dispatch_lock, self._cond:
            self._listeners.get(sysid, []).remove(listener)

    def stream(self, sysid: int, make: Callable[[], Message | None] | None) -> None:
        """Send ``make()`` to ``sysid`` at the stream rate (None stops the stream)."""
        with self._cond:
            if make is None:
                self._streams.pop(sysid, None)
            else:
                self._streams[sysid] = make

    # -- state ------------------------------------------------------------------------
    def state(self, sysid: int) -> SystemState:
        """The state of system ``sysid`` (empty until it has spoken)."""
        with self._cond:
            return self._states.setdefault(sysid, SystemState(sysid))

    def last(self, sysid: int, msg_type: str) -> Message | None:
        """The last message of ``msg_type`` from ``sysid``."""
        return self.state(sysid).messages.get(msg_type)

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        """Wait until ``predicate()`` holds (re-checked on every message); False on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not predicate():
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self._stop.is_set():
                    return False
                self._cond.wait(min(remaining, 0.1))
            return True

    def wait_vehicles(self, count: int, timeout_s: float, required: Collection[int] = ()
                      ) -> list[int]:
        """Wait for heartbeats of ``count`` autopilots, the ``required`` system ids among
        them; every system id seen, sorted (fewer than ``count`` on timeout)."""
        def seen() -> list[int]:
            return sorted(s.sysid for s in self._states.values()
                          if s.heartbeat is not None and s.heartbeat_age() < timeout_s + 1)
        self.wait_for(lambda: len(seen()) >= count and set(required) <= set(seen()),
                      timeout_s)
        with self._cond:
            return seen()

    # -- sending ----------------------------------------------------------------------
    def send(self, msg: Message) -> None:
        """Pack and send one message; tap it for its target system (all, if broadcast)."""
        if self._conn is None:
            return
        with self._send_lock:
            self._conn.mav.send(msg)
            frame = msg.get_msgbuf()
        self._tap(getattr(msg, "target_system", 0), frame)

    def send_raw(self, data: bytes) -> None:
        """Send bytes another MAVLink stack produced; tap each frame for its target."""
        if self._conn is None:
            return
        with self._send_lock:
            self._conn.write(data)
            frames = self._parser.parse_buffer(data) or []
        for msg in frames:
            self._tap(getattr(msg, "target_system", 0), msg.get_msgbuf())

    def command_long(self, sysid: int, command: int, params: list[float], *,
                     timeout_s: float = 0.5, retries: int = 5, compid: int = 1) -> CommandResult:
        """Send COMMAND_LONG until its COMMAND_ACK (confirmation counts the retries).

        IN_PROGRESS keeps waiting; no ACK after ``retries`` sends is TIMEOUT.
        """
        state = self.state(sysid)
        p = (list(params) + [0.0] * 7)[:7]
        for confirmation in range(retries):
            with self._cond:
                seen = state.acks.get(command, (0, 0))[0]
            self.send(self._conn.mav.command_long_encode(
                sysid, compid, command, min(confirmation, 255), *p))
            deadline = time.monotonic() + timeout_s
            while True:
                got = self.wait_for(lambda seen=seen: state.acks.get(command, (0, 0))[0] > seen,
                                    deadline - time.monotonic())
                if not got:
                    break
                with self._cond:
                    seen, result = state.acks[command]
                if result != mavlink.MAV_RESULT_IN_PROGRESS:
                    return CommandResult.from_ack(result)
                deadline = time.monotonic() + timeout_s
        return CommandResult.TIMEOUT

    def set_message_interval(self, sysid: int, msg_id: int, rate_hz: float) -> CommandResult:
        """Ask ``sysid`` for message ``msg_id`` at ``rate_hz`` (MAV_CMD_SET_MESSAGE_INTERVAL)."""
        return self.command_long(sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                                 [msg_id, 1e6 / rate_hz], timeout_s=0.3, retries=3)

    def encoder(self) -> Any:
        """The pymavlink encoder (``*_encode`` methods) of this link."""
        return self._conn.mav

    # -- threads ----------------------------------------------------------------------
    def _tap(self, sysid: int, frame: bytes) -> None:
        """Hand a frame to the taps of ``sysid`` (0: of every system), or keep it for later."""
        with self._cond:
            taps = [t for s, ts in self._taps.items() if sysid in (0, s) for t in ts]
            if sysid == 0 or not taps:
                self._backlog.setdefault(sysid, deque(maxlen=BACKLOG_FRAMES)).append(
                    (time.time_ns() // 1000, frame))
        for tap in taps:
            tap.write_frame(frame)

    def _read_loop(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self._conn.recv_match(blocking=True, timeout=0.05)
            except (OSError, ValueError):
                time.sleep(0.05)  # a tcp link being re-established
                continue
            if msg is None or msg.get_type() == "BAD_DATA":
                continue
            self._on_message(msg)

    def _on_message(self, msg: Message) -> None:
        sysid = msg.get_srcSystem()
        if sysid == GCS_SYSID:
            return
        frame = msg.get_msgbuf()
        kind = msg.get_type()
        with self._cond:
            state = self._states.setdefault(sysid, SystemState(sysid))
            state.messages[kind] = msg
            if kind == "HEARTBEAT" and _is_vehicle_heartbeat(msg):
                state.heartbeat = msg
                state.autopilot_id = msg.autopilot
                state.last_heartbeat = time.monotonic()
            elif kind == "COMMAND_ACK" and getattr(msg, "target_system", 0) in (0, GCS_SYSID):
                count = state.acks.get(msg.command, (0, 0))[0] + 1
                state.acks[msg.command] = (count, msg.result)
            self._cond.notify_all()
        self._tap(sysid, frame)
        with self._dispatch_lock:
            with self._cond:
                listeners = list(self._listeners.get(sysid, ()))
            for listener in listeners:
                listener(frame)

    def _tick_loop(self) -> None:
        next_heartbeat = 0.0
        while not self._stop.wait(self._stream_period):
            now = time.monotonic()
            if self._heartbeat and now >= next_heartbeat:
                next_heartbeat = now + self._heartbeat_period
                self.send(self._conn.mav.heartbeat_encode(
                    mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                    mavlink.MAV_STATE_ACTIVE))
            with self._cond:
                makers = list(self._streams.values())
            for make in makers:
                msg = make()
                if msg is not None:
                    self.send(msg)
