"""MAV_CMD_PREFLIGHT_CALIBRATION: each autopilot's calibrations as scripts of STATUSTEXTs in
simulated time (PX4 commander's "[cal] ..." protocol, ArduPilot's immediate answers), and the
run the vehicle steps through. The vehicle is level and still; where PX4 wants it turned onto
each side, a simulated user turns it to the next side the autopilot lists as pending."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.telemetry import ONE_G

INFO = mavlink.MAV_SEVERITY_INFO
CRITICAL = mavlink.MAV_SEVERITY_CRITICAL
NOTICE = mavlink.MAV_SEVERITY_NOTICE

# PX4 commander (calibration_routines.cpp): the sides in detect_orientation_return order, and
# the specific force the accelerometer reads on each (FRD, m/s^2).
PX4_SIDES = ("back", "front", "left", "right", "up", "down")
SIDE_FORCE = {
    "back": (ONE_G, 0.0, 0.0),
    "front": (-ONE_G, 0.0, 0.0),
    "left": (0.0, ONE_G, 0.0),
    "right": (0.0, -ONE_G, 0.0),
    "up": (0.0, 0.0, ONE_G),
    "down": (0.0, 0.0, -ONE_G),
}
FIRST_SIDE = "down"  # where a vehicle standing level already is
# Simulated seconds. PX4 SIH's sensors run at 250 Hz: gyro 250 samples, accelerometer 750 per
# side; the still detector wants 1.3 s (0.5 s lenient, mag); the level routine averages 0.5 s.
# The user's part is a model: a turn onto the next side, the rest before still is detected,
# the rotation that starts a mag side (0.5 rad at 1 rad/s) and its 40 samples.
PX4_TEXT_S = 0.01  # calibration_log_info's sleep after each text
PX4_GAP_S = 0.02  # the extra sleeps between texts of one side
GYRO_S = 1.0
ACCEL_SIDE_S = 3.0
STILL_S, STILL_LENIENT_S = 1.3, 0.5
LEVEL_S = 0.5
TURN_S = 2.0
SETTLE_S = 1.0
MAG_ROTATE_S = 0.5
MAG_POINTS, MAG_SIDE_S = 40, 2.0  # 240 points over the six sides
PX4_BUSY_AFTER_S = 0.6  # "give this message enough time to propagate": the worker still busy

Texts = tuple[tuple[float, int, str], ...]  # (simulated s from the start, severity, text)


class _Script:
    """Builds a Texts timeline: say a text (then PX4's short sleep), wait."""

    def __init__(self) -> None:
        self.t = 0.0
        self.texts: list[tuple[float, int, str]] = []

    def say(self, text: str, severity: int = INFO) -> None:
        self.texts.append((self.t, severity, text))
        self.t += PX4_TEXT_S

    def wait(self, seconds: float) -> None:
        self.t += seconds


@dataclass(frozen=True)
class Calibration:
    """What one kind of calibration does: its COMMAND_ACK result, its texts, and how long
    the autopilot refuses another calibration (simulated s from the start)."""

    result: int
    texts: Texts = ()
    busy_s: float = 0.0


def _px4(build: Callable[[_Script], None]) -> Calibration:
    """An accepted PX4 calibration of the texts `build` says, busy until 0.6 s after them."""
    script = _Script()
    build(script)
    busy = script.t + PX4_BUSY_AFTER_S
    return Calibration(mavlink.MAV_RESULT_ACCEPTED, tuple(script.texts), busy)


def _px4_sampled(sensor: str, seconds: float, every: int) -> Callable[[_Script], None]:
    """A PX4 calibration that only samples for `seconds`, reporting progress every `every` %:
    gyro_calibration.cpp (10 %, 250 samples), level_calibration.cpp (20 %, 0.5 s)."""

    def build(s: _Script) -> None:
        s.say(f"[cal] calibration started: 2 {sensor}")
        for percent in range(0, 100, every):
            s.say(f"[cal] progress <{percent}>")
            s.wait(seconds * every / 100)
        s.say("[cal] progress <100>")
        s.say(f"[cal] calibration done: {sensor}")

    return build


def _px4_sides(s: _Script, still_s: float, worker: Callable[[_Script, int, str], None]) -> None:
    """calibrate_from_orientation: for each side (the one it stands on first, then the pending
    ones in order) the pending list, the rest detection, `worker`, and "side done" twice."""
    order = (FIRST_SIDE, *(side for side in PX4_SIDES if side != FIRST_SIDE))
    for done, side in enumerate(order):
        pending = "".join(f" {p}" for p in PX4_SIDES if p not in order[:done])
        s.say(f"[cal] pending:{pending}")
        s.wait(PX4_GAP_S)
        s.say("[cal] hold vehicle still on a pending side")
        s.wait(PX4_GAP_S + (TURN_S if done else 0.0) + SETTLE_S)
        s.say("[cal] detected rest position, hold still...")
        s.wait(still_s)
        for _ in range(2):
            s.say(f"[cal] {side} orientation detected")
            s.wait(PX4_GAP_S)
        worker(s, done, side)
        for _ in range(2):
            s.say(f"[cal] {side} side done, rotate to a different side")
            s.wait(PX4_GAP_S)
        s.wait(0.2)


def _px4_accel(s: _Script) -> None:
    """accelerometer_calibration.cpp: six sides, progress 17 % per side (the last one, 102,
    is out of MAVSDK's range: it shows as an instruction)."""

    def measure(s: _Script, done: int, side: str) -> None:
        s.say(f"[cal] Hold still, measuring {side} side")
        s.wait(ACCEL_SIDE_S)
        x, y, z = SIDE_FORCE[side]
        s.say(f"[cal] {side} side result: [{x:.3f} {y:.3f} {z:.3f}]")
        s.say(f"[cal] progress <{17 * (done + 1)}>")

    s.say("[cal] calibration started: 2 accel")
    _px4_sides(s, STILL_S, measure)
    s.say("[cal] calibration done: accel")


def _px4_mag(s: _Script) -> None:
    """mag_calibration.cpp with SENS_MAG_SIDES 63: per side "Rotate vehicle", a progress text
    each time the whole-percent progress grows, then "side done" and the sides' share."""
    sides = len(PX4_SIDES)
    last = 0

    def collect(s: _Script, done: int, side: str) -> None:
        nonlocal last
        s.say("[cal] Rotate vehicle")
        s.wait(MAG_ROTATE_S)
        base = int(100 * done / sides)
        for point in range(1, MAG_POINTS + 1):
            s.wait(MAG_SIDE_S / MAG_POINTS)
            progress = base + int((100 // sides) * point / MAG_POINTS)
            if progress > last:
                s.say(f"[cal] {side} side calibration: progress <{progress}>")
                last = progress
        s.say(f"[cal] {side} side done, rotate to a different side")
        s.wait(PX4_GAP_S)
        s.say(f"[cal] progress <{int(100 * (done + 1) / sides)}>")

    s.say("[cal] calibration started: 2 mag")
    _px4_sides(s, STILL_LENIENT_S, collect)
    s.wait(0.2)
    s.say("[cal] progress <100>")
    s.wait(PX4_GAP_S)
    s.say("[cal] calibration done: mag")


def _texts(*texts: tuple[int, str]) -> Texts:
    return tuple((0.0, severity, text) for severity, text in texts)


@dataclass(frozen=True)
class CalibrationRules:
    """How an autopilot answers PREFLIGHT_CALIBRATION: the first kind whose parameter (index,
    value) matches runs; armed it refuses (result, text), busy it answers `busy_result`; all
    parameters 0 answer `zero_result` and cancel a running one with `cancel_text`."""

    kinds: tuple[tuple[int, float, Calibration], ...]
    armed: Calibration
    busy_result: int
    zero_result: int
    cancel_text: str | None

    def kind(self, params: Sequence[float]) -> Calibration | None:
        """The calibration `params` ask for, or None (UNSUPPORTED)."""
        return next((c for i, value, c in self.kinds if params[i] == value), None)


PX4_CALIBRATION = CalibrationRules(  # Commander::handle_command, VEHICLE_CMD_PREFLIGHT_CALIBRATION
    kinds=(
        (0, 1, _px4(_px4_sampled("gyro", GYRO_S, 10))),
        (1, 1, _px4(_px4_mag)),
        (4, 1, _px4(_px4_accel)),
        (4, 2, _px4(_px4_sampled("level", LEVEL_S, 20))),
        (  # ESC: check_battery_disconnected refuses with the battery in
            6,
            1,
            Calibration(
                mavlink.MAV_RESULT_DENIED,
                _texts((CRITICAL, "[cal] calibration failed: Disconnect battery and try again")),
            ),
        ),
    ),
    armed=Calibration(mavlink.MAV_RESULT_TEMPORARILY_REJECTED),
    busy_result=mavlink.MAV_RESULT_TEMPORARILY_REJECTED,
    zero_result=mavlink.MAV_RESULT_ACCEPTED,  # "RC calibration ended", or a cancel
    cancel_text="[cal] calibration cancelled",
)

_AP_ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
ARDUPILOT_CALIBRATION = CalibrationRules(  # GCS_MAVLINK::_handle_command_preflight_calibration
    kinds=(
        (0, 1, Calibration(_AP_ACCEPTED)),  # gyro: done before the ACK, console text only
        (
            2,
            1,
            Calibration(
                _AP_ACCEPTED,
                _texts(
                    (INFO, "Updating barometer calibration"),
                    (INFO, "Barometer calibration complete"),
                ),
            ),
        ),
        (4, 2, Calibration(_AP_ACCEPTED, _texts((INFO, "Trim OK: roll=0.00 pitch=0.00 yaw=0.00")))),
        (4, 4, Calibration(_AP_ACCEPTED)),  # simple accelerometer calibration
    ),
    armed=Calibration(mavlink.MAV_RESULT_FAILED, _texts((NOTICE, "Disarm to allow calibration"))),
    busy_result=mavlink.MAV_RESULT_TEMPORARILY_REJECTED,
    zero_result=mavlink.MAV_RESULT_UNSUPPORTED,
    cancel_text=None,
)


class CalibrationRun:
    """A calibration under way: its texts still to come, and until when it keeps the
    autopilot busy (simulated s)."""

    def __init__(self, calibration: Calibration, start: float) -> None:
        """Start `calibration` at simulated time `start`."""
        self._texts = deque((start + t, severity, text) for t, severity, text in calibration.texts)
        self._end = start + calibration.busy_s

    def due(self, now: float) -> list[tuple[int, str]]:
        """The (severity, text) due by `now`, each once."""
        out = []
        while self._texts and self._texts[0][0] <= now:
            _, severity, text = self._texts.popleft()
            out.append((severity, text))
        return out

    @property
    def pending(self) -> bool:
        """Whether texts are still to come (the calibration itself still runs)."""
        return bool(self._texts)

    def busy(self, now: float) -> bool:
        """Whether the autopilot still refuses another calibration at `now`."""
        return now < self._end

    def cancel(self, now: float, severity: int, text: str) -> None:
        """Drop the texts to come for `text` now; busy a moment longer, as after any end."""
        self._texts = deque([(now, severity, text)])
        self._end = now + PX4_BUSY_AFTER_S
