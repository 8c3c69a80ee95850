"""Connection URLs: pymavlink forms, MAVSDK ``scheme://`` forms accepted and normalised."""

from __future__ import annotations

import re

_PYMAVLINK = re.compile(r"^(udpin|udpout|udpbcast|tcp|tcpin):([^:/]+):(\d+)$")
_MAVSDK = re.compile(r"^(udpin|udpout|udp|tcpout|tcpin|tcp)://([^:/]*):(\d+)$")
_SERIAL = re.compile(r"^serial://(/[^:]+)(?::(\d+))?$")


class UrlError(ValueError):
    """A connection URL that is neither a pymavlink nor a MAVSDK form, or names a port
    outside 1..65535."""


def normalize_url(url: str) -> str:
    """The pymavlink device string for ``url``.

    Accepted: ``udpin:HOST:PORT``, ``udpout:HOST:PORT``, ``tcp:HOST:PORT``, ``tcpin:HOST:PORT``,
    serial devices ``/dev/ttyX[,BAUD]``, and MAVSDK's ``udpin://HOST:PORT``,
    ``udpout://HOST:PORT``, ``udp://[HOST]:PORT`` (empty host or 0.0.0.0 listens),
    ``tcpout://HOST:PORT``, ``tcpin://HOST:PORT``, ``serial:///dev/ttyX[:BAUD]``. Ports
    are 1..65535.
    """
    text = url.strip()
    if m := _PYMAVLINK.match(text):
        _check_port(url, m.group(3))
        return text
    if m := _MAVSDK.match(text):
        scheme, host, port = m.groups()
        _check_port(url, port)
        if scheme == "udp":
            scheme = "udpin" if host in ("", "0.0.0.0") else "udpout"
        if scheme in ("udpin", "tcpin"):
            host = host or "0.0.0.0"
        if not host:
            raise UrlError(f"connection URL {url!r} needs a host")
        name = {"tcpout": "tcp", "tcp": "tcp"}.get(scheme, scheme)
        return f"{name}:{host}:{port}"
    if m := _SERIAL.match(text):
        device, baud = m.groups()
        return f"{device},{baud}" if baud else device
    if text.startswith("/dev/") or re.match(r"^COM\d+(,\d+)?$", text):
        return text
    raise UrlError(
        f"connection URL {url!r} is not understood; use udpin:HOST:PORT, udpout:HOST:PORT, "
        "tcp:HOST:PORT, a serial device, or a MAVSDK URL such as udpin://127.0.0.1:14540"
    )


def _check_port(url: str, port: str) -> None:
    if len(port) > 5 or not 1 <= int(port) <= 65535:
        raise UrlError(f"connection URL {url!r} names port {port}; ports are 1..65535")
