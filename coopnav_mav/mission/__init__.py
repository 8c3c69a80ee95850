"""The ground station: grid <-> local NED frames, the window sensor, the step cycle for two
vehicles with start-up, abort and landing, the run directory's report and exports
(``coopnav run`` and ``coopnav report`` are in ``coopnav_mav.cli``).

Imports are per module (``coopnav_mav.mission.run``, ``.manager``, ...), so a module that
needs one of them does not pull in the MAVLink stacks with the rest.
"""
