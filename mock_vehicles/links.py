"""Transports: UDP (udpout like PX4 SITL, udpin) and TCP (like ArduPilot SITL), non-blocking."""

from __future__ import annotations

import contextlib
import selectors
import socket
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

# Frames from one peer, and that peer (an opaque key `send(..., exclude=peer)` understands).
Deliver = Callable[[list[mavlink.MAVLink_message], object], None]

MAX_PEERS = 8
MAX_DATAGRAMS_PER_WAKE = 256
MAX_TCP_BACKLOG = 1 << 20


@dataclass(frozen=True)
class EndpointSpec:
    """Where one vehicle's link lives: kind ("udpout" | "udpin" | "tcp"), host, port."""

    kind: str
    host: str
    port: int

    @property
    def client_url(self) -> str:
        """pymavlink URL a ground station uses to reach this endpoint."""
        return {"udpout": "udpin", "udpin": "udpout", "tcp": "tcp"}[self.kind] + (
            f":{self.host}:{self.port}"
        )

    @property
    def mavsdk_url(self) -> str:
        """MAVSDK URL a ground station uses to reach this endpoint."""
        if self.kind == "udpout":
            return f"udpin://0.0.0.0:{self.port}"
        scheme = "udpout" if self.kind == "udpin" else "tcpout"
        return f"{scheme}://{self.host}:{self.port}"

    @classmethod
    def parse(cls, text: str) -> EndpointSpec:
        """Parse "udpout:HOST:PORT", "udpin:HOST:PORT" or "tcp:HOST:PORT"."""
        parts = text.split(":")
        if len(parts) != 3 or parts[0] not in ("udpout", "udpin", "tcp") or not parts[2].isdigit():
            raise ValueError(
                f"Endpoint {text!r} is not udpout:HOST:PORT, udpin:HOST:PORT or tcp:HOST:PORT."
            )
        return cls(parts[0], parts[1], int(parts[2]))


def new_parser(sysid: int) -> mavlink.MAVLink:
    """A MAVLink 2 decoder that reports bad frames as BAD_DATA instead of raising."""
    parser = mavlink.MAVLink(None, sysid, 1)
    parser.robust_parsing = True
    return parser


def decode(parser: mavlink.MAVLink, data: bytes) -> list[mavlink.MAVLink_message]:
    """Every frame in `data`; malformed input comes back as BAD_DATA messages, never raises."""
    try:
        return parser.parse_buffer(data) or []
    except Exception as exc:  # a hostile byte stream must never end the fleet
        parser.buf, parser.buf_index = bytearray(), 0
        return [mavlink.MAVLink_bad_data(bytearray(data), f"decoder error: {exc}")]


def decode_datagram(parser: mavlink.MAVLink, data: bytes) -> list[mavlink.MAVLink_message]:
    """Frames of one datagram; a truncated tail is bad data, not the start of the next datagram."""
    messages = decode(parser, data)
    if parser.buf_len():
        messages.append(mavlink.MAVLink_bad_data(parser.buf[parser.buf_index :], "truncated"))
        parser.buf, parser.buf_index = bytearray(), 0
        parser.expected_length = mavlink.HEADER_LEN_V1 + 2
    return messages


def _loopback_or_any(host: str) -> str:
    return "127.0.0.1" if host.startswith("127.") or host == "localhost" else "0.0.0.0"


