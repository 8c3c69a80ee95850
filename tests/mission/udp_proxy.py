"""A UDP relay between a mock vehicle and the ground station that loses, reorders or forges
chosen frames, or cuts the link: the vehicle sends to the relay, the relay to the ground
station, and the answers go back the same way. Deterministic faults (this frame, once)
where the mocks' own loss is random."""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from mock_vehicles import free_udp_port_block
from mock_vehicles.radio import Relay

Drop = Callable[[Any], bool]
"""Whether to lose a datagram holding this message (sent by the vehicle)."""
Shape = Callable[[Any, bytes], list[bytes]]
"""The datagrams to deliver to the ground station in place of this one from the vehicle
(its message and bytes): ``[data]`` passes it, ``[]`` holds it back, more adds others."""


class UdpRelay(Relay):
    """Relay ``vehicle -> 127.0.0.1:port`` to ``ground_url``'s port; frames from the vehicle
    for which ``drop(message)`` is true are lost (the whole datagram), the rest go through
    ``shape``. While ``cut`` is set nothing passes either way (a lost link)."""

    def __init__(
        self, ground_port: int, drop: Drop | None = None, shape: Shape | None = None
    ) -> None:
        super().__init__("udp-relay")
        self.port = free_udp_port_block(1)
        self.dropped: list[Any] = []
        self.cut = threading.Event()
        self._ground = ("127.0.0.1", ground_port)
        self._drop = drop or (lambda _: False)
        self._shape = shape or (lambda _, data: [data])
        self._parser = mavlink2.MAVLink(None)
        self._parser.robust_parsing = True
        self._from_vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._from_vehicle.bind(("127.0.0.1", self.port))
        self._to_ground = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._to_ground.bind(("127.0.0.1", 0))
        self._vehicle: tuple[str, int] | None = None

    def ends(self) -> list[Any]:
        return [self._from_vehicle, self._to_ground]

    def on_readable(self, end: Any) -> None:
        data, addr = end.recvfrom(65535)
        if self.cut.is_set():
            return
        if end is self._from_vehicle:
            self._vehicle = addr
            messages = self._parser.parse_buffer(data) or []
            lost = [m for m in messages if self._drop(m)]
            if lost:
                self.dropped += lost
                return
            for out in self._shape(messages[0], data) if messages else [data]:
                self._to_ground.sendto(out, self._ground)
        elif self._vehicle is not None:
            self._from_vehicle.sendto(data, self._vehicle)

    def close(self) -> None:
        self._from_vehicle.close()
        self._to_ground.close()


def first_ack_of(command: int) -> Drop:
    """Lose the vehicle's first COMMAND_ACK to ``command`` (the command itself got through)."""
    seen = []

    def drop(message: Any) -> bool:
        if message.get_type() == "COMMAND_ACK" and message.command == command and not seen:
            seen.append(message)
            return True
        return False

    return drop
