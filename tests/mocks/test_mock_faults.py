"""Fault injection: loss each way, latency, blackouts, no heartbeats, a late position fix."""

from __future__ import annotations

import math

import pytest
from mockgcs import GCS_SYSID, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles import Faults
from mock_vehicles.cli import _fleet as cli_fleet
from mock_vehicles.cli import build_parser

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM


def _position_stamps(gcs, sysid: int, n: int) -> list[int]:
    return [gcs.recv("LOCAL_POSITION_NED", sysid).time_boot_ms for _ in range(n)]


def test_outbound_loss_drops_about_that_share(make_fleet, gcs_factory):
    fleet = make_fleet(1, speedup=20.0, seed=3, faults=Faults(loss_out=0.5))
    gcs = gcs_factory(fleet.client_urls[0])
    stamps = _position_stamps(gcs, 1, 200)
    sent = (stamps[-1] - stamps[0]) / 100 + 1  # LOCAL_POSITION_NED goes out at 10 Hz
    assert len(stamps) / sent == pytest.approx(0.5, abs=0.1)
    assert fleet.vehicles[0].counters["dropped_out"] > 150


def test_inbound_loss_and_recovery(make_fleet, gcs_factory):
    fleet = make_fleet(1, speedup=20.0, faults=Faults(loss_in=1.0))
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.recv("HEARTBEAT", 1)
    gcs.mav.command_long_send(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    wait_until(lambda: vehicle.counters["dropped_in"] >= 1, 5)
    assert not vehicle.armed
    vehicle.faults.loss_in = 0.0
    assert gcs.command(1, ARM, 1) == mavlink.MAV_RESULT_ACCEPTED


def test_latency_delays_each_direction(make_fleet, gcs_factory):
    fleet = make_fleet(1, speedup=10.0, faults=Faults(latency_s=0.5))
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.recv("HEARTBEAT", 1)
    sent_at = vehicle.sim_time
    assert gcs.command(1, ARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    assert vehicle.sim_time - sent_at >= 1.0  # 0.5 s in, 0.5 s back, simulated


def test_blackout_silences_then_resumes(make_fleet, gcs_factory):
    fleet = make_fleet(1, speedup=10.0)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.recv("LOCAL_POSITION_NED", 1)
    vehicle.faults.blackout_for(3.0)
    start, end = vehicle.faults.blackout
    gcs.drain()
    after = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: m.time_boot_ms >= start * 1000)
    assert after.time_boot_ms >= end * 1000 - 1
    assert vehicle.counters["dropped_out"] >= 25


def test_vehicle_that_never_sends_heartbeat(make_fleet, gcs_factory):
    fleet = make_fleet(2, speedup=20.0, faults=[Faults(no_heartbeat=True), Faults()])
    silent = gcs_factory(fleet.client_urls[0])
    normal = gcs_factory(fleet.client_urls[1])
    normal.recv("HEARTBEAT", 2)
    silent.recv("ATTITUDE", 1)  # so the silent vehicle's replies have an address
    request = (mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HEARTBEAT)
    assert silent.command(1, *request) == mavlink.MAV_RESULT_DENIED  # not even on request
    kinds = {silent.conn.recv_match(blocking=True, timeout=1).get_type() for _ in range(300)}
    assert "LOCAL_POSITION_NED" in kinds and "HEARTBEAT" not in kinds  # 300 messages: > 3 s


POSITION_KINDS = ["LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "HOME_POSITION"]
GPS_AND_PREARM = mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_PREARM_CHECK


def _stamp_s(msg) -> float:
    """Simulated time at which the mock built a position message."""
    usec = msg.time_usec if msg.get_type() == "HOME_POSITION" else msg.time_boot_ms * 1000
    return usec / 1e6


@pytest.mark.parametrize(
    ("autopilot", "refused", "force"),
    [
        ("px4", mavlink.MAV_RESULT_TEMPORARILY_REJECTED, 21196),
        ("ardupilot", mavlink.MAV_RESULT_FAILED, 2989),
    ],
)
def test_position_delay_boots_without_a_position(
    make_fleet, gcs_factory, autopilot, refused, force
):
    delay = 8.0  # simulated: 1.6 s of wall time at speedup 5
    fleet = make_fleet(1, autopilot=autopilot, speedup=5.0, faults=Faults(position_delay_s=delay))
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    status = gcs.recv("SYS_STATUS", 1)
    assert status.onboard_control_sensors_present & GPS_AND_PREARM == GPS_AND_PREARM
    assert status.onboard_control_sensors_enabled & GPS_AND_PREARM == GPS_AND_PREARM
    assert not status.onboard_control_sensors_health & GPS_AND_PREARM
    home = mavlink.MAVLINK_MSG_ID_HOME_POSITION
    assert gcs.command(1, mavlink.MAV_CMD_REQUEST_MESSAGE, home) == mavlink.MAV_RESULT_DENIED
    assert gcs.command(1, ARM, 1) == refused  # the pre-arm check's answer on each autopilot
    assert not vehicle.armed
    assert gcs.command(1, ARM, 1, force) == mavlink.MAV_RESULT_ACCEPTED  # forced: no checks
    assert gcs.command(1, ARM, 0) == mavlink.MAV_RESULT_ACCEPTED
    # Watch from more than one HOME_POSITION period (2 s, the slowest of them) before the end.
    assert vehicle.sim_time < delay - 2.5, "the test started too late to watch the delay"
    first: dict[str, float] = {}

    def every_kind_after_delay() -> bool:
        msg = gcs.conn.recv_match(type=POSITION_KINDS, blocking=True, timeout=0.05)
        if msg is None or msg.get_srcSystem() != 1:
            return len(first) == len(POSITION_KINDS)
        if (
            _stamp_s(msg) < delay
            and msg.get_type() == "GLOBAL_POSITION_INT"
            and (autopilot == "ardupilot")
        ):
            assert (msg.lat, msg.lon) == (0, 0)  # ArduPilot's "no fix yet"
            return False
        assert _stamp_s(msg) >= delay, f"{msg.get_type()} sent during the delay"
        first.setdefault(msg.get_type(), _stamp_s(msg))
        return len(first) == len(POSITION_KINDS)

    wait_until(every_kind_after_delay, 10)
    assert first["LOCAL_POSITION_NED"] < delay + 0.2  # 10 Hz again right after the delay
    healthy = gcs.recv(
        "SYS_STATUS", 1, where=lambda m: m.onboard_control_sensors_health & GPS_AND_PREARM
    )
    assert healthy.onboard_control_sensors_health & GPS_AND_PREARM == GPS_AND_PREARM
    assert gcs.command(1, mavlink.MAV_CMD_REQUEST_MESSAGE, home) == mavlink.MAV_RESULT_ACCEPTED
    assert gcs.command(1, ARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    assert vehicle.armed


def test_faults_reject_impossible_values():
    with pytest.raises(ValueError, match="probability"):
        Faults(loss_in=1.5)
    with pytest.raises(ValueError, match="latency"):
        Faults(latency_s=-1)
    for delay in (-1.0, math.nan):
        with pytest.raises(ValueError, match="position_delay_s"):
            Faults(position_delay_s=delay)


def test_nan_position_while_set(make_fleet, gcs_factory):
    fleet = make_fleet(1, speedup=10.0)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: math.isfinite(m.x))
    vehicle.faults.nan_position = True
    bad = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: math.isnan(m.x))
    assert all(math.isnan(getattr(bad, f)) for f in ("x", "y", "z", "vx", "vy", "vz"))
    vehicle.faults.nan_position = False
    good = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: math.isfinite(m.x))
    assert (good.x, good.y, good.z) == (0.0, 0.0, 0.0)
    assert vehicle.position_ned == (0.0, 0.0, 0.0)  # only the report was bad


