"""The integrator: saturated speeds, arrival without overshoot, the ground, the geodesy."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mock_vehicles import Home, SpeedLimits
from mock_vehicles.dynamics import integrate, rotate_by_yaw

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
