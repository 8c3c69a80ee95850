"""The planner registry: names usable as ``--planner NAME`` and ``[mission] planner``."""

from __future__ import annotations

from collections.abc import Callable

from coopnav_mav.planning.base import Planner, Problem
from coopnav_mav.planning.thesis import ThesisPlanner

PLANNERS: dict[str, Callable[[Problem], Planner]] = {
    "thesis": ThesisPlanner,
}


def make_planner(name: str, problem: Problem) -> Planner:
    """A fresh planner of the given registered name for one mission."""
    try:
        factory = PLANNERS[name]
    except KeyError:
        raise ValueError(f"unknown planner {name!r}; choose one of {', '.join(PLANNERS)}") from None
    return factory(problem)
