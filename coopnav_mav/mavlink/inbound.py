"""The receiving half of a MAVLink link: frames read, checked and kept per system.

``FrameReader`` reads the socket (a ``udpin`` one datagram by datagram, to know each
sender's address), checks signatures and the telemetry guard, matches COMMAND_ACKs to our
pending commands and hands believed frames to the listeners and message queues.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import select
import time
from collections.abc import Collection, Iterator
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.mavlink.guard import TelemetryGuard
from coopnav_mav.mavlink.signing import Signing, is_signed
from coopnav_mav.mavlink.systems import Message, SystemState, SystemTable

mavlink = mavutil.mavlink
logger = logging.getLogger(__name__)


def _log_bad_data(url: str, msg: Message, address: tuple[str, int] | None = None) -> None:
    """Log a dropped frame pymavlink could not parse (a bad CRC, an unknown message id)."""
    came = f" from {address[0]}:{address[1]}" if address else ""
    logger.debug(
        "%s: dropped a frame%s that does not parse: %s",
        url,
        came,
        getattr(msg, "reason", "bad data"),
    )


def _is_vehicle_heartbeat(msg: Message) -> bool:
    return (
        msg.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1
        and msg.type != mavlink.MAV_TYPE_GCS
        and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID
    )


class FrameReader(SystemTable):
    """A link's reader: every frame from the socket into the per-system state, what the
    vehicles sent about signing, and the queues of the request / reply protocols."""

    def __init__(
        self,
        url: str,
        *,
        udpin: bool,
        gcs_sysid: int,
        guard: TelemetryGuard,
        signing: Signing | None,
    ) -> None:
        super().__init__(url)
        self.signing = signing
        self._udpin = udpin
        self._addresses: dict[int, tuple[str, int]] = {}
        self._pinned: set[int] = set()
        """Systems whose address came with a verified signature: unsigned frames cannot
        move it."""
        self.gcs_sysid = gcs_sysid
        self.own_sysids = {gcs_sysid}
        """Ground-station system ids that are us (MAVSDK's own id joins when it flies)."""
        self.other_gcs_heartbeats: set[int] = set()
        """System ids of other ground stations whose HEARTBEAT reached this link."""
        self.guard = guard
        self._conn: Any = None

    # -- signing -----------------------------------------------------------------------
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

    # -- message queues (the mission protocol) -----------------------------------------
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

    # -- the reader thread -------------------------------------------------------------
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
