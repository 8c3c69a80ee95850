"""The base of the mission log records and the typed JSON conversion of their fields.

Each record is one JSON object: ``type`` and ``t`` (Unix seconds) beside the record's own
fields (coordinates as lists). ``records.record_from_json`` reads one back and turns a missing or
unknown field, or a value of the wrong kind, into a ``RecordError`` that names it, so a
renamed field fails loudly instead of reading as nothing. A field that is None and
optional (it has a default) is left out of the JSON.
"""

from __future__ import annotations

import dataclasses
import time
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import Any, ClassVar, Self, Union, get_args, get_origin, get_type_hints

Triple = tuple[float, float, float]
"""A mission-frame or local NED point (north, east, down), metres."""


class RecordError(ValueError):
    """A mission log record that lacks a field of its type, has one it does not know, or
    holds a value of the wrong kind."""


def now() -> float:
    """Unix seconds, to the microsecond: a record's ``t``."""
    return round(time.time(), 6)


@dataclass(frozen=True, kw_only=True)
class LogRecord:
    """What every record has: its ``type`` (``TYPE``) and ``t``, when it was made."""

    TYPE: ClassVar[str]
    t: float = field(default_factory=now)

    def to_json(self, with_type: bool = True) -> dict[str, Any]:
        """The record as a JSON object (without ``type`` when nested in another record)."""
        out: dict[str, Any] = {"type": self.TYPE} if with_type else {}
        for name, optional in written_fields(type(self)):
            value = getattr(self, name)
            if not (value is None and optional):
                out[name] = to_json_value(value)
        return out

    @classmethod
    def from_fields(cls, obj: Mapping[str, Any]) -> Self:
        """The record of one JSON object's fields (``type`` already checked or absent)."""
        return cls(**parse_fields(cls, obj, describe(cls)))


# -- conversion -------------------------------------------------------------------------
Reader = Callable[[Any], Any]
"""Reads one JSON value as a field's type; raises ``Mismatch`` (or ``RecordError``)."""
PLAIN = frozenset({int, float, str, bool, type(None)})


def describe(cls: type) -> str:
    """How an error message names a record or nested dataclass: ``a summary record``."""
    kind = getattr(cls, "TYPE", None)
    return f"a {kind} record" if kind else f"a {cls.__name__}"


WRITTEN: dict[type, tuple[tuple[str, bool], ...]] = {}
"""Each record class's fields as it writes them: (name, whether left out when None)."""


def written_fields(cls: type) -> tuple[tuple[str, bool], ...]:
    """``WRITTEN``'s entry of ``cls``, made on first use."""
    if cls not in WRITTEN:
        WRITTEN[cls] = tuple((f.name, f.default is None) for f in dataclasses.fields(cls) if f.init)
    return WRITTEN[cls]


def to_json_value(value: Any) -> Any:
    """A field's value as JSON: tuples as lists, records and dataclasses as objects."""
    if type(value) in PLAIN:
        return value
    if isinstance(value, tuple | list):
        return [to_json_value(v) for v in value]
    if isinstance(value, dict):
        return {k: to_json_value(v) for k, v in value.items()}
    if isinstance(value, LogRecord):
        return value.to_json(with_type=False)
    if hasattr(value, "to_json"):
        return value.to_json()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_json_value(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return value


@cache
def _fields(cls: type) -> dict[str, tuple[Reader, bool]]:
    """Each field a dataclass reads: its reader and whether the JSON must hold it."""
    hints = get_type_hints(cls)
    return {
        f.name: (
            _reader(hints[f.name]),
            f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING,
        )
        for f in dataclasses.fields(cls)
        if f.init
    }


def parse_fields(cls: type, obj: Mapping[str, Any], what: str) -> dict[str, Any]:
    """The keyword arguments of dataclass ``cls`` from a JSON object's fields."""
    fields = _fields(cls)
    unknown = sorted(set(obj) - set(fields))
    if unknown:
        raise RecordError(f"{what} has an unknown field {unknown[0]!r}")
    out = {}
    for name, (read, required) in fields.items():
        if name in obj:
            try:
                out[name] = read(obj[name])
            except Mismatch as exc:
                verb = "is" if exc.value is obj[name] else "holds"
                raise RecordError(
                    f"field {name!r} of {what} {verb} {exc.value!r}, not a "
                    f"{getattr(exc.kind, '__name__', exc.kind)}"
                ) from None
        elif required:
            raise RecordError(f"{what} has no field {name!r}")
    return out


class Mismatch(Exception):
    """A JSON value that is not of the kind a field holds (``parse_fields`` says where)."""

    def __init__(self, value: Any, kind: object) -> None:
        super().__init__(value, kind)
        self.value, self.kind = value, kind


@cache
def _reader(hint: Any) -> Reader:
    """How to read a JSON value as type ``hint`` (lists become tuples, objects
    dataclasses); each hint's reader is made once."""
    origin, args = get_origin(hint), get_args(hint)
    if hint is Any:
        return lambda value: value
    if origin in (Union, types.UnionType):
        nullable = type(None) in args
        options = [_reader(a) for a in args if a is not type(None)]

        def union(value: Any) -> Any:
            if value is None and nullable:
                return None
            for read in options:
                try:
                    return read(value)
                except (Mismatch, RecordError):
                    continue
            raise Mismatch(value, hint)

        return union
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            item = _reader(args[0])

            def sequence(value: Any) -> Any:
                if not isinstance(value, list):
                    raise Mismatch(value, hint)
                return tuple(item(v) for v in value)

            return sequence
        if len(set(args)) == 1 and args[0] in (int, float):  # a cell, a point: fast
            n, kinds = len(args), (int,) if args[0] is int else (int, float)

            def numbers(value: Any) -> Any:
                if not (
                    isinstance(value, list)
                    and len(value) == n
                    and all(type(v) in kinds for v in value)
                ):
                    raise Mismatch(value, hint)
                return tuple(value) if args[0] is int else tuple(map(float, value))

            return numbers
        items = [_reader(a) for a in args]

        def fixed(value: Any) -> Any:
            if not isinstance(value, list) or len(value) != len(items):
                raise Mismatch(value, hint)
            return tuple(read(v) for read, v in zip(items, value, strict=True))

        return fixed
    if origin is dict:
        entry = _reader(args[1])

        def mapping(value: Any) -> Any:
            if not isinstance(value, dict):
                raise Mismatch(value, hint)
            return {k: entry(v) for k, v in value.items()}

        return mapping
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):

        def nested(value: Any) -> Any:
            if not isinstance(value, dict):
                raise Mismatch(value, hint)
            if issubclass(hint, LogRecord):
                return hint.from_fields({k: v for k, v in value.items() if k != "type"})
            return hint(**parse_fields(hint, value, describe(hint)))

        return nested
    if hint is float:

        def number(value: Any) -> Any:
            if type(value) not in (int, float):
                raise Mismatch(value, hint)
            return float(value)

        return number

    def plain(value: Any) -> Any:
        if type(value) is not hint:
            raise Mismatch(value, hint)
        return value

    return plain
