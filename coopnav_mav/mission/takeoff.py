"""From the ground to the start cell: a usable position estimate on each vehicle, the frames
and fences, the autopilots set up, then the high vehicle up first and the low one only once
the high one is above its band, both flown over the start cell."""

from __future__ import annotations

import math

from coopnav_mav.geometry import Ned
from coopnav_mav.logs import FenceEvent, FramesEvent
from coopnav_mav.mavlink.types import VehicleError
from coopnav_mav.mavlink.vehicle import Vehicle, arm_when_ready, describe, wait_until
from coopnav_mav.mission.flight import Flight
from coopnav_mav.mission.placement import TooClose
from coopnav_mav.mission.timeline import triple


def preflight(flight: Flight) -> None:
    """Wait, up to ``[ground_station] preflight_timeout_s`` per vehicle, until each reports a
    usable position estimate (a booting autopilot's EKF has none yet)."""
    sup, timeout = flight.supervisor, flight.config.ground_station.preflight_timeout_s
    sup.poll()
    for v in flight.team:

        def ready(v: Vehicle = v) -> bool:
            t = v.telemetry()
            return t.position_ok and t.position is not None and t.origin is not None

        if not wait_until(ready, timeout, 0.01, on_poll=sup.poll, clock=flight.clock):
            raise VehicleError(
                f"{describe(v)} has no position estimate after the pre-flight timeout "
                f"of {timeout:g} s"
            )
        sup.event("position_ok", v)


def place_vehicles(flight: Flight) -> None:
    """Align the frames, bound every setpoint by the mission fence, log both, and put the
    geofences and failsafes on the autopilots."""
    place, timeline = flight.place, flight.timeline
    place.align()
    fences = place.local_fences()
    for role, fence in fences.items():
        flight.team[role].set_fence(fence)
    timeline.write_event(
        FramesEvent(
            origins={r: triple(f.origin_in_mission) for r, f in place.frames.items()},
            altitudes=place.altitudes.by_role(),
            launch={r: triple(p) for r, p in place.launch.items()}
            if place.grid_frame.geo is not None
            else None,
        )
    )
    timeline.write_event(FenceEvent(mission=place.fence, local=fences))
    flight.setup.install()


def take_off(flight: Flight) -> None:
    """Arm and take off the high vehicle, then at once the low one: each climbs straight up
    from where it stands, ``horizontal_separation_m`` or more from the other (else refused
    here, before anything is armed), so the climbs overlap; once both are at their
    altitudes they fly over the start cell."""
    preflight(flight)
    place_vehicles(flight)
    team, place, sup = flight.team, flight.place, flight.supervisor
    gs = flight.config.ground_station
    flight.timeline.mark("preflight")
    ground: dict[str, Ned] = {}
    for role in team.roles:
        v, up = team[role], place.launch[role]
        try:
            place.claim({v: Ned(up.north, up.east, up.down - place.frames[role].altitude_m)})
        except TooClose:
            low, high = place.launch["low"], place.launch["high"]
            apart = math.hypot(low.north - high.north, low.east - high.east)
            raise TooClose(
                f"the high vehicle stands {apart:.1f} m from the low one, closer than "
                f"[ground_station] horizontal_separation_m {gs.horizontal_separation_m:g} m: "
                "it would climb out over it; park them farther apart"
            ) from None
    for role in team.roles:
        v, altitude = team[role], place.frames[role].altitude_m
        on_poll = sup.watch if sup.airborne else sup.poll
        arm_when_ready(v, gs.preflight_timeout_s, on_poll=on_poll, clock=flight.clock)
        sup.airborne = True
        flight.timeline.took_off()
        sup.look()  # the arming, unless a poll caught it already
        ground[role] = place.position(v)  # before the climb starts
        v.takeoff(altitude)
        sup.engaged(v)
        sup.event("takeoff", v, altitude_m=altitude)
    for role in team.roles:  # each leg of the climb ends at its altitude: be there first
        altitude = place.frames[role].altitude_m
        sup.climb(team[role], ground[role].down - altitude, flight.acceptance_m)
    start = dict.fromkeys(team.roles, flight.config.start)
    sup.fly(place.over(start), flight.acceptance_m, extra_s=transit_s(flight))
    flight.timeline.mark("takeoff")
    flight.timeline.phase = "steps"


def transit_s(flight: Flight) -> float:
    """Wall seconds the flight from the farthest launch point to the start cell takes at
    cruise speed."""
    launch = flight.place.launch.values()
    farthest = max((math.hypot(p.north, p.east) for p in launch), default=0.0)
    return farthest / flight.config.world.speed_m_s / flight.team.anchor.time_scale
