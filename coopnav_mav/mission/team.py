"""The vehicles of one mission, held by role: the low vehicle that walks the map, the high
one that watches it, and which of them anchors the mission frame and its clock."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from coopnav_mav.mavlink.vehicle import Vehicle


@dataclass(frozen=True, eq=False)
class Team:
    """Who flies, by role. The ``anchor`` role's ground position and geodetic origin place
    the mission frame (its start cell under it) and its own clock times the phases: the low
    vehicle by default, the one that stands on the start cell."""

    low: Vehicle
    high: Vehicle
    anchor_role: str = "low"

    def __post_init__(self) -> None:
        if self.anchor_role not in self.roles:
            raise ValueError(f"anchor_role must be one of {self.roles}, not {self.anchor_role!r}")

    @property
    def roles(self) -> tuple[str, ...]:
        """The roles in take-off order: the high vehicle first, clear of the low one."""
        return ("high", "low")

    def __getitem__(self, role: str) -> Vehicle:
        return self.high if role == "high" else self.low if role == "low" else _no_role(role)

    def __iter__(self) -> Iterator[Vehicle]:
        """The vehicles in take-off order."""
        return (self[r] for r in self.roles)

    def role(self, vehicle: Vehicle) -> str:
        """The role ``vehicle`` flies (by identity, not by its name)."""
        for r in self.roles:
            if self[r] is vehicle:
                return r
        raise KeyError(f"{vehicle.name} is not in this team")

    @property
    def anchor(self) -> Vehicle:
        """The vehicle whose frame and clock the mission's are."""
        return self[self.anchor_role]

    def others(self, vehicle: Vehicle) -> list[Vehicle]:
        """Every team member but ``vehicle``."""
        return [v for v in self if v is not vehicle]


def _no_role(role: str) -> Vehicle:
    raise KeyError(f"no {role!r} role in the team (roles: high, low)")
