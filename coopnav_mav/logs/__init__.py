"""Run logs: the mission log (JSON lines of ``records`` and ``events``) and the MAVLink
telemetry logs."""

from coopnav_mav.logs.events import AutopilotFenceEvent, EventRecord, FenceEvent, FramesEvent
from coopnav_mav.logs.fields import RecordError
from coopnav_mav.logs.jsonl import (
    MissionLog,
    MissionObserver,
    RecordTail,
    VehicleSampler,
    read_records,
)
from coopnav_mav.logs.records import (
    Approach,
    ConfigRecord,
    FlownStepRecord,
    MissionSetup,
    Phases,
    Record,
    SummaryRecord,
    VehicleOutcome,
    record_from_json,
)
from coopnav_mav.logs.tlog import TlogWriter, Traffic, read_tlog, traffic

__all__ = [
    "Approach",
    "AutopilotFenceEvent",
    "ConfigRecord",
    "EventRecord",
    "FenceEvent",
    "FlownStepRecord",
    "FramesEvent",
    "MissionLog",
    "MissionObserver",
    "MissionSetup",
    "Phases",
    "Record",
    "RecordError",
    "RecordTail",
    "SummaryRecord",
    "TlogWriter",
    "Traffic",
    "VehicleOutcome",
    "VehicleSampler",
    "read_records",
    "read_tlog",
    "record_from_json",
    "traffic",
]
