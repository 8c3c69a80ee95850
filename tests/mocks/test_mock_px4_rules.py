"""PX4's and ArduPilot's measured rules: offboard entry, arming refusals with their texts,
auto-disarm on the ground, the mode after disarm, and PX4's doubled DO_SET_MODE ACK."""

from __future__ import annotations

import math

import pytest
from mockgcs import GCS_SYSID, PX4_MODES, near, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
SET_MODE = mavlink.MAV_CMD_DO_SET_MODE
FLAG = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
OFFBOARD_CUSTOM_MODE = 0x00060000
HEALTH_TEXT = "Arming denied: Resolve system health failures first"


def command_with_texts(gcs, sysid: int, command: int, *params: float) -> tuple[int, list[str]]:
    """Send COMMAND_LONG; its MAV_RESULT and the STATUSTEXTs the vehicle sent before the ACK,
    long ones reassembled from their chunks (same id, chunk_seq 0, 1, ...)."""
    gcs.mav.command_long_send(sysid, 1, command, 0, *params, *([0.0] * (7 - len(params))))
    chunks: dict[int, list[tuple[int, str]]] = {}

    def answered() -> bool:
        msg = gcs.conn.recv_match(type=["STATUSTEXT", "COMMAND_ACK"], blocking=True, timeout=0.05)
        if msg is None or msg.get_srcSystem() != sysid:
            return False
        if msg.get_type() == "STATUSTEXT":
            key = msg.id or -len(chunks) - 1  # id 0: a text of its own
            chunks.setdefault(key, []).append((msg.chunk_seq, msg.text))
            return False
        return msg.command == command and msg.target_system == GCS_SYSID and msg

    result = wait_until(answered, 5).result
    return result, ["".join(text for _, text in sorted(parts)) for parts in chunks.values()]


def idle(gcs, vehicle, seconds: float) -> None:
    """Let `seconds` of simulated time pass from now (after everything already sent), reading
    what arrives meanwhile: a socket left full drops the answer to the next command."""
    since = vehicle.sim_time
    wait_until(lambda: gcs.drain() or vehicle.sim_time >= since + seconds, 10)


def test_px4_offboard_entry_and_arming_rules(one_vehicle):
    # Speedup 2: COM_OF_LOSS_T (1 s simulated) is 0.5 s of wall time for this client.
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=2.0)
    point = (0.0, 0.0, -3.0)

    assert gcs.set_mode(1, "px4", "OFFBOARD") == ACCEPTED  # disarmed: no setpoint needed
    idle(gcs, vehicle, 1.5)  # > COM_OF_LOSS_T: no offboard-loss failsafe while disarmed
    assert vehicle.mode_name == "OFFBOARD" and not vehicle.setpoints_streaming
    assert command_with_texts(gcs, 1, ARM, 1) == (REJECTED, [HEALTH_TEXT])
    assert not vehicle.armed

    gcs.setpoint(1, *point)  # one fresh setpoint is an offboard signal
    assert command_with_texts(gcs, 1, ARM, 1) == (ACCEPTED, [])
    wait_until(lambda: gcs.setpoint(1, *point) or near(vehicle.position_ned, point), 10)

    assert gcs.set_mode(1, "px4", "LOITER") == ACCEPTED
    idle(gcs, vehicle, 1.5)
    # armed, newest setpoint too old: refused with Commander::printRejectMode's words
    refused = command_with_texts(gcs, 1, SET_MODE, FLAG, *PX4_MODES["OFFBOARD"])
    assert refused == (REJECTED, ["Switching to Offboard is currently not available"])
    assert vehicle.mode_name == "LOITER"
    gcs.setpoint(1, *point)
    assert gcs.set_mode(1, "px4", "OFFBOARD") == ACCEPTED  # armed: ONE setpoint is enough
    assert vehicle.mode_name == "OFFBOARD"


def _touchdown_s(gcs) -> float:
    """Vehicle time of the first LOCAL_POSITION_NED on the ground (streamed at 50 Hz)."""
    return gcs.recv("LOCAL_POSITION_NED", 1, 20, lambda m: m.z >= 0).time_boot_ms / 1000


