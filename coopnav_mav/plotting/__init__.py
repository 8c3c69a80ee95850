"""Pictures in the thesis's style: maps, POIs, trajectories, flown paths, time-vs-radius curves.

Cell colours follow the thesis: free space green, obstacle boundary blue, obstacle red,
undiscovered cells darkened; the discovered edge is a closed black line, dashed so that it
stays apart from the flown path (solid black with a white halo). Everything is
drawn on ``matplotlib.figure.Figure`` objects rendered by Agg, so no screen is needed and
pyplot's global state is never touched.

One module per job: ``style`` (colours and line styles), ``maps`` (``draw_mission``, a
mission on its map), ``missions`` (a simulated mission's step panels, flown paths and
animation), ``sweeps`` (time-vs-radius curves) and ``files`` (figure formats and saving).
Import from the module; the package itself loads nothing.
"""
