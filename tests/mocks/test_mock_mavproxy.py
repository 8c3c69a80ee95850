"""MAVProxy connects to a mock, shows its mode, arms it, and writes a tlog pymavlink reads back."""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path

import pytest
from mockgcs import wait_until
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")


def test_mavproxy_sees_mode_arms_and_logs(make_fleet, tmp_path):
    # Speedup 2 keeps MAVProxy's 1 Hz (wall) heartbeat inside FS_GCS_TIMEOUT (5 s simulated).
    fleet = make_fleet(1, autopilot="ardupilot", speedup=2.0)
    vehicle = fleet.vehicles[0]
    tlog = tmp_path / "flight.tlog"
    proc = subprocess.Popen(
        [
            str(MAVPROXY),
            f"--master={fleet.client_urls[0]}",
            f"--logfile={tlog}",
            f"--state-basedir={tmp_path}",
            "--default-modules=arm,mode",
            "--nowait",
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=tmp_path,
    )
    output: list[str] = []
    reader = threading.Thread(target=lambda: output.extend(proc.stdout), daemon=True)
    reader.start()
    try:
        wait_until(lambda: any("Mode STABILIZE" in line for line in output), 15)
        proc.stdin.write("set flushlogs 1\nmode GUIDED\n")  # flushlogs: the tlog survives a kill
        proc.stdin.flush()
        wait_until(lambda: vehicle.mode_name == "GUIDED", 10)
        wait_until(lambda: any("Mode GUIDED" in line for line in output), 10)
        proc.stdin.write("arm throttle\n")
        proc.stdin.flush()
        wait_until(lambda: vehicle.armed, 10)
        wait_until(lambda: any(line.strip() == "ARMED" for line in output), 10)
        # Both directions are in the tlog: the GCS's arm command and the armed heartbeat.
        wait_until(lambda: _tlog_summary(tlog) == {"vehicle_armed": True, "gcs_arm": True}, 10)
    finally:
        proc.kill()  # MAVProxy's readline thread makes a clean exit slow; the log is flushed
        proc.wait(5)
        proc.stdout.close()
        proc.stdin.close()
        reader.join(5)


def _tlog_summary(path: Path) -> dict[str, bool]:
    """Whether a tlog holds an armed ArduPilot heartbeat and a GCS arm command."""
    log = mavutil.mavlink_connection(str(path))
    seen = {"vehicle_armed": False, "gcs_arm": False}
    while (msg := log.recv_match()) is not None:
        if msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 1 and msg.autopilot == 3:
            seen["vehicle_armed"] |= bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        if msg.get_type() == "COMMAND_LONG" and msg.get_srcSystem() == 255:
            seen["gcs_arm"] |= msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM
    log.close()
    return seen
