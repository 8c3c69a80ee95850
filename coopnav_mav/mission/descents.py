"""The mission's way down: where each vehicle lands for ``land`` or ``rtl``, the landing
state machine run over the flight (``landing.py``), its last resort if that machine breaks,
and the commands it sends. No vehicle is left up and none comes down onto the other."""

from __future__ import annotations

import logging
import math

from coopnav_mav.geometry import Ned
from coopnav_mav.logs import VehicleOutcome
from coopnav_mav.mavlink.types import LandedState, Telemetry, VehicleError
from coopnav_mav.mavlink.vehicle import Vehicle, is_down, wait_until
from coopnav_mav.mission.flight import Flight
from coopnav_mav.mission.landing import Descent, Landing, ModeWatch, aside_cell, retrace
from coopnav_mav.mission.separation import Leg, Separation
from coopnav_mav.mission.timeline import triple

logger = logging.getLogger(__name__)

ON_GROUND_BELOW_M = 0.5
"""A vehicle lower than this above the ground is not flown anywhere on its way down."""
DRIFT_S = 1.0
"""How far on (in seconds at cruise speed) the low vehicle may touch down from where it was
seen as the landing began: its telemetry a little behind, then its braking."""


class LandingCrew:
    """What the landing state machine asks of the flight (``landing.Crew``)."""

    def __init__(self, flight: Flight) -> None:
        self.flight = flight

    @property
    def separation(self) -> Separation:
        return self.flight.place.separation

    @property
    def legs(self) -> dict[str, Leg]:
        return self.flight.place.legs

    @property
    def modes(self) -> dict[str, ModeWatch]:
        return self.flight.supervisor.modes

    @property
    def outcome(self) -> dict[str, VehicleOutcome]:
        return self.flight.outcome

    @property
    def vehicles(self) -> tuple[Vehicle, ...]:
        return tuple(self.flight.team)

    def role(self, v: Vehicle) -> str:
        """The role ``v`` flies."""
        return self.flight.team.role(v)

    def event(self, name: str, vehicle: Vehicle | None = None, **detail: object) -> None:
        """Log an event of ``vehicle``."""
        self.flight.supervisor.event(name, vehicle, **detail)

    def observe_vehicles(self) -> None:
        """Log what changed on both vehicles and how close they are."""
        self.flight.supervisor.look()

    def mission_position(self, v: Vehicle) -> Ned | None:
        """Where ``v`` is in the mission frame."""
        return self.flight.place.mission_position(v)

    def to_local(self, v: Vehicle, point: Ned) -> Ned:
        """A mission-frame point in ``v``'s local frame."""
        return self.flight.place.to_local(v, point)

    def altitude_of(self, v: Vehicle, t: Telemetry) -> float | None:
        """Metres above the start cell's ground, from the last believable position."""
        frame = self.flight.place.frames.get(self.role(v))
        if t.position is None or frame is None:
            return None
        return round(-frame.to_mission(t.position).down, 2)

    def command(self, v: Vehicle, action: str, target: Ned | None = None) -> bool:
        """Send one landing-phase command (``goto`` or ``descend``: the setpoint ``target``,
        in the setpoint mode; ``land``; ``disarm``); a refusal is logged, never raised;
        whether the vehicle took it."""
        try:
            if target is not None:
                v.set_target(self.to_local(v, target))
                if v.telemetry().mode != v.flavour.setpoint_mode:
                    v.resume()
            else:
                {"land": v.land, "disarm": v.disarm}[action]()
        except VehicleError as exc:
            self.event("refused", v, action=action, reason=str(exc))
            return False
        except Exception as exc:  # a bug must not end the landing: the next try may get through
            logger.exception("internal error commanding the %s vehicle to %s", v.name, action)
            self.event("refused", v, action=action, reason=f"internal error: {exc!r}")
            return False
        self.modes[self.role(v)].commanded(v.telemetry().heartbeats)
        self.event(action, v, **({"to": triple(target)} if target is not None else {}))
        return True


def land(flight: Flight, action: str = "land") -> None:
    """Bring both vehicles down apart and see them there: the low one where it is
    (``land``) or back over its flown cells to where it took off (``rtl``); the high one at
    its own altitude to a landing point ``horizontal_separation_m`` from the low one's, down
    there once the low one is. Waits up to ``landing_timeout_s``; where each vehicle ended
    up is in ``flight.outcome``."""
    sup, place, timeline = flight.supervisor, flight.place, flight.timeline
    gs = flight.config.ground_station
    sup.airborne = False
    timeline.phase = "landing"
    timeline.mark("landing_start", again=False)
    for v in flight.team:  # each is commanded from where it is now
        role = flight.team.role(v)
        if (here := place.mission_position(v)) is not None and role in place.legs:
            place.legs[role] = Leg.at(here)
    crew = LandingCrew(flight)
    start = flight.clock.now()
    try:
        plans = descents(flight, action) if place.aligned else {}
        landing = Landing(crew, plans, flight.acceptance_m, gs.landing_timeout_s / 2, flight.clock)
        landing.run(gs.landing_timeout_s)
    except Exception as exc:  # a bug in the landing must not leave a vehicle up
        logger.exception("internal error in the landing")
        sup.event("landing_failed", reason=f"internal error: {exc!r}")
        left = gs.landing_timeout_s - (flight.clock.now() - start)
        wait_until(lambda: land_in_place(crew), max(left, 0.0), 0.01, clock=flight.clock)
    timeline.mark("landing")
    for v in flight.team:
        role, t = flight.team.role(v), v.telemetry()
        if role not in flight.outcome:
            state = "airborne" if t.heartbeats and t.alive else "unknown"
            flight.outcome[role] = VehicleOutcome(state, t.armed, t.mode, crew.altitude_of(v, t))
            sup.event("not_landed", v, **flight.outcome[role].to_json())
    timeline.landed()


