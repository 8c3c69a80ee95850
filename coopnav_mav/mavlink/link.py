"""One MAVLink socket behind a small typed class: per-system state, commands, streams, taps.

pymavlink's ``mavutil`` stays inside the link: this module (the socket, sending, commands)
and the classes it builds on, ``systems.SystemTable`` (the per-system bookkeeping) and
``inbound.FrameReader`` (the reader). One link may carry several vehicles (one UDP port
behind MAVProxy, say): everything is keyed by the sender's system id.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.mavlink.guard import (
    SETPOINT_TYPES,
    Plausibility,
    TelemetryGuard,
    setpoint_refusal,
)
from coopnav_mav.mavlink.inbound import FrameReader
from coopnav_mav.mavlink.serial_rates import SERIAL_SETPOINT_HZ, serial_telemetry_rates
from coopnav_mav.mavlink.signing import STX_V2, Signing
from coopnav_mav.mavlink.systems import Message, Pending, SystemState, describe_error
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


def probe_udp_port(device: str) -> None:
    """Raise ``OSError`` (EADDRINUSE) if ``device`` is a ``udpin`` URL whose port is taken:
    pymavlink binds with SO_REUSEADDR, so a second ground station on the same port would
    not notice. Any other kind of device (tcp, serial) is left alone."""
    if not device.startswith("udpin:"):
        return
    _, host, port = device.split(":")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((host, int(port)))


class MavlinkLink(FrameReader):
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
        device = normalize_url(url)
        super().__init__(
            url,
            udpin=device.startswith("udpin:"),
            gcs_sysid=gcs_sysid,
            guard=TelemetryGuard(plausibility or Plausibility(), time_scale),
            signing=signing,
        )
        self.device = device
        self.serial = serial_device(self.device)
        """(device, baud) of a serial link; None for a network one."""
        self._heartbeat = heartbeat
        self._heartbeat_period = 1.0 / time_scale
        if self.serial is not None:
            stream_hz = min(stream_hz, SERIAL_SETPOINT_HZ)
        self._stream_period = max(1.0 / (stream_hz * time_scale), MIN_STREAM_PERIOD_S)
        self._last_setpoint: dict[int, tuple[float, tuple[object, ...]]] = {}
        """Per target system: when the last setpoint left and what it said (serial links)."""
        self._send_lock = threading.Lock()
        self._threads: list[threading.Thread] = []
        self._parser = mavlink2.MAVLink(None, srcSystem=gcs_sysid, srcComponent=GCS_COMPID)
        self._parser.robust_parsing = True

    # -- life cycle --------------------------------------------------------------------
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

    # -- bugs inside the link's threads ------------------------------------------------
    def _run_guarded(self, name: str, loop: Callable[[], None]) -> None:
        """Run one of the link's threads; if it dies of a bug, log its traceback and keep
        what happened as ``thread_failure`` (so it is reported as an internal error, not as
        a vehicle that stopped talking)."""
        try:
            loop()
        except Exception as exc:
            failure = f"internal error: the link's {name} thread stopped ({describe_error(exc)})"
            logger.error("%s: %s", self.url, failure, exc_info=exc)
            with self._cond:
                self.thread_failure = failure
                self._cond.notify_all()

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

    # -- sending -----------------------------------------------------------------------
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
        given the ones ``wanted``: those on a network link, on a serial link thinned
        (``serial_telemetry_rates``)."""
        if self.serial is None:
            return dict(wanted)
        return serial_telemetry_rates(wanted)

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

    # -- the ticker thread -------------------------------------------------------------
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
