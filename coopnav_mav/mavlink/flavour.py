"""PX4 and ArduPilot differences in one place: mode numbers, setpoint mask, take-off style."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from pymavlink.dialects.v20 import common as mavlink


class Autopilot(StrEnum):
    """The autopilot family, detected from the vehicle's HEARTBEAT."""

    PX4 = "px4"
    ARDUPILOT = "ardupilot"

    @classmethod
    def from_heartbeat(cls, autopilot_id: int) -> Autopilot | None:
        """PX4 for MAV_AUTOPILOT_PX4 (12), ArduPilot for MAV_AUTOPILOT_ARDUPILOTMEGA (3)."""
        return {mavlink.MAV_AUTOPILOT_PX4: cls.PX4,
                mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA: cls.ARDUPILOT}.get(autopilot_id)


def _px4(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


@dataclass(frozen=True)
class Flavour:
    """What differs between autopilots for the operations the ground station uses."""

    autopilot: Autopilot
    modes: dict[str, int]
    """Mode name -> custom_mode for MAV_CMD_DO_SET_MODE (param 2)."""
    setpoint_mode: str
    """The mode that follows SET_POSITION_TARGET_LOCAL_NED: OFFBOARD or GUIDED."""
    position_type_mask: int
    """SET_POSITION_TARGET_LOCAL_NED type_mask that uses position only (plus yaw)."""
    position_velocity_type_mask: int
    """The type_mask that uses position and velocity (feed-forward), as documented."""
    hold_tolerance_m: float
    """How far from a position setpoint the vehicle may hover (PX4 SIH wanders 0.3-0.9 m):
    an arrival tolerance it can always meet."""
    offboard_takeoff: bool
    """PX4 climbs on the streamed setpoint in OFFBOARD; ArduPilot needs NAV_TAKEOFF."""
    setpoint_lead_in_s: float
    """How long setpoints stream before the switch into ``setpoint_mode``: PX4's docs ask
    for a stream above 2 Hz (measured SITL takes one setpoint); 0.5 s at 20 Hz is ten."""
    arming_mode: str
    """The mode a vehicle is put in before arming: one that arms without a setpoint stream
    (PX4 returns to OFFBOARD after a landing and refuses to arm there until setpoints
    stream; ArduPilot takes off only from GUIDED)."""
    landing_modes: tuple[str, ...] = ("LAND", "RTL")
    """Modes in which the vehicle is coming down on its own."""

    def mode_name(self, custom_mode: int) -> str:
        """The name of a HEARTBEAT custom_mode, or ``MODE_<n>`` if unknown."""
        if self.autopilot is Autopilot.PX4 and (custom_mode >> 16) & 0xFF != 4:
            custom_mode &= 0x00FF0000  # sub mode only matters in AUTO
        for name, number in self.modes.items():
            if number == custom_mode:
                return name
        return f"MODE_{custom_mode}"

    def takeoff_params(self, altitude_m: float) -> list[float]:
        """The seven params of MAV_CMD_NAV_TAKEOFF (PX4: NaN = its own defaults)."""
        if self.autopilot is Autopilot.PX4:
            return [math.nan] * 7
        return [0.0] * 6 + [altitude_m]

    def land_params(self) -> list[float]:
        """The seven params of MAV_CMD_NAV_LAND: land here."""
        if self.autopilot is Autopilot.PX4:
            return [0.0] * 3 + [math.nan] * 4
        return [0.0] * 7

    def set_mode_params(self, mode: str) -> list[float]:
        """Params 1-3 of MAV_CMD_DO_SET_MODE for ``mode`` (PX4 splits main and sub mode)."""
        number = self.modes[mode]
        enabled = float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
        if self.autopilot is Autopilot.PX4:
            return [enabled, float(number >> 16 & 0xFF), float(number >> 24 & 0xFF)]
        return [enabled, float(number), 0.0]


PX4 = Flavour(
    autopilot=Autopilot.PX4,
    modes={"MANUAL": _px4(1), "ALTCTL": _px4(2), "POSCTL": _px4(3), "OFFBOARD": _px4(6),
           "STABILIZED": _px4(7), "READY": _px4(4, 1), "TAKEOFF": _px4(4, 2),
           "HOLD": _px4(4, 3), "MISSION": _px4(4, 4), "RTL": _px4(4, 5), "LAND": _px4(4, 6)},
    setpoint_mode="OFFBOARD",
    position_type_mask=0x09F8,
    position_velocity_type_mask=0x09C0,
    hold_tolerance_m=1.0,
    offboard_takeoff=True,
    setpoint_lead_in_s=0.5,
    arming_mode="HOLD",
)

ARDUPILOT = Flavour(
    autopilot=Autopilot.ARDUPILOT,
    modes={"STABILIZE": 0, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6,
           "LAND": 9, "POSHOLD": 16, "BRAKE": 17, "SMART_RTL": 21},
    setpoint_mode="GUIDED",
    position_type_mask=0x0DF8,
    position_velocity_type_mask=0x0DC0,
    hold_tolerance_m=0.5,
    offboard_takeoff=False,
    setpoint_lead_in_s=0.0,
    arming_mode="GUIDED",
    landing_modes=("LAND", "RTL", "SMART_RTL"),
)


def flavour_of(autopilot: Autopilot) -> Flavour:
    """The flavour table of an autopilot family."""
    return PX4 if autopilot is Autopilot.PX4 else ARDUPILOT
