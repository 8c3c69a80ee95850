"""The records of ``mission.jsonl`` as dataclasses (config, steps, summary) and reading one.

With the event records (``events``) and their base (``fields``, which also says how a
record is written and read), the one place that knows the records' fields.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

from coopnav_mav.grid import Coord
from coopnav_mav.logs.events import EventRecord
from coopnav_mav.logs.fields import LogRecord, RecordError, Triple, now, parse_fields

if TYPE_CHECKING:
    from coopnav_mav.sim import StepRecord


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
        setup = MissionSetup(**parse_fields(MissionSetup, found, "the logged config"))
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
            t=now() if t is None else t,
        )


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
        return cls.from_fields({k: v for k, v in summary.items() if k != "run_dir"})


Record = ConfigRecord | FlownStepRecord | EventRecord | SummaryRecord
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
    record = cls.from_fields({k: v for k, v in obj.items() if k != "type"})
    assert isinstance(record, Record)
    return record
