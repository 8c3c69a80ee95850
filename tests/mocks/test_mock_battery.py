"""The mocks' battery drains with time armed, and faster the faster the vehicle flies."""

from __future__ import annotations

import pytest

from mock_vehicles.battery import ARMED_CURRENT_A, SPEED_CURRENT, Battery


def drained(load: float, armed: bool = True) -> Battery:
    b = Battery(cells=4, load=load)
    for _ in range(100):
        b.step(0.1, armed, drain_per_s=0.001, floor=0.0)
    return b


def test_a_battery_drains_with_time_and_more_at_top_speed():
    hover, fast = drained(0.0), drained(1.0)
    assert 1.0 - hover.remaining == pytest.approx(0.01)  # 10 s at 0.1 % a second
    assert 1.0 - fast.remaining == pytest.approx(0.01 * (1 + SPEED_CURRENT))
    assert fast.current_a(True) == pytest.approx(ARMED_CURRENT_A * (1 + SPEED_CURRENT))
    assert fast.consumed_mah > hover.consumed_mah


def test_a_disarmed_battery_holds_its_charge():
    assert drained(1.0, armed=False).remaining == 1.0
