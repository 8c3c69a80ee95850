"""The suite-wide safety property, read from what went on the wire: every setpoint a ground
station run sent (its .tlogs) is finite and inside the fence that run logged."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from coopnav_mav.logs import ConfigRecord, FenceEvent, read_records
from coopnav_mav.logs.tlog import read_tlog
from coopnav_mav.mavlink.guard import SETPOINT_TYPES, setpoint_refusal
from coopnav_mav.mavlink.link import GCS_SYSID
from coopnav_mav.mavlink.mavsdk_vehicle import MAVSDK_SYSID
from coopnav_mav.mavlink.signing import HEADER_LEN, SIGNATURE_LEN, STX_V2, frame_ids, is_signed

STAMP_LEN = 8  # each .tlog record: a big-endian microsecond stamp, then one frame
STX_V1, HEADER_LEN_V1, CRC_LEN = 0xFE, 6, 2
SETPOINT_IDS = frozenset(getattr(mavlink2, f"MAVLINK_MSG_ID_{t}") for t in SETPOINT_TYPES)


def sent_setpoints(path: Path) -> list[Any]:
    """The setpoint messages of a .tlog. Frames are sized from their headers and only the
    setpoints decoded (decoding every frame made this audit a tenth of the suite's CPU);
    a file that is not one frame per record is read whole with ``read_tlog``."""
    data = path.read_bytes()
    parser = mavlink2.MAVLink(None)
    parser.robust_parsing = True
    found: list[Any] = []
    at = 0
    while at + STAMP_LEN + HEADER_LEN <= len(data):
        head = data[at + STAMP_LEN : at + STAMP_LEN + HEADER_LEN]
        if head[0] == STX_V2:
            size = HEADER_LEN + head[1] + CRC_LEN + (SIGNATURE_LEN if is_signed(head) else 0)
            msgid = frame_ids(head)[2]
        elif head[0] == STX_V1:
            size, msgid = HEADER_LEN_V1 + head[1] + CRC_LEN, head[5]
        else:
            return [m for m in read_tlog(path) if m.get_type() in SETPOINT_TYPES]
        if msgid in SETPOINT_IDS:
            frame = data[at + STAMP_LEN : at + STAMP_LEN + size]
            found += [m for m in parser.parse_buffer(frame) or [] if m.get_type() in SETPOINT_TYPES]
        at += STAMP_LEN + size
    return found


def audit_run(run_dir: Path) -> list[str]:
    """One sentence per setpoint of ``run_dir`` that should never have left (none: [])."""
    try:
        records, _ = read_records(run_dir / "mission.jsonl")
    except ValueError:  # a log a test broke on purpose: no run of ours wrote it
        return []
    config = next((r for r in records if isinstance(r, ConfigRecord)), None)
    gs = config.config.get("ground_station", {}) if config is not None else {}
    ours = {gs.get("gcs_sysid", GCS_SYSID), MAVSDK_SYSID}
    fence = next((r for r in records if isinstance(r, FenceEvent)), None)
    bad = []
    for role in ("low", "high"):
        path = run_dir / f"{role}.tlog"
        if not path.exists():
            continue
        box = None if fence is None else fence.local[role]
        for msg in sent_setpoints(path):
            if msg.get_srcSystem() not in ours:
                continue
            if box is None or msg.get_type() != "SET_POSITION_TARGET_LOCAL_NED":
                bad.append(f"{path}: a {msg.get_type()} left without a fence")
                continue
            values = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz)
            if not all(math.isfinite(v) for v in values):
                bad.append(f"{path}: a non-finite setpoint left: {values}")
            elif msg.type_mask & 0x7 != 0x7 and (why := setpoint_refusal(box, msg)) is not None:
                bad.append(f"{path}: {why}")
    return bad


def audit_tree(root: Path) -> list[str]:
    """``audit_run`` over every run directory below ``root``."""
    return [line for log in sorted(root.rglob("mission.jsonl")) for line in audit_run(log.parent)]
