"""The view's HTTP server: the static page and a server-sent-events stream of the model.

Standard library only (``http.server``): the view pushes one way, which is what
server-sent events are, and the browser's ``EventSource`` reconnects by itself; every
connection starts with the whole state, so a reloaded page or a restarted server is
redrawn as it was. Each client thread waits on the model's condition and sends at most
``UPDATE_HZ`` messages a second, however fast the mission logs.
"""

from __future__ import annotations

import ipaddress
import json
import logging
import socket
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import TYPE_CHECKING, Any

from coopnav_mav.errors import UserError

if TYPE_CHECKING:
    from coopnav_mav.view.model import ViewModel

logger = logging.getLogger(__name__)

UPDATE_HZ = 4.0
"""Most messages a second one page gets."""
KEEPALIVE_S = 10.0
"""A comment line this often keeps idle proxies and the browser from dropping the stream."""
DEFAULT_HOST = "127.0.0.1"
STATIC = resources.files("coopnav_mav.view") / "static"
TYPES = {
    ".html": "text/html",
    ".js": "text/javascript",
    ".css": "text/css",
    ".svg": "image/svg+xml",
}


class ViewError(UserError):
    """A view address that cannot be served; one sentence for the user."""


def parse_address(text: str) -> tuple[str, int]:
    """``HOST:PORT``, ``[IPv6]:PORT``, ``:PORT`` or ``PORT`` (host 127.0.0.1; port 0 = a
    free one)."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = "", text
    host = host.strip("[]") or DEFAULT_HOST
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ViewError(f"--view {text}: expected HOST:PORT with a port 0..65535")
    return host, int(port)


def is_loopback(host: str) -> bool:
    """Whether ``host`` is reachable from this machine only."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class ViewServer:
    """Serves the page and the model's stream on ``host:port`` from a background thread."""

    def __init__(
        self, model: ViewModel, host: str = DEFAULT_HOST, port: int = 0, *, public: bool = False
    ) -> None:
        if not is_loopback(host) and not public:
            raise ViewError(
                f"--view {host}:{port} would serve the view beyond this machine; "
                "add --view-public to allow it"
            )
        self.model = model
        self.clients = 0
        """Pages connected to the stream right now."""
        self._stopping = False
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        handler = type("Handler", (_Handler,), {"view": self})
        server_class = type(
            "Server", (ThreadingHTTPServer,), {"address_family": family, "daemon_threads": False}
        )  # close() joins them
        try:
            self._httpd = server_class((host, port), handler)
        except OSError as exc:
            raise ViewError(
                f"cannot serve the view on {host}:{port}: {exc.strerror or exc}"
            ) from None
        self._thread = threading.Thread(
            target=self._httpd.serve_forever,
            name="view-server",
            kwargs={"poll_interval": 0.2},
            daemon=True,
        )
        if not is_loopback(host):
            logger.warning(
                "the view at %s is open to other machines, without authentication", self.url
            )

    @property
    def url(self) -> str:
        """The page's address."""
        host, port = self._httpd.server_address[:2]
        return f"http://{f'[{host}]' if ':' in host else host}:{port}/"

    def start(self) -> ViewServer:
        """Start serving; the server."""
        self._thread.start()
        return self

    def stopping(self) -> bool:
        """Whether ``close`` was called (the streams send what is left and end)."""
        return self._stopping

    def close(self) -> None:
        """Send every page what it has not seen yet, end the streams, stop serving."""
        with self.model.lock:
            self._stopping = True
            self.model.lock.notify_all()
        if self._thread.is_alive():
            self._httpd.shutdown()
        self._httpd.server_close()  # joins the request threads

    def __enter__(self) -> ViewServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Handler(BaseHTTPRequestHandler):
    """``/`` the page, ``/static/...`` its modules, ``/state`` the model as JSON,
    ``/events`` the stream."""

    view: ViewServer
    timeout = 5.0  # an idle or stuck connection (a write that blocks) is dropped after this

    def do_GET(self) -> None:
        path = self.path.split("?", 1)[0]
        if path == "/events":
            self._stream()
        elif path == "/state":
            self._send(json.dumps(self.view.model.snapshot()).encode(), "application/json")
        else:
            name = "index.html" if path == "/" else path.removeprefix("/static/")
            file = STATIC / name
            suffix = "." + name.rpartition(".")[2]
            if "/" in name or suffix not in TYPES or not file.is_file():
                self.send_error(HTTPStatus.NOT_FOUND)
                return
            self._send(file.read_bytes(), TYPES[suffix])

    def _send(self, body: bytes, content_type: str) -> None:
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", f"{content_type}; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _event(self, name: str, data: Any) -> None:
        self.wfile.write(f"event: {name}\ndata: {json.dumps(data)}\n\n".encode())
        self.wfile.flush()

    def _stream(self) -> None:
        """The whole state, then what changed, at most ``UPDATE_HZ`` times a second, until
        the server closes (then an ``end`` event) or the page goes away."""
        view, model = self.view, self.view.model
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        with model.lock:
            view.clients += 1
        try:
            state = model.snapshot()
            self._event("state", state)
            version, frames, events = state["version"], len(state["frames"]), len(state["events"])
            while True:
                with model.lock:

                    def moved_on(seen: int = version) -> bool:
                        return model.version != seen or view.stopping()

                    model.lock.wait_for(moved_on, KEEPALIVE_S)
                    stopping = view.stopping()
                if model.version != version:
                    delta = model.since(frames, events)
                    self._event("update", delta)
                    version = delta["version"]
                    frames += len(delta["frames"])
                    events += len(delta["events"])
                elif not stopping:
                    self.wfile.write(b": keepalive\n\n")
                    self.wfile.flush()
                if stopping:
                    self._event("end", {"version": version})
                    return
                with model.lock:  # the rate limit, cut short by close()
                    model.lock.wait_for(view.stopping, 1.0 / UPDATE_HZ)
        except (BrokenPipeError, ConnectionResetError, TimeoutError):
            return  # the page went away
        finally:
            with model.lock:
                view.clients -= 1

    def log_message(self, format: str, *args: Any) -> None:
        """Quiet: the ground station's terminal shows the mission, not HTTP requests."""
