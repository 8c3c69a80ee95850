"""Vehicle links: connection URLs, heartbeats, commands with retries, setpoints, telemetry;
PX4 and ArduPilot flavours; a pymavlink backend and a MAVSDK backend behind one interface."""

from __future__ import annotations

from typing import Any

from coopnav_mav.mavlink.flavour import ARDUPILOT, PX4, Autopilot, Flavour, flavour_of
from coopnav_mav.mavlink.link import MavlinkLink
from coopnav_mav.mavlink.types import (
    CommandError,
    CommandResult,
    Geodetic,
    LandedState,
    Ned,
    Telemetry,
    VehicleError,
)
from coopnav_mav.mavlink.urls import UrlError, normalize_url
from coopnav_mav.mavlink.vehicle import Vehicle, arm_when_ready, goto, wait_landed


def make_vehicle(
    backend: str, name: str, link: MavlinkLink, sysid: int, flavour: Flavour, **options: Any
) -> Vehicle:
    """A vehicle of the named backend (one of ``coopnav_mav.config.schema.BACKENDS``) on ``link``
    (MAVSDK is imported only when asked for)."""
    if backend == "mavsdk":
        from coopnav_mav.mavlink.mavsdk_vehicle import MavsdkVehicle

        return MavsdkVehicle(name, link, sysid, flavour, **options)
    if backend == "pymavlink":
        from coopnav_mav.mavlink.pymavlink_vehicle import PymavlinkVehicle

        return PymavlinkVehicle(name, link, sysid, flavour, **options)
    raise ValueError(f"unknown backend {backend!r}")


__all__ = [
    "ARDUPILOT",
    "PX4",
    "Autopilot",
    "CommandError",
    "CommandResult",
    "Flavour",
    "Geodetic",
    "LandedState",
    "MavlinkLink",
    "Ned",
    "Telemetry",
    "UrlError",
    "Vehicle",
    "VehicleError",
    "arm_when_ready",
    "flavour_of",
    "goto",
    "make_vehicle",
    "normalize_url",
    "wait_landed",
]
