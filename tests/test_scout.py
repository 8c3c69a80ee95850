"""Scouting planners: the high vehicle leads within its leash; properties over random maps,
the GridMission API the simulator and the flying ground station share."""

import dataclasses
import itertools

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import missions, sealed_targets
from test_planners import THESIS, assert_valid_walk

from coopnav_mav.config import load_config
from coopnav_mav.grid import KnownMap
from coopnav_mav.planning import PLANNERS, make_planner
from coopnav_mav.planning.scout import ScoutPlanner, chebyshev
from coopnav_mav.sim import GridMission, simulate

SCOUTS = sorted(p for p in PLANNERS if p.startswith("scout-"))


def assert_leash(low: list, high: list, lead: int) -> None:
    """Both paths one cell per cycle; the high vehicle never beyond the leash."""
    assert len(low) == len(high)
    assert high[0] == low[0]
    for a, b in itertools.pairwise(high):
        assert chebyshev(a, b) <= 1
    assert all(chebyshev(a, b) <= lead for a, b in zip(low, high, strict=True))


@pytest.mark.parametrize("planner", SCOUTS)
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(config=missions())
def test_scouting_keeps_the_leash_on_every_reachable_mission(planner, config):
    # Termination, a valid walk that never enters an obstacle and reaching every
    # reachable target: test_planners runs those over PLANNERS, scout-* included.
    config = config.replace(planner=planner)
    result = simulate(config)
    assert result.reached
    assert all(config.grid.in_bounds(c) for c in result.high_path)
    assert_leash(list(result.path), list(result.high_path), config.radius - 1)
    assert simulate(config) == result  # same input, same result


@pytest.mark.parametrize("planner", ["scout-thesis", "scout-optimistic"])
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(config=missions(), data=st.data())
def test_the_configured_leash_holds_and_a_leash_of_0_is_the_co_located_planner(
    planner, config, data
):
    lead = data.draw(st.integers(0, config.radius - 1))
    high = dataclasses.replace(config.vehicles.high, max_lead_cells=lead)
    config = config.replace(
        planner=planner, vehicles=dataclasses.replace(config.vehicles, high=high)
    )
    result = simulate(config)
    assert result.reached
    assert_leash(list(result.path), list(result.high_path), lead)
    if lead == 0:
        assert result.high_path == result.path
        assert result.path == simulate(config.replace(planner=planner[6:])).path


@pytest.mark.parametrize("planner", SCOUTS)
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(case=sealed_targets())
def test_scouting_stops_short_of_a_walled_in_target(planner, case):
    problem, radius = case
    problem = dataclasses.replace(problem, max_lead_cells=radius - 1)
    scout = make_planner(planner, problem)
    assert isinstance(scout, ScoutPlanner)
    grid = problem.world
    known = KnownMap(grid.width, grid.height)
    low, high = [problem.start], [problem.start]
    for _ in range(20 * grid.width * grid.height):
        known.reveal(high[-1], radius)
        d = scout.plan_pair(known, low[-1], high[-1])
        if d.next_cell is None:
            break
        low.append(d.next_cell)
        high.append(d.high_cell)
    else:
        pytest.fail(f"{planner} still moving")
    assert "unreachable" in d.reason
    assert_valid_walk(grid, problem.start, low)
    assert_leash(low, high, radius - 1)


def test_the_high_vehicle_leads_and_the_lead_pays_on_complex_01():
    config = load_config(THESIS / "complex_01.toml").replace(radius=5)
    for base in ("thesis", "optimistic"):
        colocated = simulate(config.replace(planner=base))
        scouted = simulate(config.replace(planner=f"scout-{base}"))
        assert scouted.time == pytest.approx(scouted.optimal_time)
        assert colocated.time > scouted.time + 1
        assert (
            max(chebyshev(a, b) for a, b in zip(scouted.path, scouted.high_path, strict=True)) == 4
        )
        assert colocated.high_path == colocated.path


def test_a_mission_driven_the_old_way_keeps_the_high_vehicle_over_the_low_one():
    # The flying ground station today: observe at the high vehicle, plan, advance(low).
    # A scouting planner then decides exactly as its wrapped planner does.
    config = load_config(THESIS / "complex_03.toml").replace(radius=3)
    paths = {}
    for planner in ("dstar-lite", "scout-dstar-lite"):
        mission = GridMission(config.replace(planner=planner))
        mission.observe(config.start)
        while (rec := mission.plan()) is not None and rec.next_cell is not None:
            assert rec.high_cell == rec.cell
            mission.advance(rec.next_cell)
            mission.observe(rec.next_cell)
        paths[planner] = mission.result()
        assert paths[planner].high_path == paths[planner].path
    assert paths["dstar-lite"].path == paths["scout-dstar-lite"].path


def test_the_step_record_names_both_vehicles_cells():
    config = load_config(THESIS / "complex_01.toml").replace(radius=4, planner="scout-optimistic")
    mission = GridMission(config)
    mission.observe(config.start)
    first = mission.plan()
    assert first is not None and first.next_cell is not None
    mission.advance(first.next_cell, first.high_next_cell)
    mission.observe(mission.high)
    records = [first]
    while (rec := mission.plan()) is not None and rec.next_cell is not None:
        records.append(rec)
        mission.advance(rec.next_cell, rec.high_next_cell)
        mission.observe(mission.high)
    led = [r for r in records if r.high_next_cell != r.next_cell]
    assert led
    j = led[0].to_json()
    assert j["high_next_cell"] == list(led[0].high_next_cell) != j["next_cell"]
    assert j["high_cell"] == list(led[0].high_cell)
    assert mission.result().high_path[-1] == mission.high
