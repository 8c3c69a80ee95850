"""A geo-referenced mission flown against the mocks: the vehicles take off where they stand,
fly to the start cell, and the low vehicle's GLOBAL_POSITION_INT at each step lies on that
cell's centre as computed here from the map's origin and heading (a textbook formula on the
WGS-84 ellipsoid, independent of ``coopnav_mav.mission.geo``)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
from flying import mission

from coopnav_mav.config import GeoReference
from coopnav_mav.logs import FramesEvent
from coopnav_mav.logs.tlog import read_tlog
from coopnav_mav.mission.exits import RunError
from coopnav_mav.mission.report import load_run
from coopnav_mav.sim import simulate

pytestmark = pytest.mark.integration

A, F = 6378137.0, 1 / 298.257223563
E2 = F * (2 - F)


def radii(lat: float) -> tuple[float, float]:
    """The WGS-84 meridional and prime-vertical radii of curvature at ``lat``."""
    w = 1 - E2 * math.sin(math.radians(lat)) ** 2
    return A * (1 - E2) / w**1.5, A / math.sqrt(w)


def offset(lat0: float, lon0: float, north: float, east: float) -> tuple[float, float]:
    """The point ``north`` / ``east`` metres from (lat0, lon0), tangent plane, metres
    scale."""
    m, n = radii(lat0)
    return (
        lat0 + math.degrees(north / m),
        lon0 + math.degrees(east / (n * math.cos(math.radians(lat0)))),
    )


def metres(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Horizontal distance of two nearby points."""
    m, n = radii(a[0])
    return math.hypot(
        math.radians(b[0] - a[0]) * m, math.radians(b[1] - a[1]) * n * math.cos(math.radians(a[0]))
    )


def centre(geo: GeoReference, size: float, cell: tuple[int, int]) -> tuple[float, float]:
    """A cell's centre: (x - 0.5, y - 0.5) cells along the grid's axes from the origin
    corner, the +y axis at the heading's azimuth, the +x axis 90 degrees clockwise from it."""
    u, v = (cell[0] - 0.5) * size, (cell[1] - 0.5) * size
    h = math.radians(geo.heading_deg)
    return offset(*geo.origin, v * math.cos(h) - u * math.sin(h), v * math.sin(h) + u * math.cos(h))


def geo_mission(
    heading: float,
    end_action: str = "land",
    away: tuple[float, float] = (12, 9),
    home: tuple[float, float, float] | None = None,
    **ground_station,
):
    """simple_example placed ``away`` metres north / east of the mocks' home (``home``, or
    the config's), turned by ``heading``, flown stop-and-go (each step ends on the cell's
    centre)."""
    config = mission(
        "simple_example", 3, pass_through=False, acceptance_radius_m=0.25, **ground_station
    )
    if home is not None:
        config = config.replace(world=dataclasses.replace(config.world, home=home))
    home = config.world.home
    geo = GeoReference(offset(home[0], home[1], *away), heading)
    return config.replace(geo=geo, end_action=end_action)


def global_positions(run_dir: Path, sysid: int = 1) -> list[tuple[float, tuple[float, float]]]:
    """(time, (lat, lon)) of each GLOBAL_POSITION_INT the vehicle sent, from its tlog."""
    role = "low" if sysid == 1 else "high"
    return [
        (m._timestamp, (m.lat / 1e7, m.lon / 1e7))
        for m in read_tlog(run_dir / f"{role}.tlog")
        if m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == sysid
    ]


