"""One MAVLink socket behind a small typed class: per-system state, commands, streams, taps.

pymavlink's ``mavutil`` stays inside this module. One link may carry several vehicles
(one UDP port behind MAVProxy, say): everything is keyed by the sender's system id.
"""

from __future__ import annotations

import contextlib
import logging
import os
import queue
import select
import socket
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Collection, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.mavlink.guard import (
    SETPOINT_TYPES,
    Fence,
    Plausibility,
    TelemetryGuard,
    setpoint_refusal,
)
from coopnav_mav.mavlink.signing import STX_V2, Signing, is_signed
from coopnav_mav.mavlink.types import CommandResult
from coopnav_mav.mavlink.urls import normalize_url, serial_device

mavlink = mavutil.mavlink
logger = logging.getLogger(__name__)
_pymavlink_log = logging.getLogger("coopnav_mav.mavlink.pymavlink")


def _pymavlink_print(*args: object, **_: object) -> None:
    """pymavlink reports connection retries and reconnects with ``print`` (``[Errno 111]
    Connection refused sleeping``); they go to the log (``coopnav -v``), not the user's
    terminal, where our own error says what failed."""
    _pymavlink_log.info(" ".join(map(str, args)))


mavutil.print = _pymavlink_print  # module globals shadow the built-in for mavutil's calls

GCS_SYSID = 255
"""Our default MAVLink system id (``[ground_station] gcs_sysid``)."""
GCS_COMPID = mavlink.MAV_COMP_ID_MISSIONPLANNER
ACK_SETTLE_S = 0.05
"""Wall seconds after an answered command during which more ACKs of the same command id
count as duplicates (PX4 ACKs DO_SET_MODE twice, 1-9 ms apart); a new command of that id
waits them out, so a late duplicate can never answer it."""

MIN_STREAM_PERIOD_S = 0.002
BACKLOG_FRAMES = 2000
"""Frames kept per system until it gets a tap (so a tlog starts with the first heartbeat)."""

Message = Any
"""A pymavlink message object (``MAVLink_*_message``)."""

SERIAL_SETPOINT_HZ = 5.0
"""Setpoint stream rate on a serial link, Hz of vehicle time: above the 2 Hz PX4's OFFBOARD
needs, a quarter of the 20 Hz a network link streams (docs/ground_station.md, serial links)."""
SERIAL_TELEMETRY_HZ: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 10.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 2.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 2.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 0.0,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 0.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 0.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.0,
}
"""The most of each message a serial link asks for, Hz of vehicle time (0: stopped, as
nothing of ours reads it), so that two vehicles fit a 57600-baud telemetry radio; a
message not listed is asked for at most 1 Hz."""
SERIAL_OTHER_HZ = 1.0


class FrameTap(Protocol):
    """Receives every raw frame in and out for one system (a tlog writer, say)."""

    def write_frame(self, frame: bytes, usec: int | None = None) -> None:
        """Record one raw MAVLink frame, seen at ``usec`` (Unix microseconds; None: now)."""


@dataclass
class Pending:
    """A command of ours waiting for its COMMAND_ACK from one vehicle component."""

    compid: int
    result: int | None = None
    answered_at: float = -1.0


