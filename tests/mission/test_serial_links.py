"""Serial links: a mission flown over pseudo-terminals carrying MAVLink both ways between
the mock vehicles and the ground station, for both backends, at the serial rates."""

from __future__ import annotations

import contextlib
from pathlib import Path

import pytest
from flying import mission, with_urls

from coopnav_mav.logs import traffic
from coopnav_mav.mavlink.link import mavlink
from coopnav_mav.mavlink.serial_rates import SERIAL_SETPOINT_HZ, SERIAL_TELEMETRY_HZ
from coopnav_mav.mission.run import run_mission
from coopnav_mav.sim import simulate
from mock_vehicles.radio import SerialRadio

pytestmark = pytest.mark.integration

RADIO_BYTES_PER_S = 57600 / 10
"""What a 57600-baud serial port carries each way (8N1: ten bits a byte)."""


@pytest.mark.timeout(120)
@pytest.mark.parametrize(("backend", "speedup"), [("pymavlink", 10.0), ("mavsdk", 5.0)])
def test_a_mission_flies_over_serial_devices_within_a_radio_budget(
    fleet_factory, tmp_path, backend, speedup
):
    config = mission("simple_example", 3)
    fleet = fleet_factory(config, "px4", speedup)
    ports = [int(url.rsplit(":", 1)[1]) for url in fleet.client_urls]
    with contextlib.ExitStack() as stack:
        radios = [stack.enter_context(SerialRadio(port)) for port in ports]
        urls = [f"{radios[0].device},57600", f"serial://{radios[1].device}:57600"]
        summary = run_mission(with_urls(config, urls, backend), log_dir=tmp_path, speedup=speedup)
    assert summary["reached"] and summary["path"] == simulate(config).to_json()["path"]
    assert all(v.landed and not v.armed for v in fleet.vehicles)
    assert all(radio.to_ground > 0 and radio.from_ground > 0 for radio in radios)
    position = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED
    total = 0.0
    for sysid, role in ((1, "low"), (2, "high")):
        flight = traffic(Path(summary["run_dir"]) / f"{role}.tlog", sysid)
        # Positions at the serial rate (not the 50 Hz of a network link), counted against
        # the vehicle's own 1 Hz heartbeat (so a busy host does not skew the figure), no
        # ATTITUDE (the mock streams it unasked; nothing reads it), setpoints at the
        # serial rate.
        per_heartbeat = (
            flight.frames[("received", "LOCAL_POSITION_NED")]
            / flight.frames[("received", "HEARTBEAT")]
        )
        assert per_heartbeat == pytest.approx(SERIAL_TELEMETRY_HZ[position], rel=0.2)
        assert flight.frames[("received", "ATTITUDE")] <= 2
        setpoints = flight.rate_hz("sent", "SET_POSITION_TARGET_LOCAL_NED", speedup)
        assert 2.0 < setpoints <= SERIAL_SETPOINT_HZ * 1.25
        total += sum(flight.per_second(speedup))
    # Both vehicles, both ways, in half of one radio (what a SiK radio's air link leaves).
    assert total < RADIO_BYTES_PER_S / 2
