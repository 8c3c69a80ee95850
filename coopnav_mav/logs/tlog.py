"""MAVLink telemetry logs: each record an 8-byte big-endian microsecond timestamp, then the
raw frame; what MAVProxy writes and pymavlink's ``mavlogdump.py`` reads."""

from __future__ import annotations

import struct
import threading
import time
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
