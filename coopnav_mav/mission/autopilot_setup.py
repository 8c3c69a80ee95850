"""What the ground station puts on each autopilot before arming, so that the vehicle stays
safe on its own if the ground station is gone: the mission area as its geofence, and
link-loss failsafes that keep the two vehicles apart (put back after landing on request)."""

from __future__ import annotations

from collections.abc import Callable, Mapping

from coopnav_mav.config import MissionConfig
from coopnav_mav.geometry import Ned
from coopnav_mav.logs import AutopilotFenceEvent, VehicleOutcome
from coopnav_mav.mavlink.types import VehicleError
from coopnav_mav.mavlink.vehicle import describe
from coopnav_mav.mission.placement import Placement
from coopnav_mav.mission.supervision import Supervisor

GeofenceInstaller = Callable[[list[tuple[float, float]], float], None]
"""Puts an inclusion polygon of (lat, lon) vertices and a ceiling (metres above the
vehicle's home) on one vehicle's autopilot, verified; raises ``VehicleError``."""
ParamInstaller = Callable[[list[tuple[str, float, int]]], dict[str, float]]
"""Writes (name, value, MAV_PARAM_TYPE) parameters to one vehicle, each echo compared; the
values they had before. Raises ``VehicleError``."""


class AutopilotSetup:
    """The geofence and failsafe installers of each role (none: the ground station's own
    fence only, the autopilots' failsafes as they are)."""

    def __init__(
        self,
        config: MissionConfig,
        place: Placement,
        supervisor: Supervisor,
        geofences: Mapping[str, GeofenceInstaller] | None = None,
        params: Mapping[str, ParamInstaller] | None = None,
    ) -> None:
        self.gs, self.grid = config.ground_station, config.grid
        self.place, self.supervisor = place, supervisor
        self.geofences = geofences or {}
        self.params = params or {}
        self.before: dict[str, dict[str, float]] = {}
        """The failsafe parameters each vehicle had before the mission set them."""

    def install(self) -> None:
        """Both, before arming (after the frames are aligned)."""
        self.install_geofences()
        self.install_failsafes()

    def install_geofences(self) -> None:
        """Put the mission area (the map plus ``fence_margin_m`` and the launch points) and
        the ceiling on each autopilot as its own geofence, read back to verify; logged as
        ``autopilot_fence`` events."""
        if not self.geofences:
            return
        place, team = self.place, self.place.team
        ring = place.grid_frame.fence_ring(
            self.grid.width, self.grid.height, self.gs.fence_margin_m, place.launch.values()
        )
        polygon = [place.wgs84(Ned(n, e, 0.0)) for n, e in ring]
        for role in team.roles:
            v = team[role]
            ceiling = self.gs.max_altitude_m + place.frames[role].origin_in_mission.down
            try:
                self.geofences[role](polygon, ceiling)
            except VehicleError as exc:
                raise VehicleError(f"{describe(v)} did not take the geofence: {exc}") from None
            self.supervisor.timeline.write_event(
                AutopilotFenceEvent(
                    vehicle=role,
                    polygon=tuple((round(a, 8), round(b, 8)) for a, b in polygon),
                    ceiling_m=round(ceiling, 3),
                )
            )
            self.supervisor.poll()

    def install_failsafes(self) -> None:
        """Set each autopilot's own link-loss failsafe so that it keeps the vehicles apart
        (``Flavour.separation_failsafes``: the low one lands in place, the high one returns
        at its own altitude), each written and read back; logged as a ``failsafes`` event
        with the values they had."""
        if not (self.params and self.gs.configure_failsafes):
            return
        team = self.place.team
        for role in team.roles:
            v, frame = team[role], self.place.frames[role]
            above_home = frame.altitude_m + frame.origin_in_mission.down
            after_s = (self.gs.link_loss_timeout_s + self.gs.link_grace_s) * v.time_scale
            wanted = v.flavour.separation_failsafes(role, round(above_home, 2), after_s)
            try:
                self.before[role] = self.params[role](wanted)
            except VehicleError as exc:
                raise VehicleError(f"{describe(v)} did not take its failsafes: {exc}") from None
            params = {n: value for n, value, _ in wanted}
            self.supervisor.event("failsafes", v, params=params, before=self.before[role])
            self.supervisor.poll()

    def restore_failsafes(self, outcome: Mapping[str, VehicleOutcome]) -> None:
        """Put back the failsafe parameters of every vehicle that is down (``[ground_station]
        restore_failsafes``); a vehicle that does not take them is an event, not an error."""
        if not self.gs.restore_failsafes:
            return
        team = self.place.team
        for role, before in self.before.items():
            v = team[role]
            if not before or outcome.get(role, VehicleOutcome("unknown")).state != "down":
                continue
            kinds = {n: kind for n, _, kind in v.flavour.separation_failsafes(role, 0.0, 0.0)}
            try:
                self.params[role]([(n, value, kinds[n]) for n, value in before.items()])
            except VehicleError as exc:
                self.supervisor.event("refused", v, action="restore_failsafes", reason=str(exc))
                continue
            self.supervisor.event("failsafes_restored", v, params=before)
