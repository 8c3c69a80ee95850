"""Values the vehicle links hand out: command results, telemetry snapshots, errors."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from pymavlink.dialects.v20 import common as mavlink

from coopnav_mav.geometry import Geodetic, Ned
from coopnav_mav.geometry import origin_from as origin_from  # the backends' import


class CommandResult(Enum):
    """Outcome of a MAVLink command: the COMMAND_ACK result (MAV_RESULT), or why there was
    none."""

    ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
    TEMPORARILY_REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    DENIED = mavlink.MAV_RESULT_DENIED
    UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED
    FAILED = mavlink.MAV_RESULT_FAILED
    IN_PROGRESS = mavlink.MAV_RESULT_IN_PROGRESS
    CANCELLED = 6  # MAV_RESULT_CANCELLED, a name pymavlink 2.4.50's dialects lack
    TIMEOUT = 100
    NO_LINK = 101

    @classmethod
    def from_ack(cls, result: int) -> CommandResult:
        """The member for a MAV_RESULT value (unknown values count as FAILED)."""
        try:
            return cls(result)
        except ValueError:
            return cls.FAILED


class LandedState(Enum):
    """MAV_LANDED_STATE, as EXTENDED_SYS_STATE reports it."""

    UNKNOWN = mavlink.MAV_LANDED_STATE_UNDEFINED
    ON_GROUND = mavlink.MAV_LANDED_STATE_ON_GROUND
    IN_AIR = mavlink.MAV_LANDED_STATE_IN_AIR
    TAKEOFF = mavlink.MAV_LANDED_STATE_TAKEOFF
    LANDING = mavlink.MAV_LANDED_STATE_LANDING


@dataclass(frozen=True)
class Telemetry:
    """One snapshot of what a vehicle reported last."""

    position: Ned | None
    """LOCAL_POSITION_NED in the vehicle's own local frame."""
    origin: Geodetic | None
    """Geodetic position of the vehicle's local-frame origin, once known."""
    armed: bool
    mode: str
    landed: LandedState
    alive: bool
    """A heartbeat arrived within the link-loss timeout, and (once the vehicle has sent a
    believable position) a believable position within the telemetry timeout."""
    position_ok: bool
    """The autopilot reports a usable position estimate (EKF / SYS_STATUS)."""
    heartbeat_ok: bool = True
    """A heartbeat arrived within the link-loss timeout (commands can reach the vehicle)."""
    heartbeats: int = 0
    """Heartbeats received so far: a mode read after a command is current once this grew."""
    stale_reason: str | None = None
    """Why ``alive`` is False: no heartbeat, or no believable position (and the last
    rejected sample's reason)."""


@dataclass(frozen=True)
class LinkReport:
    """What the link saw around one vehicle that no telemetry field says: samples the guard
    dropped, setpoints the fence kept back, ACKs nobody waited for, other ground stations,
    frames without a valid signature."""

    rejected: int
    rejection: str | None
    blocked: int
    blocked_reason: str | None
    stray_acks: int
    other_gcs: frozenset[int]
    unsigned: int = 0
    badly_signed: int = 0
    signing_reason: str | None = None
    """Frames from the vehicle without a valid signature (dropped when signatures are
    required): unsigned ones, ones with a bad, replayed or stale signature, the last why."""
    internal_error: str | None = None
    """A bug in the link around the vehicle (``MavlinkLink.internal_error``): a link
    thread that stopped, or an error handling the vehicle's frames or setpoints."""


class VehicleError(RuntimeError):
    """A vehicle failed in a way that ends the mission; the message is one sentence."""


class CommandError(VehicleError):
    """A command that was denied, unsupported, failed or never acknowledged."""

    def __init__(self, message: str, result: CommandResult) -> None:
        super().__init__(message)
        self.result = result