def test_position_offset_moves_every_reported_position(make_fleet, gcs_factory):
    fleet = make_fleet(1, speedup=10.0)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.recv("HEARTBEAT", 1)
    vehicle.faults.position_offset = (40.0, -3.0, -2.0)
    local = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: m.x > 1)
    assert (local.x, local.y, local.z) == pytest.approx((40.0, -3.0, -2.0))
    glob = gcs.recv("GLOBAL_POSITION_INT", 1, where=lambda m: m.relative_alt > 0)
    lat, lon, alt = vehicle.home.to_global((40.0, -3.0, -2.0))
    assert (glob.lat, glob.lon) == pytest.approx((lat * 1e7, lon * 1e7), abs=1)
    assert (glob.alt, glob.relative_alt) == pytest.approx((alt * 1000, 2000), abs=1)
    gps = gcs.recv("GPS_RAW_INT", 1, where=lambda m: abs(m.lat - glob.lat) <= 1)
    assert gps.lon == pytest.approx(glob.lon, abs=1)
    assert vehicle.position_ned == (0.0, 0.0, 0.0)


def test_garbage_global_position(make_fleet, gcs_factory):
    fleet = make_fleet(1, speedup=10.0, faults=Faults(garbage_global=True))
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    bad = gcs.recv("GLOBAL_POSITION_INT", 1)
    assert (bad.lat, bad.lon) == (1_500_000_000, 2_000_000_000)  # 150 deg, 200 deg
    vehicle.faults.garbage_global = False
    good = gcs.recv("GLOBAL_POSITION_INT", 1, where=lambda m: m.lat != bad.lat)
    assert good.lat == round(vehicle.home.lat * 1e7)


def _messages_for(gcs, sysid: int, sim_seconds: float) -> list:
    """Everything `sysid` sends over `sim_seconds` of its time (counted by its 10 Hz ATTITUDE)."""
    seen, ticks = [], 0
    while ticks < sim_seconds * 10:
        msg = gcs.recv(["COMMAND_ACK", "ATTITUDE", "HEARTBEAT", "LOCAL_POSITION_NED"], sysid)
        ticks += msg.get_type() == "ATTITUDE"
        seen.append(msg)
    return seen


