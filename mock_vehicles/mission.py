"""A mock vehicle's mission protocol: upload, download, clear, set current of its lists.

The lists are the mission, the fence and the rally points; flying the mission is
``mission_flight``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.dynamics import Home, Vec3
from mock_vehicles.setpoints import AMSL_FRAMES, RELATIVE_ALT_FRAMES

if TYPE_CHECKING:
    from mock_vehicles.state import VehicleState

MISSION = mavlink.MAV_MISSION_TYPE_MISSION
FENCE = mavlink.MAV_MISSION_TYPE_FENCE
MISSION_TYPES = (MISSION, FENCE, mavlink.MAV_MISSION_TYPE_RALLY)
MAX_ITEMS = 500
NAV_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
NAV_LOITER_TIME = mavlink.MAV_CMD_NAV_LOITER_TIME
NAV_LAND = mavlink.MAV_CMD_NAV_LAND
NAV_RTL = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED
POINT_ITEMS = (NAV_WAYPOINT, NAV_LOITER_TIME)


@dataclass(frozen=True)
class Item:
    """One mission item as MISSION_ITEM_INT carries it (x, y in degE7)."""

    frame: int
    command: int
    autocontinue: int
    params: tuple[float, float, float, float]
    x: int
    y: int
    z: float

    @classmethod
    def from_message(cls, msg: Any) -> Item:
        """From a MISSION_ITEM_INT or a (float, degrees) MISSION_ITEM."""
        scale = 1 if msg.get_type() == "MISSION_ITEM_INT" else 1e7
        return cls(
            msg.frame,
            msg.command,
            msg.autocontinue,
            (msg.param1, msg.param2, msg.param3, msg.param4),
            round(msg.x * scale),
            round(msg.y * scale),
            msg.z,
        )

    def message(
        self,
        mav: mavlink.MAVLink,
        to: tuple[int, int],
        seq: int,
        kind: int,
        as_int: bool,
        current: bool,
    ) -> mavlink.MAVLink_message:
        """MISSION_ITEM_INT (or MISSION_ITEM) for download as item `seq` of list `kind`."""
        encode = mav.mission_item_int_encode if as_int else mav.mission_item_encode
        x, y = (self.x, self.y) if as_int else (self.x / 1e7, self.y / 1e7)
        return encode(
            *to,
            seq,
            self.frame,
            self.command,
            int(current),
            self.autocontinue,
            *self.params,
            x,
            y,
            self.z,
            kind,
        )

    def local(self, home: Home, pos: Vec3) -> Vec3:
        """The item's point in local NED; lat/lon 0 (unset) is the current horizontal
        position, an unknown frame or a NaN altitude the current altitude."""
        lat, lon, alt = home.to_global(pos)
        if self.x or self.y:
            lat, lon = self.x / 1e7, self.y / 1e7
        if math.isfinite(self.z) and self.frame in RELATIVE_ALT_FRAMES:
            alt = home.alt + self.z
        elif math.isfinite(self.z) and self.frame in AMSL_FRAMES:
            alt = self.z
        n, e, d = home.to_local(lat, lon, alt)
        return n, e, min(d, 0.0)


@dataclass
class Upload:
    """A transfer in progress from a ground station: its list, count and the items so far."""

    source: tuple[int, int]
    kind: int
    count: int
    items: list[Item] = field(default_factory=list)
    last_sent: float = 0.0  # the newest MISSION_REQUEST_INT
    last_heard: float = 0.0  # the newest item taken (or the MISSION_COUNT)


@dataclass
class Run:
    """Progress through the mission: the current item and when its hold ends."""

    seq: int
    reached_at: float | None = None


class MissionProtocol:
    """The mission microservice of MockVehicle (a mixin): the stored lists and their transfers."""

    def _mission_init(self: VehicleState) -> None:
        self._lists: dict[int, list[Item]] = {kind: [] for kind in MISSION_TYPES}
        self._upload: Upload | None = None
        self._run = Run(self._first_seq())
        self.fence_breached = False
        self._fence_kinds: frozenset[str] = frozenset()

    def _first_seq(self: VehicleState) -> int:
        return 1 if self.personality.mission_home_item else 0

    def _stored(self: VehicleState, kind: int) -> list[Item]:
        """The list `kind` as it is downloaded (ArduPilot's mission has home as item 0)."""
        items = self._lists[kind]
        if kind == MISSION and self.personality.mission_home_item:
            home = Item(
                mavlink.MAV_FRAME_GLOBAL,
                NAV_WAYPOINT,
                1,
                (0, 0, 0, 0),
                round(self.home.lat * 1e7),
                round(self.home.lon * 1e7),
                self.home.alt,
            )
            return [home, *items[1:]] if items else [home]
        return items

    def _to(self: VehicleState, msg: Any) -> tuple[int, int]:
        return msg.get_srcSystem(), msg.get_srcComponent()

    def _mission_ack(self: VehicleState, msg: Any, result: int, kind: int | None = None) -> None:
        kind = msg.mission_type if kind is None else kind
        self._emit(self.mav.mission_ack_encode(*self._to(msg), result, kind))

    def _on_mission_count(self: VehicleState, msg: Any) -> None:
        if msg.mission_type not in MISSION_TYPES or msg.count > MAX_ITEMS:
            no = mavlink.MAV_MISSION_NO_SPACE if msg.count > MAX_ITEMS else None
            self._mission_ack(msg, no or mavlink.MAV_MISSION_UNSUPPORTED)
            return
        if msg.count == 0:
            self._store(msg.mission_type, [])
            self._mission_ack(msg, mavlink.MAV_MISSION_ACCEPTED)
            return
        self._upload = Upload(self._to(msg), msg.mission_type, msg.count, last_heard=self._now)
        self._request_item(0)

    def _request_item(self: VehicleState, seq: int) -> None:
        up = self._upload
        assert up is not None, "an item is asked for only while an upload runs"
        up.last_sent = self._now
        self._emit(self.mav.mission_request_int_encode(*up.source, seq, up.kind))

    def _mission_transfer_step(self: VehicleState) -> None:
        """Ask again for an item that did not come within the autopilot's retry time (PX4
        250 ms, ArduPilot 1 s); give the upload up after its timeout (PX4 5 s: "Operation
        timeout", ArduPilot 8 s: MISSION_ACK OPERATION_CANCELLED) with no item."""
        up, p = self._upload, self.personality
        if up is None:
            return
        if self._now - up.last_heard > p.mission_timeout_s:
            self._upload = None
            if p.mission_timeout_text is not None:
                self._statustext(mavlink.MAV_SEVERITY_CRITICAL, p.mission_timeout_text)
            if p.mission_timeout_ack is not None:
                self._emit(self.mav.mission_ack_encode(*up.source, p.mission_timeout_ack, up.kind))
        elif self._now - up.last_sent > p.mission_retry_s:
            self._counters["mission_retries"] += 1
            self._request_item(len(up.items))

    def _on_mission_item(self: VehicleState, msg: Any) -> None:
        up = self._upload
        if up is None or msg.mission_type != up.kind or self._to(msg) != up.source:
            return
        if msg.seq != len(up.items):  # a repeat or a gap: ask for the one expected
            self._request_item(len(up.items))
            return
        item = Item.from_message(msg)
        refused = self._item_refusal(up.kind, item)
        if refused is not None:  # the upload ends; the stored list stays as it was
            self._upload = None
            self._mission_ack(msg, refused)
            return
        up.items.append(item)
        up.last_heard = self._now
        if len(up.items) < up.count:
            self._request_item(len(up.items))
            return
        self._upload = None
        self._store(up.kind, up.items)
        self._mission_ack(msg, mavlink.MAV_MISSION_ACCEPTED)

    def _item_refusal(self: VehicleState, kind: int, item: Item) -> int | None:
        """MAV_MISSION_INVALID_PARAMn for the first of params 1-4 that is inf, or NaN where
        the personality allows none (ArduPilot's mission items); None if the item passes."""
        allowed = self.personality.mission_nan_params
        if kind != MISSION or allowed is None:
            return None
        nan_ok = allowed.get(item.command, frozenset())
        for n, value in enumerate(item.params, start=1):
            if math.isinf(value) or (math.isnan(value) and n not in nan_ok):
                return int(getattr(mavlink, f"MAV_MISSION_INVALID_PARAM{n}"))
        return None

    def _store(self: VehicleState, kind: int, items: list[Item]) -> None:
        self._lists[kind] = list(items)
        if kind == MISSION:
            self._run = Run(self._first_seq())
            self._send_mission_current()

    def _on_mission_request_list(self: VehicleState, msg: Any) -> None:
        kind = msg.mission_type
        count = len(self._stored(kind)) if kind in MISSION_TYPES else 0
        self._emit(self.mav.mission_count_encode(*self._to(msg), count, kind))

    def _on_mission_request(self: VehicleState, msg: Any) -> None:
        items = self._stored(msg.mission_type) if msg.mission_type in MISSION_TYPES else []
        if not 0 <= msg.seq < len(items):
            self._mission_ack(msg, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            return
        as_int = msg.get_type() == "MISSION_REQUEST_INT"
        current = msg.mission_type == MISSION and msg.seq == self._run.seq
        self._emit(
            items[msg.seq].message(
                self.mav, self._to(msg), msg.seq, msg.mission_type, as_int, current
            )
        )

    def _on_mission_clear_all(self: VehicleState, msg: Any) -> None:
        kinds = (
            MISSION_TYPES
            if msg.mission_type == mavlink.MAV_MISSION_TYPE_ALL
            else ((msg.mission_type,) if msg.mission_type in MISSION_TYPES else ())
        )
        for kind in kinds:
            self._store(kind, [])
        ok = mavlink.MAV_MISSION_ACCEPTED if kinds else mavlink.MAV_MISSION_UNSUPPORTED
        self._mission_ack(msg, ok)

    def _on_mission_set_current(self: VehicleState, msg: Any) -> None:
        if self._set_current(msg.seq):
            return
        self._mission_ack(msg, mavlink.MAV_MISSION_INVALID_SEQUENCE, MISSION)

    def _set_current(self: VehicleState, seq: int) -> bool:
        if not self._first_seq() <= seq < len(self._stored(MISSION)):
            return False
        self._run = Run(seq)
        self._send_mission_current()
        return True

    def _send_mission_current(self: VehicleState) -> None:
        total = len(self._stored(MISSION))
        self._emit(self.mav.mission_current_encode(min(self._run.seq, max(total - 1, 0)), total))

    def _cmd_mission_start(self: VehicleState, cmd: Any) -> int:
        first = int(cmd.params[0]) if math.isfinite(cmd.params[0]) else 0
        if first and not self._set_current(first):
            return mavlink.MAV_RESULT_DENIED
        mode = self.personality.mode(self.personality.mission_mode)
        if self._request_mode(mode):
            return mavlink.MAV_RESULT_ACCEPTED
        return self._refuse("mode_change", mode)

    def _cmd_set_mission_current(self: VehicleState, cmd: Any) -> int:
        ok = math.isfinite(cmd.params[0]) and self._set_current(int(cmd.params[0]))
        return mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED

    def has_mission(self: VehicleState) -> bool:
        """Whether a mission with at least one item to fly is stored."""
        return len(self._stored(MISSION)) > self._first_seq()
