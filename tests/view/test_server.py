"""The view's HTTP server over real sockets on 127.0.0.1: the page, the state, the stream."""

from __future__ import annotations

import http.client
import json
import re
from collections.abc import Iterator
from importlib import resources
from typing import Any

import pytest
from records import simulated_records

from coopnav_mav.logs import FlownStepRecord, Record
from coopnav_mav.view.model import ViewModel
from coopnav_mav.view.server import ViewError, ViewServer, is_loopback, parse_address


@pytest.fixture
def served() -> Iterator[tuple[ViewModel, ViewServer, list[Record]]]:
    """A model holding the first two steps of a mission, served on a free loopback port."""
    _, records = simulated_records()
    model = ViewModel()
    for r in records[:4]:
        model.add(r)
    with ViewServer(model) as server:
        yield model, server, records


def _connect(server: ViewServer) -> http.client.HTTPConnection:
    host, port = server.url.removeprefix("http://").rstrip("/").rsplit(":", 1)
    return http.client.HTTPConnection(host, int(port), timeout=30)


def _get(server: ViewServer, path: str) -> http.client.HTTPResponse:
    conn = _connect(server)
    conn.request("GET", path)
    return conn.getresponse()


def _events(response: http.client.HTTPResponse) -> Iterator[tuple[str, dict[str, Any]]]:
    """(name, data) of each server-sent event; comments (keep-alives) skipped."""
    name, data = None, None
    while line := response.readline():
        text = line.decode().rstrip("\n")
        if text.startswith("event: "):
            name = text[7:]
        elif text.startswith("data: "):
            data = json.loads(text[6:])
        elif text == "" and name is not None:
            yield name, data
            name, data = None, None


def test_the_page_and_its_modules_are_served_and_nothing_else(served):
    _, server, _ = served
    page = _get(server, "/")
    assert page.status == 200 and 'src="/static/main.js"' in page.read().decode()
    js = _get(server, "/static/render.js")
    assert js.status == 200 and js.getheader("Content-Type").startswith("text/javascript")
    for path in ("/static/../server.py", "/static/nope.js", "/server.py", "/static/x.py"):
        assert _get(server, path).status == 404, path


def test_the_page_fetches_nothing_from_elsewhere():
    external = []
    for file in (resources.files("coopnav_mav.view") / "static").iterdir():
        urls = re.findall(r"(?:https?:)?//[\w.-]+\.\w+[^\s\"'`)]*", file.read_text())
        external += [(file.name, u) for u in urls if u != "http://www.w3.org/2000/svg"]
    assert external == []


def test_state_is_the_whole_model_as_json(served):
    model, server, _ = served
    state = json.loads(_get(server, "/state").read())
    assert state == json.loads(json.dumps(model.snapshot()))
    assert len(state["frames"]) == 2 and state["world"]["name"] == "simple_example"


def test_a_stream_starts_with_the_state_then_sends_coalesced_updates(served):
    model, server, records = served
    response = _get(server, "/events")
    assert response.getheader("Content-Type") == "text/event-stream"
    events = _events(response)
    name, state = next(events)
    assert name == "state" and [f["step"] for f in state["frames"]] == [0, 1]
    steps = [r for r in records if isinstance(r, FlownStepRecord)][2:]
    for r in steps:  # a burst, far faster than the stream's rate limit
        model.add(r)
    frames, updates = list(state["frames"]), 0
    while len(frames) < 2 + len(steps):
        name, delta = next(events)
        assert name == "update"
        frames += delta["frames"]
        updates += 1
    assert [f["step"] for f in frames] == list(range(2 + len(steps)))
    assert updates < len(steps)


def test_close_sends_what_is_left_and_ends_every_stream(served):
    model, server, records = served
    events = _events(_get(server, "/events"))
    assert next(events)[0] == "state"
    model.add(records[-1])  # the summary, just before the server closes
    server.close()
    rest = list(events)  # the stream ends (EOF), it does not hang
    assert rest[-1][0] == "end"
    assert any(d.get("summary") for n, d in rest if n == "update")


@pytest.mark.parametrize(
    ("text", "address"),
    [
        ("8765", ("127.0.0.1", 8765)),
        (":0", ("127.0.0.1", 0)),
        ("localhost:80", ("localhost", 80)),
        ("[::1]:9000", ("::1", 9000)),
        ("0.0.0.0:8000", ("0.0.0.0", 8000)),
    ],
)
def test_view_addresses(text, address):
    assert parse_address(text) == address


@pytest.mark.parametrize("text", ["", "host:", "x:port", "127.0.0.1:70000"])
def test_bad_view_addresses_are_one_clear_error(text):
    with pytest.raises(ViewError, match=r"--view .*expected HOST:PORT"):
        parse_address(text)


def test_loopback_only_unless_asked():
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("example.org")
    with pytest.raises(ViewError, match="add --view-public"):
        ViewServer(ViewModel(), "0.0.0.0", 0)


def test_a_public_view_warns(caplog):
    server = ViewServer(ViewModel(), "0.0.0.0", 0, public=True)
    server.close()
    assert [r.levelname for r in caplog.records] == ["WARNING"]
    assert "open to other machines, without authentication" in caplog.text


def test_a_taken_port_is_one_clear_error(served):
    _, server, _ = served
    port = int(server.url.rstrip("/").rsplit(":", 1)[1])
    with pytest.raises(ViewError, match=f"cannot serve the view on 127.0.0.1:{port}"):
        ViewServer(ViewModel(), "127.0.0.1", port)
