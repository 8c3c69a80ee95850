"""coopnav-mav: cooperative navigation of two multirotors in a partially known world.

The planner of Crowley's thesis (points of interest on the discovered edge, Dijkstra on
the weighted digraph of Algorithm 1), a grid simulator, and a MAVLink ground station
that flies the plan on PX4, ArduPilot or the bundled mock vehicles.
"""

__version__ = "0.1.0"