@dataclass
class SystemState:
    """What one remote system (a vehicle) reported last, keyed by message type."""

    sysid: int
    last_heartbeat: float = -1.0
    heartbeats: int = 0
    autopilot_id: int = 0
    heartbeat: Message | None = None
    messages: dict[str, Message] = field(default_factory=dict)
    last_position_at: float = -1.0
    """Wall (monotonic) time of the last believed LOCAL_POSITION_NED."""
    pending: dict[int, Pending] = field(default_factory=dict)
    """command id -> our command waiting for (or just answered by) its ACK."""
    acks: dict[int, int] = field(default_factory=dict)
    """command id -> MAV_RESULT of the last COMMAND_ACK to anyone (MAVSDK's included)."""
    stray_acks: int = 0
    """ACKs for us that no pending command was waiting for (duplicates, unsolicited)."""
    other_gcs: set[int] = field(default_factory=set)
    """System ids of other ground stations this vehicle answered commands of."""
    blocked: int = 0
    blocked_reason: str | None = None
    """Setpoints to this vehicle the fence kept from leaving, and why the last one was."""
    signs: bool = False
    """Whether its last heartbeat came signed."""
    unsigned: int = 0
    badly_signed: int = 0
    signing_reason: str | None = None
    """Frames from it without a signature, with a bad, replayed or stale one (dropped when
    signatures are required), and what was wrong with the last of them."""
    internal_error: str | None = None
    """The last bug met handling its frames or its setpoint stream (a sentence)."""

    def heartbeat_age(self) -> float:
        """Seconds since the last heartbeat (infinite if none yet)."""
        return time.monotonic() - self.last_heartbeat if self.last_heartbeat >= 0 else float("inf")


def probe_udp_port(device: str) -> None:
    """Raise ``OSError`` (EADDRINUSE) if ``device`` is a ``udpin`` URL whose port is taken:
    pymavlink binds with SO_REUSEADDR, so a second ground station on the same port would
    not notice. Any other kind of device (tcp, serial) is left alone."""
    if not device.startswith("udpin:"):
        return
    _, host, port = device.split(":")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((host, int(port)))


def _log_bad_data(url: str, msg: Message, address: tuple[str, int] | None = None) -> None:
    """Log a dropped frame pymavlink could not parse (a bad CRC, an unknown message id)."""
    came = f" from {address[0]}:{address[1]}" if address else ""
    logger.debug(
        "%s: dropped a frame%s that does not parse: %s",
        url,
        came,
        getattr(msg, "reason", "bad data"),
    )


def _describe(exc: BaseException) -> str:
    """``ValueError: what it says`` (the type alone when it says nothing)."""
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


def _is_vehicle_heartbeat(msg: Message) -> bool:
    return (
        msg.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1
        and msg.type != mavlink.MAV_TYPE_GCS
        and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID
    )


