"""The event records of ``mission.jsonl``: a generic event, and the ones a reader relies on."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Self, cast

from coopnav_mav.geometry import Fence
from coopnav_mav.logs.fields import LogRecord, RecordError, Triple, parse_fields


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

    @classmethod
    def from_fields(cls, obj: Mapping[str, Any]) -> Self:
        """The event of one JSON object's fields: of its kind's own class if it has one,
        any other keeping its fields other than ``t``, ``event`` and ``vehicle`` as
        ``detail``."""
        event = obj.get("event")
        kind = EVENTS.get(event) if isinstance(event, str) else None
        if kind is not None:
            return cast(Self, kind(**parse_fields(kind, obj, f"a {event} event")))
        known = {"t", "event", "vehicle"}
        fields = parse_fields(
            EventRecord, {k: v for k, v in obj.items() if k in known}, "an event record"
        )
        return cls(**fields, detail={k: v for k, v in obj.items() if k not in known})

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
