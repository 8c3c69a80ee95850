"""Scouting: the high vehicle flies ahead of the low one along the low vehicle's plan.

In the thesis the high vehicle hovers over the low one, so the known map grows only
around the low vehicle. A scouting planner wraps a low-vehicle planner (``scout-NAME``
for every planner NAME but the oracle) and also moves the high vehicle, one cell per
cycle like the low one, within a leash: after the move the two are at most
``Problem.max_lead_cells`` cells apart (Chebyshev). The simulator's leash is
``[vehicles.high] max_lead_cells``, by default and at most r - 1, so the low vehicle and
every cell it may step into next stay inside the high vehicle's window (in view, in radio
range): a leash of r would let the low vehicle plan a step into a cell nobody has seen,
which may be an obstacle.

Where to: the cells whose discovery helps the low vehicle most are the ones its plan is
about to rely on and nobody has seen, so the high vehicle aims at the first unknown cell
of the low vehicle's planned trajectory (when all of it is known, at its cell furthest
along that is within the leash of the low vehicle's next cell), and takes the king move
(or stays) that keeps the leash and brings it closest to that aim: least Chebyshev
distance, then least squared straight-line distance, then the lowest node number. It
flies high, so obstacles do not stop it. With both vehicles moving one cell per cycle
the lead builds where the low vehicle's path bends or goes round an obstacle the high
vehicle flies over.

The low vehicle's decision is the wrapped planner's, from the low vehicle's cell and on
the map the high vehicle revealed; a scouting planner with the high vehicle over the low
one decides exactly as the wrapped planner does.
"""

from __future__ import annotations

import dataclasses

from coopnav_mav.grid import Coord, KnownMap
from coopnav_mav.planning.base import Decision, Planner, Problem


def chebyshev(a: Coord, b: Coord) -> int:
    """Cells between a and b in king moves."""
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


class ScoutPlanner:
    """A low-vehicle planner plus the high vehicle's scouting move (module docstring)."""

    def __init__(self, base: Planner, problem: Problem) -> None:
        self.base = base
        self.problem = problem
        self.lead = problem.max_lead_cells

    def plan(self, known: KnownMap, at: Coord) -> Decision:
        """The decision with the high vehicle over the low one at ``at``."""
        return self.plan_pair(known, at, at)

    def plan_pair(self, known: KnownMap, low: Coord, high: Coord) -> Decision:
        """The wrapped planner's decision from ``low``, with ``high_cell`` the high
        vehicle's next cell from ``high``."""
        d = self.base.plan(known, low)
        if d.next_cell is None:
            return d
        return dataclasses.replace(d, high_cell=self.high_step(high, d, known))

    def aim(self, d: Decision, known: KnownMap) -> Coord:
        """The first unknown cell of the planned trajectory; if there is none, its
        furthest cell from the next cell on before the first beyond the leash."""
        nxt = d.next_cell
        assert nxt is not None
        trajectory = d.trajectory[1:] if d.trajectory else (nxt,)
        unknown = next((c for c in trajectory if c not in known), None)
        if unknown is not None:
            return unknown
        aim = nxt
        for cell in trajectory:
            if chebyshev(cell, nxt) > self.lead:
                break
            aim = cell
        return aim

    def high_step(self, high: Coord, d: Decision, known: KnownMap) -> Coord:
        """The high vehicle's king move (or stay) toward ``aim`` within the leash."""
        nxt, aim, world = d.next_cell, self.aim(d, known), self.problem.world
        assert nxt is not None
        best: tuple[int, int, int] | None = None
        out = high
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                c = (high[0] + dx, high[1] + dy)
                if not world.in_bounds(c) or chebyshev(c, nxt) > self.lead:
                    continue
                key = (
                    chebyshev(c, aim),
                    (c[0] - aim[0]) ** 2 + (c[1] - aim[1]) ** 2,
                    world.index(c),
                )
                if best is None or key < best:
                    best, out = key, c
        if best is None:  # the high vehicle was beyond the leash: come back over the low
            return nxt
        return out
