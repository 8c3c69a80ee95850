"""The mission log and the tlogs: append-only, flushed per record, readable after a kill."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from simulated_log import simulated_log, write_log

from coopnav_mav.cli import main
from coopnav_mav.config import load_config
from coopnav_mav.logs import (
    AutopilotFenceEvent,
    EventRecord,
    FenceEvent,
    MissionLog,
    RecordError,
    SummaryRecord,
    TlogWriter,
    read_records,
    read_tlog,
    record_from_json,
)
from coopnav_mav.mavlink.guard import Fence
from coopnav_mav.mavlink.link import mavlink
from coopnav_mav.mission.report import ReportError, build_report, load_run, report_figure
from coopnav_mav.sim import simulate

SIMPLE = Path(__file__).resolve().parents[2] / "mission_configs" / "thesis" / "simple_example.toml"
OLD_LOG = Path(__file__).with_name("logged_before_records.jsonl")
BOX = Fence((-5.0, 25.0), (-5.0, 25.0), (-120.0, 1.0))


def test_records_are_on_disk_as_soon_as_written(tmp_path):
    config, event = simulated_log(load_config(SIMPLE))[:2]
    log = MissionLog(tmp_path / "mission.jsonl")
    log.write(config)
    log.write(event)
    lines = (tmp_path / "mission.jsonl").read_text().splitlines()
    assert [json.loads(line)["type"] for line in lines] == ["config", "event"]
    log.close()


def test_a_killed_writer_leaves_every_record_it_wrote(tmp_path):
    path = tmp_path / "mission.jsonl"
    script = (
        f"from coopnav_mav.logs import EventRecord, MissionLog\nimport os\n"
        f"log = MissionLog({str(path)!r})\nfor i in range(5): "
        "log.write(EventRecord(event='mode', detail={'step': i}))\n"
        "os.kill(os.getpid(), 9)\n"
    )
    subprocess.run([sys.executable, "-c", script], check=False)
    records, warning = read_records(path)
    assert [r.detail["step"] for r in records] == list(range(5)) and warning is None


def test_every_record_reads_back_as_written(tmp_path):
    records = [
        *simulated_log(load_config(SIMPLE)),
        FenceEvent(mission=BOX, local={"low": BOX, "high": BOX}),
        AutopilotFenceEvent(
            vehicle="low", polygon=((45.0, 7.0), (45.1, 7.0), (45.1, 7.1)), ceiling_m=40.0
        ),
        EventRecord(
            event="not_landed", vehicle="high", detail={"state": "airborne", "mode": "LOITER"}
        ),
        SummaryRecord(status="failed", reached=False, reason="no heartbeat"),
    ]
    path = write_log(tmp_path / "mission.jsonl", records)
    assert read_records(path) == (records, None)


def test_the_json_is_the_format_existing_logs_have():
    """Field names on disk are the format's, so logs written before the records were
    typed still read (and a renamed dataclass field fails here)."""
    config, frames, step, *_, summary = simulated_log(load_config(SIMPLE))
    assert set(step.to_json()) == {
        "type",
        "t",
        "step",
        "cell",
        "next_cell",
        "high_cell",
        "high_next_cell",
        "pois",
        "chosen",
        "chosen_cost",
        "known_cells",
        "revisits",
        "back_and_forth",
        "observed",
        "new_cells",
        "reached",
        "plan_ms",
        "trajectory",
        "setpoint_latency_ms",
        "setpoints",
        "arrival_s",
    }
    assert set(config.to_json()) == {"type", "t", "config", "urls", "time_scale"}
    assert frames.to_json() == {
        "type": "event",
        "t": 101.0,
        "event": "frames",
        "origins": {"low": [0.0, 0.0, 0.0], "high": [0.0, 0.0, 0.0]},
        "altitudes": {"low": 2.0, "high": 6.0},
    }
    result = simulate(load_config(SIMPLE))
    assert set(result.to_json()) <= set(summary.to_json())  # run --json has sim --json's keys
    event = EventRecord(event="mode", vehicle="low", detail={"mode": "HOLD"}, t=1.0)
    assert event.to_json() == {
        "type": "event",
        "t": 1.0,
        "event": "mode",
        "vehicle": "low",
        "mode": "HOLD",
    }


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda r: r.pop("reached"), "line 3: a step record has no field 'reached'"),
        (
            lambda r: r.update(reachd=r.pop("reached")),
            "line 3: a step record has an unknown field 'reachd'",
        ),
        (lambda r: r.update(cell="1,1"), "line 3: field 'cell' of a step record is '1,1'"),
        (lambda r: r.update(type="stepp"), "line 3: unknown record type 'stepp'"),
    ],
)
def test_a_record_with_a_field_renamed_or_missing_is_one_clear_error(
    tmp_path, capsys, change, message
):
    path = write_log(tmp_path / "mission.jsonl", simulated_log(load_config(SIMPLE)))
    lines = path.read_text().splitlines()
    step = json.loads(lines[2])
    change(step)
    lines[2] = json.dumps(step)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(RecordError, match=re.escape(message)):
        read_records(path)
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"coopnav: error: {path}: {message}") and err.count("\n") == 1
    assert "not a mission log this version of coopnav wrote" in err


def test_a_log_written_before_the_records_were_typed_reads_and_writes_the_same(tmp_path):
    """``logged_before_records.jsonl``: ``coopnav run`` of simple_example by commit
    4e10c7b, the last one that wrote records as plain dicts."""
    lines = OLD_LOG.read_text().splitlines()
    for line in lines:
        assert record_from_json(json.loads(line)).to_json() == json.loads(line)
    (tmp_path / "mission.jsonl").write_text(OLD_LOG.read_text())
    report = build_report(tmp_path)
    assert report["matches_summary"] is True and report["steps"] == 13
    assert report["ratio"] == pytest.approx(1.0)


def test_a_truncated_last_line_is_reported_not_fatal(tmp_path):
    config = simulated_log(load_config(SIMPLE))[0]
    path = tmp_path / "mission.jsonl"
    path.write_text(json.dumps(config.to_json()) + '\n{"type": "step", "st')
    records, warning = read_records(path)
    assert records == [config]
    assert "last line (2) is truncated" in warning


def test_a_bad_line_in_the_middle_is_an_error(tmp_path):
    config = json.dumps(simulated_log(load_config(SIMPLE))[0].to_json())
    path = tmp_path / "mission.jsonl"
    path.write_text(f'{config}\nnot json\n{{"type": "summary"}}\n')
    with pytest.raises(ValueError, match="line 2 is not valid JSON"):
        read_records(path)


def test_the_report_plot_says_how_the_run_ended_and_whose_pois_it_shows(tmp_path):
    config = load_config(SIMPLE)
    write_log(tmp_path / "mission.jsonl", simulated_log(config))
    run, _ = load_run(tmp_path)
    report = build_report(tmp_path)
    fig = report_figure(run, report)
    (ax,) = fig.axes
    result = simulate(config)
    assert ax.get_title() == (
        f"simple_example, r = 3 (flown): reached, time "
        f"{result.time:.2f} (min {result.optimal_time:.2f}, "
        f"x{result.ratio:.2f})"
    )
    last = result.records[-1]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert f"point of interest (step {last.step})" in labels
    pois = next(
        ln
        for ln in ax.lines
        if ln.get_label() == "_child"
        or (ln.get_marker() == "o" and ln.get_markerfacecolor() == "white")
    )
    assert sorted(zip(pois.get_xdata(), pois.get_ydata(), strict=True)) == sorted(last.pois)


def test_report_of_a_directory_without_a_log_is_one_clear_error(tmp_path):
    with pytest.raises(ReportError, match=r"no mission\.jsonl"):
        build_report(tmp_path)


def test_tlog_framing_reads_back_with_pymavlink(tmp_path):
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    tlog = TlogWriter(tmp_path / "low.tlog")
    sent = [
        mav.heartbeat_encode(6, 8, 0, 0, 4),
        mav.set_position_target_local_ned_encode(
            0, 1, 1, 1, 0x0DF8, 2.0, 4.0, -2.0, 0, 0, 0, 0, 0, 0, 0, 0
        ),
    ]
    for msg in sent:
        tlog.write_frame(msg.pack(mav))
    tlog.close()
    data = (tmp_path / "low.tlog").read_bytes()
    assert len(data) == sum(8 + len(m.get_msgbuf()) for m in sent)
    back = read_tlog(tmp_path / "low.tlog")
    assert [m.get_type() for m in back] == ["HEARTBEAT", "SET_POSITION_TARGET_LOCAL_NED"]
    assert (back[1].x, back[1].y, back[1].z) == (2.0, 4.0, -2.0)
    assert abs(back[0]._timestamp - os.path.getmtime(tmp_path / "low.tlog")) < 60


def test_an_event_with_its_own_class_is_made_as_one():
    with pytest.raises(RecordError, match="a frames event is a FramesEvent"):
        EventRecord(event="frames", detail={"origins": {}})
