"""The separation rule, fresh evidence of a mode, and where each vehicle lands: pure pieces
of the ground station, in milliseconds, with no sockets (an injected clock where needed)."""

from __future__ import annotations

import itertools
import math

import pytest
from fake_team import SimClock
from hypothesis import given
from hypothesis import strategies as st

from coopnav_mav.grid import GridMap, KnownMap
from coopnav_mav.mavlink.types import Ned
from coopnav_mav.mission.landing import ModeWatch, aside_cell, retrace
from coopnav_mav.mission.separation import (
    ClosestApproach,
    Leg,
    Separation,
    track_distance,
    vertical_gap,
)

RULE = Separation(vertical_m=3.0, horizontal_m=4.0)


def at(n: float, e: float, alt: float) -> Ned:
    return Ned(n, e, -alt)


def test_stacked_vehicles_flying_the_same_step_are_apart_by_altitude():
    low = Leg(at(0, 0, 2), at(2, 0, 2))
    high = Leg(at(0, 0, 10), at(2, 0, 10))
    assert vertical_gap(low, high) == pytest.approx(8.0)
    assert track_distance(low, high) == 0.0
    assert RULE.apart(low, high)


def test_a_vehicle_coming_straight_down_onto_the_other_is_not_apart():
    low = Leg.at(at(4, 4, 0))  # on the ground
    high = Leg(at(4, 4, 10), at(4, 4, 0))  # the landing that would stack them
    assert not RULE.apart(low, high)
    assert "0.0 m apart in altitude" in RULE.why_not(low, high)


def test_a_low_vehicle_climbing_through_the_high_ones_altitude_is_not_apart():
    rtl = Leg(at(0, 0, 2), at(0, 0, 15))  # an autopilot RTL climbing to its return altitude
    high = Leg.at(at(0, 0, 10))
    assert not RULE.apart(rtl, high)


def test_descending_beside_the_other_vehicle_is_apart_over_the_ground():
    low = Leg(at(0, 0, 2), at(0, 0, 0))
    high = Leg(at(4, 0, 10), at(4, 0, 0))  # exactly the horizontal separation away
    assert RULE.apart(low, high)
    assert not RULE.apart(low, Leg(at(3.9, 0, 10), at(3.9, 0, 0)))


def test_crossing_tracks_are_zero_apart_and_touching_ends_are_not_crossings():
    a = Leg(at(-5, 0, 5), at(5, 0, 5))
    b = Leg(at(0, -5, 5), at(0, 5, 5))
    assert track_distance(a, b) == 0.0
    c = Leg(at(0, 3, 5), at(0, 8, 5))  # starts 3 m beside a's track
    assert track_distance(a, c) == pytest.approx(3.0)


points = st.tuples(*(st.floats(-50, 50, allow_nan=False) for _ in range(3)))


@given(points, points, points, points)
def test_track_distance_is_symmetric_and_no_more_than_any_pair_of_ends(p, q, r, s):
    a, b = Leg(Ned(*p), Ned(*q)), Leg(Ned(*r), Ned(*s))
    d = track_distance(a, b)
    assert d == pytest.approx(track_distance(b, a), abs=1e-9)
    ends = [
        math.hypot(x.north - y.north, x.east - y.east)
        for x in (a.start, a.end)
        for y in (b.start, b.end)
    ]
    assert d <= min(ends) + 1e-9


@given(points, points, st.floats(0, 1), st.floats(0, 1))
def test_no_two_points_on_apart_legs_are_closer_than_the_rule(p, q, u, w):
    """Wherever each vehicle is along its leg, apart legs keep it the separation away."""
    a = Leg(Ned(*p), Ned(*q))
    b = Leg(Ned(p[0] + 6, p[1], p[2] - 9), Ned(q[0] - 1, q[1] + 2, q[2] - 4))
    if not RULE.apart(a, b):
        return
    pa = [s + u * (e - s) for s, e in zip(a.start.to_list(), a.end.to_list(), strict=True)]
    pb = [s + w * (e - s) for s, e in zip(b.start.to_list(), b.end.to_list(), strict=True)]
    vertical = abs(pa[2] - pb[2])
    horizontal = math.hypot(pa[0] - pb[0], pa[1] - pb[1])
    assert vertical >= 3.0 - 1e-2 or horizontal >= 4.0 - 1e-2


