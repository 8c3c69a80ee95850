"""The view in a real headless Chromium: live during a mock mission, then replayed."""

from __future__ import annotations

import concurrent.futures
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from page import dom_state, screenshot, wait_for

from coopnav_mav.config import load_config
from coopnav_mav.mission.report import RunLog, load_run
from coopnav_mav.mission.run import run_mission
from coopnav_mav.view.live import LiveView, replay_view

pytestmark = pytest.mark.integration

CONFIG = Path(__file__).resolve().parents[2] / "mission_configs" / "thesis" / "simple_example.toml"
SPEEDUP = 3.0
"""Slow enough that a page polled every 50 ms sees the vehicles between cells."""


@dataclass
class LiveRun:
    """What the page showed while a mock mission flew with the view attached."""

    run_dir: Path
    log: RunLog
    seen: dict[str, set[tuple[float, float, float]]]
    before_reload: dict[str, Any]
    after_reload: dict[str, Any]
    final: dict[str, Any]
    fetched: list[str]
    url: str


@pytest.fixture(scope="module")
def live_run(browser: Any, tmp_path_factory: pytest.TempPathFactory) -> LiveRun:
    """Fly simple_example against the bundled mocks with a live view open in the browser;
    read the page through the flight, reload it once mid-mission, read it at the end."""
    config = load_config(CONFIG)
    config = config.replace(
        ground_station=dataclasses.replace(config.ground_station, speedup=SPEEDUP)
    )
    seen: dict[str, set[tuple[float, float, float]]] = {"low": set(), "high": set()}
    reload: tuple[dict[str, Any], dict[str, Any]] | None = None
    view = LiveView().start()
    try:
        browser.get(view.url)
        wait_for(browser, lambda s: s["connection"] == "live", "a live connection")
        with concurrent.futures.ThreadPoolExecutor(1) as pool:
            flight = pool.submit(
                run_mission, config, log_dir=tmp_path_factory.mktemp("runs"), observers=[view]
            )
            while not flight.done():
                state = dom_state(browser)
                for name, v in state["vehicles"].items():
                    seen[name].add((v["x"], v["y"], v["alt"]))
                if reload is None and state["steps"] >= 5 and state["status"] is None:
                    screenshot(browser, "live")
                    browser.refresh()
                    reload = (
                        state,
                        wait_for(
                            browser,
                            lambda s, n=state["steps"]: (
                                s["connection"] == "live" and s["steps"] >= n
                            ),
                            "the state again after the reload",
                        ),
                    )
                concurrent.futures.wait([flight], timeout=0.05)
            summary = flight.result()
    finally:
        view.close()
    final = wait_for(browser, lambda s: s["connection"] == "closed", "the end of the stream")
    fetched = browser.execute_script(
        "return performance.getEntriesByType('resource').map((e) => e.name)"
    )
    assert reload is not None, "the mission ended before the page could be reloaded"
    run_dir = Path(summary["run_dir"])
    log, warning = load_run(run_dir)
    assert warning is None
    return LiveRun(run_dir, log, seen, *reload, final, fetched, view.url)


def _lists(cells: Any) -> list[list[int]]:
    return [list(c) for c in cells]


def assert_shows_the_end(state: dict[str, Any], log: RunLog) -> None:
    """The page's state is the log's last step and summary."""
    steps, summary, last = log.steps, log.summary, log.steps[-1]
    assert summary is not None and summary.path is not None
    assert state["steps"] == len(steps) and state["index"] == len(steps) - 1
    assert state["path"] == _lists(log.path) == _lists(summary.path)
    assert sorted(state["pois"]) == sorted(_lists(last.pois))
    assert state["trajectory"] == _lists(last.trajectory)
    assert len(state["known"]) == last.known_cells
    assert state["edges"] >= 1
    assert state["status"] == summary.status == "reached"
    assert state["events"] == [e.event for e in log.events]


def test_page_shows_both_vehicles_moving(live_run: LiveRun) -> None:
    for name in ("low", "high"):
        seen = live_run.seen[name]
        assert len(seen) >= 5, f"{name}: {seen}"
        xs = [x for x, _, _ in seen]
        assert max(xs) - min(xs) >= 2, f"{name} did not move across the map: {seen}"
        off_centre = [p for p in seen if p[0] != round(p[0]) or p[1] != round(p[1])]
        assert off_centre, f"{name} was only seen at cell centres (not telemetry): {seen}"
    altitudes = {name: max(a for *_, a in live_run.seen[name]) for name in ("low", "high")}
    assert altitudes["high"] > altitudes["low"] > 1.0


def test_page_loads_everything_from_the_view_server(live_run: LiveRun) -> None:
    assert {"main.js", "render.js", "view.css"} <= {u.rsplit("/", 1)[1] for u in live_run.fetched}
    assert all(u.startswith(live_run.url) for u in live_run.fetched), live_run.fetched


def test_page_survives_a_reload_mid_mission(live_run: LiveRun) -> None:
    before, after = live_run.before_reload, live_run.after_reload
    assert before["status"] is None and after["steps"] >= before["steps"] >= 5
    assert after["path"][: len(before["path"])] == before["path"]
    assert len(after["known"]) >= len(before["known"])


def test_final_page_equals_the_mission_log(live_run: LiveRun) -> None:
    assert_shows_the_end(live_run.final, live_run.log)
    target = live_run.log.setup.target
    assert live_run.log.summary is not None
    altitudes = live_run.log.summary.altitudes or {}
    for name, v in live_run.final["vehicles"].items():  # commanded, over the target
        assert (round(v["x"]), round(v["y"])) == target
        assert v["alt"] == pytest.approx(altitudes[name], abs=0.01)


def test_replay_plays_to_the_last_step(browser: Any, live_run: LiveRun) -> None:
    steps = live_run.log.steps
    start = list(live_run.log.setup.start)
    with replay_view(live_run.run_dir) as view:
        browser.get(view.url)
        wait_for(
            browser,
            lambda s: s["connection"] == "live" and s["steps"] == len(steps),
            "every step of the log",
        )
        browser.execute_script(
            "const s = document.getElementById('slider');"
            "s.value = 0; s.dispatchEvent(new Event('input'));"
        )
        first = wait_for(browser, lambda s: s["index"] == 0, "the first step")
        assert first["path"] == [start, list(steps[0].reached)]
        assert sorted(first["pois"]) == sorted(_lists(steps[0].pois))
        browser.find_element("id", "play").click()
        wait_for(browser, lambda s: s["index"] >= len(steps) // 2, "the middle of the replay")
        screenshot(browser, "replay")
        end = wait_for(browser, lambda s: s["index"] == len(steps) - 1, "the last step")
        assert_shows_the_end(end, live_run.log)


def test_replay_follows_a_log_still_being_written(
    browser: Any, live_run: LiveRun, tmp_path: Path
) -> None:
    lines = (live_run.run_dir / "mission.jsonl").read_text().splitlines(keepends=True)
    first_steps = next(i for i, line in enumerate(lines) if '"step":3,' in line)
    log = tmp_path / "mission.jsonl"
    log.write_text("".join(lines[:first_steps]))
    with replay_view(tmp_path) as view:
        browser.get(view.url)
        early = wait_for(browser, lambda s: s["steps"] == 3, "the first three steps")
        assert early["status"] is None
        with open(log, "a") as f:
            f.write("".join(lines[first_steps:]))
        end = wait_for(browser, lambda s: s["status"] is not None, "the rest of the log")
        assert_shows_the_end(end, live_run.log)
