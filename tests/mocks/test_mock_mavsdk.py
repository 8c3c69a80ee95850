"""MAVSDK-Python 4.x (mavsdk.asyncio) discovers, arms, takes off, flies offboard, by sticks and
lands mocks."""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections.abc import AsyncIterator, Callable
from typing import Any

import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.manual_control import ManualControlAsync
from mavsdk.asyncio.plugins.mission import MissionAsync
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.action import ActionError, ActionResult, OrbitYawBehavior
from mavsdk.plugins.mission import MissionItem, MissionPlan
from mavsdk.plugins.offboard import Attitude, PositionNedYaw, VelocityBodyYawspeed, VelocityNedYaw
from mavsdk.plugins.telemetry import FlightMode, LandedState
from mockgcs import near

from mock_vehicles import Faults

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]


async def first(
    stream: AsyncIterator[Any], predicate: Callable[[Any], bool], timeout: float
) -> Any:
    """First item of a MAVSDK subscription that satisfies `predicate`, within `timeout` s."""
    async with asyncio.timeout(timeout):
        async for item in stream:
            if predicate(item):
                return item
    raise AssertionError("subscription ended")


async def until(predicate: Callable[[], bool], timeout: float) -> None:
    """Await a condition on mock state with a deadline."""
    async with asyncio.timeout(timeout):
        while not predicate():
            await asyncio.sleep(0.01)


def ground_station() -> Mavsdk:
    """A MAVSDK instance acting as a ground station."""
    return Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))


@contextlib.asynccontextmanager
async def first_vehicle(fleet: Any) -> AsyncIterator[Any]:
    """A MAVSDK ground station connected to the fleet's first vehicle: its System."""
    async with ground_station() as mavsdk:
        await mavsdk.add_any_connection(fleet.mavsdk_urls[0])
        system = await mavsdk.first_autopilot(timeout_s=10)
        assert system is not None
        yield system


async def start_offboard(offboard: OffboardAsync, target: tuple[float, float, float]) -> None:
    """`set_position_ned(target)`, then `start()` at once, as MAVSDK's offboard example does:
    the one setpoint MAVSDK sends right away is enough for PX4 (and the mock) to enter OFFBOARD."""
    await offboard.set_position_ned(PositionNedYaw(*target, 0.0))
    await offboard.start()


async def long_offboard_leg(
    system: Any, vehicle: Any, target: tuple[float, float, float], wall_s: float
) -> None:
    """Fly offboard to `target` over more than MAVSDK's ~3 s mode check; stay active throughout."""
    offboard, telemetry = OffboardAsync(system), TelemetryAsync(system)
    await start_offboard(offboard, target)
    started = time.monotonic()
    while not near(vehicle.position_ned, target):
        assert await offboard.is_active(), "MAVSDK dropped offboard mid-flight"
        await asyncio.sleep(0.2)
    assert time.monotonic() - started > wall_s
    assert await offboard.is_active()
    assert await telemetry.flight_mode() == FlightMode.OFFBOARD


def test_px4_mission_over_mavsdk(make_fleet):
    # 2 m/s over 14 m: 7 s simulated, 3.5 s wall at speedup 2 (MAVSDK streams in wall time).
    fleet = make_fleet(
        1,
        autopilot="px4",
        speedup=2.0,
        max_speed_h=2.0,
        takeoff_alt=3.0,
        params={"MPC_LAND_SPEED": 3.0},
    )
    vehicle = fleet.vehicles[0]

    async def fly() -> None:
        async with first_vehicle(fleet) as system:
            assert await system.get_system_id() == 1
            telemetry, action = TelemetryAsync(system), ActionAsync(system)
            pos = await first(
                telemetry.subscribe_position(), lambda p: not math.isnan(p.latitude_deg), 5
            )
            assert (pos.latitude_deg, pos.longitude_deg) == pytest.approx(
                (vehicle.home.lat, vehicle.home.lon), abs=1e-6
            )
            assert await first(telemetry.subscribe_flight_mode(), bool, 5) == FlightMode.HOLD
            assert await first(telemetry.subscribe_landed_state(), bool, 5) == LandedState.ON_GROUND
            assert not await first(telemetry.subscribe_armed(), lambda _a: True, 5)

            await action.arm()
            await first(telemetry.subscribe_armed(), bool, 5)
            await action.takeoff()
            await first(telemetry.subscribe_in_air(), bool, 5)
            await until(lambda: vehicle.mode_name == "LOITER", 10)
            assert vehicle.position_ned == pytest.approx((0, 0, -3.0))  # MIS_TAKEOFF_ALT

            await long_offboard_leg(system, vehicle, (14.0, 0.0, -3.0), wall_s=3.0)
            await action.land()
            await first(
                telemetry.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, 20
            )
            await first(telemetry.subscribe_armed(), lambda armed: not armed, 5)

    asyncio.run(fly())
    assert near(vehicle.position_ned, (14, 0, 0))
    assert [m for _, m in vehicle.mode_history] == [
        "LOITER",
        "TAKEOFF",
        "LOITER",
        "OFFBOARD",
        "LAND",
        "OFFBOARD",  # PX4 returns to the last mode the user chose when it disarms
    ]


