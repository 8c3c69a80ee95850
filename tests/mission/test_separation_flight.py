"""Two vehicles never meet: whole missions against the bundled mocks, the truth from the
mock fleet's own physics (``Fleet.watch_separation``), with frames reordered, forged or cut
on a UDP relay between a vehicle and the ground station."""

from __future__ import annotations

import itertools
import math
import threading
from pathlib import Path

import pytest
from flying import mission, with_urls
from pymavlink.dialects.v20 import ardupilotmega as mavlink2
from udp_proxy import Shape, UdpRelay

from coopnav_mav.logs import read_tlog
from coopnav_mav.mavlink.flavour import Autopilot, flavour_of
from coopnav_mav.mavlink.vehicle import wait_until
from coopnav_mav.mission.exits import EXIT_AIRBORNE, RunError
from coopnav_mav.mission.run import run_mission
from mock_vehicles import free_udp_port_block

pytestmark = pytest.mark.integration

LAND, RTL = 21, 20  # MAV_CMD_NAV_LAND, MAV_CMD_NAV_RETURN_TO_LAUNCH
AUTOPILOTS = ["px4", "ardupilot"]
FAILSAFE_LANDING_S = 600.0
"""Vehicle seconds an autopilot's own failsafe may take to bring its vehicle home and down."""


def commands_to(run_dir: str, role: str, sysid: int = 255) -> list[int]:
    """The COMMAND_LONG ids the ground station sent to ``role``, from its tlog."""
    return [
        m.command
        for m in read_tlog(Path(run_dir) / f"{role}.tlog")
        if m.get_type() == "COMMAND_LONG" and m.get_srcSystem() == sysid
    ]


def fly_relayed(fleet_factory, tmp_path, config, autopilot, shapes=(None, None), progress=None):
    """Fly ``config`` with each vehicle behind a ``UdpRelay`` (``shapes`` low, high); the
    summary (or the RunError), the fleet, its separation watch and the relays."""
    ground = free_udp_port_block(2)
    relays = [UdpRelay(ground + i, shape=s) for i, s in enumerate(shapes)]
    with relays[0], relays[1]:
        fleet = fleet_factory(
            config, autopilot, endpoints=[f"udpout:127.0.0.1:{r.port}" for r in relays]
        )
        watch = fleet.watch_separation()
        urls = [f"udpin:127.0.0.1:{ground}", f"udpin:127.0.0.1:{ground + 1}"]
        hook = None if progress is None else (lambda record: progress(fleet, relays, record))
        try:
            outcome = run_mission(
                with_urls(config, urls, "pymavlink"), log_dir=tmp_path, speedup=50.0, progress=hook
            )
        except RunError as exc:
            outcome = exc
        # the vehicles' own failsafes may still be bringing them down: give them the
        # vehicle time a return and a landing take, however slowly a busy machine runs them
        until = fleet.sim_time + FAILSAFE_LANDING_S
        wait_until(
            lambda: all(v.landed and not v.armed for v in fleet.vehicles) or fleet.sim_time > until,
            90.0,
            0.01,
        )
    return outcome, fleet, watch


def assert_apart(config, fleet, watch, summary=None):
    """Neither the fleet's truth nor the ground station's own figure came within the
    separation; both vehicles stand on the ground, apart."""
    gs = config.ground_station
    assert watch.closest_m >= gs.separation_m, (watch.closest_m, watch.at_s, watch.pair)
    assert all(v.landed and not v.armed for v in fleet.vehicles)
    assert watch.final_apart_m() >= gs.horizontal_separation_m - 0.5
    if summary is not None:
        assert summary["closest_approach_m"] >= gs.separation_m
        assert summary["landed_apart_m"] >= gs.horizontal_separation_m - 0.5


