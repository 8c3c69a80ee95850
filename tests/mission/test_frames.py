"""Cells <-> local NED, the two altitudes, and the alignment of two vehicles' frames."""

from __future__ import annotations

import math

import pytest
from flying import mission
from hypothesis import given
from hypothesis import strategies as st

from coopnav_mav.geometry import Geodetic, Ned, ned_offset, origin_from
from coopnav_mav.mission.frames import Altitudes, MissionFrame, high_altitude


def test_cell_centres_follow_the_design_convention():
    frame = MissionFrame(start=(2, 3), cell_size_m=2.5)
    assert frame.cell_center((2, 3), 2.0) == Ned(0.0, 0.0, -2.0)
    assert frame.cell_center((5, 3), 2.0) == Ned(0.0, 7.5, -2.0)  # x is east
    assert frame.cell_center((2, 1), 4.0) == Ned(-5.0, 0.0, -4.0)  # y is north


@given(
    st.integers(1, 200),
    st.integers(1, 200),
    st.floats(0.5, 10.0),
    st.floats(-0.49, 0.49),
    st.floats(-0.49, 0.49),
)
def test_nearest_cell_inverts_cell_center_within_half_a_cell(x, y, size, dn, de):
    frame = MissionFrame(start=(1, 1), cell_size_m=size)
    c = frame.cell_center((x, y), 3.0)
    assert frame.nearest_cell(Ned(c.north + dn * size, c.east + de * size, c.down)) == (x, y)


def test_high_altitude_sees_the_window_and_keeps_the_separation():
    assert high_altitude(5, 2.0, 90.0, 2.0, 3.0) == pytest.approx(10.0)
    assert high_altitude(3, 2.0, 60.0, 2.0, 3.0) == pytest.approx(6.0 / math.tan(math.pi / 6))
    assert high_altitude(1, 2.0, 90.0, 2.0, 3.0) == 5.0  # 2 m would be below 2 + 3


def test_altitudes_of_a_config():
    assert Altitudes.of(mission("complex_01", 8)) == Altitudes(2.0, pytest.approx(16.0))


def test_origins_metres_apart_are_aligned_onto_one_mission_frame():
    low_origin = Geodetic(47.0, 8.0, 500.0)
    east_5m = math.degrees(5.0 / (6378137.0 * math.cos(math.radians(47.0))))
    high_origin = Geodetic(47.0, 8.0 + east_5m, 500.0)
    assert ned_offset(low_origin, high_origin).east == pytest.approx(5.0, abs=1e-6)
    frame = MissionFrame(start=(1, 1), cell_size_m=2.0)
    takeoff = Ned(0.2, -0.1, 0.0)  # the low vehicle stood a little off its own origin
    low = frame.align(takeoff, low_origin, low_origin, 2.0)
    high = frame.align(takeoff, low_origin, high_origin, 10.0)
    over = frame.cell_center((3, 4), 0.0)
    lo, hi = low.to_local(over), high.to_local(over)
    assert (lo.north - hi.north, hi.east - lo.east + 5.0) == pytest.approx((0.0, 0.0), abs=1e-6)
    assert low.to_mission(lo) == over
    assert frame.nearest_cell(high.to_mission(hi)) == (3, 4)


def test_origin_from_inverts_a_local_offset():
    origin = Geodetic(-35.36, 149.16, 584.0)
    point = Ned(30.0, -40.0, -12.0)
    lat = origin.lat + math.degrees(point.north / 6378137.0)
    lon = origin.lon + math.degrees(point.east / (6378137.0 * math.cos(math.radians(lat))))
    back = origin_from(Geodetic(lat, lon, origin.alt - point.down), point)
    assert ned_offset(origin, back).distance(Ned(0, 0, 0)) < 0.01
