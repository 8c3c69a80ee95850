"""Offboard-loss (PX4) and GCS-loss (ArduPilot) failsafes fire after their timeouts, not before."""

from __future__ import annotations

import pytest
from mockgcs import near, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
CRITICAL = mavlink.MAV_SEVERITY_CRITICAL
SPEEDUP = 5.0  # setpoints and heartbeats stream in wall time: keep 1 s simulated >= 0.2 s


def _mode_entered(vehicle, name: str, after: float) -> float | None:
    return next((t for t, m in vehicle.mode_history if m == name and t >= after), None)


def test_px4_offboard_loss_holds_then_acts(make_fleet, gcs_factory):
    params = {"COM_OBL_RC_ACT": 4, "MPC_LAND_SPEED": 3.0}
    fleet = make_fleet(1, autopilot="px4", speedup=SPEEDUP, params=params)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    target = (3.0, 2.0, -5.0)
    assert gcs.enter_offboard(1, target) == ACCEPTED
    gcs.setpoint(1, *target)  # arming in OFFBOARD needs the stream too
    assert gcs.command(1, ARM, 1) == ACCEPTED
    # Keep streaming at 10 Hz (simulated) for a while: well inside COM_OF_LOSS_T = 1 s.
    wait_until(lambda: gcs.stream_setpoint(1, target, 1) or near(vehicle.position_ned, target), 10)
    gcs.stream_setpoint(1, target, 20)
    gcs.setpoint(1, *target)
    sent = vehicle.sim_time  # after the last send: not later than its arrival
    assert vehicle.mode_name == "OFFBOARD"

    texts = gcs.texts_until(lambda: _mode_entered(vehicle, "LAND", sent))
    # when the vehicle got its last setpoint, on its own clock (a loaded host may deliver
    # the last send a few steps after it was sent)
    last_setpoint = vehicle._setpoint.time
    assert last_setpoint >= sent - 0.5
    # COM_FAIL_ACT_T: PX4's failsafe framework says so as it takes over
    assert texts == [("Failsafe activated: entering Hold for 5 seconds", CRITICAL)]
    hold = _mode_entered(vehicle, "LOITER", last_setpoint)
    land = _mode_entered(vehicle, "LAND", last_setpoint)
    assert 1.0 < hold - last_setpoint <= 1.0 + 0.3  # COM_OF_LOSS_T
    assert land - hold == pytest.approx(5.0, abs=fleet.dt * 1.5)  # COM_FAIL_ACT_T, then land
    wait_until(lambda: not vehicle.armed, 20)
    # Failsafe modes are not the user's choice: on disarm PX4 is back in OFFBOARD.
    after = [m for t, m in vehicle.mode_history if t >= last_setpoint]
    assert after == ["LOITER", "LAND", "OFFBOARD"]


def _heartbeats_until(gcs, predicate, timeout: float = 10.0) -> None:
    """Send a GCS heartbeat every 0.5 simulated s (paced by ATTITUDE) until `predicate`."""

    def beat() -> bool:
        gcs.send_heartbeat()
        for _ in range(5):
            gcs.recv("ATTITUDE")
        return predicate()

    wait_until(beat, timeout)


def test_ardupilot_gcs_loss_returns_home(make_fleet, gcs_factory):
    fleet = make_fleet(2, autopilot="ardupilot", speedup=SPEEDUP, params={"LAND_SPEED": 300})
    watched, unwatched = fleet.vehicles
    gcs = gcs_factory(fleet.client_urls[0])
    silent_gcs = gcs_factory(fleet.client_urls[1])  # never sends a heartbeat
    gcs.heartbeat(1)
    silent_gcs.recv("HEARTBEAT", 2)
    for g, sysid in ((gcs, 1), (silent_gcs, 2)):
        assert g.set_mode(sysid, "ardupilot", "GUIDED") == ACCEPTED
        assert g.command(sysid, ARM, 1) == ACCEPTED
        assert g.command(sysid, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 6) == ACCEPTED
        g.setpoint(sysid, 10, 0, -6)
    _heartbeats_until(gcs, lambda: near(watched.position_ned, (10, 0, -6)))
    reached = watched.sim_time
    _heartbeats_until(gcs, lambda: watched.sim_time > reached + 6.0)  # > FS_GCS_TIMEOUT
    gcs.send_heartbeat()
    last_heartbeat = watched.sim_time
    assert watched.mode_name == "GUIDED"

    texts = gcs.texts_until(lambda: _mode_entered(watched, "RTL", last_heartbeat))
    assert texts == [("GCS Failsafe", mavlink.MAV_SEVERITY_WARNING)]  # announce_failsafe
    assert 5.0 < _mode_entered(watched, "RTL", last_heartbeat) - last_heartbeat <= 5.0 + 0.3
    wait_until(lambda: watched.landed and not watched.armed, 20)
    assert near(watched.position_ned, (0, 0, 0))
    # No GCS heartbeat was ever seen by vehicle 2, so its failsafe never armed.
    assert unwatched.mode_name == "GUIDED" and unwatched.armed
    assert [m for _, m in unwatched.mode_history] == ["STABILIZE", "GUIDED"]