@pytest.mark.timeout(240)
@pytest.mark.parametrize("autopilot", AUTOPILOTS)
@pytest.mark.parametrize(
    ("name", "radius", "abort_at"),
    [
        ("complex_01", 3, None),
        ("complex_04", 8, None),
        ("dead_end_2", 5, None),
        ("complex_02", 5, 6),
    ],
)
def test_every_mission_keeps_the_vehicles_apart_to_the_ground(
    fleet_factory, tmp_path, autopilot, name, radius, abort_at
):
    config = mission(name, radius)

    def interrupt(fleet, relays, record):
        if record.step == abort_at:
            raise KeyboardInterrupt  # an abort mid-mission lands both where they are

    summary, fleet, watch = fly_relayed(
        fleet_factory, tmp_path, config, autopilot, progress=interrupt
    )
    if abort_at is not None:
        assert isinstance(summary, RunError)
        summary = summary.summary
    assert summary["vehicles"] == {"high": {"state": "down"}, "low": {"state": "down"}}
    assert_apart(config, fleet, watch, summary)
    # the high vehicle landed beside the low one, not on it, and last
    events = [(e["event"], e.get("vehicle")) for e in summary["events"]]
    assert events.index(("landed", "low")) < events.index(("landed", "high"))


def stale_heartbeats_after_the_land_ack() -> Shape:
    """The LAND ACK delayed behind two heartbeats from before the switch: they arrive
    after it, showing the setpoint mode."""
    kept: list[bytes] = []
    done = threading.Event()

    def shape(msg, data):
        if msg.get_type() == "HEARTBEAT" and not done.is_set():
            kept[:] = [*kept[-1:], data]
        if msg.get_type() == "COMMAND_ACK" and msg.command == LAND and not done.is_set():
            done.set()
            return [data, *kept]
        return [data]

    shape.done = done  # type: ignore[attr-defined]
    return shape


def forged_heartbeat_during_landing(autopilot: str, sysid: int) -> Shape:
    """One heartbeat in the vehicle's name showing the setpoint mode, two real heartbeats
    after the LAND ACK."""
    flavour = flavour_of(Autopilot(autopilot))
    forger = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
    forged = forger.heartbeat_encode(
        mavlink2.MAV_TYPE_QUADROTOR,
        mavlink2.MAV_AUTOPILOT_PX4 if autopilot == "px4" else mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA,
        mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink2.MAV_MODE_FLAG_SAFETY_ARMED,
        flavour.modes[flavour.setpoint_mode],
        mavlink2.MAV_STATE_ACTIVE,
    ).pack(forger)
    after_ack = itertools.count()
    state = {"acked": False}
    done = threading.Event()

    def shape(msg, data):
        if msg.get_type() == "COMMAND_ACK" and msg.command == LAND:
            state["acked"] = True
        if msg.get_type() == "HEARTBEAT" and state["acked"] and next(after_ack) == 2:
            done.set()
            return [data, forged]
        return [data]

    shape.done = done  # type: ignore[attr-defined]
    return shape


@pytest.mark.timeout(120)
@pytest.mark.parametrize("autopilot", AUTOPILOTS)
@pytest.mark.parametrize("fault", ["stale", "forged"])
def test_stale_or_forged_heartbeats_during_landing_never_send_the_low_vehicle_up(
    fleet_factory, tmp_path, autopilot, fault
):
    config = mission("complex_01", 5)
    shape = (
        stale_heartbeats_after_the_land_ack()
        if fault == "stale"
        else forged_heartbeat_during_landing(autopilot, sysid=1)
    )
    summary, fleet, watch = fly_relayed(fleet_factory, tmp_path, config, autopilot, (shape, None))
    assert shape.done.is_set()  # the fault happened
    assert summary["reached"]
    assert_apart(config, fleet, watch, summary)
    low = [e["event"] for e in summary["events"] if e.get("vehicle") == "low"]
    assert low.count("land") == 1 and "descend" not in low and "refused" not in low
    sent = commands_to(summary["run_dir"], "low")
    assert RTL not in sent and sent.count(LAND) >= 1


@pytest.mark.timeout(120)
@pytest.mark.parametrize("autopilot", AUTOPILOTS)
def test_a_ground_station_lost_in_flight_leaves_each_autopilots_failsafe_to_keep_them_apart(
    fleet_factory, tmp_path, autopilot
):
    config = mission("complex_01", 5, link_grace_s=0.5, landing_timeout_s=3.0)

    def cut(fleet, relays, record):
        if record.step == 6:
            for relay in relays:
                relay.cut.set()

    error, fleet, watch = fly_relayed(fleet_factory, tmp_path, config, autopilot, progress=cut)
    assert isinstance(error, RunError) and error.exit_status == EXIT_AIRBORNE
    low, high = fleet.vehicles
    # the low vehicle landed where it was; the high one came home at its own altitude
    assert low.mode_name == "LAND" or "LAND" in [m for _, m in low.mode_history]
    assert "RTL" in [m for _, m in high.mode_history]
    assert "RTL" not in [m for _, m in low.mode_history]
    assert_apart(config, fleet, watch)


