"""What a MAVLink link knows of each remote system, and the frames and waits built on it.

``SystemTable`` is the bookkeeping half of ``MavlinkLink``: per system id its state, its
taps, listeners, fence and setpoint stream, one condition guarding them all, and the bugs
met serving it. It owns no socket.
"""

from __future__ import annotations

import logging
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from typing import Any, Protocol

from coopnav_mav.mavlink.guard import Fence

logger = logging.getLogger(__name__)

BACKLOG_FRAMES = 2000
"""Frames kept per system until it gets a tap (so a tlog starts with the first heartbeat)."""

Message = Any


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


def describe_error(exc: BaseException) -> str:
    """``ValueError: what it says`` (the type alone when it says nothing)."""
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


class SystemTable:
    """Per-system state and registrations of a link, guarded by one condition (``_cond``),
    which every message received notifies; the bugs met serving each system."""

    def __init__(self, url: str) -> None:
        self.url = url
        self._states: dict[int, SystemState] = {}
        self._taps: dict[int, list[FrameTap]] = {}
        self._backlog: dict[int, deque[tuple[int, bytes]]] = {}
        self._listeners: dict[int, list[Callable[[bytes], None]]] = {}
        self._streams: dict[int, Callable[[], Message | None]] = {}
        self._fences: dict[int, Fence] = {}
        self._cond = threading.Condition()
        self._dispatch_lock = threading.Lock()
        self._stop = threading.Event()
        self.thread_failure: str | None = None
        """Why a thread of the link stopped (a bug), once one did: the link then reads or
        sends no more, which is not the vehicle's link being lost."""
        self._errors_logged: set[tuple[str, str]] = set()

    # -- bugs met serving a system -----------------------------------------------------
    def _internal_error(self, thread: str, sysid: int, exc: Exception) -> None:
        """A bug while handling one frame of, or one setpoint to, ``sysid``: kept on its
        state; its traceback logged the first time (per thread and kind of error), later
        ones (the same error at the same place) at debug level. The thread goes on with the
        next frame or tick."""
        what = f"internal error in the link's {thread} thread: {describe_error(exc)}"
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

    # -- registration ------------------------------------------------------------------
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

    # -- state -------------------------------------------------------------------------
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
