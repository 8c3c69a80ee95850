"""Planning: Algorithm 1's graph, discovered-edge loops, Algorithm 2, and the planners."""

from coopnav_mav.planning.base import GRAPH_MODES, Decision, Planner, Problem
from coopnav_mav.planning.edges import EdgeLoop, edge_loops, edge_mask, frontier
from coopnav_mav.planning.graph import GridGraph, Weights, path_cost, path_time, to_networkx
from coopnav_mav.planning.poi import loop_points_of_interest, points_of_interest
from coopnav_mav.planning.registry import PLANNERS, make_planner
from coopnav_mav.planning.thesis import ThesisPlanner

__all__ = [
    "GRAPH_MODES",
    "PLANNERS",
    "Decision",
    "EdgeLoop",
    "GridGraph",
    "Planner",
    "Problem",
    "ThesisPlanner",
    "Weights",
    "edge_loops",
    "edge_mask",
    "frontier",
    "loop_points_of_interest",
    "make_planner",
    "path_cost",
    "path_time",
    "points_of_interest",
    "to_networkx",
]
