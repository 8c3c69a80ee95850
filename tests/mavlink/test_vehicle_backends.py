"""One vehicle, both backends, both personalities: arm, take off, goto, hold, land, disarm;
DENIED surfaced as an error; telemetry keyed by system id."""

from __future__ import annotations

import pytest

from coopnav_mav.mavlink import (
    CommandError,
    CommandResult,
    LandedState,
    Ned,
    arm_when_ready,
    flavour_of,
    goto,
    make_vehicle,
    wait_landed,
)
from coopnav_mav.mavlink.flavour import Autopilot
from coopnav_mav.mavlink.guard import Fence
from coopnav_mav.mavlink.vehicle import wait_until
from mock_vehicles import Faults

pytestmark = pytest.mark.integration

# MAVSDK streams offboard setpoints at 20 Hz of wall time, so it flies slower mocks.
COMBOS = [
    ("pymavlink", "px4", 20.0),
    ("pymavlink", "ardupilot", 20.0),
    ("mavsdk", "px4", 5.0),
    ("mavsdk", "ardupilot", 5.0),
]


AREA = Fence((-50.0, 50.0), (-50.0, 50.0), (-20.0, 1.0))
"""Where the vehicles of these tests may be sent (without a fence no setpoint leaves)."""


@pytest.fixture
def vehicle_on(connect):
    """``vehicle_on(link, backend, autopilot, speedup)``: the vehicle of sysid 1 on ``link``
    with ``backend``, closed at teardown before its link (``connect`` tears down after)."""
    made = []

    def make(link, backend: str, autopilot: str, speedup: float):
        link.wait_vehicles(1, 5.0)
        made.append(
            make_vehicle(
                backend, "low", link, 1, flavour_of(Autopilot(autopilot)), time_scale=speedup
            )
        )
        made[-1].set_fence(AREA)
        return made[-1]

    yield make
    for vehicle in made:
        vehicle.close()


@pytest.mark.timeout(60)
@pytest.mark.parametrize(("backend", "autopilot", "speedup"), COMBOS)
def test_fly_a_square_and_land(connect, vehicle_on, backend, autopilot, speedup):
    fleet, link = connect(autopilot=autopilot, speedup=speedup, max_speed_h=4.0)
    mock = fleet.vehicles[0]
    v = vehicle_on(link, backend, autopilot, speedup)
    arm_when_ready(v, 10.0)
    assert v.telemetry().armed and mock.armed
    v.takeoff(3.0)
    assert wait_until(lambda: abs(mock.position_ned[2] + 3.0) < 0.3, 10.0)
    # The mock's own altitude is current; the backend's mode is its last heartbeat's, which
    # on a busy machine may have left before the mode change.
    assert wait_until(lambda: v.telemetry().mode == v.flavour.setpoint_mode, 5.0)
    for target in (Ned(4.0, 0.0, -3.0), Ned(4.0, 4.0, -3.0), Ned(0.0, 4.0, -3.0)):
        goto(v, target, 0.3, 10.0)
        n, e, d = mock.position_ned
        assert Ned(n, e, d).distance(target) < 0.35
    v.hold()
    v.land()
    assert wait_landed(v, 20.0)
    assert wait_until(lambda: not mock.armed, 5.0) and mock.landed
    # the backend's landed state follows with the next EXTENDED_SYS_STATE
    assert wait_until(
        lambda: v.telemetry().landed in (LandedState.ON_GROUND, LandedState.UNKNOWN), 10.0
    )


@pytest.mark.timeout(60)
@pytest.mark.parametrize("backend", ["pymavlink", "mavsdk"])
def test_denied_arm_is_surfaced(connect, vehicle_on, backend):
    _, link = connect(speedup=5.0, faults=Faults(deny_commands={400}))
    v = vehicle_on(link, backend, "px4", 5.0)
    with pytest.raises(
        CommandError,
        match=r"low vehicle \(sysid 1, .*\) refused to arm: "
        r"DENIED",
    ) as caught:
        arm_when_ready(v, 5.0)
    assert caught.value.result is CommandResult.DENIED


@pytest.mark.timeout(30)
def test_arming_retries_with_back_off_until_the_vehicle_answers(connect, vehicle_on):
    fleet, link = connect(speedup=5.0)
    v = vehicle_on(link, "pymavlink", "px4", 5.0)
    mock = fleet.vehicles[0]
    mock.faults.loss_in = 1.0  # deaf through the first arm command and all its sends
    armed_before_heal: list[bool] = []

    def heal() -> None:  # polled during the back-off, so only once the first arm timed out
        if not armed_before_heal:
            armed_before_heal.append(mock.armed)
            mock.faults.loss_in = 0.0

    arm_when_ready(v, 10.0, on_poll=heal)
    assert armed_before_heal == [False]  # the first command went unanswered ...
    assert mock.armed  # ... and the retry after the back-off armed


@pytest.mark.timeout(30)
def test_link_alive_follows_the_heartbeat(connect, vehicle_on):
    fleet, link = connect(speedup=20.0)
    v = vehicle_on(link, "pymavlink", "px4", 20.0)
    # generous bounds: each wait ends as soon as it holds, so only a failure waits them out
    assert wait_until(lambda: v.telemetry().alive, 10.0)
    fleet.vehicles[0].faults.no_heartbeat = True
    assert wait_until(lambda: not v.telemetry().alive, 10.0)
    fleet.vehicles[0].faults.no_heartbeat = False
    assert wait_until(lambda: v.telemetry().alive, 10.0)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("backend", ["pymavlink", "mavsdk"])
def test_px4_refusing_to_arm_in_offboard_is_temporarily_rejected_on_both_backends(
    connect, vehicle_on, backend
):
    # PX4 after a landing: disarmed in OFFBOARD with no setpoints streaming. MAVSDK 4 calls
    # the answer COMMAND_DENIED; the vehicle's own ACK says TEMPORARILY_REJECTED.
    fleet, link = connect(autopilot="px4", speedup=5.0)
    v = vehicle_on(link, backend, "px4", 5.0)
    v.set_mode("OFFBOARD")
    assert wait_until(lambda: fleet.vehicles[0].mode_name == "OFFBOARD", 5.0)
    assert v.arm() is CommandResult.TEMPORARILY_REJECTED
    assert not fleet.vehicles[0].armed
    arm_when_ready(v, 10.0)  # out of OFFBOARD into HOLD first, then armed
    assert fleet.vehicles[0].armed and fleet.vehicles[0].mode_name == "LOITER"
