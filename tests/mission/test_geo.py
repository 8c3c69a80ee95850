"""Geo-referenced maps: grid <-> mission plane <-> WGS-84, the frames built on them, and the
``[map] origin`` / ``heading_deg`` / ``[mission] end_action`` config fields."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_geo_flight import centre, metres

from coopnav_mav.config import ConfigError, GeoReference, parse_config
from coopnav_mav.mavlink.types import Geodetic, Ned
from coopnav_mav.mission.frames import MissionFrame
from coopnav_mav.mission.geo import GeoGrid


def config(**map_fields):
    return parse_config(
        {
            "map": {"width": 6, "height": 4, **map_fields},
            "mission": {"start": [2, 1], "target": [6, 4]},
        }
    )


@given(
    st.floats(-80, 80),
    st.floats(-179, 179),
    st.floats(-360, 360),
    st.floats(-3000, 3000),
    st.floats(-3000, 3000),
)
def test_plane_and_wgs84_invert_each_other(lat, lon, heading, north, east):
    geo = GeoGrid((lat, lon), heading, 2.0)
    back = geo.from_wgs84(*geo.to_wgs84(north, east))
    assert back == pytest.approx((north, east), abs=1e-6)
    x, y = geo.grid_point(*geo.plane(north / 7, east / 7))
    assert (x, y) == pytest.approx((north / 7, east / 7), abs=1e-9)


@pytest.mark.parametrize("heading", [0.0, 30.0, -117.0, 270.0])
def test_cell_centres_match_a_textbook_tangent_plane(heading):
    ref = GeoReference((47.397742, 8.545594), heading)
    geo = GeoGrid(ref.origin, heading, 2.5)
    for cell in [(1, 1), (4, 1), (1, 7), (20, 13)]:
        assert metres(geo.cell_wgs84(cell), centre(ref, 2.5, cell)) < 0.005


def test_heading_turns_the_grid_clockwise_from_north():
    geo = GeoGrid((0.0, 0.0), 90.0, 1.0)
    north, east = geo.plane(0.0, 1.0)  # one cell up the grid's y axis: due east
    assert north == pytest.approx(0.0, abs=1e-12) and east == pytest.approx(1.0)
    north, east = geo.plane(1.0, 0.0)  # one cell along x: due south
    assert north == pytest.approx(-1.0) and east == pytest.approx(0.0, abs=1e-12)


@given(
    st.integers(1, 50),
    st.integers(1, 50),
    st.floats(-360, 360),
    st.floats(-0.49, 0.49),
    st.floats(-0.49, 0.49),
)
def test_nearest_cell_inverts_cell_center_on_a_turned_grid(x, y, heading, du, dv):
    frame = MissionFrame((3, 2), 2.0, GeoGrid((10.0, 20.0), heading, 2.0))
    c = frame.cell_center((x, y), 5.0)
    h = math.radians(heading)
    du, dv = du * 2.0, dv * 2.0
    moved = Ned(
        c.north + dv * math.cos(h) - du * math.sin(h),
        c.east + dv * math.sin(h) + du * math.cos(h),
        c.down,
    )
    assert frame.nearest_cell(moved) == (x, y)


def test_without_a_geo_reference_the_frame_is_todays():
    plain = MissionFrame((2, 3), 2.5)
    assert plain.cell_center((5, 3), 2.0) == Ned(0.0, 7.5, -2.0)
    v = plain.velocity((1, 1), (2, 2), 2.0)
    assert (v.north, v.east, v.down) == pytest.approx((math.sqrt(2), math.sqrt(2), 0.0))
    fence = plain.fence(10, 10, 5.0, 120.0)
    assert fence.north == (-11.25, 23.75) and fence.east == (-8.75, 26.25)


def test_a_turned_fence_covers_the_map_corners_and_the_launch_points():
    geo = GeoGrid((47.0, 8.0), 30.0, 2.0)
    frame = MissionFrame((1, 1), 2.0, geo)
    launch = Ned(-40.0, 25.0, 0.0)
    fence = frame.fence(6, 4, 1.0, 50.0, [launch])
    n0, e0 = geo.cell_plane((1, 1))
    for n, e in geo.corners(0, 0, 6, 4):
        assert fence.contains(Ned(n - n0, e - e0, -10.0))
    assert fence.contains(Ned(launch.north - 0.9, launch.east + 0.9, -10.0))
    assert not fence.contains(Ned(launch.north - 1.1, launch.east, -10.0))


def test_vehicle_origins_are_placed_against_the_start_cell_on_the_earth():
    geo = GeoGrid((47.0, 8.0), 0.0, 2.0)
    frame = MissionFrame((1, 1), 2.0, geo)
    lat, lon = geo.to_wgs84(-30.0, 1.0 - 20.0)  # 31 m south, 20 m west of the start centre
    origin = Geodetic(lat, lon, 400.0)
    low = frame.align(Ned(0.0, 0.0, 0.0), origin, origin, 2.0)
    assert low.origin_in_mission.north == pytest.approx(-31.0, abs=1e-6)
    assert low.origin_in_mission.east == pytest.approx(-20.0, abs=1e-6)
    assert low.origin_in_mission.down == 0.0
    high = frame.align(Ned(0.0, 0.0, 0.5), origin, Geodetic(lat, lon, 401.0), 9.0)
    assert high.origin_in_mission.down == pytest.approx(-1.5)  # 1 m above a 0.5 m lower ground


def test_config_reads_origin_heading_and_end_action():
    c = parse_config(
        {
            "map": {"width": 6, "height": 4, "origin": [47.5, 8], "heading_deg": 15},
            "mission": {"start": [2, 1], "target": [6, 4], "end_action": "rtl"},
        }
    )
    assert c.geo == GeoReference((47.5, 8.0), 15.0) and c.end_action == "rtl"
    assert c.to_dict()["map"]["origin"] == [47.5, 8.0]
    assert config().geo is None and config().end_action == "land"
    assert "origin" not in config().to_dict()["map"]


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"heading_deg": 10}, "heading_deg needs [map] origin"),
        ({"origin": [91.0, 0.0]}, "origin latitude must be a finite number >= -89"),
        ({"origin": [0.0, 200]}, "origin longitude must be a finite number >= -180"),
        ({"origin": [1.0]}, "origin must be [lat, lon]"),
        ({"origin": [1.0, 2.0], "heading_deg": 400}, "heading_deg must be a finite number"),
        ({"origin": [1.0, 2.0], "heading_deg": "north"}, "heading_deg must be a number"),
        ({"origin": [1.0, 2.0], "datum": "osgb"}, "unknown key 'datum' in [map]"),
    ],
)
def test_bad_geo_fields_are_one_sentence(fields, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[")):
        config(**fields)


def test_bad_end_action_is_one_sentence():
    with pytest.raises(ConfigError, match="end_action must be one of land, rtl"):
        parse_config(
            {
                "map": {"width": 3, "height": 3},
                "mission": {"start": [1, 1], "target": [3, 3], "end_action": "hover"},
            }
        )
