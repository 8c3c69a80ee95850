"""The integrator: saturated speeds, arrival without overshoot, the ground, the geodesy."""

from __future__ import annotations

import itertools
import math
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mockgcs import near, wait_until
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles import Home, SpeedLimits
from mock_vehicles.dynamics import Wander, integrate, rotate_by_yaw
from mock_vehicles.setpoints import Setpoint

coord = st.floats(-500, 500)
point = st.tuples(coord, coord, st.floats(-200, 0))
LIMITS = SpeedLimits(horizontal=5.0, up=3.0, down=1.5)
DT = 0.02


@given(start=point, target=point)
def test_position_control_arrives_exactly_without_overshoot(start, target):
    pos, distances = start, []
    for _ in range(20000):
        vel = LIMITS.toward(pos, target, DT)
        assert math.hypot(vel[0], vel[1]) <= LIMITS.horizontal + 1e-9
        assert -LIMITS.up - 1e-9 <= vel[2] <= LIMITS.down + 1e-9
        pos = integrate(pos, vel, DT)
        distances.append(math.dist(pos, target))
        if distances[-1] < 1e-9:
            break
    assert distances[-1] < 1e-6
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(distances))


def test_velocity_saturates_and_ground_is_a_floor():
    assert LIMITS.saturate((6.0, 8.0, -10.0)) == pytest.approx((3.0, 4.0, -3.0))
    assert integrate((0.0, 0.0, -0.01), (0.0, 0.0, 1.5), DT) == (0.0, 0.0, 0.0)


def test_body_frame_rotation():
    assert rotate_by_yaw(1.0, 0.0, math.pi / 2) == pytest.approx((0.0, 1.0))
    assert rotate_by_yaw(0.0, 1.0, math.pi / 2) == pytest.approx((-1.0, 0.0))


@given(n=coord, e=coord, d=st.floats(-1000, 0))
def test_local_global_round_trip(n, e, d):
    home = Home(47.397742, 8.545594, 488.0)
    assert home.to_local(*home.to_global((n, e, d))) == pytest.approx((n, e, d), abs=1e-6)


def test_offset_home_is_that_far_away():
    home = Home(-35.363261, 149.165230, 584.0)
    other = home.offset(0.0, 5.0)
    assert home.to_local(other.lat, other.lon, other.alt) == pytest.approx((0, 5, 0), abs=1e-6)


@settings(deadline=None, max_examples=50)  # up to ~4000 steps each: no per-example deadline
@given(start=point, target=point, accel=st.floats(0.5, 8.0))
def test_accel_limited_position_control_brakes_into_the_target(start, target, accel):
    limits = SpeedLimits(horizontal=5.0, up=3.0, down=1.5, accel=accel)
    pos, vel, distances = start, (0.0, 0.0, 0.0), [math.dist(start, target)]
    for _ in range(100000):
        new = limits.accelerate(vel, limits.toward(pos, target, DT), DT)
        assert math.dist(new, vel) <= accel * DT + 1e-9
        assert math.hypot(new[0], new[1]) <= limits.horizontal + 1e-9
        assert -limits.up - 1e-9 <= new[2] <= limits.down + 1e-9
        pos, vel = integrate(pos, new, DT), new
        distances.append(math.dist(pos, target))
        if distances[-1] < 1e-9 and math.hypot(*vel) < 1e-9:
            break
    assert distances[-1] < 1e-6
    assert all(b <= a + 1e-3 for a, b in itertools.pairwise(distances))  # no real overshoot


def test_accel_limited_leg_takes_the_trapezoid_time():
    limits = SpeedLimits(horizontal=5.0, up=3.0, down=1.5, accel=2.5)
    pos, vel, steps = (0.0, 0.0, -10.0), (0.0, 0.0, 0.0), 0
    target = (20.0, 0.0, -10.0)
    while math.dist(pos, target) > 1e-6:
        vel = limits.accelerate(vel, limits.toward(pos, target, DT), DT)
        pos = integrate(pos, vel, DT)
        steps += 1
    # 2 s up to 5 m/s, 2 s cruise, 2 s braking: 20 / 5 + 5 / 2.5 = 6 s
    assert steps * DT == pytest.approx(6.0, abs=3 * DT)
    first_order = SpeedLimits(horizontal=5.0, up=3.0, down=1.5)
    assert first_order.accelerate((0.0, 0.0, 0.0), (5.0, 0.0, 0.0), DT) == (5.0, 0.0, 0.0)


def test_wander_is_bounded_slow_and_deterministic_per_seed():
    def trace(seed: int) -> list[tuple[float, float, float]]:
        wander = Wander(0.3, random.Random(seed))
        return [wander.offset(k * 0.1) for k in range(1200)]  # 120 s

    first = trace(7)
    assert first == trace(7) and first != trace(8)
    radii = [math.hypot(n, e) for n, e, _ in first]
    assert max(radii) <= 0.3 + 1e-12 and max(radii) > 0.2
    assert all(d == 0.0 for _, _, d in first)
    north = [n for n, _, _ in first]
    crossings = sum(1 for a, b in itertools.pairwise(north) if a < 0 <= b)
    assert 120 / 12 - 1 <= crossings <= 120 / 8 + 1  # one per period of 8-12 s
    assert Wander(0.0, random.Random(1)).offset(3.0) == (0.0, 0.0, 0.0)