def land_in_place(crew: LandingCrew) -> bool:
    """The landing's last resort: LAND for each vehicle not down whose descent where it is
    stays apart from the others (the low one always is: the other is above or beside it);
    one that is not flies home at its own altitude first, and lands there once that is
    apart. Whether every vehicle is down."""
    place = crew.flight.place
    crew.observe_vehicles()
    down = 0
    for v in crew.vehicles:
        role, t = crew.role(v), v.telemetry()
        if is_down(t):
            crew.outcome.setdefault(role, VehicleOutcome("down"))
            down += 1
            continue
        here = place.mission_position(v)
        if here is None or not t.heartbeat_ok or t.mode in v.flavour.landing_modes:
            continue
        others = [place.mission_position(o) for o in crew.vehicles if o is not v]
        leg = Leg(here, Ned(here.north, here.east, 0.0))
        if all(o is None or place.separation.apart(leg, Leg.at(o)) for o in others):
            crew.command(v, "land" if t.landed is not LandedState.ON_GROUND else "disarm")
        elif role in place.launch:  # over the other one: home first, at its altitude
            home = Ned(place.launch[role].north, place.launch[role].east, here.down)
            if place.legs.get(role) != Leg.at(home) and crew.command(v, "goto", home):
                place.legs[role] = Leg.at(home)
    return down == len(crew.vehicles)


def descents(flight: Flight, action: str) -> dict[str, Descent]:
    """Each role's way down for ``action``, mission frame: ``land`` where the low one is,
    the high one aside; ``rtl`` both back to where they took off, the low one over its
    flown cells and the straight transit it came by. Each comes down on the setpoint to
    ``handover_altitude_m`` over its touchdown before LAND. A vehicle not up in the air
    (armed on the ground, say) only comes down where it is."""
    place, team = flight.place, flight.team
    handover = flight.config.ground_station.handover_altitude_m
    (low, low_at), (high, high_at) = (
        (place.mission_position(team[r]) or place.legs[r].end, place.frames[r].altitude_m)
        for r in ("low", "high")
    )
    if action == "rtl" and -low.down > ON_GROUND_BELOW_M:
        back = [place.grid_frame.cell_center(c, low_at) for c in retrace(flight.mission.path)]
        launch = place.launch["low"]  # and on the line it came by from where it stood
        back.append(Ned(launch.north, launch.east, -low_at))
        low_way = Descent(down_to(back, launch, low_at, handover), launch)
    else:
        touchdown = Ned(low.north, low.east, 0.0)
        low_way = Descent(down_to([], touchdown, -low.down, handover), touchdown)
    if -high.down <= ON_GROUND_BELOW_M:
        return {"low": low_way, "high": Descent([], high, after="low")}
    spot = high_landing_spot(flight, low_way.touchdown, action, from_flight=not low_way.route)
    route = down_to([Ned(spot.north, spot.east, -high_at)], spot, high_at, handover)
    return {"low": low_way, "high": Descent(route, spot, after="low", lowering=len(route) - 1)}


def down_to(route: list[Ned], touchdown: Ned, altitude_m: float, handover_m: float) -> list[Ned]:
    """``route`` flown at ``altitude_m``, then (from higher up) the point ``handover_m``
    over ``touchdown``: the descent at the autopilot's setpoint speed, LAND only near the
    ground, where it is slow."""
    if altitude_m <= handover_m:
        return route
    return [*route, Ned(touchdown.north, touchdown.east, touchdown.down - handover_m)]


def high_landing_spot(flight: Flight, low_touchdown: Ned, action: str, from_flight: bool) -> Ned:
    """Where the high vehicle comes down: its launch point (``rtl``, or ``high_landing =
    "launch"``) if that is ``horizontal_separation_m`` plus the acceptance radius (what a
    landing may drift) from where the low one lands (plus ``DRIFT_S`` at cruise speed when
    it lands ``from_flight``, not from a stop), else the nearest known free cell that is
    (``landing.aside_cell``; without the drift margin if no known cell is that far), else
    its launch point all the same (the separation rule then holds it until the low one is
    down)."""
    place = flight.place
    launch = place.launch["high"]
    drift = flight.config.world.speed_m_s * DRIFT_S if from_flight else 0.0
    near = place.separation.horizontal_m + flight.acceptance_m  # apart however each lands
    far = near + drift

    def apart(p: Ned) -> bool:
        return math.hypot(p.north - low_touchdown.north, p.east - low_touchdown.east) >= far

    if (action == "rtl" or flight.config.ground_station.high_landing == "launch") and apart(launch):
        return launch
    for distance in dict.fromkeys((far, near)):
        cell = aside_cell(
            flight.config.grid,
            flight.mission.known,
            lambda c: place.grid_frame.cell_center(c, 0.0),
            low_touchdown,
            place.legs["high"].end,
            distance,
        )
        if cell is not None:
            return place.grid_frame.cell_center(cell, 0.0)
    return launch
