"""The planner registry: names usable as ``--planner NAME`` and ``[mission] planner``."""

from __future__ import annotations

from collections.abc import Callable

from coopnav_mav.planning.base import Planner, Problem
from coopnav_mav.planning.dstar_lite import DStarLitePlanner
from coopnav_mav.planning.frontier import FrontierPlanner
from coopnav_mav.planning.lookahead import LookaheadPlanner
from coopnav_mav.planning.optimistic import LearnedPlanner, OptimisticPlanner
from coopnav_mav.planning.oracle import OraclePlanner
from coopnav_mav.planning.scout import ScoutPlanner
from coopnav_mav.planning.thesis import ThesisPlanner

BASE_PLANNERS: dict[str, Callable[[Problem], Planner]] = {
    "thesis": ThesisPlanner,
    "poi-lookahead": LookaheadPlanner,
    "dstar-lite": DStarLitePlanner,
    "frontier": FrontierPlanner,
    "optimistic": OptimisticPlanner,
    "learned": LearnedPlanner,
    "oracle": OraclePlanner,
}


def _scouting(name: str) -> Callable[[Problem], Planner]:
    return lambda problem: ScoutPlanner(BASE_PLANNERS[name](problem), problem)


PLANNERS: dict[str, Callable[[Problem], Planner]] = {
    **BASE_PLANNERS,
    **{f"scout-{name}": _scouting(name) for name in BASE_PLANNERS if name != "oracle"},
}


def make_planner(name: str, problem: Problem) -> Planner:
    """A fresh planner of the given registered name for one mission."""
    try:
        factory = PLANNERS[name]
    except KeyError:
        raise ValueError(f"unknown planner {name!r}; choose one of {', '.join(PLANNERS)}") from None
    return factory(problem)
