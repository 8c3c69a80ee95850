"""Run logs: the mission log (JSON lines) and the MAVLink telemetry logs (.tlog)."""

from coopnav_mav.logs.jsonl import (
    MissionLog,
    MissionObserver,
    Record,
    RecordTail,
    VehicleSampler,
    read_records,
)
from coopnav_mav.logs.tlog import TlogWriter, read_tlog

__all__ = ["MissionLog", "MissionObserver", "Record", "RecordTail", "TlogWriter",
           "VehicleSampler", "read_records", "read_tlog"]
