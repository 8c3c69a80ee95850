"""The MAVSDK backend: a ``Vehicle`` driven by MAVSDK-Python's Action, Offboard and Telemetry.

MAVSDK runs over a ``raw://`` connection fed by the vehicle's :class:`MavlinkLink`, so both
backends share one socket per URL, per-vehicle routing by system id, and the .tlog taps.
One Mavsdk instance (one System) per vehicle.
"""

from __future__ import annotations

import contextlib
import threading
from typing import Any

from mavsdk import ComponentType, Configuration, ConnectionResult, LogLevel, Mavsdk
from mavsdk import log_subscribe as mavsdk_log_subscribe
from mavsdk.plugins.action import Action, ActionError, ActionResult
from mavsdk.plugins.offboard import (
    Offboard,
    OffboardError,
    OffboardResult,
    PositionNedYaw,
    VelocityNedYaw,
)
from mavsdk.plugins.telemetry import LandedState as MavsdkLanded
from mavsdk.plugins.telemetry import Telemetry as MavsdkTelemetry
from mavsdk.plugins.telemetry import TelemetryError

from coopnav_mav.mavlink.flavour import Flavour
from coopnav_mav.mavlink.link import MavlinkLink, mavlink
from coopnav_mav.mavlink.types import (
    CommandError,
    CommandResult,
    Geodetic,
    LandedState,
    Ned,
    Telemetry,
    VehicleError,
    origin_from,
)
from coopnav_mav.mavlink.vehicle import (
    MAX_WALL_HZ,
    TELEMETRY_HZ,
    LinkedVehicle,
    check,
    describe,
    heartbeat_mode,
    retry_rejected,
    took_off,
)

_RESULTS = {
    ActionResult.SUCCESS: CommandResult.ACCEPTED,
    ActionResult.COMMAND_DENIED: CommandResult.DENIED,
    ActionResult.COMMAND_DENIED_NOT_LANDED: CommandResult.DENIED,
    ActionResult.COMMAND_DENIED_LANDED_STATE_UNKNOWN: CommandResult.DENIED,
    ActionResult.UNSUPPORTED: CommandResult.UNSUPPORTED,
    ActionResult.TIMEOUT: CommandResult.TIMEOUT,
    ActionResult.BUSY: CommandResult.TEMPORARILY_REJECTED,
    ActionResult.NO_SYSTEM: CommandResult.NO_LINK,
    ActionResult.CONNECTION_ERROR: CommandResult.NO_LINK,
    OffboardResult.SUCCESS: CommandResult.ACCEPTED,
    OffboardResult.COMMAND_DENIED: CommandResult.DENIED,
    OffboardResult.TIMEOUT: CommandResult.TIMEOUT,
    OffboardResult.BUSY: CommandResult.TEMPORARILY_REJECTED,
    OffboardResult.NO_SYSTEM: CommandResult.NO_LINK,
    OffboardResult.CONNECTION_ERROR: CommandResult.NO_LINK,
}

_LANDED = {
    MavsdkLanded.ON_GROUND: LandedState.ON_GROUND,
    MavsdkLanded.IN_AIR: LandedState.IN_AIR,
    MavsdkLanded.TAKING_OFF: LandedState.TAKEOFF,
    MavsdkLanded.LANDING: LandedState.LANDING,
}

_RATED_TOPICS = {
    "position_velocity_ned": mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    "position": mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    "landed_state": mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
}
"""The Telemetry topics whose rate is set (to ``TELEMETRY_HZ``), by the message each is read
from."""

MAVSDK_SYSID = 245
"""The system id MAVSDK speaks as: its heartbeats and the ACKs addressed to it are ours."""

_quiet = False


def _quiet_mavsdk_log() -> None:
    """Keep MAVSDK's own log lines off the terminal, except errors about the system."""
    global _quiet
    if not _quiet:
        mavsdk_log_subscribe(
            lambda level, message, file, line: (
                level < LogLevel.ERROR or "Sending message failed" in message
            )
        )
        _quiet = True


