"""HIGHRES_IMU on request and PREFLIGHT_CALIBRATION, over pymavlink and MAVSDK 4."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Awaitable, Callable
from typing import Any

import pytest
from mavsdk.asyncio.plugins.calibration import CalibrationAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.calibration import CalibrationError, CalibrationResult
from mockgcs import wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from test_mock_commands import _airborne
from test_mock_mavsdk import first, first_vehicle, until

from mock_vehicles.telemetry import EARTH_FIELD_NED_GA, ONE_G, isa_pressure_pa

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
HIGHRES = mavlink.MAVLINK_MSG_ID_HIGHRES_IMU
CALIBRATE = mavlink.MAV_CMD_PREFLIGHT_CALIBRATION


def _text_then_ack(gcs, *params: float) -> tuple[str, int]:
    """PREFLIGHT_CALIBRATION answered at once: the STATUSTEXT sent before the ACK, the result."""
    gcs.mav.command_long_send(1, 1, CALIBRATE, 0, *params, *[0.0] * (7 - len(params)))
    chunks = [gcs.recv("STATUSTEXT", 1)]
    while chunks[-1].id and len(chunks[-1].text) == 50:  # chunked: the last one is shorter
        chunks.append(gcs.recv("STATUSTEXT", 1))
    text = "".join(chunk.text for chunk in chunks)
    return text, gcs.recv("COMMAND_ACK", 1, where=gcs.acks(CALIBRATE)).result


def _interval_us(gcs, msg_id: int) -> int:
    assert gcs.command(1, mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, msg_id) == ACCEPTED
    return gcs.recv("MESSAGE_INTERVAL", 1, where=lambda m: m.message_id == msg_id).interval_us


@pytest.mark.parametrize(("autopilot", "pa_per_unit"), [("px4", 1.0), ("ardupilot", 100.0)])
def test_highres_imu_on_request_tracks_altitude_acceleration_and_turn(
    one_vehicle, autopilot, pa_per_unit
):
    _, vehicle, gcs = one_vehicle(autopilot=autopilot, speedup=5.0, accel_m_s2=2.0)
    assert _interval_us(gcs, HIGHRES) == -1  # neither firmware streams it unasked
    assert gcs.command(1, mavlink.MAV_CMD_REQUEST_MESSAGE, HIGHRES) == ACCEPTED
    ground = gcs.recv("HIGHRES_IMU", 1)
    assert (ground.xacc, ground.yacc, ground.zacc) == pytest.approx((0, 0, -ONE_G))
    assert (ground.xmag, ground.ymag, ground.zmag) == pytest.approx(EARTH_FIELD_NED_GA)
    assert ground.abs_pressure == pytest.approx(isa_pressure_pa(vehicle.home.alt) / pa_per_unit)
    assert ground.pressure_alt == pytest.approx(vehicle.home.alt)
    assert ground.temperature == pytest.approx(15.0 - 0.0065 * vehicle.home.alt)

    assert gcs.command(1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, HIGHRES, 20_000) == ACCEPTED
    assert _interval_us(gcs, HIGHRES) == 20_000
    if autopilot == "ardupilot":
        assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    offset = vehicle.home.alt if autopilot == "px4" else 0.0  # PX4 reads param7 as AMSL
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 10 + offset) == ACCEPTED
    speeding_up = gcs.recv("HIGHRES_IMU", 1, where=lambda m: m.zacc < -ONE_G - 0.1)
    assert speeding_up.zacc == pytest.approx(-ONE_G - 2.0)  # 2 m/s^2 upward
    braking = gcs.recv("HIGHRES_IMU", 1, where=lambda m: m.zacc > -ONE_G + 0.1)
    assert braking.zacc <= -ONE_G + 2.0 + 1e-4  # slowing the climb, at most at 2 m/s^2
    wait_until(
        lambda: (
            vehicle.velocity_ned == (0, 0, 0)
            and vehicle.position_ned[2] == pytest.approx(-10.0, abs=1e-3)
        ),
        20,
    )
    now_us = (vehicle.sim_time + 0.05) * 1e6  # a step after it stopped
    top = gcs.recv("HIGHRES_IMU", 1, where=lambda m: m.time_usec >= now_us)  # not a queued one
    amsl = vehicle.global_position[2]
    assert top.pressure_alt == pytest.approx(amsl) and amsl == pytest.approx(vehicle.home.alt + 10)
    assert top.abs_pressure == pytest.approx(isa_pressure_pa(amsl) / pa_per_unit)
    assert ground.abs_pressure - top.abs_pressure == pytest.approx(115 / pa_per_unit, rel=0.05)
    if autopilot == "ardupilot":  # since the ground, hPa
        assert top.diff_pressure == pytest.approx(top.abs_pressure - ground.abs_pressure, abs=1e-3)
    assert top.fields_updated == (0x1FFF if autopilot == "ardupilot" else 0x1BFF)
    assert (top.zacc, top.zgyro) == pytest.approx((-ONE_G, 0.0))  # hovering: unaccelerated

    if autopilot == "ardupilot":  # GUIDED: turn at 0.5 rad/s (yaw ignored, yaw rate not)
        gcs.mav.set_position_target_local_ned_send(
            0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0x05C7, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.5
        )
        turning = gcs.recv("HIGHRES_IMU", 1, where=lambda m: m.zgyro > 0)
        assert turning.zgyro == pytest.approx(0.5)
        # The field turns in the body frame: past 90 deg its forward part points backwards.
        turned = gcs.recv("HIGHRES_IMU", 1, where=lambda m: m.xmag < 0)
        north, east, down = EARTH_FIELD_NED_GA
        assert math.hypot(turned.xmag, turned.ymag) == pytest.approx(math.hypot(north, east))
        assert turned.zmag == pytest.approx(down)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_mavsdk_streams_the_imu(make_fleet, autopilot):
    fleet = make_fleet(1, autopilot=autopilot, speedup=2.0)

    async def run() -> None:
        async with first_vehicle(fleet) as system:
            telemetry = TelemetryAsync(system)
            await telemetry.set_rate_imu(200.0)  # the official example's rate; DENIED before
            imus = telemetry.subscribe_imu()
            one = await first(imus, lambda _i: True, 5)
            later = await first(imus, lambda i: i.timestamp_us > one.timestamp_us, 5)
            accel = later.acceleration_frd
            assert (accel.forward_m_s2, accel.right_m_s2, accel.down_m_s2) == pytest.approx(
                (0, 0, -ONE_G), abs=1e-5
            )
            assert later.magnetic_field_frd.down_gauss == pytest.approx(EARTH_FIELD_NED_GA[2])

    asyncio.run(run())


async def _progress(stream) -> tuple[list[float], list[str]]:
    """Run a MAVSDK calibration to its SUCCESS: the progress values and instructions seen."""
    progress: list[float] = []
    texts: list[str] = []
    async with asyncio.timeout(30):
        async for result, data in stream:
            if data.has_progress:
                progress.append(data.progress)
            if data.has_status_text:
                texts.append(data.status_text)
            last = result
    assert last == CalibrationResult.SUCCESS
    return progress, texts


def _after_a_gyro_calibration(
    make_fleet, speedup: float, then: Callable[[CalibrationAsync, Any], Awaitable[None]]
) -> None:
    """Calibrate a PX4 mock's gyro over MAVSDK (its progress checked), then
    `await then(calibration, vehicle)` on the same connection."""
    fleet = make_fleet(1, autopilot="px4", speedup=speedup)

    async def run() -> None:
        async with first_vehicle(fleet) as system:
            calibration = CalibrationAsync(system)
            progress, _ = await _progress(calibration.calibrate_gyro())
            assert progress == pytest.approx([0.0, *(k / 10 for k in range(11))])  # started, 0-100
            await then(calibration, fleet.vehicles[0])

    asyncio.run(run())


def test_px4_is_busy_just_after_a_calibration_over_mavsdk(make_fleet):
    # PX4's worker stays busy 0.6 s of vehicle time after a calibration ends, and MAVSDK must
    # ask again within it. At speedup 1 that window is 0.6 s of wall time too, the clock on
    # which MAVSDK answers (at speedup 20 it was 30 ms, which a busy machine overruns).
    async def again(calibration: CalibrationAsync, vehicle: Any) -> None:
        with pytest.raises(CalibrationError) as busy:  # commander's worker still busy
            async for _ in calibration.calibrate_accelerometer():
                pass
        assert busy.value.result == CalibrationResult.COMMAND_DENIED
        await until(lambda: not vehicle.calibrating, 5)

    _after_a_gyro_calibration(make_fleet, 1.0, again)


def test_px4_calibrations_over_mavsdk(make_fleet):
    async def the_others(calibration: CalibrationAsync, vehicle: Any) -> None:
        await until(lambda: not vehicle.calibrating, 5)
        progress, texts = await _progress(calibration.calibrate_accelerometer())
        assert progress == pytest.approx([0.0, 0.17, 0.34, 0.51, 0.68, 0.85])
        detected = [t.split()[0] for t in texts if t.endswith("orientation detected")]
        assert detected == [
            s for s in ("down", "back", "front", "left", "right", "up") for _ in range(2)
        ]
        assert texts[0] == "pending: back front left right up down"
        assert "progress <102>" in texts  # PX4's 17 % x 6, beyond MAVSDK's 0-100
        await until(lambda: not vehicle.calibrating, 5)

        progress, texts = await _progress(calibration.calibrate_magnetometer())
        assert progress == sorted(progress) and progress[-1] == 1.0
        assert texts.count("Rotate vehicle") == 6
        await until(lambda: not vehicle.calibrating, 5)

        progress, _ = await _progress(calibration.calibrate_level_horizon())
        assert progress == pytest.approx([0.0, 0.0, 0.2, 0.4, 0.6, 0.8, 1.0])

    _after_a_gyro_calibration(make_fleet, 20.0, the_others)


def test_px4_calibration_refused_armed_and_cancelled(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=2.0)
    assert _text_then_ack(gcs, 0, 0, 0, 0, 0, 0, 1) == (  # ESC
        "[cal] calibration failed: Disconnect battery and try again",
        mavlink.MAV_RESULT_DENIED,
    )
    assert (
        gcs.command(1, CALIBRATE, 0, 0, 1) == mavlink.MAV_RESULT_UNSUPPORTED
    )  # baro: not modelled
    assert gcs.command(1, CALIBRATE, 0, 0, 0, 0, 1) == ACCEPTED  # accelerometer
    started = gcs.recv("STATUSTEXT", 1)
    assert started.text == "[cal] calibration started: 2 accel"
    assert gcs.command(1, CALIBRATE, 1) == mavlink.MAV_RESULT_TEMPORARILY_REJECTED  # busy
    assert gcs.command(1, CALIBRATE) == ACCEPTED  # all zeros: cancel
    texts = gcs.texts_until(lambda: not vehicle.calibrating)
    assert ("[cal] calibration cancelled", mavlink.MAV_SEVERITY_CRITICAL) in texts
    assert not any("done" in text for text, _ in texts)

    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    assert gcs.command(1, CALIBRATE, 1) == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    assert not vehicle.calibrating


def test_ardupilot_calibration_answers(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0)
    assert gcs.command(1, CALIBRATE, 1) == ACCEPTED  # gyro, done before the ACK
    assert _text_then_ack(gcs, 0, 0, 0, 0, 2) == (  # level (trim)
        "Trim OK: roll=0.00 pitch=0.00 yaw=0.00",
        ACCEPTED,
    )
    assert gcs.command(1, CALIBRATE, 0, 1) == mavlink.MAV_RESULT_UNSUPPORTED  # mag: not this way
    _airborne(gcs, vehicle, "ardupilot")
    assert _text_then_ack(gcs, 1) == ("Disarm to allow calibration", mavlink.MAV_RESULT_FAILED)