@pytest.mark.timeout(120)
@pytest.mark.parametrize("autopilot", AUTOPILOTS)
def test_an_abort_with_rtl_flies_the_low_vehicle_back_over_its_own_cells(
    fleet_factory, tmp_path, autopilot
):
    config = mission("complex_01", 5, abort_action="rtl")

    def interrupt(fleet, relays, record):
        if record.step == 9:
            raise KeyboardInterrupt

    error, fleet, watch = fly_relayed(
        fleet_factory, tmp_path, config, autopilot, progress=interrupt
    )
    assert isinstance(error, RunError)
    summary = error.summary
    flown = {tuple(c) for c in summary["path"]}
    size = config.world.cell_size_m
    route = [e["to"] for e in summary["events"] if e["event"] == "goto" and e["vehicle"] == "low"]
    assert route and all(r[2] == -2.0 for r in route)  # at its own altitude all the way
    for north, east, _ in route:  # every corner of the way back is a cell it flew over
        cell = (config.start[0] + round(east / size), config.start[1] + round(north / size))
        assert cell in flown
    low, high = fleet.vehicles
    assert math.hypot(*low.position_ned[:2]) < 1.0 and math.hypot(*high.position_ned[:2]) < 1.0
    assert not any("RTL" in [m for _, m in v.mode_history] for v in fleet.vehicles)
    assert_apart(config, fleet, watch, summary)


@pytest.mark.timeout(60)
def test_vehicles_parked_too_close_are_refused_before_anything_arms(fleet_factory, tmp_path):
    config = mission("simple_example", 3)
    fleet = fleet_factory(config, spacing_m=1.5)
    with pytest.raises(
        RunError,
        match=r"the high vehicle stands 1\.5 m from the low one, closer "
        r"than \[ground_station\] horizontal_separation_m 4 m",
    ) as raised:
        run_mission(
            with_urls(config, fleet.client_urls, "pymavlink"), log_dir=tmp_path, speedup=50.0
        )
    assert raised.value.exit_status == 2
    assert not any(v.armed or v.arming_history for v in fleet.vehicles)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("autopilot", AUTOPILOTS)
def test_the_failsafes_are_read_back_set_per_role_and_restored_when_asked(
    fleet_factory, tmp_path, autopilot
):
    config = mission("simple_example", 3, restore_failsafes=True)
    fleet = fleet_factory(config, autopilot)
    seen = {}

    def during(record):
        seen.update({v.sysid: v.params.get("gcs_action") for v in fleet.vehicles})

    summary = run_mission(
        with_urls(config, fleet.client_urls, "pymavlink"),
        log_dir=tmp_path,
        speedup=50.0,
        progress=during,
    )
    land, rtl = (3, 2) if autopilot == "px4" else (5, 1)
    assert seen == {1: land, 2: rtl}  # in flight: low lands in place, high returns
    set_ = {e["vehicle"]: e for e in summary["events"] if e["event"] == "failsafes"}
    assert set(set_) == {"low", "high"}
    restored = {e["vehicle"] for e in summary["events"] if e["event"] == "failsafes_restored"}
    assert restored == {"low", "high"}
    for v, role in zip(fleet.vehicles, ("low", "high"), strict=True):
        assert (
            v.params.get("gcs_action")
            == set_[role]["before"]["NAV_DLL_ACT" if autopilot == "px4" else "FS_GCS_ENABLE"]
        )


@pytest.mark.timeout(120)
@pytest.mark.parametrize("autopilot", AUTOPILOTS)
def test_two_vehicles_parked_side_by_side_9_m_apart_with_the_high_one_west_fly_the_mission(
    fly, autopilot
):
    config = mission("simple_example", 3)
    summary, fleet = fly(config, autopilot, spacing_m=-9.0)  # the high vehicle 9 m west
    assert summary["reached"] and summary["landed_apart_m"] >= 4.0
    assert summary["closest_approach_m"] >= config.ground_station.separation_m
    low, high = fleet.vehicles
    assert high.home.lon < low.home.lon