def test_ardupilot_over_mavsdk(make_fleet):
    fleet = make_fleet(
        1, autopilot="ardupilot", speedup=2.0, max_speed_h=2.0, params={"LAND_SPEED": 300.0}
    )
    vehicle = fleet.vehicles[0]

    async def fly() -> None:
        async with first_vehicle(fleet) as system:
            telemetry, action = TelemetryAsync(system), ActionAsync(system)
            # STABILIZE is reported as MAVSDK's STABILIZED; GUIDED as OFFBOARD.
            assert await first(telemetry.subscribe_flight_mode(), bool, 5) == FlightMode.STABILIZED
            # takeoff_and_land reads it: RTL_ALT_M gets no answer (as from ArduPilot SITL), then
            # RTL_ALT comes as the INT32 centimetres ArduCopter declares.
            assert await action.get_return_to_launch_altitude() == pytest.approx(15.0)
            await action.arm()
            await action.takeoff()  # MAVSDK switches to GUIDED, then NAV_TAKEOFF p7 = 2 m
            await until(lambda: vehicle.position_ned[2] == pytest.approx(-2.0), 10)
            assert vehicle.mode_name == "GUIDED"
            await long_offboard_leg(system, vehicle, (0.0, 14.0, -4.0), wall_s=3.0)
            await OffboardAsync(system).stop()  # MAVSDK 4.1 sends BRAKE
            await until(lambda: vehicle.mode_name == "BRAKE", 5)
            await action.land()
            await first(telemetry.subscribe_armed(), lambda armed: not armed, 20)

    asyncio.run(fly())
    assert near(vehicle.position_ned, (0, 14, 0))
    assert vehicle.mode_name == "LAND"


def test_px4_position_delay_over_mavsdk(make_fleet):
    # MAVSDK reads the mock's SYS_STATUS and HOME_POSITION as a booting PX4's: no position.
    delay = 25.0  # simulated: 5 s of wall time at speedup 5, room for a slow MAVSDK start
    fleet = make_fleet(1, autopilot="px4", speedup=5.0, faults=Faults(position_delay_s=delay))
    vehicle = fleet.vehicles[0]

    async def check() -> None:
        async with first_vehicle(fleet) as system:
            telemetry, action = TelemetryAsync(system), ActionAsync(system)
            # Gyro healthy means the health comes from a SYS_STATUS, not MAVSDK's defaults.
            booting = await first(
                telemetry.subscribe_health(), lambda h: h.is_gyrometer_calibration_ok, 5
            )
            assert not booting.is_local_position_ok and not booting.is_global_position_ok
            assert not booting.is_home_position_ok and not booting.is_armable
            with pytest.raises(ActionError) as refused:
                await action.arm()  # PX4's TEMPORARILY_REJECTED is MAVSDK's COMMAND_DENIED
            assert refused.value.result == ActionResult.COMMAND_DENIED
            assert vehicle.sim_time < delay and not vehicle.armed
            ready = await first(
                telemetry.subscribe_health(),
                lambda h: h.is_local_position_ok and h.is_home_position_ok and h.is_armable,
                15,
            )
            assert ready.is_global_position_ok and vehicle.sim_time >= delay
            await action.arm()
            assert vehicle.armed

    asyncio.run(check())


