"""The geofence on the autopilot: uploaded with the mission protocol's fence type, enabled
with each autopilot's parameters, read back, and enforced by a mock that breaches it."""

from __future__ import annotations

import math

import pytest
from test_geo_flight import geo_mission, offset

from coopnav_mav.logs import AutopilotFenceEvent
from coopnav_mav.mavlink import MavlinkLink, flavour_of
from coopnav_mav.mavlink.flavour import Autopilot
from coopnav_mav.mavlink.guard import Fence
from coopnav_mav.mavlink.mission_protocol import (
    MissionClient,
    MissionProtocolError,
    MissionType,
    fence_polygon,
    install_geofence,
)
from coopnav_mav.mavlink.pymavlink_vehicle import PymavlinkVehicle
from coopnav_mav.mavlink.types import Ned
from coopnav_mav.mavlink.vehicle import arm_when_ready, wait_until
from coopnav_mav.mission.exits import RunError
from coopnav_mav.mission.mocks import mock_params
from coopnav_mav.mission.report import load_run
from mock_vehicles import Fleet, free_udp_port_block

pytestmark = pytest.mark.integration
GEOFENCE = 1 << 20  # MAV_SYS_STATUS_GEOFENCE


@pytest.fixture
def fleet(request):
    autopilot = request.param
    with Fleet(
        count=1,
        autopilot=autopilot,
        speedup=20.0,
        base_port=free_udp_port_block(1),
        params=mock_params(autopilot, 20.0),
    ) as f:
        yield f


@pytest.fixture
def link(fleet):
    with MavlinkLink(fleet.client_urls[0], time_scale=20.0) as link:
        assert link.wait_vehicles(1, 10.0) == [1]
        yield link


def square(home, half_m):
    """A square of side 2 * ``half_m`` around ``home`` (lat, lon), counter-clockwise."""
    return [
        offset(home[0], home[1], n, e)
        for n, e in ((-half_m, -half_m), (-half_m, half_m), (half_m, half_m), (half_m, -half_m))
    ]


@pytest.mark.timeout(60)
@pytest.mark.parametrize("fleet", ["px4", "ardupilot"], indirect=True)
def test_fence_is_uploaded_read_back_and_in_force(fleet, link):
    autopilot = Autopilot(fleet.vehicles[0].personality.name)
    mock = fleet.vehicles[0]
    home = (mock.home.lat, mock.home.lon)
    polygon = square(home, 30.0)
    install_geofence(link, 1, autopilot, polygon, 25.0)
    back = MissionClient(link, 1).download(MissionType.FENCE)
    assert [(i.x, i.y) for i in back] == [(round(a * 1e7), round(b * 1e7)) for a, b in polygon]
    assert {i.params[0] for i in back} == {4.0}
    assert mock.params.get("fence_alt_max") == 25.0
    assert link.wait_for(
        lambda: (
            (s := link.last(1, "SYS_STATUS")) is not None
            and s.onboard_control_sensors_enabled & GEOFENCE
            and s.onboard_control_sensors_health & GEOFENCE
        ),
        5.0,
    )
    mission = MissionClient(link, 1).download(MissionType.MISSION)  # a list of its own:
    assert len(mission) == (1 if autopilot is Autopilot.ARDUPILOT else 0)  # (ArduPilot: home)


@pytest.mark.timeout(90)
@pytest.mark.parametrize(
    ("fleet", "mode"), [("px4", "LOITER"), ("ardupilot", "BRAKE")], indirect=["fleet"]
)
def test_a_vehicle_breaching_the_fence_stops_as_its_autopilot_would(fleet, link, mode):
    autopilot = Autopilot(fleet.vehicles[0].personality.name)
    mock = fleet.vehicles[0]
    install_geofence(link, 1, autopilot, square((mock.home.lat, mock.home.lon), 10.0), 30.0)
    vehicle = PymavlinkVehicle("low", link, 1, flavour_of(autopilot), time_scale=20.0)
    try:
        # a ground station that ignores the geofence: its own box lets anything out
        vehicle.set_fence(Fence((-1e4, 1e4), (-1e4, 1e4), (-1e3, 10.0)))
        arm_when_ready(vehicle, 20.0)
        vehicle.takeoff(5.0)
        assert wait_until(lambda: mock.position_ned[2] < -4.0, 20.0)
        assert not mock.fence_breached
        vehicle.set_target(Ned(0.0, 40.0, -5.0))  # 30 m past the fence's east side
        assert wait_until(lambda: mock.mode_name == mode, 20.0), mock.mode_history
        assert mock.fence_breached
        assert mock.position_ned[1] < 20.0  # stopped near the fence, not at the setpoint
    finally:
        vehicle.close()


@pytest.mark.timeout(30)
@pytest.mark.parametrize("fleet", ["px4"], indirect=True)
def test_a_refused_upload_is_one_sentence(fleet, link):
    too_many = fence_polygon([(0.0, 0.0)] * 501)
    with pytest.raises(MissionProtocolError, match="refused the fence upload"):
        MissionClient(link, 1).upload(MissionType.FENCE, too_many)


@pytest.mark.timeout(180)
def test_a_geo_referenced_run_installs_the_fence_before_arming(fly):
    config = geo_mission(30.0)
    summary, fleet = fly(config, "ardupilot", speedup=25.0)
    assert summary["reached"]
    events = load_run(summary["run_dir"])[0].events
    names = [e.event for e in events]
    fenced = [e for e in events if isinstance(e, AutopilotFenceEvent)]
    assert {e.vehicle for e in fenced} == {"low", "high"}
    assert max(
        names.index("autopilot_fence"), len(names) - 1 - names[::-1].index("autopilot_fence")
    ) < names.index("armed")
    for v in fleet.vehicles:
        assert v.params.get("fence_enable") == 1
        assert not any(mode in ("BRAKE", "RTL") for _, mode in v.mode_history)
    polygon = fenced[0].polygon
    assert len(polygon) >= 4 and all(math.isfinite(x) for p in polygon for x in p)


@pytest.mark.timeout(60)
def test_a_fence_the_autopilot_refuses_stops_the_run_before_arming(fly):
    config = geo_mission(30.0, max_altitude_m=8.0)  # ArduPilot's FENCE_ALT_MAX is 10 .. 1000
    with pytest.raises(
        RunError,
        match=r"high vehicle \(sysid 2, .*\) did not take the "
        "geofence: vehicle 2 kept FENCE_ALT_MAX at 100, not 8",
    ):
        fly(config, "ardupilot", speedup=25.0)
