"""A telemetry radio in front of a mock vehicle, on a pseudo-terminal (POSIX only): the
vehicle's UDP frames come out of the pty as a serial byte stream, and what a ground station
writes to the pty's device goes back to the vehicle. The ground station opens ``device``
as a serial port (pymavlink, pyserial), as it would a real radio's; tests and
``benchmarks/serial_budget.py`` fly missions through it."""

from __future__ import annotations

import contextlib
import os
import selectors
import socket
import threading
import tty
from typing import Any, Self


class Relay:
    """A thread that moves data between the ends it watches while the ``with`` block runs:
    a subclass names its ``ends``, handles ``on_readable(end)`` and closes them in
    ``close``."""

    def __init__(self, name: str) -> None:
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def ends(self) -> list[Any]:
        """The sockets or file descriptors to watch."""
        raise NotImplementedError

    def on_readable(self, end: Any) -> None:
        """Move what ``end`` has to read."""
        raise NotImplementedError

    def close(self) -> None:
        """Close the ends (after the thread has stopped)."""

    def __enter__(self) -> Self:
        """Start relaying."""
        self._thread.start()
        return self

    def __exit__(self, *_: object) -> None:
        """Stop relaying, then close the ends."""
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.close()

    def _run(self) -> None:
        with selectors.DefaultSelector() as sel:
            for end in self.ends():
                sel.register(end, selectors.EVENT_READ)
            while not self._stop.is_set():
                for key, _ in sel.select(0.05):
                    self.on_readable(key.fileobj)


class SerialRadio(Relay):
    """Relay the vehicle that sends to ``127.0.0.1:port`` (a ``udpout`` mock) over the pty
    whose device is ``device``; ``to_ground`` and ``from_ground`` count the bytes each way
    on the serial side."""

    def __init__(self, port: int) -> None:
        super().__init__("serial-radio")
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line discipline, before anything is written
        os.set_blocking(self._master, False)
        self.device = os.ttyname(self._slave)
        self.to_ground = 0
        self.from_ground = 0
        self._udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._udp.bind(("127.0.0.1", port))
        self._vehicle: tuple[str, int] | None = None

    def ends(self) -> list[Any]:
        """The vehicle's socket and the pty's master side."""
        return [self._udp, self._master]

    def on_readable(self, end: Any) -> None:
        """A datagram from the vehicle goes out on the serial line; bytes from the ground
        station go to the vehicle."""
        if end is self._udp:
            data, self._vehicle = self._udp.recvfrom(65535)
            with contextlib.suppress(BlockingIOError):  # a full pty loses bytes, as radios do
                self.to_ground += os.write(self._master, data)
            return
        try:
            data = os.read(self._master, 65536)
        except OSError:  # nothing yet, or the ground station closed the device
            return
        self.from_ground += len(data)
        if self._vehicle is not None:
            self._udp.sendto(data, self._vehicle)

    def close(self) -> None:
        """Close the socket and both sides of the pty."""
        self._udp.close()
        os.close(self._master)
        os.close(self._slave)