class UdpEndpoint:
    """A vehicle's UDP socket: sends every frame to its remote (udpout) and to whoever spoke to
    it (up to MAX_PEERS), so each peer sees what the vehicle says to the others."""

    def __init__(self, spec: EndpointSpec, sysid: int, deliver: Deliver) -> None:
        """Bind now, so a taken port fails in the caller's thread."""
        self.spec = spec
        self._deliver = deliver
        self._parser = new_parser(sysid)
        self._peers: dict[tuple[str, int], None] = {}
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        try:
            if spec.kind == "udpout":
                self.sock.bind((_loopback_or_any(spec.host), 0))
                self._peers[(socket.gethostbyname(spec.host), spec.port)] = None
            else:
                self.sock.bind((spec.host, spec.port))
        except OSError:
            self.sock.close()
            raise

    def register(self, selector: selectors.BaseSelector) -> None:
        """Watch the socket for input."""
        selector.register(self.sock, selectors.EVENT_READ, self._on_readable)

    def _on_readable(self, _sock: socket.socket, _selector: selectors.BaseSelector) -> None:
        for _ in range(MAX_DATAGRAMS_PER_WAKE):
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. ICMP port unreachable reported on the socket
                continue
            if addr not in self._peers:
                if len(self._peers) >= MAX_PEERS:
                    self._peers.pop(next(iter(self._peers)))
                self._peers[addr] = None
            self._deliver(decode_datagram(self._parser, data), addr)

    def send(self, buf: bytes, exclude: object = None) -> None:
        """Send one frame to every known peer but `exclude`; an unreachable peer is no error."""
        for addr in self._peers:
            if addr != exclude:
                with contextlib.suppress(OSError):
                    self.sock.sendto(buf, addr)

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()


class _TcpClient:
    def __init__(self, sock: socket.socket, sysid: int) -> None:
        self.sock = sock
        self.parser = new_parser(sysid)
        self.pending = bytearray()


class TcpEndpoint:
    """A vehicle's TCP server: any number of clients, each its own byte stream."""

    def __init__(self, spec: EndpointSpec, sysid: int, deliver: Deliver) -> None:
        """Listen now, so a taken port fails in the caller's thread."""
        self.spec = spec
        self._sysid = sysid
        self._deliver = deliver
        self._clients: dict[socket.socket, _TcpClient] = {}
        self._selector: selectors.BaseSelector | None = None
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.setblocking(False)
        try:
            self.sock.bind((spec.host, spec.port))
            self.sock.listen(4)
        except OSError:
            self.sock.close()
            raise

    def register(self, selector: selectors.BaseSelector) -> None:
        """Watch the listening socket for new clients."""
        self._selector = selector
        selector.register(self.sock, selectors.EVENT_READ, self._on_accept)

    def _on_accept(self, _sock: socket.socket, selector: selectors.BaseSelector) -> None:
        try:
            conn, _addr = self.sock.accept()
        except OSError:
            return
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._clients[conn] = _TcpClient(conn, self._sysid)
        selector.register(conn, selectors.EVENT_READ, self._on_client_readable)

    def _on_client_readable(self, conn: socket.socket, _selector: selectors.BaseSelector) -> None:
        try:
            data = conn.recv(65536)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            data = b""
        if not data:
            self._drop(conn)
            return
        self._deliver(decode(self._clients[conn].parser, data), conn)

    def send(self, buf: bytes, exclude: object = None) -> None:
        """Queue one frame to every client but `exclude` and push out what the kernel takes."""
        for conn, client in list(self._clients.items()):
            if conn is exclude:
                continue
            client.pending += buf
            try:
                sent = conn.send(client.pending)
                del client.pending[:sent]
            except (BlockingIOError, InterruptedError):
                pass
            except OSError:
                self._drop(conn)
                continue
            if len(client.pending) > MAX_TCP_BACKLOG:
                self._drop(conn)

    def _drop(self, conn: socket.socket) -> None:
        if self._selector is not None:
            with contextlib.suppress(KeyError, ValueError):
                self._selector.unregister(conn)
        self._clients.pop(conn, None)
        conn.close()

    def close(self) -> None:
        """Close every client and the listening socket."""
        for conn in list(self._clients):
            self._drop(conn)
        self.sock.close()


Endpoint = UdpEndpoint | TcpEndpoint


def open_endpoint(spec: EndpointSpec, sysid: int, deliver: Deliver) -> Endpoint:
    """The transport `spec` names, bound and ready to register."""
    return (TcpEndpoint if spec.kind == "tcp" else UdpEndpoint)(spec, sysid, deliver)
