"""What the live view shows, rebuilt from mission log records: the world, one frame per
flown step, the events, the summary and the vehicles' latest reported positions.

The model is plain data behind one lock; the server reads it, the record pump and the
telemetry sampler write it. Nothing here touches the network or the step cycle.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from coopnav_mav.grid import GridMap, KnownMap
from coopnav_mav.logs import (
    ConfigRecord,
    EventRecord,
    FlownStepRecord,
    FramesEvent,
    Record,
    SummaryRecord,
)
from coopnav_mav.mission.geo import unrotate
from coopnav_mav.planning import edge_loops
from coopnav_mav.plotting.style import CELL_COLOURS, CHOSEN_COLOUR, UNKNOWN_SHADE

Json = dict[str, Any]
FRAME_FIELDS = (
    "step",
    "cell",
    "next_cell",
    "reached",
    "observed",
    "pois",
    "chosen",
    "chosen_cost",
    "known_cells",
    "plan_ms",
    "setpoint_latency_ms",
    "trajectory",
)
"""The step record's fields a frame carries as they are logged (coordinates as lists)."""


def palette() -> Json:
    """The thesis colours (``plotting``) keyed by the map rows' characters."""
    from coopnav_mav.grid import Cell

    return {
        "cells": {
            ".": CELL_COLOURS[Cell.FREE],
            "+": CELL_COLOURS[Cell.BOUNDARY],
            "#": CELL_COLOURS[Cell.OBSTACLE],
        },
        "unknown_shade": UNKNOWN_SHADE,
        "chosen": CHOSEN_COLOUR,
    }


def cell_position(
    mission_ned: list[float], start: list[int], cell_size_m: float, heading_deg: float = 0.0
) -> Json:
    """A mission-frame NED point as fractional grid coordinates and altitude (m); the grid's
    axes are turned ``heading_deg`` from north on a geo-referenced map."""
    north, east, down = mission_ned
    u, v = unrotate(north, east, heading_deg)
    return {
        "x": round(start[0] + u / cell_size_m, 3),
        "y": round(start[1] + v / cell_size_m, 3),
        "alt": round(-down, 2),
    }


class ViewModel:
    """The page's state; ``add`` one log record at a time, ``set_vehicles`` from telemetry.

    Each step record becomes a frame: the known map after that step's observation (the
    window of half-width r around the cell the high vehicle reported, as ``coopnav report``
    rebuilds it), its discovered edge, POIs, chosen trajectory, the reached cell and the
    commanded vehicle positions. Events carry ``at_step``, the number of steps before them.
    """

    def __init__(self) -> None:
        self.lock = threading.Condition()
        """Held to read or change the model; notified on every change."""
        self.version = 0
        self.world: Json | None = None
        self.frames: list[Json] = []
        self.events: list[Json] = []
        self.summary: Json | None = None
        self.vehicles: Json | None = None
        self._grid: GridMap | None = None
        self._known: KnownMap | None = None
        self._origins: dict[str, tuple[float, float, float]] = {}

    def add(self, record: Record) -> None:
        """Take one mission log record (config, step, event or summary); records come from
        one thread at a time, in the order they were written."""
        frame = (
            self._frame(record)
            if isinstance(record, FlownStepRecord) and self._grid is not None
            else None
        )
        with self.lock:
            if isinstance(record, ConfigRecord):
                self._start(record)
            elif frame is not None:
                self.frames.append(frame)
            elif isinstance(record, EventRecord):
                if isinstance(record, FramesEvent):
                    self._origins = record.origins
                self.events.append({**record.to_json(with_type=False), "at_step": len(self.frames)})
            elif isinstance(record, SummaryRecord):
                self.summary = record.to_json(with_type=False)
            else:
                return
            self._changed()

    def set_vehicles(self, states: dict[str, dict[str, Any]]) -> None:
        """The vehicles' reported state from a ``VehicleSampler``: positions become
        fractional grid coordinates and altitude, beside mode, armed and alive."""
        if self.world is None:
            return
        vehicles = {}
        for name, s in states.items():
            v = {k: s[k] for k in ("mode", "armed", "alive")}
            if s.get("position") is not None:
                v.update(
                    cell_position(
                        s["position"],
                        self.world["start"],
                        self.world["cell_size_m"],
                        self.world["heading_deg"],
                    )
                )
            vehicles[name] = v
        with self.lock:
            if vehicles != self.vehicles:
                self.vehicles = vehicles
                self._changed()

    def snapshot(self) -> Json:
        """Everything the page needs to draw any step (sent on every (re)connection)."""
        with self.lock:
            return {
                "version": self.version,
                "world": self.world,
                "frames": list(self.frames),
                "events": list(self.events),
                "summary": self.summary,
                "vehicles": self.vehicles,
            }

    def since(self, frames: int, events: int) -> Json:
        """What changed for a client that has ``frames`` frames and ``events`` events."""
        with self.lock:
            return {
                "version": self.version,
                "world": self.world,
                "frames": self.frames[frames:],
                "events": self.events[events:],
                "summary": self.summary,
                "vehicles": self.vehicles,
            }

    # -- building ---------------------------------------------------------------------
    def _changed(self) -> None:
        self.version += 1
        self.lock.notify_all()

    def _start(self, record: ConfigRecord) -> None:
        setup = record.setup
        rows = list(setup.rows)
        self._grid = GridMap.from_rows([row.replace("+", ".") for row in rows])
        self._known = KnownMap(self._grid.width, self._grid.height)
        self.world = {
            "name": setup.name,
            "width": self._grid.width,
            "height": self._grid.height,
            "rows": rows,
            "start": list(setup.start),
            "target": list(setup.target),
            "radius": setup.radius,
            "cell_size_m": setup.cell_size_m,
            "planner": setup.planner,
            "heading_deg": setup.heading_deg,
            "t0": record.t,
            "palette": palette(),
        }
        self.frames, self.events, self.summary, self.vehicles = [], [], None, None

    def _frame(self, step: FlownStepRecord) -> Json:
        """One step record as a frame (called off the model's lock: edge loops take time)."""
        assert self._grid is not None and self._known is not None and self.world is not None
        grid, known = self._grid, self._known
        known.reveal(step.observed, self.world["radius"])
        mask = known.mask
        json = step.to_json(with_type=False)
        frame = {k: json[k] for k in FRAME_FIELDS}
        frame["known"] = (mask.ravel().astype(np.uint8) + ord("0")).tobytes().decode()
        frame["known_count"] = int(np.count_nonzero(mask))
        frame["edge"] = [[list(grid.coord(c)) for c in loop.cells] for loop in edge_loops(mask)]
        frame["commanded"] = {
            name: cell_position(
                [a + b for a, b in zip(sp, self._origins[name], strict=True)],
                self.world["start"],
                self.world["cell_size_m"],
                self.world["heading_deg"],
            )
            for name, sp in step.setpoints.items()
            if name in self._origins
        }
        return frame
