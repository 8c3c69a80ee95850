"""Connection URLs: pymavlink forms, MAVSDK ``scheme://`` forms accepted and normalised,
serial devices (a telemetry radio) with their baud rate."""

from __future__ import annotations

import re

_PYMAVLINK = re.compile(r"^(udpin|udpout|udpbcast|tcp|tcpin):([^:/]+):(\d+)$")
_MAVSDK = re.compile(r"^(udpin|udpout|udp|tcpout|tcpin|tcp)://([^:/]*):(\d+)$")
_SERIAL = re.compile(r"^serial://(/[^:,]+|COM\d+)(?::(\w+))?$")
_DEVICE = re.compile(r"^(/dev/[^:,]+|COM\d+)(?:,(\w+))?$")

DEFAULT_BAUD = 57600
"""A serial device's baud rate when the URL names none: a SiK telemetry radio's default."""
BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 921600, 1500000)
"""The baud rates a serial URL may name: what telemetry radios and autopilot serial ports
(PX4 ``SER_TEL1_BAUD``, ArduPilot ``SERIALn_BAUD``) offer."""


class UrlError(ValueError):
    """A connection URL that is neither a pymavlink nor a MAVSDK form, names a port outside
    1..65535, or a baud rate a serial port does not offer."""


def normalize_url(url: str) -> str:
    """The pymavlink device string for ``url``.

    Accepted: ``udpin:HOST:PORT``, ``udpout:HOST:PORT``, ``tcp:HOST:PORT``, ``tcpin:HOST:PORT``,
    serial devices ``/dev/ttyX[,BAUD]`` and ``COMn[,BAUD]``, and MAVSDK's
    ``udpin://HOST:PORT``, ``udpout://HOST:PORT``, ``udp://[HOST]:PORT`` (empty host or
    0.0.0.0 listens), ``tcpout://HOST:PORT``, ``tcpin://HOST:PORT``,
    ``serial:///dev/ttyX[:BAUD]``. Ports are 1..65535; a serial device always comes back
    with its baud rate (``DEFAULT_BAUD`` if none was given).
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
    if m := _SERIAL.match(text) or _DEVICE.match(text):
        device, baud = m.groups()
        return f"{device},{_baud(url, baud)}"
    raise UrlError(
        f"connection URL {url!r} is not understood; use udpin:HOST:PORT, udpout:HOST:PORT, "
        "tcp:HOST:PORT, a serial device /dev/ttyUSB0[,BAUD] or COM3[,BAUD], or a MAVSDK "
        "URL such as udpin://127.0.0.1:14540"
    )


def serial_device(device: str) -> tuple[str, int] | None:
    """The serial device and baud rate of a normalised URL (``normalize_url``'s result),
    or None for a network URL."""
    m = _DEVICE.match(device)
    return (m.group(1), int(m.group(2) or DEFAULT_BAUD)) if m else None


def _baud(url: str, text: str | None) -> int:
    """The baud rate a serial URL names (``DEFAULT_BAUD`` for none); UrlError unless it is
    one of ``BAUDS``."""
    if text is None:
        return DEFAULT_BAUD
    if not (text.isdigit() and int(text) in BAUDS):
        raise UrlError(
            f"connection URL {url!r} names baud rate {text}; use one of "
            + ", ".join(map(str, BAUDS))
        )
    return int(text)


def _check_port(url: str, port: str) -> None:
    if len(port) > 5 or not 1 <= int(port) <= 65535:
        raise UrlError(f"connection URL {url!r} names port {port}; ports are 1..65535")
