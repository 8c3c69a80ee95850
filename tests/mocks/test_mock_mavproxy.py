"""MAVProxy connects to a mock, shows its mode, arms it, writes a tlog pymavlink reads back,
loads a QGC WPL mission that the mock flies in AUTO, and loads and enables a fence."""

from __future__ import annotations

import contextlib
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from mockgcs import near, wait_until
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")


class MavProxy:
    """A MAVProxy process on a vehicle, driven through its stdin; `output` collects its lines."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        """Follow the process's output."""
        self.proc = proc
        self.output: list[str] = []
        self._reader = threading.Thread(target=lambda: self.output.extend(proc.stdout), daemon=True)
        self._reader.start()

    def send(self, *lines: str) -> None:
        """Type `lines` at MAVProxy's prompt."""
        self.proc.stdin.write("".join(f"{line}\n" for line in lines))
        self.proc.stdin.flush()

    def said(self, text: str) -> bool:
        """Whether a line of output contains `text`."""
        return any(text in line for line in self.output)

    def close(self) -> None:
        """Kill it (its readline thread makes a clean exit slow) and close its pipes."""
        self.proc.kill()
        self.proc.wait(5)
        self.proc.stdout.close()
        self.proc.stdin.close()
        self._reader.join(5)


@contextlib.contextmanager
def mavproxy(url: str, folder: Path, modules: str, *args: str) -> Iterator[MavProxy]:
    """MAVProxy with `modules` on `url`, working in `folder`; killed at the end."""
    proc = subprocess.Popen(
        [
            str(MAVPROXY),
            f"--master={url}",
            f"--state-basedir={folder}",
            f"--default-modules={modules}",
            "--nowait",
            *args,
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=folder,
    )
    session = MavProxy(proc)
    try:
        yield session
    finally:
        session.close()


def test_mavproxy_sees_mode_arms_and_logs(make_fleet, tmp_path):
    # Speedup 2 keeps MAVProxy's 1 Hz (wall) heartbeat inside FS_GCS_TIMEOUT (5 s simulated).
    fleet = make_fleet(1, autopilot="ardupilot", speedup=2.0)
    vehicle = fleet.vehicles[0]
    tlog = tmp_path / "flight.tlog"
    with mavproxy(fleet.client_urls[0], tmp_path, "arm,mode", f"--logfile={tlog}") as mp:
        wait_until(lambda: mp.said("Mode STABILIZE"), 15)
        mp.send("set flushlogs 1", "mode GUIDED")  # flushlogs: the tlog survives a kill
        wait_until(lambda: vehicle.mode_name == "GUIDED", 10)
        wait_until(lambda: mp.said("Mode GUIDED"), 10)
        mp.send("arm throttle")
        wait_until(lambda: vehicle.armed, 10)
        wait_until(lambda: any(line.strip() == "ARMED" for line in mp.output), 10)
        # Both directions are in the tlog: the GCS's arm command and the armed heartbeat.
        wait_until(lambda: _tlog_summary(tlog) == {"vehicle_armed": True, "gcs_arm": True}, 10)


def test_mavproxy_wp_load_flies_in_auto(make_fleet, tmp_path):
    fleet = make_fleet(1, autopilot="ardupilot", speedup=2.0, params={"LAND_SPEED": 300})
    vehicle = fleet.vehicles[0]
    home = vehicle.home
    lat, lon, _ = home.to_global((20.0, -5.0, 0.0))
    rows = [  # seq current frame command p1-p4 lat lon alt autocontinue
        (0, 1, 0, 16, 0, 0, 0, 0, home.lat, home.lon, home.alt, 1),
        (1, 0, 3, 22, 0, 0, 0, 0, 0, 0, 5.0, 1),
        (2, 0, 3, 16, 0, 0, 0, 0, lat, lon, 5.0, 1),
        (3, 0, 3, 21, 0, 0, 0, 0, 0, 0, 0, 1),
    ]
    plan = tmp_path / "mission.txt"
    plan.write_text(
        "QGC WPL 110\n" + "".join("\t".join(str(v) for v in row) + "\n" for row in rows)
    )
    with mavproxy(fleet.client_urls[0], tmp_path, "arm,mode,wp") as mp:
        wait_until(lambda: mp.said("Mode STABILIZE"), 15)
        mp.send(f"wp load {plan}")
        wait_until(lambda: mp.said("Loaded 4 waypoints"), 10)
        wait_until(lambda: mp.said("Sent all 4 waypoints"), 10)
        mp.send("wp list")
        wait_until(lambda: mp.said("Requesting 4 waypoints"), 10)
        mp.send("mode GUIDED", "arm throttle")
        wait_until(lambda: vehicle.armed, 10)
        mp.send("mode AUTO")
        wait_until(lambda: vehicle.mode_name == "AUTO", 10)
        wait_until(lambda: vehicle.landed and not vehicle.armed and vehicle.position_ned[0] > 1, 30)
    # Landed where the waypoint was reached: within WPNAV_RADIUS (2 m) of it.
    assert near(vehicle.position_ned, (20.0, -5.0, 0.0), 2.0)
    assert [m for _, m in vehicle.mode_history] == ["STABILIZE", "GUIDED", "AUTO"]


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


def test_mavproxy_fence_load_enable_and_breach(make_fleet, tmp_path):
    # MAVProxy's fence module: a polygon file, `fence enable` (DO_FENCE_ENABLE), a flight
    # out of it: ArduPilot's FENCE_ACTION 2 lands, and MAVProxy shows AC_Fence's text.
    fleet = make_fleet(
        1, autopilot="ardupilot", speedup=2.0, params={"FENCE_TYPE": 4, "FENCE_ACTION": 2}
    )
    vehicle = fleet.vehicles[0]
    corners = [(-15.0, -15.0), (-15.0, 15.0), (15.0, 15.0), (15.0, -15.0)]
    ring = [(0.0, 0.0), *corners, corners[0]]
    points = [vehicle.home.to_global((n, e, 0.0))[:2] for n, e in ring]
    fence = tmp_path / "fence.txt"  # the return point, then the polygon, closed
    fence.write_text("".join(f"{lat:.7f} {lon:.7f}\n" for lat, lon in points))
    out_lat, out_lon, _ = vehicle.home.to_global((40.0, 0.0, 0.0))
    with mavproxy(fleet.client_urls[0], tmp_path, "arm,mode,fence,cmdlong") as mp:
        wait_until(lambda: mp.said("Mode STABILIZE"), 15)
        mp.send(f"fence load {fence}")
        wait_until(lambda: mp.said("Sent all 5 fence items"), 15)
        mp.send("fence enable")
        wait_until(lambda: vehicle.params.get("fence_enable") == 1, 10)
        assert vehicle.fence() is not None  # the polygon is in force
        mp.send("mode GUIDED", "arm throttle")
        wait_until(lambda: vehicle.armed, 10)
        mp.send("takeoff 5")
        wait_until(lambda: vehicle.position_ned[2] < -4.9, 15)
        mp.send(f"guided {out_lat:.7f} {out_lon:.7f} 5")
        wait_until(lambda: vehicle.mode_name == "LAND", 20)
        wait_until(lambda: mp.said("AP: Polygon fence breached"), 10)
    assert vehicle.position_ned[0] == pytest.approx(15.0, abs=0.2)
