"""The MAVLink mission protocol (upload, download) and parameter writes over a
:class:`MavlinkLink`, and the geofence built on them.

Upload: MISSION_COUNT, the vehicle asks MISSION_REQUEST_INT (or MISSION_REQUEST) for each
item, we answer MISSION_ITEM_INT, it ends with MISSION_ACK. Download: MISSION_REQUEST_LIST,
MISSION_COUNT, one MISSION_REQUEST_INT / MISSION_ITEM_INT per item, our MISSION_ACK. A
message lost either way is resent after ``timeout_s`` (the vehicle does not re-request).
Parameters: PARAM_SET until the PARAM_VALUE echo; PX4 carries integers bytewise in the
float field, ArduPilot as their value.

The geofence is one inclusion polygon (mission type FENCE,
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION items) plus the altitude ceiling, enabled with
each autopilot's own parameters (:meth:`Flavour.fence_params`) and read back to verify. It runs on
the pymavlink link both backends share, so a MAVSDK vehicle gets it the same way.
"""

from __future__ import annotations

import functools
import queue
import struct
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import IntEnum

from coopnav_mav.mavlink.flavour import Autopilot, flavour_of
from coopnav_mav.mavlink.link import MavlinkLink, mavlink
from coopnav_mav.mavlink.systems import Message
from coopnav_mav.mavlink.types import VehicleError


class MissionType(IntEnum):
    """MAV_MISSION_TYPE: which of the vehicle's lists an exchange is about."""

    MISSION = mavlink.MAV_MISSION_TYPE_MISSION
    FENCE = mavlink.MAV_MISSION_TYPE_FENCE
    RALLY = mavlink.MAV_MISSION_TYPE_RALLY


class MissionProtocolError(VehicleError):
    """A mission or parameter exchange the vehicle refused or never finished."""


@dataclass(frozen=True)
class MissionItem:
    """One MISSION_ITEM_INT: command, frame, params 1-4, x / y (degrees x 1e7 in global
    frames) and z."""

    command: int
    frame: int
    params: tuple[float, float, float, float]
    x: int
    y: int
    z: float
    autocontinue: int = 1

    @classmethod
    def of(cls, msg: Message) -> MissionItem:
        """The item a MISSION_ITEM_INT carries."""
        return cls(
            msg.command,
            msg.frame,
            (msg.param1, msg.param2, msg.param3, msg.param4),
            msg.x,
            msg.y,
            msg.z,
            msg.autocontinue,
        )


def fence_polygon(vertices: Sequence[tuple[float, float]]) -> list[MissionItem]:
    """An inclusion polygon of (lat, lon) vertices as fence items (param1: the count)."""
    n = len(vertices)
    return [
        MissionItem(
            mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            mavlink.MAV_FRAME_GLOBAL,
            (float(n), 0.0, 0.0, 0.0),
            round(lat * 1e7),
            round(lon * 1e7),
            0.0,
            0,
        )
        for lat, lon in vertices
    ]


