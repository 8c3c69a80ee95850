"""Fleet lifecycle, ports, homes, speedup, one socket for two vehicles, and the CLI."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from mockgcs import jitter_tolerant, near, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles import Fleet, free_udp_port_block
from mock_vehicles.links import LOOPBACK_NOTE

pytestmark = pytest.mark.timeout(60)

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
CLI = Path(sys.executable).with_name("coopnav-mock")


def test_one_thread_idempotent_stop(make_fleet):
    # stop() joins the thread (prompt by MAX_SELECT_WAIT_S); its speed is not raced here.
    before = threading.active_count()
    fleet = make_fleet(8, speedup=5.0)
    assert threading.active_count() == before + 1
    wait_until(lambda: fleet.sim_time > 0.5, 5)
    fleet.stop()
    assert not fleet.running and threading.active_count() == before
    stepped = fleet.sim_time
    fleet.stop()
    assert fleet.sim_time == stepped  # stopped: no step after stop() returned
    assert Fleet(count=1).stop() is None  # stop before start is harmless


def test_default_ports_and_urls():
    assert Fleet(count=2).client_urls == ["udpin:127.0.0.1:14540", "udpin:127.0.0.1:14541"]
    assert Fleet(count=2).mavsdk_urls == ["udpin://127.0.0.1:14540", "udpin://127.0.0.1:14541"]
    assert Fleet(count=2, link="udpin").client_urls[1] == "udpout:127.0.0.1:14551"
    tcp = Fleet(count=3, link="tcp")
    assert tcp.client_urls[2] == "tcp:127.0.0.1:5780"
    assert tcp.mavsdk_urls[0] == "tcpout://127.0.0.1:5760"


def test_taken_port_fails_in_start():
    base = free_udp_port_block(2)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as squatter:
        squatter.bind(("127.0.0.1", base + 1))
        fleet = Fleet(count=2, link="udpin", base_port=base)
        with pytest.raises(OSError):
            fleet.start()
        assert not fleet.running
        fleet.stop()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"count": 0}, "count"),
        ({"autopilot": "inav"}, "px4 or ardupilot"),
        ({"link": "serial"}, "udpout, udpin or tcp"),
        ({"speedup": 0}, "speedup"),
        ({"count": 2, "faults": []}, "one Faults per vehicle"),
        ({"params": {"NO_SUCH": 1}}, "no parameter NO_SUCH"),
        ({"max_speed_h": -1.0}, "MPC_XY_VEL_MAX = -1 is out of its range"),
        ({"autopilot": "ardupilot", "params": {"FS_GCS_ENABLE": 9}}, "out of its range"),
    ],
)
def test_bad_configuration_is_one_sentence(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Fleet(**kwargs)


def test_homes_metres_apart_each_with_own_origin():
    fleet = Fleet(count=2, autopilot="ardupilot", home=(10.0, 20.0, 100.0), spacing_m=4.0)
    first, second = fleet.vehicles
    assert (first.home.lat, first.home.lon, first.home.alt) == (10.0, 20.0, 100.0)
    assert first.position_ned == second.position_ned == (0.0, 0.0, 0.0)
    assert second.home.to_local(first.home.lat, first.home.lon, 100.0) == pytest.approx(
        (0.0, -4.0, 0.0), abs=1e-6
    )


@pytest.mark.integration
@pytest.mark.parametrize("speedup", [2.0, 40.0])
def test_speedup_scales_wall_time(make_fleet, gcs_factory, speedup):
    started = time.monotonic()
    fleet = make_fleet(1, autopilot="ardupilot", speedup=speedup, max_speed_h=10.0)
    vehicle = fleet.vehicles[0]
    gcs = gcs_factory(fleet.client_urls[0])
    gcs.heartbeat(1)
    position = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED
    assert gcs.command(1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, position, 20_000) == ACCEPTED
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 5) == ACCEPTED
    wait_until(lambda: near(vehicle.position_ned, (0, 0, -5)), 10)
    leg_s = max(4.0, speedup)  # at least 1 s of wall time
    gcs.setpoint(1, 10.0 * leg_s, 0, -5)  # at 10 m/s
    # telemetry at the physics rate, stamped by the vehicle's clock: the first step that
    # moves and the step that arrives are exact whatever the host's load
    moving = gcs.recv("LOCAL_POSITION_NED", 1, timeout=20, where=lambda m: m.x > 0)
    arrival = gcs.recv("LOCAL_POSITION_NED", 1, timeout=20, where=lambda m: m.x >= 10 * leg_s)
    wall = time.monotonic() - started
    sim = (arrival.time_boot_ms - moving.time_boot_ms) / 1000 + fleet.dt
    assert sim == pytest.approx(leg_s, abs=1.5 * fleet.dt)
    # The fleet never runs ahead of its schedule (step k at k dt / speedup wall seconds after
    # start() or later), so the arrival was sent at least its time stamp / speedup after the
    # start, whatever the load; how closely it keeps to the schedule is a benchmark figure
    # (benchmarks/mock_fleet.py), not a race here.
    assert wall >= arrival.time_boot_ms / 1000 / speedup


@pytest.mark.integration
def test_two_vehicles_one_pymavlink_socket_no_cross_talk(gcs_factory, make_fleet):
    port = free_udp_port_block(1)
    fleet = make_fleet(
        2,
        autopilot="px4",
        speedup=20.0,
        endpoints=[f"udpout:127.0.0.1:{port}"] * 2,
        params=jitter_tolerant(20.0),
    )
    gcs = gcs_factory(f"udpin:127.0.0.1:{port}")
    gcs.heartbeat(1)
    gcs.heartbeat(2)
    one, two = fleet.vehicles
    assert gcs.command(2, ARM, 1) == ACCEPTED
    assert two.armed and not one.armed
    assert gcs.command(1, ARM, 1) == ACCEPTED
    targets = {1: (5.0, 5.0, -5.0), 2: (-8.0, 2.0, -9.0)}
    for sysid, target in targets.items():
        assert gcs.enter_offboard(sysid, target) == ACCEPTED

    def streamed() -> bool:
        for sysid, target in targets.items():
            gcs.setpoint(sysid, *target)
        gcs.recv("ATTITUDE", 1)
        return near(one.position_ned, targets[1]) and near(two.position_ned, targets[2])

    wait_until(streamed, 10)
    gcs.drain()
    assert gcs.local_position(2) == pytest.approx(targets[2], abs=0.05)
    assert gcs.local_position(1) == pytest.approx(targets[1], abs=0.05)
    assert one.counters["ignored_target"] > 10 and two.counters["ignored_target"] > 10
    # Each reports in its own frame; vehicle 2's home is 5 m east of vehicle 1's.
    n, e, d = targets[2]
    assert one.home.to_local(*two.global_position) == pytest.approx((n, e + 5.0, d), abs=1e-3)


def test_cli_bad_arguments_exit_2_with_one_sentence():
    for args in (
        ["--count", "x"],
        ["--home", "1,2"],
        ["--out", "serial:/dev/tty"],
        ["--count", "2", "--out", "udpout:a:1", "--out", "udpout:a:2", "--out", "udpout:a:3"],
        ["--position-delay", "-1"],
    ):
        result = subprocess.run([str(CLI), *args], capture_output=True, text=True, timeout=30)
        assert result.returncode == 2, args
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("coopnav-mock: ") and lines[0].endswith(".")


@pytest.mark.integration
def test_cli_runs_until_ctrl_c(gcs_factory):
    port = free_udp_port_block(2)
    args = ["--count", "2", "--autopilot", "ardupilot", "--speedup", "5"]
    args += ["--out", f"udpout:127.0.0.1:{port}", "--deny", str(ARM), "--no-heartbeat", "1"]
    args += ["--position-delay", "600"]  # simulated s: longer than this test
    proc = subprocess.Popen(
        [str(CLI), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        lines = [proc.stdout.readline() for _ in range(3)]
        assert f"pymavlink udpin:127.0.0.1:{port + 1}" in lines[2]
        second = gcs_factory(f"udpin:127.0.0.1:{port + 1}")
        assert second.heartbeat(2).autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
        assert second.command(2, ARM, 1) == mavlink.MAV_RESULT_DENIED  # --deny 400
        first = gcs_factory(f"udpin:127.0.0.1:{port}")
        kinds = {first.recv("ATTITUDE", 1).get_type()}
        kinds |= {first.conn.recv_match(blocking=True, timeout=1).get_type() for _ in range(100)}
        assert "HEARTBEAT" not in kinds  # --no-heartbeat 1
        assert (
            "LOCAL_POSITION_NED" not in kinds
        )  # --position-delay (ArduPilot sends (0, 0) globals)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0  # a bound, not a race: a loaded host is slow to stop
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
        proc.stdout.close()
        proc.stderr.close()


@pytest.mark.integration
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_cli_stops_cleanly_on_a_signal_even_started_with_sigint_ignored(signum):
    # A background job of a non-interactive shell inherits SIGINT ignored.
    port = free_udp_port_block(1)
    args = ["--count", "1", "--out", f"udpout:127.0.0.1:{port}"]
    proc = subprocess.Popen(
        [str(CLI), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    try:
        # The whole banner first: communicate() reads the pipe itself, so a line that came
        # after the ones read here (on a busy machine, the loopback note) would be in `out`.
        banner = [proc.stdout.readline() for _ in range(3)]
        assert "pymavlink" in banner[1] and banner[2].startswith(LOOPBACK_NOTE)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=10)
        assert proc.returncode == 0, err
        name = signal.Signals(signum).name
        assert out.splitlines() == [
            f"coopnav-mock: {name}: stopping the vehicles.",
            "coopnav-mock: stopped.",
        ]
        assert err == ""
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=5)
