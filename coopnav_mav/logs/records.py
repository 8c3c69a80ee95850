"""The records of ``mission.jsonl`` as dataclasses: the one place that knows their fields.

Each record is one JSON object: ``type`` and ``t`` (Unix seconds) beside the record's own
fields (coordinates as lists). ``record_from_json`` reads one back and turns a missing or
unknown field, or a value of the wrong kind, into a ``RecordError`` that names it, so a
renamed field fails loudly instead of reading as nothing. A field that is None and
optional (it has a default) is left out of the JSON.
"""

from __future__ import annotations

import dataclasses
import json
import time
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import (
    TYPE_CHECKING,
    Any,
    ClassVar,
    TypeVar,
    Union,
    cast,
    get_args,
    get_origin,
    get_type_hints,
)

from coopnav_mav.geometry import Fence
from coopnav_mav.grid import Coord

if TYPE_CHECKING:
    from coopnav_mav.sim import StepRecord

Triple = tuple[float, float, float]
"""A mission-frame or local NED point (north, east, down), metres."""


class RecordError(ValueError):
    """A mission log record that lacks a field of its type, has one it does not know, or
    holds a value of the wrong kind."""


def _now() -> float:
    return round(time.time(), 6)


@dataclass(frozen=True, kw_only=True)
class LogRecord:
    """What every record has: its ``type`` (``TYPE``) and ``t``, when it was made."""

    TYPE: ClassVar[str]
    t: float = field(default_factory=_now)

    def to_json(self, with_type: bool = True) -> dict[str, Any]:
        """The record as a JSON object (without ``type`` when nested in another record)."""
        out: dict[str, Any] = {"type": self.TYPE} if with_type else {}
        for name, optional in _written(type(self)):
            value = getattr(self, name)
            if not (value is None and optional):
                out[name] = _to_json(value)
        return out


@dataclass(frozen=True)
class MissionSetup:
    """The parts of the logged config that reading a run needs."""

    name: str
    rows: tuple[str, ...]
    """The map's rows, y = 1 first: ``.`` free, ``+`` obstacle boundary, ``#`` obstacle."""
    start: Coord
    target: Coord
    radius: int
    planner: str
    cell_size_m: float
    speed_m_s: float
    end_action: str = "land"
    heading_deg: float = 0.0
    origin: tuple[float, float] | None = None
    """The start cell's centre (lat, lon) on a geo-referenced map; None: not referenced."""
    separation_m: float = 3.0
    horizontal_separation_m: float = 4.0


SETUP_KEYS = {
    "name": ("name",),
    "rows": ("map", "rows"),
    "start": ("mission", "start"),
    "target": ("mission", "target"),
    "radius": ("mission", "radius"),
    "planner": ("mission", "planner"),
    "cell_size_m": ("world", "cell_size_m"),
    "speed_m_s": ("world", "speed_m_s"),
    "end_action": ("mission", "end_action"),
    "heading_deg": ("map", "heading_deg"),
    "origin": ("map", "origin"),
    "separation_m": ("ground_station", "separation_m"),
    "horizontal_separation_m": ("ground_station", "horizontal_separation_m"),
}
"""Where each ``MissionSetup`` field sits in ``MissionConfig.to_dict()``."""


@dataclass(frozen=True, kw_only=True)
class ConfigRecord(LogRecord):
    """The first record: the resolved config (``MissionConfig.to_dict()``), each vehicle's
    URL and how fast the vehicles' clocks run."""

    TYPE: ClassVar[str] = "config"
    config: dict[str, Any]
    urls: dict[str, str]
    time_scale: float
    setup: MissionSetup = field(init=False, repr=False, compare=False)
    """The config's fields a reader of the run needs, checked when the record is made."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "config", json.loads(json.dumps(self.config)))  # as read
        found: dict[str, Any] = {}
        for name, path in SETUP_KEYS.items():
            value: Any = self.config
            for key in path:
                value = value.get(key) if isinstance(value, dict) else None
            if value is not None:
                found[name] = value
        setup = MissionSetup(**_parse_fields(MissionSetup, found, "the logged config"))
        object.__setattr__(self, "setup", setup)


@dataclass(frozen=True, kw_only=True)
class FlownStepRecord(LogRecord):
    """One flown step: the planner's decision (``sim.StepRecord``) and what the vehicles
    did with it."""

    TYPE: ClassVar[str] = "step"
    step: int
    cell: Coord
    next_cell: Coord | None
    high_cell: Coord
    high_next_cell: Coord | None
    pois: tuple[Coord, ...]
    chosen: Coord | None
    chosen_cost: float | None
    known_cells: int
    revisits: int
    back_and_forth: int
    observed: Coord
    """The cell the high vehicle was over when the window was observed."""
    new_cells: int
    reached: Coord
    """The cell the low vehicle was captured over."""
    plan_ms: float
    trajectory: tuple[Coord, ...]
    setpoint_latency_ms: float
    """Plan decision to both setpoints on the wire."""
    setpoints: dict[str, Triple]
    """Each vehicle's setpoint in its local NED frame."""
    arrival_s: dict[str, float]
    """Wall seconds each vehicle took to arrive."""

    @classmethod
    def of(
        cls,
        decision: StepRecord,
        *,
        observed: Coord,
        new_cells: int,
        reached: Coord,
        plan_ms: float,
        setpoint_latency_ms: float,
        setpoints: dict[str, Triple],
        arrival_s: dict[str, float],
        t: float | None = None,
    ) -> FlownStepRecord:
        """The record of one planner decision and what the vehicles did with it (the high
        vehicle's cells default to the low one's, as the planner means them)."""
        d = decision
        return cls(
            step=d.step,
            cell=d.cell,
            next_cell=d.next_cell,
            high_cell=d.high_cell or d.cell,
            high_next_cell=d.high_next_cell or d.next_cell,
            pois=d.pois,
            chosen=d.chosen,
            chosen_cost=d.chosen_cost,
            known_cells=d.known_cells,
            revisits=d.revisits,
            back_and_forth=d.back_and_forth,
            trajectory=d.trajectory,
            observed=observed,
            new_cells=new_cells,
            reached=reached,
            plan_ms=plan_ms,
            setpoint_latency_ms=setpoint_latency_ms,
            setpoints=setpoints,
            arrival_s=arrival_s,
            t=_now() if t is None else t,
        )


