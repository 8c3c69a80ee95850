"""A battery that drains while armed: remaining charge, voltage and current for the telemetry."""

from __future__ import annotations

from dataclasses import dataclass

CELL_FULL_V = 4.2
CELL_EMPTY_V = 3.2  # the voltage is linear in the remaining charge between these
IDLE_CURRENT_A = 0.5
ARMED_CURRENT_A = 10.0
SPEED_CURRENT = 0.5
"""Extra current at the top horizontal speed, as a share of the hover current: a
multirotor in fast forward flight draws more than hovering."""


@dataclass
class Battery:
    """Charge as a fraction of full. Armed it drains by `drain_per_s` (fraction per simulated
    second of hover, more the faster it flies: `load`) down to `floor`; disarmed it holds.
    `cells` sets the voltage (a LiPo pack)."""

    cells: int
    remaining: float = 1.0
    consumed_mah: float = 0.0
    load: float = 0.0
    """Horizontal speed over the vehicle's top speed, 0 to 1."""

    def step(self, dt: float, armed: bool, drain_per_s: float, floor: float) -> None:
        """Advance `dt` simulated seconds."""
        self.consumed_mah += self.current_a(armed) * dt / 3.6
        if armed and self.remaining > floor:
            drained = drain_per_s * (1 + SPEED_CURRENT * self.load) * dt
            self.remaining = max(floor, self.remaining - drained)

    def voltage(self) -> float:
        """Pack voltage, V."""
        return self.cells * (CELL_EMPTY_V + (CELL_FULL_V - CELL_EMPTY_V) * self.remaining)

    def current_a(self, armed: bool) -> float:
        """Current draw, A: hover (and more with speed) when armed, electronics when not."""
        return ARMED_CURRENT_A * (1 + SPEED_CURRENT * self.load) if armed else IDLE_CURRENT_A
