"""Observers of the mission log, the record tail, the live view's pump and the CLI."""

from __future__ import annotations

import http.client
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from records import CONFIGS, simulated_records

from coopnav_mav.cli import main
from coopnav_mav.logs import FlownStepRecord, MissionLog, RecordTail
from coopnav_mav.view.live import LiveView


def test_observers_get_every_record_in_order_once_it_is_on_disk(tmp_path):
    _, records = simulated_records()
    path = tmp_path / "mission.jsonl"
    log = MissionLog(path)
    seen = []

    def observer(record):
        on_disk = [json.loads(line) for line in path.read_text().splitlines()]
        seen.append((record, on_disk[-1] == record.to_json()))

    unsubscribe = log.subscribe(observer)
    written = [log.write(records[0]), log.write(records[2])]
    unsubscribe()
    log.write(records[-1])
    log.close()
    assert seen == [(r, True) for r in written]


def test_an_observer_that_raises_is_dropped_and_the_log_goes_on(tmp_path):
    _, records = simulated_records()
    log = MissionLog(tmp_path / "mission.jsonl")
    good = []

    def bad(record):
        raise RuntimeError("boom")

    log.subscribe(bad)
    log.subscribe(good.append)
    with pytest.warns(RuntimeWarning, match="dropped: boom"):
        log.write(records[2])
    log.write(records[3])
    log.close()
    assert [r.step for r in good] == [0, 1]
    assert len((tmp_path / "mission.jsonl").read_text().splitlines()) == 2


def test_the_tail_returns_complete_lines_only(tmp_path):
    _, records = simulated_records()
    config, step = (json.dumps(records[i].to_json()) for i in (0, 2))
    path = tmp_path / "mission.jsonl"
    path.write_text(f"{config}\n{step[:20]}")
    tail = RecordTail(path)
    assert tail.read() == [records[0]]
    assert tail.read() == []
    with open(path, "a") as f:
        f.write(f"{step[20:]}\n\nnot json\n")
    with pytest.raises(ValueError, match="line 4 is not valid JSON"):
        tail.read()


def test_the_live_view_takes_the_records_queued_right_before_close():
    _, records = simulated_records()
    view = LiveView().start()
    for r in records:
        view.on_record(r)
    view.close()
    assert len(view.model.frames) == len([r for r in records if isinstance(r, FlownStepRecord)])
    assert view.model.summary is not None


def test_coopnav_view_of_a_missing_run_is_one_clear_error(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no mission.jsonl" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("flag", "message"), [("0.0.0.0:0", "add --view-public"), ("nope", "expected HOST:PORT")]
)
def test_coopnav_run_with_a_bad_view_stops_before_anything_flies(tmp_path, capsys, flag, message):
    argv = ["run", str(CONFIGS / "simple_example.toml"), "--log-dir", str(tmp_path), "--view", flag]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert list(tmp_path.iterdir()) == []  # no run directory: nothing was started


@pytest.mark.integration
def test_coopnav_run_view_prints_a_loopback_url_on_stderr_and_serves_it(tmp_path):
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "coopnav_mav.cli",
            "run",
            str(CONFIGS / "simple_example.toml"),
            "--log-dir",
            str(tmp_path),
            "--speedup",
            "10",
            "--json",
            "--view",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = proc.stderr.readline()
        url = re.fullmatch(r"live view: (http://127\.0\.0\.1:(\d+)/)\n", first)
        assert url, first
        conn = http.client.HTTPConnection("127.0.0.1", int(url.group(2)), timeout=30)
        conn.request("GET", "/")
        assert conn.getresponse().status == 200
        out, err = proc.communicate(timeout=240)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 0, err
    summary = json.loads(out)  # the URL went to stderr: stdout is the summary alone
    assert summary["reached"] and (Path(summary["run_dir"]) / "mission.jsonl").is_file()
