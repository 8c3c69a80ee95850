"""Does the live view slow the step cycle? The same mock mission flown with and without
``--view`` (a page connected to the stream the whole time), compared on the step cycle's
own figures from ``mission.jsonl``: ``plan_ms``, ``setpoint_latency_ms``, the wall time
between step records, and steps per second; plus what one ``MissionLog.write`` costs the
writer with and without the view's observer.

    python benchmarks/view_latency.py                      # simple_example, 4 rounds, speedup 50
    python benchmarks/view_latency.py --config complex_01 --rounds 6 --speedup 20

Rounds alternate (without, with, without, ...) so drift on a shared machine hits both.
"""

from __future__ import annotations

import argparse
import dataclasses
import http.client
import itertools
import statistics
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from coopnav_mav.config import load_config
from coopnav_mav.logs import FlownStepRecord, MissionLog
from coopnav_mav.mission.report import load_run
from coopnav_mav.mission.run import run_mission
from coopnav_mav.view.live import LiveView

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"


class Page(threading.Thread):
    """A client reading the view's event stream as a browser does; counts the bytes."""

    def __init__(self, url: str) -> None:
        super().__init__(daemon=True)
        host, port = url.removeprefix("http://").rstrip("/").rsplit(":", 1)
        self.conn = http.client.HTTPConnection(host, int(port), timeout=60)
        self.bytes = 0

    def run(self) -> None:
        self.conn.request("GET", "/events")
        response = self.conn.getresponse()
        while chunk := response.read1(65536):
            self.bytes += len(chunk)


def fly(config: Any, log_dir: Path, view: bool) -> dict[str, list[float]]:
    """One mission; the step figures from its log."""
    observers, page = [], None
    if view:
        live = LiveView().start()
        page = Page(live.url)
        page.start()
        observers = [live]
    try:
        summary = run_mission(config, log_dir=log_dir, observers=observers)
    finally:
        for o in observers:
            o.close()
    if page is not None:
        page.join(timeout=10)
    steps = load_run(summary["run_dir"])[0].steps
    t = [r.t for r in steps]
    return {
        "plan_ms": [r.plan_ms for r in steps],
        "setpoint_latency_ms": [r.setpoint_latency_ms for r in steps],
        "step_period_ms": [(b - a) * 1e3 for a, b in itertools.pairwise(t)],
        "steps_per_s": [(len(t) - 1) / (t[-1] - t[0])],
        "page_kib": [page.bytes / 1024] if page is not None else [],
    }


def write_cost_us(subscribed: bool, n: int = 20000) -> float:
    """Mean microseconds of one step-sized ``MissionLog.write``."""
    with tempfile.TemporaryDirectory() as d:
        log = MissionLog(Path(d) / "mission.jsonl")
        view = LiveView() if subscribed else None  # not started: on_record only queues
        if view is not None:
            log.subscribe(view.on_record)
        step = FlownStepRecord(
            step=1,
            cell=(3, 4),
            next_cell=(4, 4),
            high_cell=(3, 4),
            high_next_cell=(4, 4),
            pois=((1, 2),) * 12,
            chosen=(1, 2),
            chosen_cost=3.0,
            known_cells=80,
            revisits=0,
            back_and_forth=0,
            observed=(3, 4),
            new_cells=7,
            reached=(4, 4),
            plan_ms=0.5,
            trajectory=((3, 4), (4, 4), (5, 4)),
            setpoint_latency_ms=0.1,
            setpoints={"low": (2.0, 4.0, -2.0), "high": (2.0, 4.0, -6.0)},
            arrival_s={"low": 0.05, "high": 0.05},
        )
        t0 = time.perf_counter()
        for _ in range(n):
            log.write(step)
        cost = (time.perf_counter() - t0) / n * 1e6
        log.close()
        if view is not None:
            view.server.close()
        return cost


def _line(name: str, values: list[float]) -> str:
    values = sorted(values)
    p95 = values[min(len(values) - 1, round(0.95 * (len(values) - 1)))]
    return f"{name:>20}  median {statistics.median(values):8.3f}  p95 {p95:8.3f}  n {len(values)}"


def main() -> int:
    """Fly the rounds and print the comparison."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="simple_example")
    parser.add_argument("--rounds", type=int, default=4, help="missions per side")
    parser.add_argument("--speedup", type=float, default=50.0)
    args = parser.parse_args()
    config = load_config(CONFIGS / f"{args.config}.toml")
    config = config.replace(
        ground_station=dataclasses.replace(config.ground_station, speedup=args.speedup)
    )
    figures: dict[bool, dict[str, list[float]]] = {False: {}, True: {}}
    with tempfile.TemporaryDirectory() as d:
        for i in range(2 * args.rounds):
            view = bool(i % 2)
            for k, v in fly(config, Path(d), view).items():
                figures[view].setdefault(k, []).extend(v)
    print(f"{args.config} at speedup {args.speedup:g}, {args.rounds} missions each")
    for view in (False, True):
        print("with --view (a page connected)" if view else "without --view")
        for k, v in figures[view].items():
            if v:
                print(_line(k, v))
    print(
        f"MissionLog.write: {write_cost_us(False):.1f} us alone, "
        f"{write_cost_us(True):.1f} us with the view subscribed"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