def test_two_vehicles_one_mavsdk(make_fleet):
    # Two offboard streams from one MAVSDK on a loaded 2-core host: a 1 s (wall) offboard-loss
    # timeout keeps scheduling jitter from ending offboard; cross-talk is what is tested here.
    params = {"MPC_LAND_SPEED": 3.0, "COM_OF_LOSS_T": 3.0}
    fleet = make_fleet(2, autopilot="px4", speedup=3.0, params=params)
    targets = {1: (8.0, 3.0, -4.0), 2: (-5.0, -6.0, -7.0)}

    async def fly() -> None:
        async with ground_station() as mavsdk:
            for url in fleet.mavsdk_urls:
                await mavsdk.add_any_connection(url)
            systems: dict[int, Any] = {}
            async with asyncio.timeout(10):
                while len(systems) < 2:
                    for system in await mavsdk.get_systems():
                        if await system.has_autopilot():
                            systems[await system.get_system_id()] = system
                    await asyncio.sleep(0.05)

            async def mission(sysid: int) -> None:
                system, vehicle = systems[sysid], fleet.vehicles[sysid - 1]
                action, offboard = ActionAsync(system), OffboardAsync(system)
                await action.arm()
                await start_offboard(offboard, targets[sysid])
                await until(lambda: near(vehicle.position_ned, targets[sysid]), 15)
                await action.land()
                await until(lambda: not vehicle.armed, 30)

            await asyncio.gather(mission(1), mission(2))

    asyncio.run(fly())
    for v in fleet.vehicles:
        assert near(v.position_ned, (*targets[v.sysid][:2], 0.0))
        assert [m for _, m in v.mode_history] == ["LOITER", "OFFBOARD", "LAND", "OFFBOARD"]


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_goto_location_over_mavsdk(make_fleet, autopilot):
    # As MAVSDK's goto example: arm, take off, goto_location (DO_REPOSITION), then land.
    fleet = make_fleet(1, autopilot=autopilot, speedup=5.0, max_speed_h=5.0)
    target_ned = (15.0, -10.0, -6.0)
    lat, lon, alt = fleet.vehicles[0].home.to_global(target_ned)

    async def program(system: Any, vehicle: Any) -> None:
        await ActionAsync(system).goto_location(lat, lon, alt, 0.0)
        await until(lambda: near(vehicle.position_ned, target_ned, 0.05), 20)

    vehicle = _fly(fleet, program, take_off=True)
    assert near(vehicle.position_ned, (*target_ned[:2], 0.0), 0.05)
    goto_mode = "LOITER" if autopilot == "px4" else "GUIDED"
    assert goto_mode in [m for _, m in vehicle.mode_history]


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_mission_upload_and_fly_over_mavsdk(make_fleet, autopilot):
    # As MAVSDK's mission example: upload a plan, arm, start, follow the progress to the end.
    params = {"px4": {"MPC_LAND_SPEED": 3.0}, "ardupilot": {"LAND_SPEED": 300}}[autopilot]
    fleet = make_fleet(1, autopilot=autopilot, speedup=5.0, max_speed_h=5.0, params=params)
    vehicle = fleet.vehicles[0]
    points = [(10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
    # MAVSDK 4.1 sends ArduPilot no home item, and ArduPilot (like the mock) takes item 0 as
    # home: lead with a placeholder at home. A speed adds a DO_CHANGE_SPEED after each item,
    # which ArduPilot never reports reached, so MAVSDK would never see the end: none there.
    speed = 5.0 if autopilot == "px4" else math.nan
    if autopilot == "ardupilot":
        points.insert(0, (0.0, 0.0))
    items = []
    for north, east in points:
        lat, lon, _ = vehicle.home.to_global((north, east, 0.0))
        items.append(
            MissionItem(
                lat,
                lon,
                5.0,
                speed,
                True,
                math.nan,
                math.nan,
                MissionItem.CameraAction.NONE,
                math.nan,
                math.nan,
                1.0,
                math.nan,
                math.nan,
                MissionItem.VehicleAction.NONE,
            )
        )

    async def fly() -> None:
        async with first_vehicle(fleet) as system:
            mission, action = MissionAsync(system), ActionAsync(system)
            await mission.upload_mission(MissionPlan(items))
            if autopilot == "px4":
                back = await mission.download_mission()
                assert len(back.mission_items) == len(points)
                assert back.mission_items[1].latitude_deg == pytest.approx(items[1].latitude_deg)
            else:  # MAVSDK 4.1's Mission plugin rejects ArduPilot's home item (frame GLOBAL)
                raw = await MissionRawAsync(system).download_mission()
                home, *rest = raw
                assert (home.seq, home.frame, home.x) == (0, 0, round(vehicle.home.lat * 1e7))
                assert [i.x for i in rest] == [round(i.latitude_deg * 1e7) for i in items[1:]]
            await action.arm()
            if autopilot == "ardupilot":  # AUTO needs a take-off item on the ground: GUIDED
                await action.takeoff()
                await until(lambda: vehicle.position_ned[2] < -1.5, 10)
            await mission.start_mission()
            progress = await first(
                mission.subscribe_mission_progress(), lambda p: p.current == p.total, 60
            )
            assert progress.total == len(points)
            assert await mission.is_mission_finished()
            await action.land()
            await until(lambda: not vehicle.armed, 30)

    asyncio.run(fly())
    assert near(vehicle.position_ned, (0.0, 10.0, 0.0), 1.0)  # within the acceptance radius
    assert ("MISSION" if autopilot == "px4" else "AUTO") in [m for _, m in vehicle.mode_history]


def _fly(fleet: Any, program: Callable[..., Any], take_off: bool) -> Any:
    """Connect to the fleet's first vehicle, arm, take off if `take_off` (MAVSDK: 2 m; on
    ArduPilot GUIDED first), `await program(system, vehicle)`, land and wait for the disarm;
    the vehicle."""
    vehicle = fleet.vehicles[0]

    async def fly() -> None:
        async with first_vehicle(fleet) as system:
            action = ActionAsync(system)
            await action.arm()
            if take_off:
                await action.takeoff()
                await until(lambda: vehicle.position_ned[2] < -1.9, 10)
            await program(system, vehicle)
            await action.land()
            await until(lambda: not vehicle.armed, 30)

    asyncio.run(fly())
    return vehicle


def _offboard_fleet(make_fleet: Any, autopilot: str) -> Any:
    """One vehicle at speedup 2 for an offboard program; PX4's offboard-loss timeout at 3 s
    (1.5 s of wall time: MAVSDK's 20 Hz stream may pause on a loaded host, this is not about
    the failsafe)."""
    params = {"COM_OF_LOSS_T": 3.0} if autopilot == "px4" else {}
    return make_fleet(1, autopilot=autopilot, speedup=2.0, params=params)


def _moving(vehicle: Any, velocity: tuple[float, float, float], tol: float = 0.05) -> bool:
    return near(vehicle.velocity_ned, velocity, tol)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_offboard_velocity_over_mavsdk(make_fleet, autopilot):
    # As offboard_velocity_body, offboard_velocity_ned and offboard_position_velocity_ned:
    # body velocities with a yaw rate, NED velocities with a yaw, position + feed-forward.
    # (ArduPilot's GUIDED takes no velocity or attitude target on the ground: it takes off)
    async def program(system: Any, vehicle: Any) -> None:
        offboard = OffboardAsync(system)
        await offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0))
        await offboard.start()
        await offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, -1.0, 60.0))
        await until(lambda: vehicle.position_ned[2] < -4.0, 15)  # up at 1 m/s (PX4 from 0)
        assert _moving(vehicle, (0.0, 0.0, -1.0))
        assert vehicle.yaw != 0.0  # turning at 60 deg/s
        await offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0))
        await until(lambda: _moving(vehicle, (0.0, 0.0, 0.0), 1e-9), 5)
        heading = vehicle.yaw
        await offboard.set_velocity_body(VelocityBodyYawspeed(2.0, 0.0, 0.0, 0.0))
        # forward is along the heading the yaw rate left it at
        forward = (2.0 * math.cos(heading), 2.0 * math.sin(heading), 0.0)
        await until(lambda: _moving(vehicle, forward), 5)
        assert vehicle.yaw == pytest.approx(heading)

        await offboard.set_velocity_ned(VelocityNedYaw(0.0, 2.0, 0.0, 90.0))
        await until(lambda: _moving(vehicle, (0.0, 2.0, 0.0)), 5)
        assert vehicle.yaw == pytest.approx(math.pi / 2)

        n, e, _ = vehicle.position_ned
        target = (n + 6.0, e, -5.0)
        await offboard.set_position_velocity_ned(
            PositionNedYaw(*target, 0.0), VelocityNedYaw(0.0, 0.0, 0.0, 0.0)
        )
        await until(lambda: near(vehicle.position_ned, target), 20)
        assert vehicle.mode_name == ("OFFBOARD" if autopilot == "px4" else "GUIDED")

    _fly(_offboard_fleet(make_fleet, autopilot), program, autopilot == "ardupilot")


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_offboard_attitude_over_mavsdk(make_fleet, autopilot):
    # As offboard_attitude: thrust above hover climbs, a roll moves sideways (the documented
    # velocity approximation of SET_ATTITUDE_TARGET).
    async def program(system: Any, vehicle: Any) -> None:
        offboard = OffboardAsync(system)
        await offboard.set_attitude(Attitude(0.0, 0.0, 0.0, 0.5))
        await offboard.start()
        start = vehicle.position_ned
        await offboard.set_attitude(Attitude(0.0, 0.0, 0.0, 0.7))
        await until(lambda: vehicle.position_ned[2] < start[2] - 2.0, 15)
        assert _moving(vehicle, (0.0, 0.0, -1.2))  # (0.7 - 0.5) / 0.5 * 3 m/s
        await offboard.set_attitude(Attitude(30.0, 0.0, 0.0, 0.5))
        right = 9.81 * math.tan(math.radians(30.0))
        await until(lambda: _moving(vehicle, (0.0, right, 0.0)), 5)  # roll right: east
        await offboard.set_attitude(Attitude(-30.0, 0.0, 0.0, 0.5))
        await until(lambda: _moving(vehicle, (0.0, -right, 0.0)), 5)
        await offboard.set_attitude(Attitude(0.0, -10.0, 90.0, 0.5))  # nose down, facing east
        forward = 9.81 * math.tan(math.radians(10.0))
        await until(lambda: _moving(vehicle, (0.0, forward, 0.0)), 5)
        assert vehicle.yaw == pytest.approx(math.pi / 2)
        await offboard.stop()

    _fly(_offboard_fleet(make_fleet, autopilot), program, autopilot == "ardupilot")


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_do_orbit_over_mavsdk(make_fleet, autopilot):
    # As do_orbit: PX4 flies the circle; ArduCopter has no DO_ORBIT (UNSUPPORTED).
    fleet = make_fleet(1, autopilot=autopilot, speedup=5.0)
    centre = (15.0, -10.0, -8.0)
    lat, lon, alt = fleet.vehicles[0].home.to_global(centre)

    async def program(system: Any, vehicle: Any) -> None:
        action = ActionAsync(system)
        orbit = action.do_orbit(
            5.0, 2.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER, lat, lon, alt
        )
        if autopilot == "ardupilot":
            with pytest.raises(ActionError) as refused:
                await orbit
            assert refused.value.result == ActionResult.UNSUPPORTED
            return
        await orbit
        await until(lambda: vehicle.mode_name == "ORBIT", 5)

        def on_circle() -> bool:
            n, e, _ = vehicle.position_ned
            return math.hypot(n - centre[0], e - centre[1]) == pytest.approx(5.0, abs=0.1)

        await until(lambda: on_circle() and vehicle.position_ned[2] == pytest.approx(-8.0), 20)
        since = vehicle.sim_time
        await until(lambda: vehicle.sim_time > since + 5.0, 10)
        assert on_circle()
        assert math.hypot(*vehicle.velocity_ned[:2]) == pytest.approx(2.0, abs=0.05)

    _fly(fleet, program, take_off=True)


@pytest.mark.parametrize(("autopilot", "mode"), [("px4", "POSCTL"), ("ardupilot", "POSHOLD")])
def test_manual_control_over_mavsdk(make_fleet, autopilot, mode):
    # As manual_control: sticks centred, start_position_control() (POSHOLD on ArduPilot), then
    # full pitch (x) flies forward (north at heading 0) until the sticks stop, then it holds.
    fleet = make_fleet(1, autopilot=autopilot, speedup=2.0)

    async def program(system: Any, vehicle: Any) -> None:
        manual = ManualControlAsync(system)
        await manual.set_manual_control_input(0.0, 0.0, 0.5, 0.0)
        await manual.start_position_control()
        assert vehicle.mode_name == mode
        async with asyncio.timeout(20):
            while vehicle.position_ned[0] < 5.0:
                await manual.set_manual_control_input(1.0, 0.0, 0.5, 0.0)
                await asyncio.sleep(0.05)
        assert vehicle.velocity_ned[0] == pytest.approx(vehicle.params.get("manual_speed_h"))
        await until(lambda: vehicle.velocity_ned == (0.0, 0.0, 0.0), 5)  # stale sticks: hold

    _fly(fleet, program, take_off=True)
