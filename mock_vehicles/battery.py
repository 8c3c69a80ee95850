"""A battery that drains while armed: remaining charge, voltage and current for the telemetry."""

from __future__ import annotations

from dataclasses import dataclass

CELL_FULL_V = 4.2
CELL_EMPTY_V = 3.2  # the voltage is linear in the remaining charge between these
IDLE_CURRENT_A = 0.5
ARMED_CURRENT_A = 10.0


@dataclass
class Battery:
    """Charge as a fraction of full. Armed it drains by `drain_per_s` (fraction per simulated
    second) down to `floor`; disarmed it holds. `cells` sets the voltage (a LiPo pack)."""

    cells: int
    remaining: float = 1.0
    consumed_mah: float = 0.0

    def step(self, dt: float, armed: bool, drain_per_s: float, floor: float) -> None:
        """Advance `dt` simulated seconds."""
        self.consumed_mah += self.current_a(armed) * dt / 3.6
        if armed and self.remaining > floor:
            self.remaining = max(floor, self.remaining - drain_per_s * dt)

    def voltage(self) -> float:
        """Pack voltage, V."""
        return self.cells * (CELL_EMPTY_V + (CELL_FULL_V - CELL_EMPTY_V) * self.remaining)

    @staticmethod
    def current_a(armed: bool) -> float:
        """Current draw, A: hovering when armed, electronics only when not."""
        return ARMED_CURRENT_A if armed else IDLE_CURRENT_A
