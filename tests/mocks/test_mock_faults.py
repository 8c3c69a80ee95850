"""Fault injection: loss each way, latency, blackouts and a vehicle without heartbeats."""

from __future__ import annotations

import pytest
from mockgcs import wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles import Faults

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
    kinds = {silent.conn.recv_match(blocking=True, timeout=1).get_type() for _ in range(300)}
    assert "LOCAL_POSITION_NED" in kinds and "HEARTBEAT" not in kinds  # 300 messages: > 3 s


def test_faults_reject_impossible_values():
    with pytest.raises(ValueError, match="probability"):
        Faults(loss_in=1.5)
    with pytest.raises(ValueError, match="latency"):
        Faults(latency_s=-1)
