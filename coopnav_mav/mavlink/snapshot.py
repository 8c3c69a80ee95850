"""What the preflight checks read from one vehicle, as plain data: its last messages (each
asked for once with MAV_CMD_REQUEST_MESSAGE when it has not come) and its parameters."""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from coopnav_mav.mavlink.flavour import Autopilot, flavour_of
from coopnav_mav.mavlink.link import MavlinkLink, mavlink
from coopnav_mav.mavlink.mission_protocol import MissionClient
from coopnav_mav.mavlink.types import CommandResult, VehicleError

MESSAGES = (
    "AUTOPILOT_VERSION",
    "GPS_RAW_INT",
    "SYS_STATUS",
    "BATTERY_STATUS",
    "HOME_POSITION",
    "EKF_STATUS_REPORT",
    "ESTIMATOR_STATUS",
)
"""The messages the checks read; ``REFRESHED`` are asked for again on each read."""
REFRESHED = frozenset({"GPS_RAW_INT", "EKF_STATUS_REPORT"})
NOT_ON = {Autopilot.PX4: {"EKF_STATUS_REPORT"}, Autopilot.ARDUPILOT: {"ESTIMATOR_STATUS"}}
"""Messages an autopilot does not send (PX4 SITL answers FAILED for EKF_STATUS_REPORT)."""


@dataclass(frozen=True)
class Reading:
    """One read: the messages by type (their fields), parameters (None: no answer), the
    heartbeat's age (wall s) and the signing state (``off``, ``signed``, ``unsigned``)."""

    messages: dict[str, dict[str, Any]]
    params: dict[str, float | None]
    heartbeat_age_s: float
    signing: str


def read_vehicle(
    link: MavlinkLink, sysid: int, autopilot: Autopilot, param_names: Iterable[str]
) -> Reading:
    """Ask for each message the checks read that has not come (``REFRESHED`` ones always),
    read ``param_names`` (PARAM_REQUEST_READ), and take the vehicle's state."""
    state = link.state(sysid)
    for name in MESSAGES:
        if name in NOT_ON[autopilot] or (name in state.messages and name not in REFRESHED):
            continue
        msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
        answer = link.command_long(
            sysid, mavlink.MAV_CMD_REQUEST_MESSAGE, [msg_id], timeout_s=0.3, retries=2
        )
        if answer is CommandResult.ACCEPTED:
            link.wait_for(functools.partial(state.messages.__contains__, name), 0.3)
    client = MissionClient(link, sysid, timeout_s=0.3, retries=3)
    params: dict[str, float | None] = {}
    for name in param_names:
        try:
            params[name] = client.get_param(name, flavour_of(autopilot).bytewise_params)
        except VehicleError:
            params[name] = None
    messages = {k: m.to_dict() for k, m in dict(state.messages).items() if k in MESSAGES}
    signing = "off" if link.signing is None else "signed" if state.signs else "unsigned"
    return Reading(messages, params, state.heartbeat_age(), signing)