@pytest.mark.parametrize("landing", ["NAV_LAND", "setpoint"])
def test_px4_disarms_after_touchdown_and_returns_to_the_user_mode(one_vehicle, landing):
    params = {"MPC_LAND_SPEED": 3.0, "COM_OF_LOSS_T": 5.0}
    fleet, vehicle, gcs = one_vehicle(autopilot="px4", speedup=5.0, params=params)
    interval = (mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20_000)
    assert gcs.command(1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, *interval) == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[math.nan] * 7) == ACCEPTED
    wait_until(lambda: vehicle.mode_name == "LOITER" and not vehicle.landed, 10)
    air = (2.0, 1.0, -2.5)
    assert gcs.enter_offboard(1, air) == ACCEPTED
    wait_until(lambda: gcs.setpoint(1, *air) or near(vehicle.position_ned, air), 10)

    if landing == "NAV_LAND":
        assert gcs.command(1, mavlink.MAV_CMD_NAV_LAND) == ACCEPTED
        touchdown = _touchdown_s(gcs)
    else:  # in OFFBOARD onto the ground: PX4's land detector disarms in any mode
        gcs.setpoint(1, *air[:2], 0.0)
        touchdown = _touchdown_s(gcs)
    wait_until(lambda: not vehicle.armed, 10)
    disarmed_at, armed = vehicle.arming_history[-1]
    assert not armed
    # COM_DISARM_LAND after the touchdown, not at once (read from the vehicle clock: no race)
    assert disarmed_at - touchdown == pytest.approx(2.0, abs=1.5 * fleet.dt)
    hb = gcs.recv("HEARTBEAT", 1, where=lambda m: not m.base_mode & 128)
    assert hb.custom_mode == OFFBOARD_CUSTOM_MODE  # the last mode the user chose
    expected = ["OFFBOARD", "LAND", "OFFBOARD"] if landing == "NAV_LAND" else ["OFFBOARD"]
    assert [m for _, m in vehicle.mode_history][-len(expected) :] == expected

    # A second mission: arming in OFFBOARD waits for the setpoints, as on real PX4.
    idle(gcs, vehicle, 5.5)  # > COM_OF_LOSS_T since the last setpoint
    assert command_with_texts(gcs, 1, ARM, 1) == (REJECTED, [HEALTH_TEXT])
    gcs.setpoint(1, *air)
    assert command_with_texts(gcs, 1, ARM, 1) == (ACCEPTED, [])


@pytest.mark.parametrize(
    ("autopilot", "param"), [("px4", "COM_DISARM_PRFLT"), ("ardupilot", "DISARM_DELAY")]
)
def test_armed_on_the_ground_without_take_off_disarms_after_the_delay(
    one_vehicle, autopilot, param
):
    fleet, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=10.0, params={param: 3})
    if autopilot == "ardupilot":
        assert gcs.set_mode(1, autopilot, "GUIDED") == ACCEPTED
    mode = vehicle.mode_name
    assert gcs.command(1, ARM, 1) == ACCEPTED
    wait_until(lambda: not vehicle.armed, 10)
    (armed_at, _), (disarmed_at, armed) = vehicle.arming_history
    assert not armed
    assert disarmed_at - armed_at == pytest.approx(3.0, abs=1.5 * fleet.dt)
    assert vehicle.mode_name == mode  # the user's mode on PX4, unchanged on ArduPilot


@pytest.mark.parametrize(
    ("autopilot", "param"), [("px4", "COM_DISARM_PRFLT"), ("ardupilot", "DISARM_DELAY")]
)
def test_a_zero_disarm_delay_disables_the_auto_disarm(one_vehicle, autopilot, param):
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=25.0, params={param: 0})
    assert gcs.command(1, ARM, 1) == ACCEPTED
    idle(gcs, vehicle, 12.0)  # longer than either default
    assert vehicle.armed and vehicle.landed


def test_ardupilot_disarms_on_touchdown_and_stays_in_land(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0, params={"LAND_SPEED": 300})
    interval = (mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20_000)
    assert gcs.command(1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, *interval) == ACCEPTED
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 3) == ACCEPTED
    wait_until(lambda: near(vehicle.position_ned, (0, 0, -3)), 10)
    assert gcs.command(1, mavlink.MAV_CMD_NAV_LAND) == ACCEPTED
    touchdown = _touchdown_s(gcs)
    wait_until(lambda: not vehicle.armed, 10)
    assert vehicle.arming_history[-1][0] == pytest.approx(touchdown, abs=1e-6)  # same step
    assert vehicle.mode_name == "LAND"


@pytest.mark.parametrize(("autopilot", "acks"), [("px4", 2), ("ardupilot", 1)])
def test_do_set_mode_ack_count(one_vehicle, autopilot, acks):
    _, _, gcs = one_vehicle(autopilot=autopilot, speedup=10.0)
    params = (FLAG, *PX4_MODES["POSCTL"]) if autopilot == "px4" else (FLAG, 16, 0)  # POSHOLD
    gcs.mav.command_long_send(1, 1, SET_MODE, 0, *params, 0, 0, 0, 0)
    results: list[int] = []
    attitudes = 0
    while attitudes < 10:  # 1 s of vehicle time after the command
        msg = gcs.recv(["COMMAND_ACK", "ATTITUDE"], 1)
        if msg.get_type() == "ATTITUDE":
            attitudes += 1
        elif msg.command == SET_MODE:
            results.append(msg.result)
    assert results == [ACCEPTED] * acks


def test_ardupilot_refused_mode_change_texts(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0)
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, ARM, 1) == ACCEPTED
    # Armed on the ground with no mission: ModeAuto::init refuses, Copter::mode_change_failed
    # says so (severity warning).
    result, texts = command_with_texts(gcs, 1, SET_MODE, FLAG, 3)
    assert (result, texts) == (
        mavlink.MAV_RESULT_FAILED,
        ["Mode change to AUTO failed: init failed"],
    )
    assert vehicle.mode_name == "GUIDED"