class MissionClient:
    """The mission and parameter protocols with one vehicle (``sysid``, component 1)."""

    def __init__(
        self,
        link: MavlinkLink,
        sysid: int,
        *,
        timeout_s: float = 0.5,
        retries: int = 6,
        compid: int = 1,
    ) -> None:
        self.link, self.sysid, self.compid = link, sysid, compid
        self.timeout_s, self.retries = timeout_s, retries

    def _send(self, msg: Message) -> None:
        self.link.send(msg)

    def _await(
        self, inbox: queue.Queue[Message], resend: Message, accept: Callable[[Message], bool]
    ) -> Message:
        """The first message of ``inbox`` for which ``accept(msg)`` holds, sending
        ``resend`` first and again after each ``timeout_s`` without one."""
        for _ in range(self.retries):
            self._send(resend)
            deadline = time.monotonic() + self.timeout_s
            while (left := deadline - time.monotonic()) > 0:
                try:
                    msg = inbox.get(timeout=left)
                except queue.Empty:
                    break
                if accept(msg):
                    return msg
        raise MissionProtocolError(
            f"vehicle {self.sysid} did not answer {resend.get_type()} ({self.retries} tries)"
        )

    def _for_us(self, msg: Message, mission_type: MissionType) -> bool:
        return (
            getattr(msg, "target_system", 0) in (0, self.link.gcs_sysid)
            and getattr(msg, "mission_type", 0) == mission_type
        )

    def _is_item(self, msg: Message, seq: int, mission_type: MissionType) -> bool:
        return (
            msg.get_type() == "MISSION_ITEM_INT"
            and msg.seq == seq
            and self._for_us(msg, mission_type)
        )

    def upload(
        self, mission_type: MissionType, items: Sequence[MissionItem], attempts: int = 3
    ) -> None:
        """Replace the vehicle's ``mission_type`` list with ``items``; a transfer that
        stalls (a vehicle that does not ask again for an item whose request was lost) is
        started over from MISSION_COUNT, up to ``attempts`` times. A vehicle silent after the
        last item sent its one MISSION_ACK and lost it (the autopilots do not ACK a repeat
        once the transfer is over): the caller's read-back (``download``) says what it holds."""
        for attempt in range(attempts):
            try:
                return self._upload(mission_type, items)
            except MissionProtocolError:
                if attempt == attempts - 1:
                    raise

    def _upload(self, mission_type: MissionType, items: Sequence[MissionItem]) -> None:
        mav = self.link.encoder()
        kinds = ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK")
        with self.link.receive(self.sysid, kinds) as inbox:
            last = mav.mission_count_encode(self.sysid, self.compid, len(items), mission_type)
            final_sent = False
            while True:
                try:
                    msg = self._await(inbox, last, lambda m: self._for_us(m, mission_type))
                except MissionProtocolError:
                    if final_sent:  # its one ACK lost, the vehicle is done: the read-back tells
                        return
                    raise
                if msg.get_type() == "MISSION_ACK":
                    if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                        raise MissionProtocolError(
                            f"vehicle {self.sysid} refused the {mission_type.name.lower()} "
                            f"upload (MAV_MISSION_RESULT {msg.type})"
                        )
                    return
                if not 0 <= msg.seq < len(items):
                    raise MissionProtocolError(
                        f"vehicle {self.sysid} asked for item {msg.seq} of {len(items)}"
                    )
                item = items[msg.seq]
                final_sent = msg.seq == len(items) - 1
                last = mav.mission_item_int_encode(
                    self.sysid,
                    self.compid,
                    msg.seq,
                    item.frame,
                    item.command,
                    0,
                    item.autocontinue,
                    *item.params,
                    item.x,
                    item.y,
                    item.z,
                    mission_type,
                )

    def download(self, mission_type: MissionType) -> list[MissionItem]:
        """The vehicle's ``mission_type`` list."""
        mav = self.link.encoder()
        with self.link.receive(self.sysid, ("MISSION_COUNT", "MISSION_ITEM_INT")) as inbox:
            count = self._await(
                inbox,
                mav.mission_request_list_encode(self.sysid, self.compid, mission_type),
                lambda m: m.get_type() == "MISSION_COUNT" and self._for_us(m, mission_type),
            ).count
            items = []
            for seq in range(count):
                msg = self._await(
                    inbox,
                    mav.mission_request_int_encode(self.sysid, self.compid, seq, mission_type),
                    functools.partial(self._is_item, seq=seq, mission_type=mission_type),
                )
                items.append(MissionItem.of(msg))
        self._send(
            mav.mission_ack_encode(
                self.sysid, self.compid, mavlink.MAV_MISSION_ACCEPTED, mission_type
            )
        )
        return items

    def set_param(self, name: str, value: float, param_type: int, bytewise: bool) -> float:
        """Write one parameter; the value the vehicle echoes (PARAM_VALUE)."""
        wire = (
            struct.unpack("<f", struct.pack("<i", int(value)))[0]
            if bytewise and param_type != mavlink.MAV_PARAM_TYPE_REAL32
            else float(value)
        )
        mav = self.link.encoder()
        return self._param_value(
            mav.param_set_encode(self.sysid, self.compid, name.encode(), wire, param_type),
            name,
            bytewise,
            wanted=value,
        )

    def get_param(self, name: str, bytewise: bool) -> float:
        """Read one parameter (PARAM_REQUEST_READ by name)."""
        mav = self.link.encoder()
        return self._param_value(
            mav.param_request_read_encode(self.sysid, self.compid, name.encode(), -1),
            name,
            bytewise,
        )

    def _param_value(
        self, request: Message, name: str, bytewise: bool, wanted: float | None = None
    ) -> float:
        """Send ``request`` until the PARAM_VALUE of ``name`` comes; its value. With
        ``wanted`` (a write), only an echo of that value ends the wait early: a PARAM_VALUE
        with another one may answer an earlier, resent read, so the last value seen is
        returned only once every try is spent."""
        seen: list[float] = []

        def value(m: Message) -> float:
            if bytewise and m.param_type != mavlink.MAV_PARAM_TYPE_REAL32:
                return float(struct.unpack("<i", struct.pack("<f", m.param_value))[0])
            return float(m.param_value)

        def echo(m: Message) -> bool:
            if _param_name(m) != name:
                return False
            seen.append(value(m))
            return wanted is None or _same(seen[-1], wanted)

        with self.link.receive(self.sysid, ("PARAM_VALUE",)) as inbox:
            try:
                return value(self._await(inbox, request, echo))
            except MissionProtocolError:
                if not seen:
                    raise
                return seen[-1]

    def write_params(
        self, params: Sequence[tuple[str, float, int]], bytewise: bool
    ) -> dict[str, float]:
        """Write each (name, value, MAV_PARAM_TYPE) in order and compare its echo; the
        values they had before. ``MissionProtocolError`` if one is kept at another value."""
        before = {}
        for name, value, ptype in params:
            before[name] = self.get_param(name, bytewise)
            echoed = self.set_param(name, value, ptype, bytewise)
            if not _same(echoed, value):
                raise MissionProtocolError(
                    f"vehicle {self.sysid} kept {name} at {echoed:g}, not {value:g}"
                )
        return before


