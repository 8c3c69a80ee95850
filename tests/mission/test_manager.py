"""The mission manager over fake vehicles on the test's own clock: a whole mission, the
re-engagement after a failsafe, the pause on a silent vehicle, the aborts and the landing's
fallbacks, each in milliseconds of wall time, with no sockets and the same way every time."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import pytest
from fake_team import SimClock, fake_team
from flying import mission

from coopnav_mav.geometry import Ned
from coopnav_mav.grid import Coord
from coopnav_mav.logs import EventRecord, FlownStepRecord, MissionLog, Record, SummaryRecord
from coopnav_mav.mavlink.vehicle import describe, wait_until
from coopnav_mav.mission.energy import Charge, shortfall
from coopnav_mav.mission.manager import MissionAborted, MissionManager
from coopnav_mav.mission.sensor import TrueMapWindow
from coopnav_mav.mission.supervision import WALL_SLACK, FlightTime
from coopnav_mav.sim import GridMission, simulate

RULE_M = 3.0
"""The closest the vehicles may come (3-D): ``separation_m``, less than the horizontal rule."""


class Fly:
    """One mission of the fake team: ``at_step[k]`` runs after step k, ``on_event[name]``
    when the ground station logs that event (once each)."""

    def __init__(self, tmp_path: Path, config_name: str = "simple_example", **gs: object) -> None:
        self.clock = SimClock()
        self.low, self.high = fake_team(self.clock)
        self.config = mission(config_name, **gs)
        self.log = MissionLog(tmp_path / "mission.jsonl")
        self.at_step: dict[int, Callable[[], object]] = {}
        self.on_event: dict[str, Callable[[], object]] = {}
        self.log.subscribe(self._seen)
        self.sensor = TrueMapWindow()

    def _seen(self, record: Record) -> None:
        if isinstance(record, EventRecord) and record.event in self.on_event:
            self.on_event.pop(record.event)()

    def _step(self, record: FlownStepRecord) -> None:
        if (act := self.at_step.pop(record.step, None)) is not None:
            act()

    def run(self) -> tuple[SummaryRecord, list[EventRecord]]:
        """The summary, aborted or not, and every event."""
        manager = MissionManager(
            self.config, self.low, self.high, self.log, self.sensor, self._step, clock=self.clock
        )
        try:
            summary = manager.run()
        except MissionAborted as exc:
            summary = exc.summary
        finally:
            self.log.close()
        return summary, list(summary.events or ())


def named(events: list[EventRecord], name: str, vehicle: str | None = None) -> list[EventRecord]:
    return [e for e in events if e.event == name and (vehicle is None or e.vehicle == vehicle)]


def both_down_apart(summary: SummaryRecord) -> None:
    assert {r: o.state for r, o in (summary.vehicles or {}).items()} == {
        "low": "down",
        "high": "down",
    }
    assert summary.landed_apart_m is not None and summary.landed_apart_m >= 4.0
    assert summary.closest_approach_m is not None and summary.closest_approach_m >= RULE_M


def test_a_whole_mission_flies_the_simulated_path_and_lands_both_apart(tmp_path):
    fly = Fly(tmp_path)
    summary, events = fly.run()
    assert summary.status == "reached"
    assert summary.path == simulate(fly.config).path  # flown = simulated, step for step
    both_down_apart(summary)
    takeoffs = [e.vehicle for e in named(events, "takeoff")]
    assert takeoffs == ["high", "low"]  # the high one first, clear of the low one
    landed = [e.vehicle for e in named(events, "landed")]
    assert landed == ["low", "high"]
    assert summary.phases is not None and summary.phases.steps_s > 0  # on the anchor's clock


def test_a_failsafe_mode_change_is_switched_back_and_the_mission_goes_on(tmp_path):
    fly = Fly(tmp_path)
    fly.at_step[2] = lambda: setattr(fly.high, "mode", "AUTO.LOITER")
    summary, events = fly.run()
    assert summary.status == "reached"
    [failsafe] = named(events, "failsafe", "high")
    assert failsafe.detail == {"mode": "AUTO.LOITER", "reengage": 1}
    assert named(events, "reengaged", "high")
    both_down_apart(summary)


def test_a_vehicle_that_keeps_leaving_the_setpoint_mode_aborts_and_both_land(tmp_path):
    fly = Fly(tmp_path, reengage_attempts=1)

    def failsafe() -> None:
        fly.high.mode = "AUTO.LOITER"
        fly.on_event["reengaged"] = failsafe  # and again, every time it is switched back

    fly.at_step[2] = failsafe
    summary, events = fly.run()
    assert summary.status == "aborted"
    assert summary.reason == f"{describe(fly.high)} left OFFBOARD for AUTO.LOITER 2 times"
    assert len(named(events, "failsafe", "high")) == 2
    both_down_apart(summary)


def test_a_short_silence_holds_the_other_vehicle_until_it_is_back(tmp_path):
    fly = Fly(tmp_path)
    held: dict[str, object] = {}

    def silence() -> None:
        fly.low.silent = True
        fly.clock.after(0.5, lambda: held.setdefault("lost", fly.high.position))
        fly.clock.after(2.0, lambda: held.setdefault("back", fly.high.position))
        fly.clock.after(2.0, lambda: setattr(fly.low, "silent", False))

    fly.at_step[2] = silence
    summary, events = fly.run()
    assert summary.status == "reached"
    assert [e.event for e in events if e.vehicle == "low" and "heartbeat" in e.event] == [
        "heartbeat_lost",
        "heartbeat_back",
    ]
    assert held["lost"] == held["back"]  # the high vehicle held where it was
    both_down_apart(summary)


def test_a_silence_past_the_grace_period_aborts_and_lands_both_once_it_is_back(tmp_path):
    fly = Fly(tmp_path)
    grace = fly.config.ground_station.link_grace_s

    def silence() -> None:
        fly.low.silent = True
        fly.clock.after(grace + 3.0, lambda: setattr(fly.low, "silent", False))

    fly.at_step[2] = silence
    summary, events = fly.run()
    assert summary.status == "aborted"
    assert summary.reason == (
        f"lost the {describe(fly.low)} for longer than the {grace:g} s grace period (no heartbeat)"
    )
    assert named(events, "abort")[0].detail["action"] == "land"
    both_down_apart(summary)


def test_a_denied_arm_aborts_with_nothing_in_the_air(tmp_path):
    fly = Fly(tmp_path)
    fly.high.refuses.add("arm")
    summary, events = fly.run()
    assert summary.status == "aborted"
    assert "arm" in (summary.reason or "")
    assert not fly.low.armed and not fly.high.armed
    assert fly.low.commands == [] and "takeoff" not in fly.high.commands
    assert named(events, "takeoff") == []


class BrokenSensor(TrueMapWindow):
    """A sensor with a bug at its third look."""

    def __init__(self) -> None:
        self.looks = 0

    def observe(self, mission: GridMission, high_cell: Coord) -> int:
        self.looks += 1
        if self.looks == 3:
            raise ZeroDivisionError("a bug in the sensor")
        return super().observe(mission, high_cell)


def test_a_bug_in_the_step_cycle_keeps_its_traceback_and_both_land(tmp_path):
    fly = Fly(tmp_path)
    fly.sensor = BrokenSensor()
    summary, events = fly.run()
    assert summary.reason == "internal error: ZeroDivisionError: a bug in the sensor"
    [abort] = named(events, "abort")
    assert "in observe" in abort.detail["traceback"]
    assert "ZeroDivisionError" in abort.detail["traceback"]
    both_down_apart(summary)


def test_a_refused_land_comes_down_on_the_setpoint_and_is_disarmed_there(tmp_path):
    fly = Fly(tmp_path)
    fly.low.refuses.add("land")
    summary, events = fly.run()
    assert summary.status == "reached"
    low = [e.event for e in events if e.vehicle == "low"]
    assert low.index("refused") < low.index("descend") < low.index("disarm")
    both_down_apart(summary)


def test_a_bug_in_the_landing_falls_back_to_landing_each_vehicle_where_it_stays_apart(tmp_path):
    fly = Fly(tmp_path)
    # once the low vehicle was told to land, one read of the high one's telemetry raises
    fly.on_event["land"] = lambda: setattr(fly.high, "broken_reads", 1)
    summary, events = fly.run()
    [failed] = named(events, "landing_failed")
    assert failed.detail["reason"].startswith("internal error: RuntimeError(")
    # stacked over the low one, the high one went home at its altitude before coming down
    assert [e.detail["to"][1] for e in named(events, "goto", "high")][-1] == pytest.approx(6.0)
    assert summary.status == "reached"
    both_down_apart(summary)


def test_vehicles_parked_too_close_are_refused_before_arming(tmp_path):
    fly = Fly(tmp_path)
    fly.high.position = Ned(0.0, 2.0, 0.0)
    summary, _ = fly.run()
    assert summary.reason == (
        "the high vehicle stands 2.0 m from the low one, closer than [ground_station] "
        "horizontal_separation_m 4 m: it would climb out over it; park them farther apart"
    )
    assert not fly.low.armed and not fly.high.armed


@pytest.mark.parametrize("action", ["land", "rtl"])
def test_either_end_action_brings_both_down_apart_never_by_rtl(tmp_path, action):
    fly = Fly(tmp_path)
    fly.config = fly.config.replace(end_action=action)
    summary, _ = fly.run()
    assert summary.status == "reached"
    both_down_apart(summary)
    if action == "rtl":  # each landed where it took off
        assert fly.low.position.north == pytest.approx(0.0, abs=0.5)
        assert fly.high.position.east == pytest.approx(6.0, abs=0.5)


@pytest.mark.parametrize(("rate", "waited"), [(1.0, 10.0), (0.5, 20.0), (0.0, 10.0 * WALL_SLACK)])
def test_a_flight_timeout_runs_on_the_vehicles_own_clock_within_a_wall_bound(rate, waited):
    clock = SimClock()
    low, _ = fake_team(clock)
    low.clock_rate = rate  # its simulator runs at this share of its speedup (0: stopped)
    assert not wait_until(lambda: False, 10.0, 0.01, clock=FlightTime(low, clock))
    assert clock.t == pytest.approx(waited, abs=0.05)


def test_a_vehicle_beside_the_map_is_named_by_its_signed_direction(tmp_path):
    fly = Fly(tmp_path, max_transit_m=500.0)
    fly.high.position = Ned(-3.0, -609.0, 0.0)  # parked west (and a little south) of it
    summary, _ = fly.run()
    assert summary.reason == (
        f"{describe(fly.high)} stands 3 m south, 609 m west of the start cell (609 m), "
        "farther than [ground_station] max_transit_m 500 m: fly it closer first"
    )
    assert not fly.low.armed and not fly.high.armed


def test_two_vehicles_parked_side_by_side_west_of_the_start_cell_fly_the_mission(tmp_path):
    fly = Fly(tmp_path)
    fly.high.position = Ned(0.0, -9.0, 0.0)  # 9 m west, as two SITLs side by side
    summary, _ = fly.run()
    assert summary.status == "reached"
    both_down_apart(summary)


def test_the_high_vehicle_comes_down_on_the_setpoint_while_the_low_one_lands(tmp_path):
    fly = Fly(tmp_path)
    fly.low.land_m_s = 0.5  # LAND is slow near the ground, as on the autopilots
    handover = fly.config.ground_station.handover_altitude_m
    summary, events = fly.run()
    kinds = [(e.event, e.vehicle) for e in events]
    [*_, aside, low_over_spot] = named(events, "goto", "high")
    assert aside.detail["to"][2] == pytest.approx(-summary.altitudes["high"])
    assert low_over_spot.detail["to"][:2] == aside.detail["to"][:2]
    assert low_over_spot.detail["to"][2] == pytest.approx(-handover)  # then LAND
    # its descent overlaps the low one's landing; its touchdown waits for it
    assert events.index(low_over_spot) < kinds.index(("landed", "low"))
    assert kinds.index(("disarmed", "low")) < kinds.index(("land", "high"))
    both_down_apart(summary)


class FullDisk(MissionLog):
    """A mission log whose disk fills up once the landing has begun."""

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self.full = False

    def write(self, record: Record) -> Record:
        if self.full:
            raise OSError(28, "No space left on device")
        if isinstance(record, EventRecord) and record.event == "land":
            self.full = True
        return super().write(record)


def test_a_log_that_cannot_be_written_in_the_landing_keeps_no_vehicle_up(tmp_path):
    fly = Fly(tmp_path)
    fly.log = FullDisk(tmp_path / "full.jsonl")
    with pytest.raises(OSError, match="No space left"):  # the summary cannot be written
        fly.run()
    for v in (fly.low, fly.high):
        assert v.on_ground and not v.armed
    low, high = fly.low.position, fly.high.position
    assert math.hypot(low.north - high.north, low.east - high.east) >= 4.0


def test_a_battery_that_cannot_finish_lands_both_while_it_keeps_its_reserve(tmp_path):
    fly = Fly(tmp_path)
    reserve = fly.config.ground_station.energy_reserve
    fly.low.drain_per_s = 0.2  # 20 % a second: the charge cannot last the mission
    summary, events = fly.run()
    assert summary.status == "aborted"
    assert summary.reason is not None
    assert summary.reason.startswith("the low vehicle's battery has ")
    assert summary.reason.endswith(f"below the {reserve:.0%} reserve: landing both")
    [low] = named(events, "energy_low", "low")
    both_down_apart(summary)
    assert fly.low.charge >= reserve - 0.1  # the landing it kept the reserve for took little
    assert low.detail["charge"] > reserve
    assert summary.steps is not None and 0 < summary.steps < len(simulate(fly.config).path) - 1


def test_a_battery_that_lasts_is_followed_and_logged_without_ending_the_mission(tmp_path):
    fly = Fly(tmp_path)
    fly.low.drain_per_s = fly.high.drain_per_s = 0.002
    summary, events = fly.run()
    assert summary.status == "reached"
    charges = [e.detail["charge"] for e in named(events, "battery", "low")]
    assert charges and charges == sorted(charges, reverse=True)  # logged as it drains
    assert named(events, "energy_low") == []


def test_the_energy_rule_judges_only_measured_use_and_always_the_reserve():
    start = Charge(1.0, 0.0)
    used = Charge(0.9, 10.0)  # 1 % a second
    assert shortfall(start, used, 50.0, 0.25) is None  # 0.4 left after 50 s
    assert shortfall(start, used, 100.0, 0.25) == (
        "has 90% left and uses 60.0% a minute: the 100 s the rest of the mission takes at "
        "least would leave 0%, below the 25% reserve"
    )
    assert shortfall(start, Charge(0.99, 10.0), 1000.0, 0.25) is None  # 1 %: too little to judge
    assert shortfall(start, Charge(0.2, 10.0), 0.0, 0.25) == "is at 20%, its reserve of 25%"


def test_a_low_vehicle_landing_from_speed_touches_down_farther_on_and_still_apart(tmp_path):
    fly = Fly(tmp_path)
    fly.low.drain_per_s = 0.2  # the mission ends mid-flight, the low vehicle at speed
    fly.low.coast_s = 0.04  # LAND from its speed touches down 1.6 m further on
    summary, _ = fly.run()
    assert summary.status == "aborted"
    both_down_apart(summary)
