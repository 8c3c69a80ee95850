"""The mission log: one JSON object per line (a ``records`` record), appended and flushed
per record."""

from __future__ import annotations

import json
import threading
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from coopnav_mav.errors import parse_nested
from coopnav_mav.logs.fields import RecordError
from coopnav_mav.logs.records import Record, record_from_json

Subscriber = Callable[[Record], None]
VehicleSampler = Callable[[], dict[str, dict[str, Any]]]
"""Each vehicle's reported state right now: {name: {position (mission-frame NED, or None),
mode, armed, alive}}; callable from any thread."""


class MissionObserver(Protocol):
    """Watches a mission without taking part (the live view): it gets every log record as
    written and a way to sample the vehicles. Both calls return at once."""

    def on_record(self, record: Record) -> None:
        """One record the mission log has just written."""

    def on_vehicles(self, sample: VehicleSampler) -> None:
        """The way to read the vehicles' reported state, from the observer's own thread."""


class MissionLog:
    """``mission.jsonl``: each record is written as its JSON object and flushed to the OS
    at once, so a killed process leaves every record written so far.

    Observers (a live view) ``subscribe`` to get every record as it is written, in order.
    They are called on the writer's thread and must return at once (queue the record, never
    wait); one that raises is dropped with a warning, the log and the mission go on.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - closed by close()
        self._lock = threading.Lock()
        self._subscribers: list[Subscriber] = []

    def subscribe(self, subscriber: Subscriber) -> Callable[[], None]:
        """Call ``subscriber(record)`` after each record is written; the unsubscribe call."""
        with self._lock:
            self._subscribers.append(subscriber)

        def unsubscribe() -> None:
            with self._lock:
                if subscriber in self._subscribers:
                    self._subscribers.remove(subscriber)

        return unsubscribe

    def write(self, record: Record) -> Record:
        """Append one record; the record."""
        line = json.dumps(record.to_json(), separators=(",", ":"), allow_nan=False) + "\n"
        with self._lock:
            if not self._file.closed:
                self._file.write(line)
                self._file.flush()
            for subscriber in list(self._subscribers):  # under the lock: observers see order
                try:
                    subscriber(record)
                except Exception as exc:  # an observer never stops the mission
                    self._subscribers.remove(subscriber)
                    warnings.warn(
                        f"mission log observer {subscriber!r} dropped: {exc}",
                        RuntimeWarning,
                        stacklevel=2,
                    )
        return record

    def close(self) -> None:
        """Close the file (idempotent)."""
        with self._lock:
            self._file.close()


class LineError(ValueError):
    """A complete line of a mission log that is not JSON."""


def _parse(line: str, path: str | Path, number: int) -> Record:
    """One line of a mission log; ``LineError`` naming the line if it is not JSON, else
    ``RecordError`` naming it if it is not a record."""
    try:
        obj = parse_nested(
            json.loads, line, lambda why: RecordError(f"{path}: line {number} {why}")
        )
    except json.JSONDecodeError:
        raise LineError(f"{path}: line {number} is not valid JSON") from None
    try:
        return record_from_json(obj)
    except RecordError as exc:
        raise RecordError(f"{path}: line {number}: {exc}") from None


def read_records(path: str | Path) -> tuple[list[Record], str | None]:
    """The records of a mission log and a warning if its last line is truncated (a line
    that is not valid JSON anywhere else, or not a record, is an error)."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    records: list[Record] = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            records.append(_parse(line, path, i + 1))
        except LineError:
            if i == len(lines) - 1:
                return records, f"{path}: the last line ({i + 1}) is truncated and was skipped"
            raise
    return records, None


class RecordTail:
    """Follows a mission log that may still be written: each ``read()`` returns the records
    of the lines completed since the last one (a line without its newline yet waits)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._offset = 0
        self._line = 0

    def read(self) -> list[Record]:
        """The records appended since the last call; ``ValueError`` for a line that is
        complete but not a record."""
        with open(self.path, "rb") as f:
            f.seek(self._offset)
            data = f.read()
        end = data.rfind(b"\n") + 1
        self._offset += end
        records = []
        for line in data[:end].decode("utf-8").splitlines():
            self._line += 1
            if line.strip():
                records.append(_parse(line, self.path, self._line))
        return records
