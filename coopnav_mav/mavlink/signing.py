"""MAVLink 2 message signing for one link: sign every outgoing frame, check every incoming one.

A frame is signed with a 13-byte trailer: link id, a 48-bit timestamp (10 us units since
2015-01-01 UTC) and the first 6 bytes of SHA-256(key + frame + link id + timestamp). A
frame is accepted once per (link id, system, component) stream, with a timestamp newer than
the last one of its stream; a new stream may start at most a minute behind our own clock
(the rules ArduPilot and the MAVLink reference library apply). Signing works on raw frames,
so the frames another stack (MAVSDK) hands the link are signed as they are forwarded.
"""

from __future__ import annotations

import hashlib
import itertools
import struct
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from pymavlink.dialects.v20 import all as mavlink2  # every dialect: mavutil's default

EPOCH_2015 = 1420070400
"""Unix seconds of 2015-01-01 00:00 UTC, the origin of signing timestamps."""
NEW_STREAM_WINDOW = 6_000_000
"""A new stream's first timestamp may be this far (one minute, in 10 us units) behind ours."""
ALLOWED_UNSIGNED = frozenset({mavlink2.MAVLINK_MSG_ID_RADIO_STATUS, mavlink2.MAVLINK_MSG_ID_RADIO})
"""Messages taken unsigned even when signatures are required: a telemetry radio's own status
(ArduPilot's accepted unsigned set); they command nothing."""
SIGNATURE_LEN = 13
STX_V2 = 0xFD
HEADER_LEN = 10
IFLAG_SIGNED = 0x01

_link_ids = itertools.count()


class SigningKeyError(ValueError):
    """A key file that cannot be used; the message is one sentence."""


def passphrase_key(passphrase: str) -> bytes:
    """The 32-byte key MAVProxy's ``signing setup PASSPHRASE`` derives: SHA-256 of it."""
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def read_key(path: str | Path) -> bytes:
    """The 32-byte key in ``path``: 64 hex digits, 32 raw bytes, or else a passphrase on
    its first line (hashed as MAVProxy does)."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise SigningKeyError(
            f"signing key {path} cannot be read ({exc.strerror or exc})"
        ) from None
    text = data.decode("utf-8", errors="replace").strip()
    if len(text) == 64 and all(c in "0123456789abcdefABCDEF" for c in text):
        return bytes.fromhex(text)
    if len(data) == 32 and not data.decode("utf-8", errors="replace").isprintable():
        return data  # binary, not a line of text
    line = text.splitlines()[0].strip() if text else ""
    if not line:
        raise SigningKeyError(
            f"signing key {path} is empty; write a passphrase or 64 hex digits in it"
        )
    return passphrase_key(line)


def now_timestamp() -> int:
    """Now as a signing timestamp: 10 us units since 2015-01-01 UTC."""
    return max(0, time.time_ns() // 10_000 - EPOCH_2015 * 100_000)


def is_signed(frame: bytes) -> bool:
    """Whether ``frame`` is a MAVLink 2 frame carrying a signature."""
    return len(frame) > 2 and frame[0] == STX_V2 and bool(frame[2] & IFLAG_SIGNED)


def frame_ids(frame: bytes) -> tuple[int, int, int]:
    """System id, component id and message id of a MAVLink 2 frame."""
    return frame[5], frame[6], int.from_bytes(frame[7:10], "little")


def signature(key: bytes, signed_part: bytes) -> bytes:
    """The 6 signature bytes over a frame up to and including its timestamp."""
    return hashlib.sha256(key + signed_part).digest()[:6]


@dataclass
class Verdict:
    """Whether an incoming frame is believed, and if not why (one phrase)."""

    ok: bool
    reason: str | None = None
    signed: bool = False


@dataclass
class Signing:
    """The key and clocks of one link: ``sign`` frames going out, ``check`` frames coming in.

    ``require_signed``: unsigned frames (but ``ALLOWED_UNSIGNED``) and frames with a bad
    signature, a replayed or a stale timestamp fail ``check``; without it they pass (and
    are counted by the caller). Thread-safe.
    """

    key: bytes
    require_signed: bool = True
    link_id: int = field(default_factory=lambda: next(_link_ids) % 256)
    timestamp: int = 0
    """The last timestamp we signed with, or the newest we accepted, whichever is later."""
    streams: dict[tuple[int, int, int], int] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def __post_init__(self) -> None:
        if len(self.key) != 32:
            raise SigningKeyError("a signing key is 32 bytes")

    def sign(self, frame: bytes) -> bytes:
        """``frame`` signed (an existing signature replaced; the CRC follows the flag). A
        MAVLink 1 frame, or one of a message we cannot checksum, goes out unchanged."""
        if len(frame) < HEADER_LEN + 2 or frame[0] != STX_V2:
            return frame
        msg_type = mavlink2.mavlink_map.get(frame_ids(frame)[2])
        if msg_type is None:
            return frame
        body = bytearray(frame[: HEADER_LEN + frame[1]])
        body[2] |= IFLAG_SIGNED
        crc = mavlink2.x25crc(body[1:])
        crc.accumulate(bytes([msg_type.crc_extra]))
        with self._lock:
            self.timestamp = max(self.timestamp + 1, now_timestamp())
            stamp = self.timestamp
        body += struct.pack("<HB", crc.crc, self.link_id) + stamp.to_bytes(6, "little")
        return bytes(body + signature(self.key, bytes(body)))

    def check(self, frame: bytes) -> Verdict:
        """Whether to believe an incoming frame (whole, its signature included)."""
        if not is_signed(frame):
            if len(frame) > HEADER_LEN and frame[0] == STX_V2:
                msgid = frame_ids(frame)[2]
            else:
                msgid = frame[5] if len(frame) > 5 else -1
            return Verdict(not self.require_signed or msgid in ALLOWED_UNSIGNED, "unsigned")
        if len(frame) < HEADER_LEN + 2 + SIGNATURE_LEN:
            return self._refuse("a truncated signature")
        if signature(self.key, frame[:-6]) != frame[-6:]:
            return self._refuse("a bad signature (another key?)")
        sysid, compid, _ = frame_ids(frame)
        stream = (frame[-SIGNATURE_LEN], sysid, compid)
        stamp = int.from_bytes(frame[-12:-6], "little")
        with self._lock:
            last = self.streams.get(stream)
            if last is not None and stamp <= last:
                return self._refuse("a replayed timestamp")
            if last is None and stamp + NEW_STREAM_WINDOW < max(self.timestamp, now_timestamp()):
                return self._refuse("a stale timestamp")
            self.streams[stream] = stamp
            self.timestamp = max(self.timestamp, stamp)
        return Verdict(True, signed=True)

    def _refuse(self, reason: str) -> Verdict:
        return Verdict(not self.require_signed, reason, signed=True)
