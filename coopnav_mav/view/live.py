"""The live view as a mission observer, and the replay of a logged run."""

from __future__ import annotations

import collections
import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Self

from coopnav_mav.logs import Record, RecordTail, VehicleSampler
from coopnav_mav.mission.report import load_run
from coopnav_mav.view.model import ViewModel
from coopnav_mav.view.server import DEFAULT_HOST, ViewServer

logger = logging.getLogger(__name__)

PUMP_S = 0.2
"""How often new records reach the model and the vehicles are sampled (5 Hz)."""


class View:
    """A model fed by a record source (and a vehicle sampler), served on ``host:port``.

    A pump thread takes the new records every ``PUMP_S``: the one who writes them (the
    step cycle) only ever appends to a queue. Telemetry is sampled only while a page is
    connected and until the summary record arrives.
    """

    def __init__(
        self,
        source: Callable[[], list[Record]],
        host: str = DEFAULT_HOST,
        port: int = 0,
        *,
        public: bool = False,
    ) -> None:
        self.model = ViewModel()
        self.server = ViewServer(self.model, host, port, public=public)
        self._source = source
        self._sample: VehicleSampler | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._pump, name="view-pump", daemon=True)

    @property
    def url(self) -> str:
        """The page's address."""
        return self.server.url

    def start(self) -> Self:
        """Serve the page and start feeding the model; the view."""
        self.server.start()
        self._thread.start()
        return self

    def close(self) -> None:
        """Take the last records, send them to the pages, stop serving (idempotent)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        self.server.close()

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _pump(self) -> None:
        while True:
            stopping = self._stop.wait(PUMP_S)
            try:
                for record in self._source():
                    self.model.add(record)
            except ValueError as exc:  # a replayed log that went bad: keep what was read
                logger.warning("%s; the view stops reading it", exc)
                self._source = list
            if self._sample is not None and self.model.summary is None and self.server.clients:
                try:
                    self.model.set_vehicles(self._sample())
                except Exception as exc:  # the view must never take the mission down
                    logger.warning("the view stops sampling the vehicles: %s", exc)
                    self._sample = None
            if stopping:
                return


class LiveView(View):
    """The observer ``run_mission`` takes: each log record is queued as it is written
    (``on_record`` returns at once), and the manager's sampler gives the vehicles'
    reported positions between steps."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = 0, *, public: bool = False) -> None:
        self._queue: collections.deque[Record] = collections.deque()
        super().__init__(self._drain, host, port, public=public)

    def on_record(self, record: Record) -> None:
        """Queue one record (called on the writer's thread)."""
        self._queue.append(record)

    def on_vehicles(self, sample: VehicleSampler) -> None:
        """Sample the vehicles with ``sample`` from now on."""
        self._sample = sample

    def _drain(self) -> list[Record]:
        records = []
        while self._queue:
            records.append(self._queue.popleft())
        return records


def replay_view(
    run_dir: str | Path, host: str = DEFAULT_HOST, port: int = 0, *, public: bool = False
) -> View:
    """A view of ``RUN_DIR/mission.jsonl`` that follows the file while it grows (a mission
    still flying); ``ReportError`` if it is not a run directory."""
    load_run(run_dir)  # one clear error for a missing or malformed log, before serving
    return View(RecordTail(Path(run_dir) / "mission.jsonl").read, host, port, public=public)
