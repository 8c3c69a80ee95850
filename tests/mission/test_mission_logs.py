"""The mission log and the tlogs: append-only, flushed per record, readable after a kill."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from coopnav_mav.logs import MissionLog, TlogWriter, read_records, read_tlog
from coopnav_mav.mavlink.link import mavlink
from coopnav_mav.mission.report import ReportError, build_report


def test_records_are_on_disk_as_soon_as_written(tmp_path):
    log = MissionLog(tmp_path / "mission.jsonl")
    log.write("config", config={"name": "x"})
    log.write("event", event="armed", vehicle="low")
    lines = (tmp_path / "mission.jsonl").read_text().splitlines()
    assert [json.loads(line)["type"] for line in lines] == ["config", "event"]
    log.close()


def test_a_killed_writer_leaves_every_record_it_wrote(tmp_path):
    path = tmp_path / "mission.jsonl"
    script = (f"from coopnav_mav.logs import MissionLog\nimport os\nlog = MissionLog({str(path)!r})"
              "\nfor i in range(5): log.write('step', step=i)\nos.kill(os.getpid(), 9)\n")
    subprocess.run([sys.executable, "-c", script], check=False)
    records, warning = read_records(path)
    assert [r["step"] for r in records] == list(range(5)) and warning is None


def test_a_truncated_last_line_is_reported_not_fatal(tmp_path):
    path = tmp_path / "mission.jsonl"
    path.write_text('{"type": "config"}\n{"type": "step", "st')
    records, warning = read_records(path)
    assert records == [{"type": "config"}]
    assert "last line (2) is truncated" in warning


def test_a_bad_line_in_the_middle_is_an_error(tmp_path):
    path = tmp_path / "mission.jsonl"
    path.write_text('{"type": "config"}\nnot json\n{"type": "summary"}\n')
    with pytest.raises(ValueError, match="line 2 is not valid JSON"):
        read_records(path)


def test_report_of_a_directory_without_a_log_is_one_clear_error(tmp_path):
    with pytest.raises(ReportError, match=r"no mission\.jsonl"):
        build_report(tmp_path)


def test_tlog_framing_reads_back_with_pymavlink(tmp_path):
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    tlog = TlogWriter(tmp_path / "low.tlog")
    sent = [mav.heartbeat_encode(6, 8, 0, 0, 4),
            mav.set_position_target_local_ned_encode(0, 1, 1, 1, 0x0DF8, 2.0, 4.0, -2.0,
                                                     0, 0, 0, 0, 0, 0, 0, 0)]
    for msg in sent:
        tlog.write_frame(msg.pack(mav))
    tlog.close()
    data = (tmp_path / "low.tlog").read_bytes()
    assert len(data) == sum(8 + len(m.get_msgbuf()) for m in sent)
    back = read_tlog(tmp_path / "low.tlog")
    assert [m.get_type() for m in back] == ["HEARTBEAT", "SET_POSITION_TARGET_LOCAL_NED"]
    assert (back[1].x, back[1].y, back[1].z) == (2.0, 4.0, -2.0)
    assert abs(back[0]._timestamp - os.path.getmtime(tmp_path / "low.tlog")) < 60
