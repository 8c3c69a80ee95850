"""The view model rebuilds, from log records, what the planner knew at every step."""

from __future__ import annotations

import numpy as np
import pytest
from records import simulated_records

from coopnav_mav.grid import KnownMap
from coopnav_mav.logs import EventRecord, FlownStepRecord, FramesEvent
from coopnav_mav.planning import edge_loops
from coopnav_mav.sim import simulate
from coopnav_mav.view.model import ViewModel, cell_position


def test_frames_hold_the_planners_known_map_edge_pois_and_trajectory():
    config, records = simulated_records()
    model = ViewModel()
    for r in records:
        model.add(r)
    steps = [r for r in records if isinstance(r, FlownStepRecord)]
    assert len(model.frames) == len(steps) == simulate(config).steps
    known = KnownMap(config.grid.width, config.grid.height)
    for frame, step in zip(model.frames, steps, strict=True):
        known.reveal(step.observed, config.radius)
        assert frame["known_count"] == step.known_cells
        mask = np.array([c == "1" for c in frame["known"]]).reshape(known.mask.shape)
        assert (mask == known.mask).all()
        assert frame["edge"] == [
            [list(config.grid.coord(c)) for c in loop.cells] for loop in edge_loops(known.mask)
        ]
        assert frame["pois"] == [list(p) for p in step.pois]
        assert frame["trajectory"] == [list(c) for c in step.trajectory]
    assert model.summary["path"] == [list(config.start)] + [list(s.reached) for s in steps]


def test_commanded_positions_are_setpoints_in_grid_coordinates():
    _, records = simulated_records()
    frames, step = records[1], records[2]
    assert isinstance(frames, FramesEvent) and isinstance(step, FlownStepRecord)
    frames.origins["high"] = (2.0, -4.0, 0.0)  # high's local origin 1 cell north, 2 west
    north, east, _ = step.setpoints["high"]
    step.setpoints["high"] = (north - 2.0, east + 4.0, -6.0)  # the same place, own frame
    model = ViewModel()
    for r in records[:3]:
        model.add(r)
    x, y = step.reached
    assert model.frames[0]["commanded"] == {
        "high": {"x": x, "y": y, "alt": 6.0},
        "low": {"x": x, "y": y, "alt": 2.0},
    }


def test_events_know_how_many_steps_came_before_them():
    _, records = simulated_records()
    model = ViewModel()
    for r in records[:4]:
        model.add(r)
    model.add(EventRecord(t=105.0, event="failsafe", vehicle="low"))
    assert [(e["event"], e["at_step"]) for e in model.events] == [("frames", 0), ("failsafe", 2)]


def test_vehicle_samples_become_grid_positions_and_bump_the_version_only_on_change():
    _, records = simulated_records()
    model = ViewModel()
    model.add(records[0])
    sample = {
        "low": {"position": [2.0, 4.0, -2.0], "mode": "OFFBOARD", "armed": True, "alive": True},
        "high": {"position": None, "mode": "HOLD", "armed": False, "alive": False},
    }
    model.set_vehicles(sample)
    version = model.version
    model.set_vehicles(sample)
    assert model.version == version
    assert model.vehicles == {
        "low": {"x": 3.0, "y": 2.0, "alt": 2.0, "mode": "OFFBOARD", "armed": True, "alive": True},
        "high": {"mode": "HOLD", "armed": False, "alive": False},
    }


def test_since_gives_only_what_a_client_has_not_seen():
    _, records = simulated_records()
    model = ViewModel()
    for r in records[:4]:
        model.add(r)
    seen = model.snapshot()
    model.add(records[4])
    delta = model.since(len(seen["frames"]), len(seen["events"]))
    assert [f["step"] for f in delta["frames"]] == [getattr(records[4], "step", None)]
    assert delta["events"] == [] and delta["version"] == seen["version"] + 1


@pytest.mark.parametrize(
    ("heading", "ned", "cell"),
    [
        (0.0, [2.0, 0.0, -5.0], (1.0, 2.0)),  # north is the grid's +y
        (90.0, [0.0, 2.0, -5.0], (1.0, 2.0)),  # turned 90 degrees: +y points east
        (90.0, [-2.0, 0.0, -5.0], (2.0, 1.0)),  # and +x points south
    ],
)
def test_vehicles_land_in_their_cells_on_a_turned_map(heading, ned, cell):
    at = cell_position(ned, [1, 1], 2.0, heading)
    assert (at["x"], at["y"], at["alt"]) == (*cell, 5.0)
