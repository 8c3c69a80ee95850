"""One mission's working parts, built once and shared by its phases (take-off, the step
cycle, the landing): the team, the clock, the record, the placement and the supervisor."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from coopnav_mav.clock import WALL, Clock
from coopnav_mav.config import MissionConfig
from coopnav_mav.logs import MissionLog, VehicleOutcome
from coopnav_mav.mavlink.flavour import Flavour
from coopnav_mav.mission.autopilot_setup import AutopilotSetup, GeofenceInstaller, ParamInstaller
from coopnav_mav.mission.placement import Placement
from coopnav_mav.mission.supervision import Supervisor
from coopnav_mav.mission.team import Team
from coopnav_mav.mission.timeline import Timeline
from coopnav_mav.sim import GridMission

CAPTURE_CELLS = 0.4
"""Default capture distance of a pass-through step, in cells: well inside the next cell
(whose nearest centre it is), so the vehicle is seen there before it starts braking."""


def acceptance_m(config: MissionConfig, flavours: tuple[Flavour, ...]) -> float:
    """Where a vehicle counts as having stopped at a setpoint: ``acceptance_radius_m``, or
    the largest hold tolerance of the autopilots flying."""
    return config.ground_station.acceptance_radius_m or max(f.hold_tolerance_m for f in flavours)


def step_reach_m(config: MissionConfig, flavours: tuple[Flavour, ...]) -> float:
    """How close to its next cell's centre a vehicle must come for a step to end: the
    capture distance; for stop-and-go steps the acceptance radius (by default what the
    autopilots hold) if that is smaller. Never half a cell or more, so the cell the vehicle
    is seen over is its next cell."""
    gs = config.ground_station
    capture = gs.capture_distance_m or CAPTURE_CELLS * config.world.cell_size_m
    return capture if gs.pass_through else min(capture, acceptance_m(config, flavours))


@dataclass
class Flight:
    """The parts every phase of one mission uses; ``outcome`` is where each vehicle (by
    role) ended up, filled in by the landing."""

    config: MissionConfig
    team: Team
    clock: Clock
    timeline: Timeline
    place: Placement
    supervisor: Supervisor
    setup: AutopilotSetup
    mission: GridMission
    acceptance_m: float
    step_reach_m: float
    outcome: dict[str, VehicleOutcome] = field(default_factory=dict)

    @classmethod
    def build(
        cls,
        config: MissionConfig,
        team: Team,
        log: MissionLog,
        geofences: Mapping[str, GeofenceInstaller] | None = None,
        params: Mapping[str, ParamInstaller] | None = None,
        clock: Clock = WALL,
    ) -> Flight:
        """Every part wired to the others, before any vehicle is asked anything."""
        timeline = Timeline(log, team.anchor, clock)
        place = Placement(config, team)
        supervisor = Supervisor(config, team, timeline, place, clock)
        flavours = tuple(v.flavour for v in team)
        return cls(
            config,
            team,
            clock,
            timeline,
            place,
            supervisor,
            AutopilotSetup(config, place, supervisor, geofences, params),
            GridMission(config),
            acceptance_m(config, flavours),
            step_reach_m(config, flavours),
        )

    @property
    def all_down(self) -> bool:
        """Whether every vehicle was seen on the ground and disarmed at the end."""
        return bool(self.outcome) and all(o.state == "down" for o in self.outcome.values())