@dataclass(frozen=True, kw_only=True)
class EventRecord(LogRecord):
    """Something that happened: ``event`` names it, ``vehicle`` the vehicle (None: the
    mission), ``detail`` its other fields. The events a reader relies on have their own
    class (``FramesEvent``, ``FenceEvent``, ``AutopilotFenceEvent``)."""

    TYPE: ClassVar[str] = "event"
    EVENT: ClassVar[str | None] = None
    event: str
    vehicle: str | None = None
    detail: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.EVENT is not None and (self.event != self.EVENT or self.detail):
            raise RecordError(f"a {self.EVENT} event takes its own fields only")
        if self.EVENT is None and self.event in EVENTS:
            raise RecordError(f"a {self.event} event is a {EVENTS[self.event].__name__}")

    def to_json(self, with_type: bool = True) -> dict[str, Any]:
        """The event as a JSON object, its ``detail`` beside the other fields."""
        out = super().to_json(with_type)
        detail = out.pop("detail", {})
        return {**out, **detail}


@dataclass(frozen=True, kw_only=True)
class FramesEvent(EventRecord):
    """Where each vehicle's local origin lies in the mission frame, the two flight
    altitudes (m above the start cell) and, on a geo-referenced map, where each vehicle
    stood at take-off."""

    EVENT: ClassVar[str | None] = "frames"
    event: str = "frames"
    origins: dict[str, Triple]
    altitudes: dict[str, float]
    launch: dict[str, Triple] | None = None


@dataclass(frozen=True, kw_only=True)
class FenceEvent(EventRecord):
    """The mission fence in the mission frame and each vehicle's in its local frame."""

    EVENT: ClassVar[str | None] = "fence"
    event: str = "fence"
    mission: Fence
    local: dict[str, Fence]


@dataclass(frozen=True, kw_only=True)
class AutopilotFenceEvent(EventRecord):
    """The geofence put on one vehicle's autopilot: (lat, lon) vertices and a ceiling (m
    above its home)."""

    EVENT: ClassVar[str | None] = "autopilot_fence"
    event: str = "autopilot_fence"
    polygon: tuple[tuple[float, float], ...]
    ceiling_m: float


EVENTS: dict[str, type[EventRecord]] = {
    c.EVENT: c for c in (FramesEvent, FenceEvent, AutopilotFenceEvent) if c.EVENT
}