def test_closest_approach_keeps_the_smallest_look_and_its_phase():
    c = ClosestApproach()
    assert c.record() is None
    c.update({"low": at(0, 0, 2), "high": at(0, 0, 10)}, "steps")
    c.update({"low": at(0, 0, 0), "high": at(3, 4, 0)}, "landing")
    c.update({"low": at(0, 0, 0), "high": at(0, 0, 9)}, "landing")
    r = c.record()
    assert r is not None
    assert (r.closest_approach_m, r.horizontal_m, r.vertical_m, r.phase) == (
        5.0,
        5.0,
        0.0,
        "landing",
    )


def test_a_mode_counts_only_when_seen_steadily_after_the_ack():
    clock = SimClock()
    watch = ModeWatch(confirm_s=1.0, clock=clock)
    watch.commanded(10)  # LAND was ACKed when 10 heartbeats had come
    watch.observe("GUIDED", 9)  # a stale heartbeat from before the ACK
    watch.observe("GUIDED", 10)
    assert watch.steady() is None
    for hb in (11, 12, 13):
        clock.t += 0.5
        watch.observe("LAND", hb)
    assert watch.steady() == "LAND"


def test_one_forged_heartbeat_among_real_ones_never_makes_a_steady_mode():
    clock = SimClock()
    watch = ModeWatch(confirm_s=1.0, clock=clock)
    watch.commanded(0)
    modes = ["LAND", "LAND", "OFFBOARD", "LAND", "LAND", "LAND", "LAND"]
    for hb, mode in enumerate(modes, start=1):
        clock.t += 0.4
        watch.observe(mode, hb)
        assert watch.steady() in (None, "LAND")
    assert watch.steady() == "LAND"


def test_a_real_mode_change_is_seen_after_the_confirmation_time():
    clock = SimClock()
    watch = ModeWatch(confirm_s=1.0, clock=clock)
    watch.commanded(0)
    for hb in range(1, 4):
        watch.observe("RTL", hb)  # three heartbeats at once: not yet a second
    assert watch.steady() is None
    clock.t = 1.0
    watch.observe("RTL", 4)
    assert watch.steady() == "RTL"


def test_retrace_goes_back_over_flown_cells_without_loops_keeping_corners():
    path = [(1, 1), (1, 2), (1, 3), (2, 3), (3, 3), (2, 3), (2, 4), (3, 5)]
    back = retrace(path)
    assert back[0] == (3, 5) and back[-1] == (1, 1)
    assert (3, 3) not in back  # the dead end at (3, 3) was a loop
    assert back == [(3, 5), (2, 4), (2, 3), (1, 3), (1, 1)]
    flown = set(path)
    for a, b in itertools.pairwise(back):  # every straight run is over flown cells
        n = max(abs(b[0] - a[0]), abs(b[1] - a[1]))
        for k in range(n + 1):
            cell = (a[0] + (b[0] - a[0]) * k // n, a[1] + (b[1] - a[1]) * k // n)
            assert cell in flown


def test_retrace_of_a_mission_that_never_moved_is_its_start():
    assert retrace([(4, 4)]) == [(4, 4)]


def test_the_aside_cell_is_known_free_far_enough_and_nearest_with_the_documented_tie_rule():
    grid = GridMap.from_rows(["....", ".#..", "....", "...."])  # (2, 3) is an obstacle
    known = KnownMap(4, 4)
    known.reveal((2, 2), 1)  # cells x 1..3, y 1..3

    def center(c):
        return at((c[1] - 1) * 2.0, (c[0] - 1) * 2.0, 0)

    low = center((1, 1))
    cell = aside_cell(grid, known, center, low, near=center((1, 1)), distance_m=4.0)
    # (1, 3) and (3, 1) are both 4 m away: the lower row wins
    assert cell == (3, 1)
    assert aside_cell(grid, known, center, low, center((1, 1)), distance_m=10.0) is None
    # from (2, 1) the obstacle (2, 3) would be nearest at 4 m: the next are (1, 3) and (3, 3)
    assert aside_cell(grid, known, center, center((2, 1)), center((2, 1)), 4.0) == (1, 3)
