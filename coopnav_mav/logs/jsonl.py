"""The mission log: one JSON object per line, appended and flushed per record."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any


class MissionLog:
    """``mission.jsonl``: each record gets ``type`` and ``t`` (Unix time, s) and is flushed
    to the OS at once, so a killed process leaves every record written so far."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - closed by close()
        self._lock = threading.Lock()

    def write(self, kind: str, **fields: Any) -> dict[str, Any]:
        """Append one record of type ``kind``; the record."""
        record = {"type": kind, "t": round(time.time(), 6), **fields}
        line = json.dumps(record, separators=(",", ":"), allow_nan=False) + "\n"
        with self._lock:
            if not self._file.closed:
                self._file.write(line)
                self._file.flush()
        return record

    def close(self) -> None:
        """Close the file (idempotent)."""
        with self._lock:
            self._file.close()


def read_records(path: str | Path) -> tuple[list[dict[str, Any]], str | None]:
    """The records of a mission log and a warning if its last line is truncated (a line
    that is not valid JSON anywhere else is an error)."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    records: list[dict[str, Any]] = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            if i == len(lines) - 1:
                return records, f"{path}: the last line ({i + 1}) is truncated and was skipped"
            raise ValueError(f"{path}: line {i + 1} is not valid JSON") from None
    return records, None
