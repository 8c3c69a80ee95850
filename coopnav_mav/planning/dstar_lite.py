"""``dstar-lite``: D* Lite (Koenig & Likhachev, 2002, the optimized version) with the
freespace assumption on the 8-connected weighted grid.

Every unknown cell is assumed free (lambda_F); a known cell costs its true weight to
enter, a known obstacle cannot be entered. The search runs from the target back to the
vehicle with the octile heuristic scaled by the cheapest weight (consistent), a binary
heap with lazy deletion, and the key modifier km, so a step that reveals cells updates
only the vertices whose outgoing edge costs changed: the 8 neighbours of each revealed
cell whose weight is not lambda_F. Revealed free cells change nothing.

Each step the vehicle moves to the neighbour s' minimising c(s, s') + g(s'), ties to the
lowest node number. In ``true-map`` mode every cell's true weight is known from the
start, so the planner follows the full-knowledge optimum (the oracle's cost).

Costs are exact integers in units of 2^-32 (each step's cost rounded up, the heuristic
rounded down, so it stays consistent): D* Lite decides by equality (g = rhs, equal keys),
and float sums of one path length in two orders differ in the last bit, which would leave
vertices looking inconsistent forever. Reported costs are within 2^-32 per step of the
real ones. Cells are held in a padded grid (one ring of blocked sentinel cells around the
map) so neighbour loops need no bounds checks; padding keeps the order of node numbers.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from coopnav_mav.grid import Coord, KnownMap
from coopnav_mav.planning.base import Decision, Problem
from coopnav_mav.planning.graph import SQRT2
from coopnav_mav.planning.support import lowest_weight, passable_weights

INF = math.inf
UNIT = 2**32


class DStarLite:
    """The incremental search itself, on flat (unpadded) weights with inf = blocked (an
    extra trailing entry, the off-map sentinel, is ignored)."""

    def __init__(
        self, width: int, height: int, weight: np.ndarray, start: int, goal: int, scale: float
    ) -> None:
        self.width, self.height = width, height
        pw = width + 2
        self._pw = pw
        padded = np.full((height + 2, pw), INF)
        padded[1:-1, 1:-1] = np.asarray(weight[: width * height], dtype=float).reshape(
            height, width
        )
        flat = padded.ravel().tolist()
        n = len(flat)
        # Cost of entering each cell by a straight and by a diagonal step.
        self._straight: list[float] = [_units(1.0, w) for w in flat]
        self._diagonal: list[float] = [_units(SQRT2, w) for w in flat]
        self.g: list[float] = [INF] * n
        self.rhs: list[float] = [INF] * n
        self._key: list[tuple[float, float, int] | None] = [None] * n
        self._heap: list[tuple[float, float, int]] = []
        # Ascending offsets, so the first of equal-cost neighbours has the lowest number.
        self._moves = [
            (dy * pw + dx, self._diagonal if dx and dy else self._straight)
            for dy in (-1, 0, 1)
            for dx in (-1, 0, 1)
            if dx or dy
        ]
        self._scale = scale * UNIT
        self.km = 0
        self.start = self._pad(start)
        self._last = self.start
        self.goal = self._pad(goal)
        self.expanded = 0
        self.rhs[self.goal] = 0
        self._push(self.goal)

    def _pad(self, flat: int) -> int:
        y, x = divmod(flat, self.width)
        return (y + 1) * self._pw + x + 1

    def _unpad(self, p: int) -> int:
        y, x = divmod(p, self._pw)
        return (y - 1) * self.width + x - 1

    def _h(self, a: int, b: int) -> int:
        """support.octile x the cheapest weight, in units, rounded down (a test pins it)."""
        # Written out rather than calling support.octile: a shared form that also takes
        # ints (no max/min, one more call per vertex) made fresh searches ~5 % slower
        # (513 x 513 maze, true-map mode: 207 -> 218 ms).
        ay, ax = divmod(a, self._pw)
        by, bx = divmod(b, self._pw)
        dx, dy = abs(ax - bx), abs(ay - by)
        if dx < dy:
            dx, dy = dy, dx
        return int(self._scale * (dx + (SQRT2 - 1.0) * dy))

    def _push(self, s: int) -> None:
        """Queue s under its current key (an older entry becomes stale)."""
        m = min(self.g[s], self.rhs[s])
        entry = (m + self._h(self.start, s) + self.km, m, s)
        self._key[s] = entry
        heapq.heappush(self._heap, entry)

    def _update(self, s: int) -> None:
        """UpdateVertex: queue s when locally inconsistent, drop it otherwise."""
        if self.g[s] != self.rhs[s]:
            self._push(s)
        else:
            self._key[s] = None

    def _best_rhs(self, s: int) -> float:
        """min over successors s' of c(s, s') + g(s')."""
        g = self.g
        best = INF
        for off, cost in self._moves:
            v = s + off
            c = cost[v] + g[v]
            if c < best:
                best = c
        return best

    def _blocked(self, s: int) -> bool:
        return self._straight[s] == INF

    def move_to(self, flat: int) -> None:
        """The vehicle is now at ``flat`` (km catches up at the next weight change)."""
        self.start = self._pad(flat)

    def set_weights(self, cells: np.ndarray, weights: np.ndarray) -> None:
        """Change the entering weight of some cells (flat indices) and repair rhs of the
        vertices whose edge into them changed."""
        if cells.size == 0:
            return
        self.km += self._h(self._last, self.start)
        self._last = self.start
        g, rhs, goal = self.g, self.rhs, self.goal
        straight, diagonal = self._straight, self._diagonal
        for flat, w in zip(cells.tolist(), weights.tolist(), strict=True):
            v = self._pad(flat)
            old_s, old_d = straight[v], diagonal[v]
            new_s, new_d = _units(1.0, w), _units(SQRT2, w)
            if new_s == old_s:
                continue
            straight[v], diagonal[v] = new_s, new_d
            gv = g[v]
            if new_s == INF and v != goal:
                g[v] = rhs[v] = INF
                self._key[v] = None
            for off, cost in self._moves:
                u = v - off
                if self._blocked(u) or u == goal:
                    continue
                old, new = (old_d, new_d) if cost is diagonal else (old_s, new_s)
                if new < old:
                    if new + gv < rhs[u]:
                        rhs[u] = new + gv
                        self._update(u)
                elif rhs[u] == old + gv:
                    rhs[u] = self._best_rhs(u)
                    self._update(u)

    def compute(self) -> None:
        """ComputeShortestPath: settle vertices until the vehicle's cell is consistent."""
        heap, key, g, rhs = self._heap, self._key, self.g, self.rhs
        moves, goal, start, straight = self._moves, self.goal, self.start, self._straight
        h, km = self._h, self.km
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            top = heap[0]
            u = top[2]
            if key[u] is not top:
                pop(heap)
                continue
            gs, rs = g[start], rhs[start]
            ms = gs if gs < rs else rs
            if not ((top[0], top[1]) < (ms + km, ms) or rs > gs):
                break
            gu, ru = g[u], rhs[u]
            m = gu if gu < ru else ru
            new = (m + h(start, u) + km, m, u)
            if top < new:
                key[u] = new
                heapq.heapreplace(heap, new)
                continue
            pop(heap)
            key[u] = None
            self.expanded += 1
            if gu > ru:
                g[u] = ru
                for off, cost in moves:
                    s = u + off
                    if straight[s] == INF or s == goal:
                        continue
                    c = cost[u] + ru
                    if c < rhs[s]:
                        rhs[s] = c
                        gs_ = g[s]
                        if gs_ == c:
                            key[s] = None
                        else:
                            ms_ = gs_ if gs_ < c else c
                            entry = (ms_ + h(start, s) + km, ms_, s)
                            key[s] = entry
                            push(heap, entry)
            else:
                g[u] = INF
                for off, cost in moves:
                    s = u + off
                    if straight[s] == INF or s == goal:
                        continue
                    if rhs[s] == cost[u] + gu:
                        rhs[s] = self._best_rhs(s)
                        self._update(s)
                self._update(u)

    def cost(self) -> float:
        """Cost of the cheapest path from the vehicle's cell to the goal (inf if none)."""
        return 0.0 if self.start == self.goal else self.rhs[self.start] / UNIT

    def next_cell(self, s: int | None = None) -> int | None:
        """The successor of s (default the vehicle's cell) on the cheapest path, as a flat
        index; ties to the lowest node number; None if the goal cannot be reached."""
        s = self.start if s is None else self._pad(s)
        g = self.g
        best, best_cost = None, INF
        for off, cost in self._moves:
            v = s + off
            c = cost[v] + g[v]
            if c < best_cost:
                best, best_cost = v, c
        return None if best is None else self._unpad(best)

    def path(self) -> list[int]:
        """The cheapest path from the vehicle's cell to the goal (flat indices)."""
        out = [self._unpad(self.start)]
        goal = self._unpad(self.goal)
        limit = self.width * self.height
        while out[-1] != goal and len(out) <= limit:
            nxt = self.next_cell(out[-1])
            if nxt is None:
                break
            out.append(nxt)
        return out


def _units(length: float, weight: float) -> float:
    """The cost of a step of ``length`` into a cell of ``weight``, in exact integer units
    rounded up (inf stays inf)."""
    return INF if weight == INF else math.ceil(length * weight * UNIT)


class DStarLitePlanner:
    """D* Lite as a planner: feed it each step's newly revealed cells, then move."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        world = problem.world
        self._true = passable_weights(problem)
        self._assumed = problem.weights.free
        true_map = problem.graph == "true-map"
        self._seen = (
            np.ones(world.width * world.height, dtype=bool)
            if true_map
            else np.zeros(world.width * world.height, dtype=bool)
        )
        initial = self._true if true_map else np.full(world.width * world.height, self._assumed)
        self.search = DStarLite(
            world.width,
            world.height,
            initial,
            world.index(problem.start),
            world.index(problem.target),
            lowest_weight(problem),
        )

    def observe(self, known: KnownMap, at: Coord) -> None:
        """Move the search's start to ``at`` and apply the cells revealed since last time
        whose true weight differs from the assumed lambda_F."""
        self.search.move_to(self.problem.world.index(at))
        mask = known.mask.ravel()
        new = np.flatnonzero(mask & ~self._seen)
        self._seen[new] = True
        changed = new[self._true[new] != self._assumed]
        self.search.set_weights(changed, self._true[changed])
        self.search.compute()

    def plan(self, known: KnownMap, at: Coord) -> Decision:
        """One planning step from ``at``."""
        world = self.problem.world
        self.observe(known, at)
        cost = self.search.cost()
        if not math.isfinite(cost):
            return Decision(
                None, reason="target unreachable: no path even with every unknown cell free"
            )
        coords = tuple(world.coord(c) for c in self.search.path())
        if len(coords) < 2:
            return Decision(None, reason="already at the target")
        return Decision(coords[1], (), self.problem.target, cost, coords)