@pytest.mark.timeout(180)
@pytest.mark.parametrize(
    ("autopilot", "heading", "backend", "speedup", "where"),
    [
        ("px4", 30.0, "pymavlink", 25.0, {}),
        ("ardupilot", -117.0, "pymavlink", 25.0, {}),
        ("px4", 200.0, "mavsdk", 5.0, {}),
        # 300 m from the equator's launch point: the mocks' flat earth is 0.67 % off the
        # ellipsoid there, 2 m over the transit, unless the frames allow for it
        ("ardupilot", 75.0, "pymavlink", 50.0, {"away": (-250, 170), "home": (0.3, 32.5, 1100)}),
    ],
)
def test_geo_referenced_mission_flies_over_the_cells_on_the_earth(
    fly, autopilot, heading, backend, speedup, where
):
    config = geo_mission(heading, **where)
    summary, fleet = fly(config, autopilot, backend, speedup)
    assert summary["reached"] and summary["path"] == simulate(config).to_json()["path"]
    fenced = {e["vehicle"] for e in summary["events"] if e["event"] == "autopilot_fence"}
    assert fenced == {"low", "high"}  # each autopilot's own fence, whatever the backend
    ceiling = config.ground_station.max_altitude_m  # both homes stand at one altitude
    assert [v.params.get("fence_alt_max") for v in fleet.vehicles] == [ceiling, ceiling]
    run = Path(summary["run_dir"])
    size, capture = config.world.cell_size_m, 0.4 * config.world.cell_size_m
    fixes = global_positions(run)
    home = config.world.home[:2]
    start = centre(config.geo, size, config.start)
    assert metres(fixes[0][1], home) < 0.1  # the low vehicle took off where it stood,
    assert metres(home, start) > 10.0  # well away from the start cell
    assert metres(home, start) == pytest.approx(math.hypot(*where.get("away", (12, 9))), rel=0.1)
    steps = load_run(run)[0].steps
    assert len(steps) == summary["steps"] > 5
    for record in steps:
        last = [p for t, p in fixes if t <= record.t][-1]
        cell = record.reached
        assert metres(last, centre(config.geo, size, cell)) <= capture, cell
    target = centre(config.geo, size, config.target)
    assert metres(fixes[-1][1], target) <= capture  # landed at the target
    assert all(v.landed and not v.armed for v in fleet.vehicles)
    high_end = fleet.vehicles[1].global_position  # beside the low one, never on it
    assert metres(high_end[:2], target) >= config.ground_station.horizontal_separation_m - 0.5


@pytest.mark.timeout(180)
def test_end_action_rtl_brings_both_vehicles_back_to_their_launch_points(fly):
    config = geo_mission(45.0, "rtl")
    summary, fleet = fly(config, "ardupilot", speedup=25.0)
    assert summary["reached"]
    run = Path(summary["run_dir"])
    # the ground station flies both home (the low one over its flown cells), never RTL
    landed = [e["vehicle"] for e in summary["events"] if e["event"] == "land"]
    assert sorted(landed) == ["high", "low"] and landed.index("low") < landed.index("high")
    for v in fleet.vehicles:
        assert "RTL" not in [m for _, m in v.mode_history]
        lat, lon, _ = v.global_position
        assert metres((lat, lon), (v.home.lat, v.home.lon)) < 1.5
        assert v.landed and not v.armed
    frames = next(e for e in load_run(run)[0].events if isinstance(e, FramesEvent))
    assert frames.launch is not None
    assert math.hypot(*frames.launch["low"][:2]) > 10.0  # the low vehicle stood off the start cell


@pytest.mark.timeout(60)
def test_a_map_placed_far_from_the_vehicles_is_refused_before_arming(fly):
    config = geo_mission(0.0)
    far = GeoReference(offset(*config.geo.origin, 900.0, -300.0), 0.0)  # ~950 m away
    with pytest.raises(
        RunError,
        match=r"stands [89][0-9]{2} m south, [23][0-9]{2} m east of the start cell \(9[0-9]{2} m\), "
        "farther "
        r"than \[ground_station\] max_transit_m 500 m",
    ) as caught:
        fly(config.replace(geo=far))
    assert not caught.value.summary.get("flight_time_s")
    assert not any(e["event"] == "armed" for e in caught.value.summary.get("events", []))