def test_silent_commands_are_neither_executed_nor_acked(make_fleet, gcs_factory):
    land = mavlink.MAV_CMD_NAV_LAND
    fleet = make_fleet(1, speedup=10.0, faults=Faults(silent_commands={land}))
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    gcs.mav.command_long_send(1, 1, land, 0, 0, 0, 0, 0, 0, 0, 0)
    assert not [m for m in _messages_for(gcs, 1, 1.0) if m.get_type() == "COMMAND_ACK"]
    assert vehicle.mode_name == "LOITER" and vehicle.counters["silenced"] == 1
    vehicle.faults.silent_commands.clear()
    assert gcs.command(1, land) == mavlink.MAV_RESULT_ACCEPTED
    assert vehicle.mode_name == "LAND"


def test_stray_acks_while_set(make_fleet, gcs_factory):
    fleet = make_fleet(1, speedup=10.0)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0], sysid=42)
    gcs.heartbeat(1)
    gcs.send_heartbeat()  # now that the GCS knows where the vehicle is: stray ACKs come to us
    wait_until(lambda: vehicle.counters["received"] >= 1, 5)
    vehicle.faults.stray_acks = True
    acks = [m for m in _messages_for(gcs, 1, 1.0) if m.get_type() == "COMMAND_ACK"]
    assert len(acks) >= 3  # 4 per simulated second
    assert {a.command for a in acks} == {21, 400, 176}
    assert {(a.result, a.target_system, a.target_component) for a in acks} == {
        (mavlink.MAV_RESULT_ACCEPTED, 42, 190)
    }
    vehicle.faults.stray_acks = False
    gcs.recv("ATTITUDE", 1)
    gcs.drain()
    assert not [m for m in _messages_for(gcs, 1, 1.0) if m.get_type() == "COMMAND_ACK"]
    assert not vehicle.armed and vehicle.mode_name == "LOITER"  # nothing was executed


def test_blackout_on_mode_entry(make_fleet, gcs_factory):
    faults = Faults(blackout_on_mode=("GUIDED", 3.0))
    fleet = make_fleet(1, autopilot="ardupilot", speedup=10.0, faults=faults)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    assert gcs.set_mode(1, "ardupilot", "LOITER") == mavlink.MAV_RESULT_ACCEPTED  # not that one
    assert vehicle.faults.blackout is None
    gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0)
    wait_until(lambda: vehicle.mode_name == "GUIDED", 5)
    entered = vehicle.mode_history[-1][0]
    assert vehicle.faults.blackout == pytest.approx((entered, entered + 3.0))
    # one stamped at the very step of the mode change may have gone out before it
    first = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: m.time_boot_ms > entered * 1000)
    assert first.time_boot_ms >= (entered + 3.0) * 1000 - 1  # the ACK was lost with the rest
    assert gcs.conn.recv_match(type="COMMAND_ACK", blocking=False) is None


def test_a_second_gcs_sees_the_first_ones_acks_and_heartbeats(make_fleet, gcs_factory):
    fleet = make_fleet(1, autopilot="ardupilot", speedup=10.0, link="udpin")
    first = gcs_factory(fleet.client_urls[0])
    second = gcs_factory(fleet.client_urls[0], sysid=200)
    second.heartbeat(1)
    first.heartbeat(1)
    forwarded = second.recv("HEARTBEAT", GCS_SYSID)
    assert forwarded.type == mavlink.MAV_TYPE_GCS and forwarded.get_srcComponent() == 190
    assert first.command(1, ARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    ack = second.recv("COMMAND_ACK", 1, where=lambda m: m.command == ARM)
    assert (ack.target_system, ack.target_component) == (GCS_SYSID, 190)
    first.drain()
    first.recv("ATTITUDE", 1)
    with pytest.raises(pytest.fail.Exception):  # never one's own heartbeat back
        first.recv("HEARTBEAT", GCS_SYSID, timeout=0.5)


def test_new_faults_reject_impossible_values():
    with pytest.raises(ValueError, match="position_offset"):
        Faults(position_offset=(0.0, math.nan, 0.0))
    with pytest.raises(ValueError, match="position_offset"):
        Faults(position_offset=(1.0, 2.0))
    with pytest.raises(ValueError, match="blackout_on_mode"):
        Faults(blackout_on_mode=("OFFBOARD", -1.0))


def test_cli_flags_set_the_new_faults():
    args = build_parser().parse_args(
        [
            "--count",
            "1",
            "--nan-position",
            "--position-offset",
            "40,0,-1",
            "--garbage-global",
            "--silent",
            "21",
            "--stray-acks",
            "--blackout-on-mode",
            "offboard,50",
        ]
    )
    faults = cli_fleet(args).vehicles[0].faults
    assert faults.nan_position and faults.garbage_global and faults.stray_acks
    assert faults.position_offset == (40.0, 0.0, -1.0)
    assert faults.silent_commands == {21}
    assert faults.blackout_on_mode == ("OFFBOARD", 50.0)