class MavsdkVehicle(LinkedVehicle):
    """A vehicle over MAVSDK: actions block until acknowledged, offboard streams setpoints."""

    def __init__(
        self,
        name: str,
        link: MavlinkLink,
        sysid: int,
        flavour: Flavour,
        *,
        link_loss_timeout_s: float = 2.0,
        time_scale: float = 1.0,
        telemetry_timeout_s: float = 2.0,
        discovery_timeout_s: float = 10.0,
    ) -> None:
        super().__init__(
            name, link, sysid, flavour, link_loss_timeout_s, time_scale, telemetry_timeout_s
        )
        _quiet_mavsdk_log()
        link.own_sysids.add(MAVSDK_SYSID)
        self._mavsdk = Mavsdk(
            Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        )
        self._stop = threading.Event()
        self._feed = self._mavsdk.pass_received_raw_bytes
        if self._mavsdk.add_any_connection("raw://") != ConnectionResult.SUCCESS:
            self._mavsdk.destroy()
            raise VehicleError(f"MAVSDK could not open a raw connection for {describe(self)}")
        self._mavsdk.subscribe_raw_bytes_to_be_sent(link.send_raw)
        link.add_listener(sysid, self._feed)
        system = self._mavsdk.first_autopilot(discovery_timeout_s)
        if system is None:
            self.close()
            raise VehicleError(f"MAVSDK found no autopilot behind {describe(self)}")
        self._action = Action(system)
        self._offboard = Offboard(system)
        self._telemetry = MavsdkTelemetry(system)
        self._lock = threading.Lock()
        self._state: dict[str, Any] = {}
        self._target: Ned | None = None
        for topic in ("position_velocity_ned", "position", "armed", "landed_state", "health"):
            getattr(self._telemetry, f"subscribe_{topic}")(self._store, topic)
        self._set_rates(time_scale)

    def _set_rates(self, time_scale: float) -> None:
        """The rated topics at the rates the link carries (thinner on a serial radio, which
        also stops the streams nothing reads: those go over the link itself)."""
        rates = self._link.telemetry_rates({m: TELEMETRY_HZ[m] for m in _RATED_TOPICS.values()})
        for topic, msg_id in _RATED_TOPICS.items():
            with contextlib.suppress(TelemetryError):  # else the vehicle's default rate
                getattr(self._telemetry, f"set_rate_{topic}")(
                    min(rates.pop(msg_id), MAX_WALL_HZ / time_scale)
                )
        for msg_id, hz in rates.items():
            self._link.set_message_interval(self.sysid, msg_id, hz)

    def _store(self, value: Any, topic: str) -> None:
        with self._lock:
            self._state[topic] = value

    # -- telemetry --------------------------------------------------------------------
    def telemetry(self) -> Telemetry:
        """What MAVSDK's Telemetry plugin reported last (mode and liveness from the link)."""
        with self._lock:
            s = dict(self._state)
        pv, pos, health = s.get("position_velocity_ned"), s.get("position"), s.get("health")
        local = (
            Ned(pv.position.north_m, pv.position.east_m, pv.position.down_m)
            if pv is not None
            else None
        )
        origin = (
            origin_from(
                Geodetic(pos.latitude_deg, pos.longitude_deg, pos.absolute_altitude_m), local
            )
            if pos is not None and local is not None
            else None
        )
        landed = s.get("landed_state")
        return Telemetry(
            position=local,
            origin=origin,
            armed=bool(s.get("armed", False)),
            mode=heartbeat_mode(self._link, self.sysid, self.flavour),
            landed=_LANDED.get(landed, LandedState.UNKNOWN),
            position_ok=bool(health and health.is_local_position_ok),
            heartbeats=self._link.state(self.sysid).heartbeats,
            **self._liveness(),
        )

    # -- commands ---------------------------------------------------------------------
    def _call(self, command: int, fn: Any, *args: Any) -> CommandResult:
        """Run a blocking MAVSDK request for MAV_CMD ``command``; its result as a
        :class:`CommandResult`. MAVSDK 4 reports TEMPORARILY_REJECTED as COMMAND_DENIED:
        the vehicle's own ACK, which the link saw, says which it was."""
        try:
            fn(*args)
        except (ActionError, OffboardError) as exc:
            result = _RESULTS.get(exc.result, CommandResult.FAILED)
            acked = self._link.state(self.sysid).acks.get(command)
            if result is CommandResult.DENIED and acked == mavlink.MAV_RESULT_TEMPORARILY_REJECTED:
                return CommandResult.TEMPORARILY_REJECTED
            return result
        return CommandResult.ACCEPTED

    def arm(self) -> CommandResult:
        """Action.arm()."""
        return self._call(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, self._action.arm)

    def takeoff(self, altitude_m: float) -> None:
        """PX4: Offboard.start() on a hover setpoint; ArduPilot: Action.takeoff()."""
        here = self.telemetry().position or Ned(0.0, 0.0, 0.0)
        above = Ned(here.north, here.east, here.down - altitude_m)
        if self.flavour.offboard_takeoff:
            self.set_target(above)
            self.resume()
            return
        check(
            self,
            "set the take-off altitude",
            self._call(mavlink.MAV_CMD_NAV_TAKEOFF, self._action.set_takeoff_altitude, altitude_m),
        )
        result = self._call(mavlink.MAV_CMD_NAV_TAKEOFF, self._action.takeoff)
        check(self, "take off", took_off(self, result))

    def resume(self) -> None:
        """Offboard.start() once setpoints have streamed for the lead-in time."""
        if self._target is None:
            raise CommandError(f"{describe(self)}: no setpoint to resume on", CommandResult.FAILED)
        self._stop.wait(self._lead_in)
        check(
            self,
            f"switch to {self.flavour.setpoint_mode}",
            retry_rejected(lambda: self._call(mavlink.MAV_CMD_DO_SET_MODE, self._offboard.start)),
        )

    def set_target(self, target: Ned, velocity: Ned | None = None) -> None:
        """Offboard.set_position_ned(target), or set_position_velocity_ned with the
        feed-forward ``velocity``: MAVSDK streams it at 20 Hz (wall clock)."""
        with self._lock:
            self._target = target
        position = PositionNedYaw(target.north, target.east, target.down, 0.0)
        if velocity is None:
            self._offboard.set_position_ned(position)
        else:
            self._offboard.set_position_velocity_ned(
                position, VelocityNedYaw(velocity.north, velocity.east, velocity.down, 0.0)
            )
        if not self.flavour.offboard_takeoff and not self._offboard.is_active():
            self.resume()

    def _stop_stream(self) -> None:
        with self._lock:
            self._target = None

    def land(self) -> None:
        """Action.land()."""
        self._stop_stream()
        check(self, "land", self._call(mavlink.MAV_CMD_NAV_LAND, self._action.land))

    def return_to_launch(self) -> None:
        """Action.return_to_launch()."""
        self._stop_stream()
        check(
            self,
            "return to launch",
            self._call(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, self._action.return_to_launch),
        )

    def disarm(self) -> None:
        """Action.disarm()."""
        self._stop_stream()
        check(self, "disarm", self._call(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, self._action.disarm))

    def close(self) -> None:
        """Stop feeding MAVSDK, then destroy its instance (a destroyed instance fed one more
        frame would crash the process)."""
        self._stop.set()
        self._link.remove_listener(self.sysid, self._feed)
        self._mavsdk.destroy()
