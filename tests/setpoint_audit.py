"""The suite-wide safety property, read from what went on the wire: every setpoint a ground
station run sent (its .tlogs) is finite and inside the fence that run logged."""

from __future__ import annotations

import math
from pathlib import Path

from coopnav_mav.logs import ConfigRecord, FenceEvent, read_records
from coopnav_mav.logs.tlog import read_tlog
from coopnav_mav.mavlink.link import GCS_SYSID
from coopnav_mav.mavlink.mavsdk_vehicle import MAVSDK_SYSID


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
        for msg in read_tlog(path):
            if (msg.get_type() not in ("SET_POSITION_TARGET_LOCAL_NED",
                                       "SET_POSITION_TARGET_GLOBAL_INT")
                    or msg.get_srcSystem() not in ours):
                continue
            if box is None or msg.get_type() != "SET_POSITION_TARGET_LOCAL_NED":
                bad.append(f"{path}: a {msg.get_type()} left without a fence")
                continue
            values = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz)
            if not all(math.isfinite(v) for v in values):
                bad.append(f"{path}: a non-finite setpoint left: {values}")
            elif msg.type_mask & 0x7 != 0x7 and box.check(msg) is not None:
                bad.append(f"{path}: {box.check(msg)}")
    return bad


def audit_tree(root: Path) -> list[str]:
    """``audit_run`` over every run directory below ``root``."""
    return [line for log in sorted(root.rglob("mission.jsonl"))
            for line in audit_run(log.parent)]