def _same(echoed: float, value: float) -> bool:
    """Whether a parameter's echo is the value written (to the float32 it travels as)."""
    return abs(echoed - value) <= 1e-3 * max(1.0, abs(value))


def _param_name(msg: Message) -> str:
    pid = msg.param_id
    return (pid.decode(errors="replace") if isinstance(pid, bytes) else pid).rstrip("\x00")


FENCE_UPLOADS = 2
"""How often a fence is uploaded before one that does not read back is an error."""


def install_geofence(
    link: MavlinkLink,
    sysid: int,
    autopilot: Autopilot,
    polygon: Sequence[tuple[float, float]],
    ceiling_m: float,
) -> None:
    """Upload the inclusion ``polygon`` ((lat, lon) vertices) as the vehicle's fence, enable
    it with ``ceiling_m`` (metres above home), and read both back; raise
    ``MissionProtocolError`` unless the vehicle holds exactly that. A fence that does not
    read back is uploaded once more first (a transfer restarted by a resent MISSION_COUNT
    on a slow link can end with the ground station's side done and the vehicle's not)."""
    client = MissionClient(link, sysid)
    items = fence_polygon(polygon)
    wanted = [(i.command, i.x, i.y, i.params[0]) for i in items]
    for attempt in range(FENCE_UPLOADS):
        client.upload(MissionType.FENCE, items)
        back = client.download(MissionType.FENCE)
        if [(i.command, i.x, i.y, i.params[0]) for i in back] == wanted:
            break
        if attempt == FENCE_UPLOADS - 1:
            raise MissionProtocolError(
                f"vehicle {sysid} holds another fence than the one "
                f"uploaded ({len(back)} items read back, {len(items)} sent)"
            )
    flavour = flavour_of(autopilot)
    client.write_params(flavour.fence_params(ceiling_m), flavour.bytewise_params)


def install_params(
    link: MavlinkLink, sysid: int, autopilot: Autopilot, params: Sequence[tuple[str, float, int]]
) -> dict[str, float]:
    """Write ``params`` ((name, value, MAV_PARAM_TYPE)) to the vehicle, each echo compared;
    the values they had before, for putting them back."""
    return MissionClient(link, sysid).write_params(params, flavour_of(autopilot).bytewise_params)
