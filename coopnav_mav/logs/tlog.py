"""MAVLink telemetry logs: each record an 8-byte big-endian microsecond timestamp, then the
raw frame; what MAVProxy writes and pymavlink's ``mavlogdump.py`` reads."""

from __future__ import annotations

import struct
import threading
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any


class TlogWriter:
    """Append-only .tlog file, flushed per frame, safe to share between threads."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._file = open(self.path, "ab")  # noqa: SIM115 - closed by close()
        self._lock = threading.Lock()
        self.frames = 0

    def write_frame(self, frame: bytes, usec: int | None = None) -> None:
        """Append one frame stamped ``usec`` (Unix microseconds; None: now)."""
        with self._lock:
            if self._file.closed:
                return
            if usec is None:  # stamped under the lock: the file's stamps never go back
                usec = time.time_ns() // 1000
            self._file.write(struct.pack(">Q", usec) + frame)
            self._file.flush()
            self.frames += 1

    def close(self) -> None:
        """Close the file (idempotent)."""
        with self._lock:
            self._file.close()


def read_tlog(path: str | Path) -> list[Any]:
    """Every message of a .tlog, read back through pymavlink (imported here, so the records
    and ``coopnav report`` without exports never load it)."""
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(path))
    try:
        messages = []
        while (msg := log.recv_msg()) is not None:
            if msg.get_type() != "BAD_DATA":
                messages.append(msg)
        return messages
    finally:
        log.close()


@dataclass(frozen=True)
class Traffic:
    """The bytes one vehicle's .tlog saw each way between its first and last setpoint (the
    flight, without the set-up exchanges before it), per message type."""

    seconds: float
    """Wall seconds from the first setpoint to the last."""
    received: Counter[str]
    sent: Counter[str]
    """Bytes from the vehicle, and to it, by message type."""
    frames: Counter[tuple[str, str]]
    """Frames by (``"received"`` or ``"sent"``, message type)."""

    def per_second(self, time_scale: float = 1.0) -> tuple[float, float]:
        """Bytes per second of vehicle time received and sent (``time_scale``: how much
        faster than real time the vehicle ran)."""
        vehicle_s = self.seconds * time_scale
        return sum(self.received.values()) / vehicle_s, sum(self.sent.values()) / vehicle_s

    def rate_hz(self, direction: str, kind: str, time_scale: float = 1.0) -> float:
        """Frames of ``kind`` per second of vehicle time, ``"received"`` or ``"sent"``."""
        return self.frames[(direction, kind)] / (self.seconds * time_scale)


def traffic(path: str | Path, sysid: int) -> Traffic:
    """What the .tlog of vehicle ``sysid`` carried during the flight (between its first and
    last SET_POSITION_TARGET_*): the figures of a telemetry radio's byte budget."""
    messages = read_tlog(path)
    stamps = [m._timestamp for m in messages if m.get_type().startswith("SET_POSITION_TARGET")]
    if len(stamps) < 2:
        raise ValueError(f"{path} holds fewer than two setpoints: no flight to measure")
    first, last = stamps[0], stamps[-1]
    received: Counter[str] = Counter()
    sent: Counter[str] = Counter()
    frames: Counter[tuple[str, str]] = Counter()
    for m in messages:
        if first <= m._timestamp < last:
            direction = "received" if m.get_srcSystem() == sysid else "sent"
            (received if direction == "received" else sent)[m.get_type()] += len(m.get_msgbuf())
            frames[(direction, m.get_type())] += 1
    return Traffic(last - first, received, sent, frames)
