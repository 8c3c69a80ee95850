"""The mission config's schema: a dataclass per TOML table and the resolved ``MissionConfig``."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coopnav_mav.grid import Coord, GridMap
from coopnav_mav.perception.settings import MapChange, SensorConfig
from coopnav_mav.planning import Weights

AUTOPILOTS = ("px4", "ardupilot")
BACKENDS = ("pymavlink", "mavsdk")
ABORT_ACTIONS = ("land", "rtl")
HIGH_LANDINGS = ("aside", "launch")
"""Where the high vehicle lands: the nearest known free cell ``horizontal_separation_m``
from the low one, or its own launch point."""
END_ACTIONS = ("land", "rtl")
DEFAULT_HOME = (36.9990, -122.0600, 0.0)


def _shape(text: str) -> dict[str, str]:
    """Field metadata: how a list-valued key is written, for its error message (a field
    without one is an ``[x, y]`` cell)."""
    return {"shape": text}


@dataclass(frozen=True)
class VehicleRoleConfig:
    """One role's vehicle: connection and flight settings (``[vehicles.low]`` /
    ``[vehicles.high]``; the bundled mocks' own setup is ``mock_vehicles.VehicleConfig``).

    ``url`` None means the bundled mock vehicle; ``altitude_m`` None means the default
    (low: 2 m; high: the altitude whose camera sees the window of half-width r); ``sysid``
    None means the vehicle's system id is found on its URL (low takes the lower one).
    ``max_lead_cells`` (high only) is a scouting planner's leash in cells; None means r - 1.
    """

    url: str | None = None
    backend: str = "pymavlink"
    altitude_m: float | None = None
    fov_deg: float = 90.0
    sysid: int | None = None
    max_lead_cells: int | None = None


@dataclass(frozen=True)
class VehiclesConfig:
    """Both vehicles and the autopilot the bundled mocks imitate."""

    autopilot: str = "px4"
    low: VehicleRoleConfig = field(default_factory=VehicleRoleConfig)
    high: VehicleRoleConfig = field(default_factory=VehicleRoleConfig)


@dataclass(frozen=True)
class WorldConfig:
    """How the grid lies in the world: cell size, cruise speed, home (lat, lon, alt), and the
    bundled mocks' opt-in realism: an acceleration limit (None: first-order, instant speed
    changes) and hover wander of ``position_noise_m`` metres."""

    cell_size_m: float = 2.0
    speed_m_s: float = 2.0
    home: tuple[float, float, float] = field(
        default=DEFAULT_HOME, metadata=_shape("[lat, lon, alt] (three numbers)")
    )
    accel_m_s2: float | None = None
    position_noise_m: float = 0.0


@dataclass(frozen=True)
class GeoReference:
    """Where the map lies on the earth (``[map] origin``, ``heading_deg``): the south-west
    corner of cell (1, 1) at ``origin`` (WGS-84 latitude, longitude), the grid's +y axis
    (its rows, upward) at azimuth ``heading_deg`` clockwise from true north."""

    origin: tuple[float, float] = field(metadata=_shape("[lat, lon] (two numbers)"))
    heading_deg: float = 0.0


@dataclass(frozen=True)
class GroundStationConfig:
    """Timeouts and policies of the flying ground station (``[ground_station]``).

    ``reengage_attempts``: how often the ground station switches a vehicle back to the
    setpoint mode after the autopilot left it on its own (a setpoint-loss failsafe) before
    aborting; 0 never fights a mode change, which suits flights with a pilot on the RC.

    Safety: every setpoint stays inside the mission fence (the map's extent plus
    ``fence_margin_m``, up to ``max_altitude_m`` above the start cell); a telemetry sample
    that is non-finite, out of range or implies a speed above ``max_speed_m_s`` (plus
    ``jump_margin_m``) is dropped, and telemetry invalid for ``telemetry_timeout_s`` counts
    as a lost link. ``landing_timeout_s`` bounds the wait for each vehicle to be on the
    ground and disarmed. ``gcs_sysid`` is our own MAVLink system id; ``allow_other_gcs``
    lets another ground station command the vehicles (else an error before take-off).
    ``signing_key`` names a MAVLink 2 signing key file (docs/signing.md): every frame we send
    is signed, and with ``require_signed`` frames from the vehicles without a valid signature
    are dropped.
    ``autopilot_fence``: before arming, the same area (a polygon) and ceiling go to each
    autopilot as its own geofence (mission protocol, PX4 GF_* / ArduPilot FENCE_*).
    ``max_transit_m``: on a geo-referenced map, the farthest a vehicle may stand from the
    start cell (a wrong ``[map] origin`` must not send the vehicles kilometres away).

    Separation (docs/ground_station.md): every move keeps the two vehicles ``separation_m``
    apart in altitude or ``horizontal_separation_m`` over the ground. At the end the high
    vehicle lands ``high_landing``: ``aside`` (the nearest known free cell that far from
    the low one) or at its ``launch`` point. With ``configure_failsafes`` each autopilot's
    own link-loss failsafe is set before take-off (low: land in place; high: return at its
    own altitude), and put back afterwards with ``restore_failsafes``. A mode a vehicle
    reports counts only once it was seen ``mode_confirm_s`` (vehicle seconds) steadily.
    A vehicle comes down in its setpoint mode (at the autopilot's descent speed) to
    ``handover_altitude_m`` over its landing point, and only then hands over to LAND (slow
    near the ground); the ground there is taken as level with the start cell's.
    Before every step the mission ends (both vehicles land) once a battery, at the rate it
    used so far, cannot take the rest of the mission and keep ``energy_reserve`` of its
    charge (0: never).

    Preflight (docs/preflight.md): before anything arms each vehicle needs a GPS fix of
    type ``preflight_min_fix_type`` (3: 3D) with ``preflight_min_satellites`` and a battery
    holding ``preflight_min_battery`` (a fraction) of its charge.

    Motion: with ``pass_through`` a step ends once both vehicles are within
    ``capture_distance_m`` (default 0.4 cell) of their next cell's centre, horizontally, and
    setpoints carry the cruise velocity along the planned trajectory, so the vehicles fly
    through the cells; without it each step stops within ``acceptance_radius_m`` (default:
    what the autopilot holds, ``Flavour.hold_tolerance_m``) of the cell's centre.
    """

    heartbeat_timeout_s: float = 10.0
    link_loss_timeout_s: float = 2.0
    link_grace_s: float = 5.0
    abort_action: str = "land"
    acceptance_radius_m: float | None = None
    capture_distance_m: float | None = None
    pass_through: bool = True
    step_timeout_s: float = 30.0
    preflight_timeout_s: float = 60.0
    separation_m: float = 3.0
    speedup: float = 50.0
    log_dir: str = "runs"
    reengage_attempts: int = 3
    fence_margin_m: float = 5.0
    max_altitude_m: float = 120.0
    max_speed_m_s: float = 15.0
    jump_margin_m: float = 3.0
    telemetry_timeout_s: float = 2.0
    landing_timeout_s: float = 120.0
    gcs_sysid: int = 255
    allow_other_gcs: bool = False
    signing_key: str = ""
    require_signed: bool = True
    autopilot_fence: bool = True
    max_transit_m: float = 500.0
    horizontal_separation_m: float = 4.0
    high_landing: str = "aside"
    configure_failsafes: bool = True
    restore_failsafes: bool = False
    mode_confirm_s: float = 1.0
    preflight_min_fix_type: int = 3
    preflight_min_satellites: int = 6
    preflight_min_battery: float = 0.5
    handover_altitude_m: float = 2.0
    energy_reserve: float = 0.25


@dataclass(frozen=True)
class MissionConfig:
    """A resolved mission: map, start, target, planner settings, vehicles. The ones
    :func:`parse_config`, :func:`load_config` and :meth:`replace` hand out are validated;
    one built directly is not until it passes :func:`validated`."""

    name: str
    grid: GridMap
    start: Coord
    target: Coord
    radius: int = 3
    free_space_threshold: int = 4
    graph: str = "known"
    planner: str = "thesis"
    weights: Weights = field(default_factory=Weights)
    max_steps: int | None = None
    source: Path | None = None
    vehicles: VehiclesConfig = field(default_factory=VehiclesConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    ground_station: GroundStationConfig = field(default_factory=GroundStationConfig)
    geo: GeoReference | None = None
    """None: the map lies where the low vehicle stands (its start cell under it)."""
    end_action: str = "land"
    """What both vehicles do once the mission ends: ``land`` where they are (over the
    target) or ``rtl`` (each autopilot's return to launch)."""
    sensor: SensorConfig = field(default_factory=SensorConfig)
    changes: tuple[MapChange, ...] = ()
    """``[map] changes``: obstacles that appear or vanish as the mission goes."""

    @property
    def step_cap(self) -> int:
        """Most moves a run may take before it ends as not reached (default 20 x w x h)."""
        if self.max_steps is not None:
            return self.max_steps
        return 20 * self.grid.width * self.grid.height

    def replace(self, **changes: Any) -> MissionConfig:
        """A copy with some fields changed (``None`` values are ignored), validated; the
        feasibility search runs again only if the map, start or target changed."""
        from coopnav_mav.config.checks import check_feasible, validate  # checks imports us

        changed = {k: v for k, v in changes.items() if v is not None}
        copy = dataclasses.replace(self, **changed)
        validate(copy)
        if not ROUTE_FIELDS.isdisjoint(changed):
            check_feasible(copy)
        return copy

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as a JSON-able dict (for logs)."""
        return {
            "name": self.name,
            "source": str(self.source) if self.source else None,
            "map": {
                "width": self.grid.width,
                "height": self.grid.height,
                "rows": self.grid.to_rows(),
                **(
                    {"origin": list(self.geo.origin), "heading_deg": self.geo.heading_deg}
                    if self.geo is not None
                    else {}
                ),
            },
            "mission": {
                "start": list(self.start),
                "target": list(self.target),
                "radius": self.radius,
                "free_space_threshold": self.free_space_threshold,
                "graph": self.graph,
                "planner": self.planner,
                "max_steps": self.step_cap,
                "end_action": self.end_action,
            },
            "weights": dataclasses.asdict(self.weights),
            "vehicles": dataclasses.asdict(self.vehicles),
            "world": dataclasses.asdict(self.world),
            "ground_station": dataclasses.asdict(self.ground_station),
        }


ROUTE_FIELDS = frozenset({"grid", "start", "target"})
"""The fields the feasibility search depends on."""