def test_position_and_velocity_setpoint_is_feed_forward_plus_a_pull():
    limits = SpeedLimits(horizontal=5.0, up=3.0, down=1.5)
    sp = Setpoint((10.0, 0.0, -5.0), (1.0, 0.5, 0.0), None, 0.0)
    command = sp.velocity_command((8.0, 1.0, -4.0), limits, DT, (0.5, 1.0), (0.0, 0.0, 0.0))
    assert command == pytest.approx((1.0 + 0.5 * 2.0, 0.5 - 0.5 * 1.0, -1.0))
    far = sp.velocity_command((-90.0, 0.0, -5.0), limits, DT, (1.0, 1.0), (0.0, 0.0, 0.0))
    assert math.hypot(far[0], far[1]) == pytest.approx(5.0)  # saturated by the speed limit


ACCEPTED = mavlink.MAV_RESULT_ACCEPTED


def _guided_at(gcs, vehicle, altitude: float) -> None:
    """ArduPilot: LOCAL_POSITION_NED at 50 Hz, GUIDED, armed, hovering at `altitude`."""
    interval = (mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20_000)
    assert gcs.command(1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, *interval) == ACCEPTED
    assert gcs.set_mode(1, "ardupilot", "GUIDED") == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[0] * 6, altitude) == ACCEPTED
    wait_until(
        lambda: (
            near(vehicle.position_ned, (0, 0, -altitude), 1e-6)
            and vehicle.velocity_ned == (0, 0, 0)
        ),
        20,
    )


@pytest.mark.integration
@pytest.mark.timeout(60)
def test_accel_limit_over_mavlink(one_vehicle):
    fleet, vehicle, gcs = one_vehicle(
        autopilot="ardupilot", speedup=10.0, max_speed_h=5.0, accel_m_s2=2.5
    )
    _guided_at(gcs, vehicle, 5.0)
    gcs.drain()
    rest = gcs.recv("LOCAL_POSITION_NED", 1)
    gcs.setpoint(1, 20.0, 0.0, -5.0)
    moving = gcs.recv("LOCAL_POSITION_NED", 1)
    while moving.vx == 0:
        rest, moving = moving, gcs.recv("LOCAL_POSITION_NED", 1)
    trace = [rest, moving]  # the last sample at rest, then the whole leg
    while not (trace[-1].x == pytest.approx(20.0, abs=1e-6) and trace[-1].vx == 0):
        trace.append(gcs.recv("LOCAL_POSITION_NED", 1))
    for a, b in itertools.pairwise(trace):
        dt = (b.time_boot_ms - a.time_boot_ms) / 1000
        assert abs(b.vx - a.vx) <= 2.5 * dt + 1e-4  # never faster than 2.5 m/s^2
    assert max(m.vx for m in trace) == pytest.approx(5.0)
    started = moving.time_boot_ms / 1000 - moving.vx / 2.5  # constant 2.5 m/s^2 from rest
    leg = trace[-1].time_boot_ms / 1000 - started
    assert leg == pytest.approx(6.0, abs=3 * fleet.dt)  # 20 m / 5 m/s + 5 / 2.5 s


@pytest.mark.integration
@pytest.mark.timeout(60)
def test_hover_wander_over_mavlink(one_vehicle):
    _, vehicle, gcs = one_vehicle(autopilot="px4", speedup=10.0, position_noise_m=0.5, seed=3)
    assert gcs.command(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
    assert gcs.command(1, mavlink.MAV_CMD_NAV_TAKEOFF, *[math.nan] * 7) == ACCEPTED
    wait_until(lambda: vehicle.mode_name == "LOITER", 10)
    held = vehicle.mode_history[-1][0]
    samples = []
    while len(samples) < 200:  # 20 s of hover at 10 Hz
        m = gcs.recv("LOCAL_POSITION_NED", 1)
        if m.time_boot_ms / 1000 > held:
            samples.append(math.hypot(m.x, m.y))
    assert 0.3 < max(samples) <= 0.5 + 1e-6  # about the amplitude, never more


@pytest.mark.integration
@pytest.mark.timeout(60)
@pytest.mark.parametrize("mask", [0x0DC0, 0x09C0])  # ArduPilot's, PX4-style (yaw used)
def test_position_velocity_setpoint_over_mavlink(one_vehicle, mask):
    _, vehicle, gcs = one_vehicle(autopilot="ardupilot", speedup=10.0, max_speed_h=20.0)
    _guided_at(gcs, vehicle, 5.0)
    gcs.mav.set_position_target_local_ned_send(
        0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, mask, 0, 10, -5, 0, 1, 0, 0, 0, 0, 0, 0
    )
    first = gcs.recv("LOCAL_POSITION_NED", 1, where=lambda m: m.vy > 0)
    assert first.vy == pytest.approx(1.0 + 1.0 * 10.0)  # feed-forward + PSC_POSXY_P * error
    # A held target with a feed-forward: at rest where the pull cancels it, 1 m past.
    wait_until(lambda: near(vehicle.position_ned, (0, 11, -5), 1e-3), 20)