class MavlinkLink:
    """A MAVLink connection from a URL, read by a background thread.

    It keeps a :class:`SystemState` per system id, sends our GCS heartbeat at 1 Hz
    (``heartbeat=True``), streams registered setpoints at ``stream_hz``, copies every frame
    to the taps of the system it comes from or goes to, and runs the command protocol.
    ``time_scale`` is how much faster than real time the vehicles run (a SITL or mock
    speedup): heartbeat and stream rates are scaled by it, so the vehicles see the same
    rates in their own time (the stream is capped at 1 / MIN_STREAM_PERIOD_S).

    A serial device (a telemetry radio) streams setpoints at ``SERIAL_SETPOINT_HZ`` at
    most, MAVSDK's repeats of an unchanged setpoint included, and ``telemetry_rates``
    thins what the vehicles are asked for, so two vehicles fit a 57600-baud radio.

    With ``signing`` every frame leaving is signed (MAVSDK's too, in ``send_raw``) and
    every frame arriving is checked; a ``udpin`` link sends only to the addresses its
    vehicles' heartbeats (signed ones, when signatures are required) came from.
    """

    def __init__(
        self,
        url: str,
        *,
        heartbeat: bool = True,
        stream_hz: float = 20.0,
        time_scale: float = 1.0,
        gcs_sysid: int = GCS_SYSID,
        plausibility: Plausibility | None = None,
        signing: Signing | None = None,
    ) -> None:
        self.url = url
        self.device = normalize_url(url)
        self.serial = serial_device(self.device)
        """(device, baud) of a serial link; None for a network one."""
        self.signing = signing
        self._udpin = self.device.startswith("udpin:")
        self._addresses: dict[int, tuple[str, int]] = {}
        self._pinned: set[int] = set()
        """Systems whose address came with a verified signature: unsigned frames cannot
        move it."""
        self.gcs_sysid = gcs_sysid
        self.own_sysids = {gcs_sysid}
        """Ground-station system ids that are us (MAVSDK's own id joins when it flies)."""
        self.other_gcs_heartbeats: set[int] = set()
        """System ids of other ground stations whose HEARTBEAT reached this link."""
        self.guard = TelemetryGuard(plausibility or Plausibility(), time_scale)
        self._fences: dict[int, Fence] = {}
        self._heartbeat = heartbeat
        self._heartbeat_period = 1.0 / time_scale
        if self.serial is not None:
            stream_hz = min(stream_hz, SERIAL_SETPOINT_HZ)
        self._stream_period = max(1.0 / (stream_hz * time_scale), MIN_STREAM_PERIOD_S)
        self._last_setpoint: dict[int, tuple[float, tuple[object, ...]]] = {}
        """Per target system: when the last setpoint left and what it said (serial links)."""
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
        self._parser = mavlink2.MAVLink(None, srcSystem=gcs_sysid, srcComponent=GCS_COMPID)
        self._parser.robust_parsing = True
        self.thread_failure: str | None = None
        """Why a thread of the link stopped (a bug), once one did: the link then reads or
        sends no more, which is not the vehicle's link being lost."""
        self._errors_logged: set[tuple[str, str]] = set()

    # -- life cycle -------------------------------------------------------------------
    def open(self) -> MavlinkLink:
        """Open the socket (or serial device) and start the reader and ticker threads;
        ``OSError`` if a ``udpin`` port is already taken or the device cannot be opened."""
        probe_udp_port(self.device)
        device, baud = self.serial or (self.device, 0)
        try:
            self._conn = mavutil.mavlink_connection(
                device,
                baud=baud,
                source_system=self.gcs_sysid,
                source_component=GCS_COMPID,
                autoreconnect=True,
            )
        except OSError as exc:
            if self.serial is None or not isinstance(exc.errno, int):
                raise
            raise OSError(  # pyserial's message repeats the device; say what to check
                exc.errno,
                f"{os.strerror(exc.errno)} (is the radio plugged in, and may this user "
                "open it: the dialout group on Linux?)",
            ) from None
        if self.signing is not None:  # MAVLink 2 from the first frame: only it is signed
            self._conn.auto_mavlink_version(bytes([STX_V2]))
        for name, loop in (("reader", self._read_loop), ("ticker", self._tick_loop)):
            thread = threading.Thread(
                target=self._run_guarded, args=(name, loop), name=f"mavlink-{name}", daemon=True
            )
            thread.start()
            self._threads.append(thread)
        return self

    # -- bugs inside the link's threads -----------------------------------------------
    def _run_guarded(self, name: str, loop: Callable[[], None]) -> None:
        """Run one of the link's threads; if it dies of a bug, log its traceback and keep
        what happened as ``thread_failure`` (so it is reported as an internal error, not as
        a vehicle that stopped talking)."""
        try:
            loop()
        except Exception as exc:
            failure = f"internal error: the link's {name} thread stopped ({_describe(exc)})"
            logger.error("%s: %s", self.url, failure, exc_info=exc)
            with self._cond:
                self.thread_failure = failure
                self._cond.notify_all()

    def _internal_error(self, thread: str, sysid: int, exc: Exception) -> None:
        """A bug while handling one frame of, or one setpoint to, ``sysid``: kept on its
        state; its traceback logged the first time (per thread and kind of error), later
        ones (the same error at the same place) at debug level. The thread goes on with the
        next frame or tick."""
        what = f"internal error in the link's {thread} thread: {_describe(exc)}"
        frames = traceback.extract_tb(exc.__traceback__)
        where = f"{frames[-1].filename}:{frames[-1].lineno}" if frames else ""
        key = (thread, f"{type(exc).__qualname__} at {where}")
        with self._cond:
            self._states.setdefault(sysid, SystemState(sysid)).internal_error = what
            first = key not in self._errors_logged
            self._errors_logged.add(key)
        if first:
            logger.error("%s: sysid %d: %s", self.url, sysid, what, exc_info=exc)
        else:
            logger.debug("%s: sysid %d: %s (again)", self.url, sysid, what)

    def internal_error(self, sysid: int) -> str | None:
        """The bug that keeps the link from serving ``sysid``, as a sentence (None: none
        seen): a thread of the link that stopped, else the last error handling its frames
        or its setpoint stream."""
        with self._cond:
            state = self._states.get(sysid)
            return self.thread_failure or (state.internal_error if state else None)

    def close(self) -> None:
        """Stop the threads and close the socket (idempotent)."""
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self._threads.clear()
        if self._conn is not None:
            try:
                self._conn.close()
            except OSError as exc:
                logger.debug("%s: closing the socket failed: %s", self.url, exc)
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

    def set_fence(self, sysid: int, fence: Fence | None) -> None:
        """Let setpoints to ``sysid`` leave only inside ``fence`` (its local frame); without
        a fence no setpoint to it leaves at all."""
        with self._cond:
            if fence is None:
                self._fences.pop(sysid, None)
            else:
                self._fences[sysid] = fence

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

    def wait_vehicles(
        self, count: int, timeout_s: float, required: Collection[int] = ()
    ) -> list[int]:
        """Wait for heartbeats of ``count`` autopilots, the ``required`` system ids among
        them; every system id seen, sorted (fewer than ``count`` on timeout)."""

        def seen() -> list[int]:
            return sorted(
                s.sysid
                for s in self._states.values()
                if s.heartbeat is not None and s.heartbeat_age() < timeout_s + 1
            )

        self.wait_for(lambda: len(seen()) >= count and set(required) <= set(seen()), timeout_s)
        with self._cond:
            return seen()

    def signing_problem(self, sysid: int) -> str | None:
        """Why signing keeps us from flying ``sysid``, as the end of a sentence (None: it
        does not): it signs and we do not, so it would drop every command of ours."""
        if self.signing is None and self.state(sysid).signs:
            return (
                "signs its MAVLink messages, so it would drop our unsigned commands; give "
                "its key with --signing-key FILE or [ground_station] signing_key"
            )
        return None

    def dropped_note(self) -> str:
        """`` (N frames without a valid signature were dropped: why)``, or ``""``."""
        with self._cond:
            states = [s for s in self._states.values() if s.signing_reason is not None]
        dropped = sum(s.unsigned + s.badly_signed for s in states)
        if self.signing is None or not self.signing.require_signed or not dropped:
            return ""
        return (
            f" ({dropped} frames without a valid signature were dropped, the last with "
            f"{states[-1].signing_reason}; is the vehicle keyed with our key?)"
        )

    # -- sending ----------------------------------------------------------------------
    def _blocked(self, msg: Message) -> bool:
        """Whether the fence keeps ``msg`` from leaving (counted on its target's state)."""
        if msg.get_type() not in SETPOINT_TYPES:
            return False
        sysid = msg.target_system
        with self._cond:
            fence = self._fences.get(sysid)
            reason = "no mission fence is set" if fence is None else setpoint_refusal(fence, msg)
            if reason is None:
                return False
            state = self._states.setdefault(sysid, SystemState(sysid))
            state.blocked += 1
            state.blocked_reason = reason
        return True

    def _repeated(self, msg: Message) -> bool:
        """Whether ``msg`` is a setpoint a serial link keeps back: the same as the last one
        to its target, less than a stream period (``SERIAL_SETPOINT_HZ``) after it. MAVSDK
        repeats its offboard setpoint at 20 Hz of wall time; a changed one always leaves."""
        if self.serial is None or msg.get_type() not in SETPOINT_TYPES:
            return False
        said = tuple(getattr(msg, name) for name in msg.get_fieldnames() if name != "time_boot_ms")
        now = time.monotonic()
        with self._cond:
            last = self._last_setpoint.get(msg.target_system)
            if last is not None and last[1] == said and now - last[0] < self._stream_period:
                return True
            self._last_setpoint[msg.target_system] = (now, said)
        return False

    def send(self, msg: Message) -> bool:
        """Pack and send one message, unless it is a setpoint the fence blocks; tap it for
        its target system (all, if broadcast). Whether it was sent."""
        if self._conn is None or self._blocked(msg):
            return False
        target = getattr(msg, "target_system", 0)
        with self._send_lock:
            mav = self._conn.mav
            frame = self._write(msg.pack(mav), target)
            mav.seq = (mav.seq + 1) % 256
        self._tap(target, frame)
        return True

    def send_raw(self, data: bytes) -> None:
        """Send the frames another MAVLink stack produced (MAVSDK), less any setpoint frame
        the fence blocks, signed when the link signs; tap each frame for its target."""
        if self._conn is None:
            return
        with self._send_lock:
            frames = self._parser.parse_buffer(data) or []
        for msg in frames:
            if msg.get_type() == "BAD_DATA" or self._repeated(msg) or self._blocked(msg):
                continue
            target = getattr(msg, "target_system", 0)
            with self._send_lock:
                frame = self._write(bytes(msg.get_msgbuf()), target)
            self._tap(target, frame)

    def _write(self, frame: bytes, target: int) -> bytes:
        """Sign (if the link signs) and send one frame towards system ``target`` (0: all);
        the frame as sent. Called with the send lock held."""
        if self.signing is not None:
            frame = self.signing.sign(frame)
        if not self._udpin:
            self._conn.write(frame)
            return frame
        with self._cond:
            known = self._addresses.get(target)
            addresses = {known} if known else set() if target else set(self._addresses.values())
        for address in addresses:
            try:
                self._conn.port.sendto(frame, address)
            except OSError as exc:
                logger.debug("%s: sending to %s:%d failed: %s", self.url, *address, exc)
        return frame

    def command_long(
        self,
        sysid: int,
        command: int,
        params: list[float],
        *,
        timeout_s: float = 0.5,
        retries: int = 5,
        compid: int = 1,
    ) -> CommandResult:
        """Send COMMAND_LONG until its COMMAND_ACK (confirmation counts the retries).

        Only an ACK from ``sysid``/``compid`` for this command id, addressed to us, while
        the command waits, answers it. IN_PROGRESS keeps waiting; no ACK after ``retries``
        sends is TIMEOUT.
        """
        state = self.state(sysid)
        p = (list(params) + [0.0] * 7)[:7]
        with self._cond:
            before = state.pending.get(command)
            settle = before.answered_at + ACK_SETTLE_S - time.monotonic() if before else 0.0
        if settle > 0:
            time.sleep(settle)  # let a duplicate ACK of the previous command arrive first
        pending = Pending(compid)
        with self._cond:
            state.pending[command] = pending
        for confirmation in range(retries):
            self.send(
                self._conn.mav.command_long_encode(
                    sysid, compid, command, min(confirmation, 255), *p
                )
            )
            deadline = time.monotonic() + timeout_s
            while True:
                if not self.wait_for(
                    lambda: pending.result is not None, deadline - time.monotonic()
                ):
                    break
                with self._cond:
                    result = pending.result
                    if result is None or result == mavlink.MAV_RESULT_IN_PROGRESS:
                        pending.result = None  # keep waiting for the final answer
                    else:
                        pending.answered_at = time.monotonic()
                        return CommandResult.from_ack(result)
                deadline = time.monotonic() + timeout_s
        with self._cond:
            pending.answered_at = time.monotonic()
            pending.result = mavlink.MAV_RESULT_FAILED  # late ACKs of it are strays
        return CommandResult.TIMEOUT

    def telemetry_rates(self, wanted: Mapping[int, float]) -> dict[int, float]:
        """The rates (message id -> Hz of vehicle time; 0 stops it) to ask a vehicle for,
        given the ones ``wanted``: those on a network link; on a serial link each capped at
        its ``SERIAL_TELEMETRY_HZ`` entry (``SERIAL_OTHER_HZ`` if it has none), and every
        other stream of that table too (an autopilot sends them unasked, at its own rates,
        or a backend reads them without asking), the ones nothing reads stopped."""
        if self.serial is None:
            return dict(wanted)
        return {
            **SERIAL_TELEMETRY_HZ,
            **{m: min(hz, SERIAL_TELEMETRY_HZ.get(m, SERIAL_OTHER_HZ)) for m, hz in wanted.items()},
        }

    def set_message_interval(self, sysid: int, msg_id: int, rate_hz: float) -> CommandResult:
        """Ask ``sysid`` for message ``msg_id`` at ``rate_hz`` (MAV_CMD_SET_MESSAGE_INTERVAL;
        0 or less stops it)."""
        return self.command_long(
            sysid,
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
            [msg_id, 1e6 / rate_hz if rate_hz > 0 else -1],
            timeout_s=0.3,
            retries=3,
        )

    def encoder(self) -> Any:
        """The pymavlink encoder (``*_encode`` methods) of this link."""
        return self._conn.mav

    # -- message queues (the mission protocol) ---------------------------------------
    @contextlib.contextmanager
    def receive(self, sysid: int, kinds: Collection[str]) -> Iterator[queue.Queue[Message]]:
        """Queue every message of ``kinds`` from ``sysid`` (decoded from the frames the
        link hands its listeners) while the ``with`` block runs: the request / reply
        exchanges of the mission and parameter protocols read their answers from it."""
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        received: queue.Queue[Message] = queue.Queue()

        def on_frame(frame: bytes) -> None:
            for msg in parser.parse_buffer(frame) or []:
                if msg.get_type() in kinds:
                    received.put(msg)

        self.add_listener(sysid, on_frame)
        try:
            yield received
        finally:
            self.remove_listener(sysid, on_frame)

    # -- threads ----------------------------------------------------------------------
    def _tap(self, sysid: int, frame: bytes) -> None:
        """Hand a frame to the taps of ``sysid`` (0: of every system), or keep it for later."""
        with self._cond:
            taps = [t for s, ts in self._taps.items() if sysid in (0, s) for t in ts]
            if sysid == 0 or not taps:
                self._backlog.setdefault(sysid, deque(maxlen=BACKLOG_FRAMES)).append(
                    (time.time_ns() // 1000, frame)
                )
        for tap in taps:
            tap.write_frame(frame)

    def _read_loop(self) -> None:
        if self._udpin:
            self._read_datagrams()
            return
        failing = False
        while not self._stop.is_set():
            try:
                msg = self._conn.recv_match(blocking=True, timeout=0.05)
            except (OSError, ValueError) as exc:
                logger.log(
                    logging.DEBUG if failing else logging.INFO,
                    "%s: reading failed (%s); retrying",
                    self.url,
                    exc,
                )
                failing = True
                time.sleep(0.05)  # a tcp link being re-established
                continue
            if failing and msg is not None:
                logger.info("%s: reading again", self.url)
                failing = False
            if msg is None:
                continue
            if msg.get_type() == "BAD_DATA":
                _log_bad_data(self.url, msg)
                continue
            self._on_message_guarded(msg)

    def _read_datagrams(self) -> None:
        """The ``udpin`` reader: each frame with the address its datagram came from (which
        pymavlink does not tell), so replies go to vehicles only."""
        conn = self._conn
        while not self._stop.is_set():
            if not select.select([conn.port], [], [], 0.05)[0]:
                continue
            try:
                data, address = conn.port.recvfrom(65535)
            except OSError as exc:
                logger.debug("%s: receiving failed: %s", self.url, exc)
                continue
            if conn.first_byte:
                conn.auto_mavlink_version(data)  # as mavutil's own reader does
            for msg in conn.mav.parse_buffer(data) or []:
                if msg.get_type() == "BAD_DATA":
                    _log_bad_data(self.url, msg, address)
                    continue
                conn.post_message(msg)
                self._on_message_guarded(msg, address)

    def _on_message_guarded(self, msg: Message, address: tuple[str, int] | None = None) -> None:
        """``_on_message``; a bug in it (or in a listener or tap it calls) is an internal
        error of the sender's, and the reader goes on with the next frame."""
        try:
            self._on_message(msg, address)
        except Exception as exc:
            self._internal_error("reader", msg.get_srcSystem(), exc)

    def _on_message(self, msg: Message, address: tuple[str, int] | None = None) -> None:
        sysid = msg.get_srcSystem()
        if sysid in self.own_sysids:
            return
        frame = bytes(msg.get_msgbuf())
        kind = msg.get_type()
        now = time.monotonic()
        verdict = self.signing.check(frame) if self.signing is not None else None
        with self._cond:
            state = self._states.setdefault(sysid, SystemState(sysid))
            if verdict is not None and verdict.reason is not None:
                if verdict.signed:
                    state.badly_signed += 1
                else:
                    state.unsigned += 1
                state.signing_reason = verdict.reason
                if not verdict.ok:
                    logger.debug(
                        "%s: dropped a %s from sysid %d: %s", self.url, kind, sysid, verdict.reason
                    )
                    return
            hb = state.heartbeat
            armed = hb is not None and bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            believed = self.guard.admit(sysid, msg, now, armed)
            if not believed:
                logger.debug(
                    "%s: the telemetry guard dropped a %s from sysid %d", self.url, kind, sysid
                )
            if believed:
                state.messages[kind] = msg
                if kind == "LOCAL_POSITION_NED":
                    state.last_position_at = now
            if kind == "HEARTBEAT" and _is_vehicle_heartbeat(msg):
                state.signs = is_signed(frame)
                trusted = verdict is not None and verdict.reason is None
                if address is not None and (trusted or sysid not in self._pinned):
                    self._addresses[sysid] = address  # a verified address is never unpinned
                    if trusted:
                        self._pinned.add(sysid)
                state.heartbeat = msg
                state.autopilot_id = msg.autopilot
                state.last_heartbeat = now
                state.heartbeats += 1
            elif kind == "HEARTBEAT" and msg.type == mavlink.MAV_TYPE_GCS:
                self.other_gcs_heartbeats.add(sysid)
            elif kind == "COMMAND_ACK":
                self._on_ack(state, msg, now)
            self._cond.notify_all()
        self._tap(sysid, frame)
        if not believed:
            return  # MAVSDK never sees a sample the guard dropped
        with self._dispatch_lock:
            with self._cond:
                listeners = list(self._listeners.get(sysid, ()))
            for listener in listeners:
                listener(frame)

    def _on_ack(self, state: SystemState, msg: Message, now: float) -> None:
        """Match a COMMAND_ACK to the pending command it answers, or count it as stray."""
        target = getattr(msg, "target_system", 0)
        state.acks[msg.command] = msg.result
        if target not in (0, *self.own_sysids):
            state.other_gcs.add(target)
            return
        if target != self.gcs_sysid and target != 0:
            return  # MAVSDK's own command: it matches its ACKs itself
        pending = state.pending.get(msg.command)
        if (
            pending is None
            or pending.answered_at >= 0
            or pending.result is not None
            or msg.get_srcComponent() != pending.compid
        ):
            state.stray_acks += 1
            logger.debug(
                "%s: stray COMMAND_ACK of command %d from sysid %d (result %d)",
                self.url,
                msg.command,
                state.sysid,
                msg.result,
            )
            return
        pending.result = msg.result

    def _tick_loop(self) -> None:
        next_heartbeat = 0.0
        while not self._stop.wait(self._stream_period):
            now = time.monotonic()
            if self._heartbeat and now >= next_heartbeat:
                next_heartbeat = now + self._heartbeat_period
                self.send(
                    self._conn.mav.heartbeat_encode(
                        mavlink.MAV_TYPE_GCS,
                        mavlink.MAV_AUTOPILOT_INVALID,
                        0,
                        0,
                        mavlink.MAV_STATE_ACTIVE,
                    )
                )
            with self._cond:
                makers = list(self._streams.items())
            for sysid, make in makers:
                try:
                    msg = make()
                    if msg is not None:
                        self.send(msg)  # a blocked setpoint is counted on its vehicle's state
                except Exception as exc:  # one vehicle's stream must not stop the heartbeat
                    self._internal_error("ticker", sysid, exc)
