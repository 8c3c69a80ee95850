"""MAVLink 2 signing on a mock vehicle, as ArduPilot does it, on pymavlink's own signing code.

A keyed vehicle signs everything it sends, and its links drop unsigned frames (but the
radio's, ``ALLOWED_UNSIGNED``), frames with a bad signature and replays (a timestamp not
newer than the last one of its link id, system and component). SETUP_SIGNING for the
vehicle sets, replaces or (an all-zero key) clears the key for the mock's lifetime, unless
the vehicle is armed; once keyed, only a SETUP_SIGNING signed with the current key is taken.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

ALLOWED_UNSIGNED = frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS, mavlink.MAVLINK_MSG_ID_RADIO})
"""What ArduPilot takes unsigned on a keyed link: a telemetry radio's status."""
SIGNING_EPOCH = 1420070400  # 2015-01-01 UTC
NEW_STREAM_WINDOW = 6_000_000  # a new stream may start one minute (10 us units) behind us
HEX_KEY = re.compile(r"[0-9a-fA-F]{64}")


def read_key_file(path: str) -> bytes:
    """`--signing-key FILE`: the 32-byte key in FILE, written as 64 hex digits, as 32 raw
    bytes, or else as a passphrase on its first line (SHA-256 of it, as MAVProxy's `signing
    setup` derives it). The ground station reads the same format, so one file keys both; the
    mocks keep their own reader so that they stay independent of coopnav_mav (a test feeds
    both readers the same files)."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"signing key {path} cannot be read ({exc.strerror or exc})"
        ) from None
    text = data.decode("utf-8", errors="replace")
    if HEX_KEY.fullmatch(text.strip()):
        return bytes.fromhex(text.strip())
    if len(data) == 32 and not text.isprintable():
        return data
    lines = text.strip().splitlines()
    if not lines:
        raise argparse.ArgumentTypeError(
            f"signing key {path} is empty; write a passphrase or 64 hex digits in it"
        )
    return hashlib.sha256(lines[0].strip().encode("utf-8")).digest()


def wall_timestamp() -> int:
    """Now in signing units (10 us since 2015-01-01 UTC)."""
    return int((time.time() - SIGNING_EPOCH) * 100_000)


class VerifyingParser(mavlink.MAVLink):
    """A decoder whose signature check runs in ArduPilot's order: the signature first, so a
    forged frame can never move a stream's timestamp; then the replay rules."""

    owner: MockSigning

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:
        """Whether the frame's signature is good and its timestamp new for its stream."""
        signing = self.signing
        assert signing.secret_key is not None
        self.owner.checked = True
        digest = hashlib.sha256(signing.secret_key + bytes(msgbuf[:-6])).digest()
        if digest[:6] != bytes(msgbuf[-6:]):
            self.owner.rejected["bad signature"] += 1
            return False
        stamp = int.from_bytes(msgbuf[-12:-6], "little")
        stream = (msgbuf[-13], srcSystem, srcComponent)
        last = signing.stream_timestamps.get(stream)
        if last is not None and stamp <= last:
            self.owner.rejected["replay"] += 1
            return False
        if last is None and stamp + NEW_STREAM_WINDOW < signing.timestamp:
            self.owner.rejected["stale"] += 1
            return False
        signing.stream_timestamps[stream] = stamp
        signing.timestamp = max(signing.timestamp, stamp)
        self.owner.checked = False
        return True


class MockSigning:
    """The signing state of one vehicle, shared by its encoder and every decoder of its link."""

    def __init__(
        self,
        mav: mavlink.MAVLink,
        sysid: int,
        key: bytes | None = None,
        armed: Callable[[], bool] = lambda: False,
    ) -> None:
        """Sign `mav`'s output once a key is set (now, if `key` is given); `armed` tells
        whether the vehicle is armed (no new key then, as on ArduPilot)."""
        self.sysid = sysid
        self._armed = armed
        self.state = mav.signing
        self.rejected: Counter[str] = Counter()
        """Frames refused, by reason: "unsigned", "bad signature", "replay", "stale"."""
        self.checked = False  # the frame pymavlink asks about had a signature, now refused
        self.state.allow_unsigned_callback = self._allow_unsigned
        self.set_key(key)

    @property
    def key(self) -> bytes | None:
        """The current key (None: the vehicle takes and sends unsigned frames)."""
        return self.state.secret_key

    def set_key(self, key: bytes | None, timestamp: int = 0) -> None:
        """Use `key` from now on; None or all zeros turns signing off (ArduPilot's rule)."""
        keyed = key is not None and any(key)
        self.state.secret_key = bytes(key) if key is not None and keyed else None
        self.state.sign_outgoing = keyed
        self.state.stream_timestamps.clear()
        self.state.timestamp = max(self.state.timestamp, timestamp, wall_timestamp())

    def parser(self) -> mavlink.MAVLink:
        """A robust decoder for one link (or TCP client) that checks signatures."""
        parser = VerifyingParser(None, self.sysid, 1)
        parser.robust_parsing = True
        parser.signing = self.state
        parser.owner = self
        return parser

    def before_send(self) -> None:
        """Keep the signing clock at wall time (pymavlink only adds 1 per frame)."""
        if self.state.sign_outgoing:
            self.state.timestamp = max(self.state.timestamp, wall_timestamp())

    def take_setup(self, messages: list[Any]) -> list[Any]:
        """Apply SETUP_SIGNING for this vehicle (it already passed the signature check);
        the other messages."""
        rest = []
        for msg in messages:
            if msg.get_type() == "SETUP_SIGNING" and msg.target_system == self.sysid:
                if not self._armed():
                    self.set_key(bytes(msg.secret_key), msg.initial_timestamp)
            else:
                rest.append(msg)
        return rest

    def _allow_unsigned(self, _mav: mavlink.MAVLink, msg_id: int) -> bool:
        """pymavlink asks this for unsigned frames and for signed ones that failed."""
        signed, self.checked = self.checked, False
        if msg_id in ALLOWED_UNSIGNED:
            return True
        if not signed:
            self.rejected["unsigned"] += 1
        return False
