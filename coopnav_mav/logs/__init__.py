"""Run logs: the mission log (JSON lines) and the MAVLink telemetry logs (.tlog)."""

from coopnav_mav.logs.jsonl import MissionLog, read_records
from coopnav_mav.logs.tlog import TlogWriter, read_tlog

__all__ = ["MissionLog", "TlogWriter", "read_records", "read_tlog"]