@dataclass(frozen=True)
class VehicleOutcome:
    """Where one vehicle ended up: ``state`` ``down``, ``airborne`` or ``unknown``; for a
    vehicle not seen down, its last arming, mode and altitude (m above the start cell)."""

    state: str
    armed: bool | None = None
    mode: str | None = None
    altitude_m: float | None = None

    def to_json(self) -> dict[str, Any]:
        """The outcome, its unknown fields left out."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


@dataclass(frozen=True)
class Phases:
    """Vehicle seconds (wall time times the speedup) each phase of a mission took; a
    phase that never ran is 0."""

    preflight_s: float
    takeoff_s: float
    steps_s: float
    landing_s: float


@dataclass(frozen=True)
class Approach:
    """How close our two vehicles came (3-D, from telemetry in the mission frame), its
    horizontal and vertical parts, and the phase it happened in."""

    closest_approach_m: float
    horizontal_m: float
    vertical_m: float
    phase: str


@dataclass(frozen=True, kw_only=True)
class SummaryRecord(LogRecord):
    """The last record, also ``coopnav run --json``: the sim result's fields, the flight's
    figures, where each vehicle ended up, and on an abort ``status`` ``aborted`` with its
    reason. A run that failed before it flew has only ``status``, ``reached`` and the
    reason."""

    TYPE: ClassVar[str] = "summary"
    status: str
    reached: bool
    steps: int | None = None
    time: float | None = None
    cost: float | None = None
    path: tuple[Coord, ...] | None = None
    first_pois: tuple[Coord, ...] | None = None
    optimal_time: float | None = None
    optimal_cost: float | None = None
    shortest_time: float | None = None
    revisits: int | None = None
    back_and_forth: int | None = None
    high_path: tuple[Coord, ...] | None = None
    flight_time_s: float | None = None
    """First arming to both landed, wall seconds."""
    phases: Phases | None = None
    path_length_m: float | None = None
    events: tuple[EventRecord, ...] | None = None
    altitudes: dict[str, float] | None = None
    vehicles: dict[str, VehicleOutcome] | None = None
    closest_approach_m: float | None = None
    """The smallest 3-D distance between the two vehicles from the first take-off to the
    end of the landing (None: never both seen)."""
    approach: Approach | None = None
    landed_apart_m: float | None = None
    """How far apart (horizontally) the two vehicles ended on the ground."""
    abort_reason: str | None = None
    reason: str | None = None

    def to_summary(self, run_dir: str) -> dict[str, Any]:
        """The ``--json`` summary: the record's fields without ``type`` and ``t``, and the
        run directory."""
        out = self.to_json(with_type=False)
        del out["t"]
        return {**out, "run_dir": run_dir}

    @classmethod
    def from_summary(cls, summary: Mapping[str, Any]) -> SummaryRecord:
        """The record of a ``--json`` summary (``to_summary``)."""
        return _record_of(cls, {k: v for k, v in summary.items() if k != "run_dir"})


Record = ConfigRecord | FlownStepRecord | EventRecord | SummaryRecord
R = TypeVar("R", bound=LogRecord)
RECORDS: dict[str, type[LogRecord]] = {
    c.TYPE: c for c in (ConfigRecord, FlownStepRecord, EventRecord, SummaryRecord)
}


def record_from_json(obj: object) -> Record:
    """The record of one parsed JSON line; ``RecordError`` for anything else."""
    if not isinstance(obj, dict):
        raise RecordError("not a JSON object")
    kind = obj.get("type")
    cls = RECORDS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise RecordError(f"unknown record type {kind!r}")
    record = _record_of(cls, {k: v for k, v in obj.items() if k != "type"})
    assert isinstance(record, Record)
    return record


def _record_of(cls: type[R], obj: Mapping[str, Any]) -> R:
    """The record of one JSON object's fields (``type`` already checked or absent); an
    event of a kind with its own class is of that class, any other keeps its fields other
    than ``t``, ``event`` and ``vehicle`` as ``detail``."""
    if not issubclass(cls, EventRecord):
        return cls(**_parse_fields(cls, obj, _what(cls)))
    event = obj.get("event")
    kind = EVENTS.get(event) if isinstance(event, str) else None
    if kind is not None:
        return cast(R, kind(**_parse_fields(kind, obj, f"a {event} event")))
    known = {"t", "event", "vehicle"}
    fields = _parse_fields(
        EventRecord, {k: v for k, v in obj.items() if k in known}, "an event record"
    )
    return cls(**fields, detail={k: v for k, v in obj.items() if k not in known})


# -- conversion -------------------------------------------------------------------------
Reader = Callable[[Any], Any]
"""Reads one JSON value as a field's type; raises ``Mismatch`` (or ``RecordError``)."""
PLAIN = frozenset({int, float, str, bool, type(None)})


def _what(cls: type) -> str:
    kind = getattr(cls, "TYPE", None)
    return f"a {kind} record" if kind else f"a {cls.__name__}"


WRITTEN: dict[type, tuple[tuple[str, bool], ...]] = {}
"""Each record class's fields as it writes them: (name, whether left out when None)."""


def _written(cls: type) -> tuple[tuple[str, bool], ...]:
    if cls not in WRITTEN:
        WRITTEN[cls] = tuple((f.name, f.default is None) for f in dataclasses.fields(cls) if f.init)
    return WRITTEN[cls]


def _to_json(value: Any) -> Any:
    if type(value) in PLAIN:
        return value
    if isinstance(value, tuple | list):
        return [_to_json(v) for v in value]
    if isinstance(value, dict):
        return {k: _to_json(v) for k, v in value.items()}
    if isinstance(value, LogRecord):
        return value.to_json(with_type=False)
    if hasattr(value, "to_json"):
        return value.to_json()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _to_json(getattr(value, f.name)) for f in dataclasses.fields(value)}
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


def _parse_fields(cls: type, obj: Mapping[str, Any], what: str) -> dict[str, Any]:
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
    """A JSON value that is not of the kind a field holds (``_parse_fields`` says where)."""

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
                return _record_of(hint, {k: v for k, v in value.items() if k != "type"})
            return hint(**_parse_fields(hint, value, _what(hint)))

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
