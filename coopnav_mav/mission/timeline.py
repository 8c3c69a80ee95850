"""The mission's record: every event written to the log and kept for the summary, when each
phase began and ended, and the summary that closes the log."""

from __future__ import annotations

import logging
from typing import Any

from coopnav_mav.clock import WALL, Clock
from coopnav_mav.geometry import Ned
from coopnav_mav.logs import EventRecord, MissionLog, Phases, SummaryRecord, VehicleOutcome
from coopnav_mav.logs.fields import Triple
from coopnav_mav.mavlink.vehicle import Vehicle
from coopnav_mav.sim import GridMission

logger = logging.getLogger(__name__)


def triple(p: Ned) -> Triple:
    """A point as the log writes it: (north, east, down) rounded to the millimetre."""
    north, east, down = p.to_list()
    return (north, east, down)


class Timeline:
    """Events and phase marks of one mission. Phases are timed on the ``anchor`` vehicle's
    own clock where it sent one at both ends (a mock or SITL that fell behind and caught up
    ran faster than wall time times its speedup), else on scaled ``clock`` time."""

    def __init__(self, log: MissionLog, anchor: Vehicle, clock: Clock = WALL) -> None:
        self.log = log
        self.anchor = anchor
        self.clock = clock
        self.events: list[EventRecord] = []
        self.phase = "takeoff"
        """What the mission is doing: ``takeoff``, ``steps`` or ``landing``."""
        self.took_off_at: float | None = None
        self.landed_at: float | None = None
        self._marks: dict[str, tuple[float, float | None]] = {}
        self.mark("start")

    def event(self, name: str, role: str | None = None, **detail: Any) -> None:
        """Log an event of the vehicle flying ``role`` (None: of the mission)."""
        self.write_event(EventRecord(event=name, vehicle=role, detail=detail))

    def write_event(self, record: EventRecord) -> None:
        """Write an event record and keep it for the summary. In the landing a log that
        cannot be written is reported here and flown on: it must not keep a vehicle up."""
        self.events.append(record)
        try:
            self.log.write(record)
        except OSError:
            if self.phase != "landing":
                raise
            logger.exception("the mission log could not be written in the landing")

    def mark(self, name: str, again: bool = True) -> None:
        """Note that phase mark ``name`` is now (unless it was noted already and not
        ``again``)."""
        if again or name not in self._marks:
            self._marks[name] = (self.clock.now(), self.anchor.clock_s())

    def took_off(self) -> None:
        """The first vehicle armed: the flight time starts (once)."""
        self.took_off_at = self.took_off_at or self.clock.now()

    def landed(self) -> None:
        """The landing ended, each vehicle down or given up on."""
        self.landed_at = self.clock.now()

    @property
    def flight_time_s(self) -> float:
        """Wall seconds from the first arming to the landing's end (0 before either)."""
        if self.took_off_at is None or self.landed_at is None:
            return 0.0
        return self.landed_at - self.took_off_at

    def phases(self) -> Phases:
        """Seconds of vehicle time each phase took; a phase that never ran is 0."""
        m, scale = self._marks, self.anchor.time_scale

        def span(begin: str, end: str) -> float:
            if begin not in m or end not in m:
                return 0.0
            (wall0, clock0), (wall1, clock1) = m[begin], m[end]
            if clock0 is not None and clock1 is not None and clock1 >= clock0:
                return round(clock1 - clock0, 3)
            return round((wall1 - wall0) * scale, 3)

        return Phases(
            preflight_s=span("start", "preflight"),
            takeoff_s=span("preflight", "takeoff"),
            steps_s=span("steps_start", "steps"),
            landing_s=span("landing_start", "landing"),
        )


def summarise(
    mission: GridMission,
    timeline: Timeline,
    outcomes: dict[str, VehicleOutcome],
    abort_reason: str | None,
    **flight: Any,
) -> SummaryRecord:
    """The ``coopnav run --json`` summary: the sim result's fields, the ``flight`` figures
    (altitudes, closest approach, ...), where each vehicle ended up (``outcomes`` by role;
    a role without one is ``unknown``), and ``status`` / ``reason`` of an abort."""
    result = mission.result()
    all_down = bool(outcomes) and all(o.state == "down" for o in outcomes.values())
    status, reached, reason = result.status, result.reached, None
    if abort_reason is not None:
        status, reached, reason = "aborted", False, abort_reason
    elif not all_down:
        status, reason = "not_landed", "a vehicle did not land"
    ref = result.reference
    return SummaryRecord(
        status=status,
        reached=reached,
        steps=result.steps,
        time=result.time,
        cost=result.cost,
        path=result.path,
        first_pois=result.first_pois,
        optimal_time=ref.optimal_time,
        optimal_cost=ref.optimal_cost,
        shortest_time=ref.shortest_time,
        revisits=result.revisits,
        back_and_forth=result.back_and_forth,
        high_path=result.high_path,
        flight_time_s=round(timeline.flight_time_s, 3),
        phases=timeline.phases(),
        path_length_m=round(result.time * mission.config.world.cell_size_m, 3),
        events=tuple(timeline.events),
        abort_reason=abort_reason,
        reason=reason,
        **flight,
    )
