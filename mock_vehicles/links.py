"""Transports: UDP (udpout like PX4 SITL, udpin) and TCP (like ArduPilot SITL), non-blocking."""

from __future__ import annotations

import contextlib
import selectors
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.signing import MockSigning

# Frames from one peer, and that peer (an opaque key `send(..., exclude=peer)` understands).
Deliver = Callable[[list[mavlink.MAVLink_message], object], None]

LOOPBACK_NOTE = (
    "Ground stations on this machine: use the 127.0.0.1 URLs above. Another machine needs "
    "--out udpin:0.0.0.0:PORT (or tcp:0.0.0.0:PORT), and then --signing-key."
)
MAX_PEERS = 8
PEER_TIMEOUT_S = 10.0
"""Wall seconds of silence (no valid MAVLink) after which a UDP peer is no longer sent to."""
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
            return f"udpin://{self.host}:{self.port}"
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
        if not 1 <= int(parts[2]) <= 65535:
            raise ValueError(f"Endpoint {text!r} names port {parts[2]}; ports are 1..65535.")
        return cls(parts[0], parts[1], int(parts[2]))


def new_parser(sysid: int, signing: MockSigning | None = None) -> mavlink.MAVLink:
    """A MAVLink 2 decoder that reports bad frames (badly signed ones too, once `signing`
    has a key) as BAD_DATA instead of raising."""
    if signing is not None:
        return signing.parser()
    parser = mavlink.MAVLink(None, sysid, 1)
    parser.robust_parsing = True
    return parser


def _valid(messages: list[mavlink.MAVLink_message]) -> list[mavlink.MAVLink_message]:
    return [
        m
        for m in messages
        if m.get_type() != "BAD_DATA" and not m.get_type().startswith("UNKNOWN_")
    ]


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


def _source_address(host: str, port: int) -> str:
    """The local address that routes to `host`: loopback for a local ground station, one
    interface (never all of them) for a remote one."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.connect((host, port))
        return probe.getsockname()[0]


@dataclass
class _Peer:
    heard: float
    """Wall (monotonic) time of its last valid MAVLink frame."""
    gcs: bool = False
    """Whether it sent a ground station's HEARTBEAT."""


class UdpEndpoint:
    """A vehicle's UDP socket: sends every frame to its remote (udpout) and to whoever sent
    it valid MAVLink in the last PEER_TIMEOUT_S (up to MAX_PEERS), so each peer sees what the
    vehicle says to the others. A full table makes room by dropping its longest-silent
    peer that is not a ground station; live ground stations are never pushed out."""

    def __init__(
        self, spec: EndpointSpec, sysid: int, deliver: Deliver, signing: MockSigning | None = None
    ) -> None:
        """Bind now, so a taken port fails in the caller's thread."""
        self.spec = spec
        self._deliver = deliver
        self._signing = signing
        self._parser = new_parser(sysid, signing)
        self._remote: tuple[str, int] | None = None
        self._peers: dict[tuple[str, int], _Peer] = {}
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        try:
            if spec.kind == "udpout":
                self._remote = (socket.gethostbyname(spec.host), spec.port)
                self.sock.bind((_source_address(*self._remote), 0))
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
            messages = decode_datagram(self._parser, data)
            if self._signing is not None:
                messages = self._signing.take_setup(messages)
            valid = _valid(messages)
            if valid and addr != self._remote:
                self._heard(
                    addr,
                    any(
                        m.get_type() == "HEARTBEAT" and m.type == mavlink.MAV_TYPE_GCS
                        for m in valid
                    ),
                )
            self._deliver(messages, addr)

    def _heard(self, addr: tuple[str, int], gcs: bool) -> None:
        """Note valid MAVLink from `addr`, making room for a new peer if it is needed."""
        now = time.monotonic()
        peer = self._peers.get(addr)
        if peer is None:
            for old in [a for a, p in self._peers.items() if now - p.heard > PEER_TIMEOUT_S]:
                del self._peers[old]
            if len(self._peers) >= MAX_PEERS:
                others = [a for a, p in self._peers.items() if not p.gcs]
                if not others:
                    return  # every place is a live ground station's
                del self._peers[min(others, key=lambda a: self._peers[a].heard)]
            peer = self._peers[addr] = _Peer(now)
        peer.heard = now
        peer.gcs = peer.gcs or gcs

    def send(self, buf: bytes, exclude: object = None) -> None:
        """Send one frame to the remote and every live peer but `exclude`; an unreachable
        peer is no error."""
        if self._signing is not None:
            self._signing.before_send()
        now = time.monotonic()
        live = [a for a, p in self._peers.items() if now - p.heard <= PEER_TIMEOUT_S]
        for addr in ([self._remote] if self._remote else []) + live:
            if addr != exclude:
                with contextlib.suppress(OSError):
                    self.sock.sendto(buf, addr)

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()


class _TcpClient:
    def __init__(self, sock: socket.socket, sysid: int, signing: MockSigning | None) -> None:
        self.sock = sock
        self.parser = new_parser(sysid, signing)
        self.pending = bytearray()


class TcpEndpoint:
    """A vehicle's TCP server: any number of clients, each its own byte stream."""

    def __init__(
        self, spec: EndpointSpec, sysid: int, deliver: Deliver, signing: MockSigning | None = None
    ) -> None:
        """Listen now, so a taken port fails in the caller's thread."""
        self.spec = spec
        self._sysid = sysid
        self._deliver = deliver
        self._signing = signing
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
        self._clients[conn] = _TcpClient(conn, self._sysid, self._signing)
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
        messages = decode(self._clients[conn].parser, data)
        if self._signing is not None:
            messages = self._signing.take_setup(messages)
        self._deliver(messages, conn)

    def send(self, buf: bytes, exclude: object = None) -> None:
        """Queue one frame to every client but `exclude` and push out what the kernel takes."""
        if self._signing is not None:
            self._signing.before_send()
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


def open_endpoint(
    spec: EndpointSpec, sysid: int, deliver: Deliver, signing: MockSigning | None = None
) -> Endpoint:
    """The transport `spec` names, bound and ready to register; frames checked and signed
    with `signing`'s key when it has one."""
    return (TcpEndpoint if spec.kind == "tcp" else UdpEndpoint)(spec, sysid, deliver, signing)
