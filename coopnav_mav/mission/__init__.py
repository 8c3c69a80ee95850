"""The ground station: grid <-> local NED frames, the window sensor, the step cycle for two
vehicles with start-up, abort and landing, ``coopnav run`` and ``coopnav report``.

Imports are per module (``coopnav_mav.mission.run``, ``.manager``, ...): ``coopnav``'s parser
loads ``coopnav_mav.mission.cli`` without pulling in the MAVLink stacks.
"""
