"""Flight-time benchmark: each phase of a mission flown with the bundled mocks against its
physical limit, the time the vehicles need at the speeds their autopilots are configured
with (the mocks' PX4 / ArduPilot parameter defaults, the cruise speed of ``[world]``).

- take-off: both climb at once (climb speed), then the high vehicle flies from where it
  stood to over the start cell (cruise speed);
- steps: the flown path at cruise speed;
- landing: the low vehicle at the landing speed from its altitude; the high one aside
  (cruise), down on the setpoint to ``handover_altitude_m`` (descent speed), and, once the
  low one is down, LAND from there (landing speed).

Arming, mode changes and the controllers' approach are what the limit leaves out. Phases
are vehicle seconds read off the low vehicle's own clock (``summary.phases``).

    python benchmarks/flight_phases.py               # 3 runs per autopilot, speedup 10
    python benchmarks/flight_phases.py --runs 1 --speedup 5 --config complex_05
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import tempfile
from pathlib import Path

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.logs import FramesEvent
from coopnav_mav.mission.report import load_run
from coopnav_mav.mission.run import run_mission
from mock_vehicles.param_tables import ARDUPILOT_PARAMS, PX4_PARAMS

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"
SPEEDS = ("speed_up", "speed_down", "land_speed")


def autopilot_speeds(autopilot: str) -> dict[str, float]:
    """Climb, descent and landing speed (m/s) the mocks of ``autopilot`` fly by default."""
    table = PX4_PARAMS if autopilot == "px4" else ARDUPILOT_PARAMS
    return {p.role: p.default * p.scale for p in table if p.role in SPEEDS}


def limits(config: MissionConfig, summary: dict, high_from: float, speeds: dict) -> dict:
    """Each phase's physical limit (vehicle seconds) for one flown mission; ``high_from``
    is how far (m, over the ground) the high vehicle stood from the start cell."""
    alt, cruise = summary["altitudes"], config.world.speed_m_s
    handover = min(config.ground_station.handover_altitude_m, alt["high"])
    low_down = alt["low"] / speeds["land_speed"]
    high_down = (summary["landed_apart_m"] or 0.0) / cruise + (alt["high"] - handover) / speeds[
        "speed_down"
    ]
    return {
        "takeoff_s": max(alt.values()) / speeds["speed_up"] + high_from / cruise,
        "steps_s": summary["path_length_m"] / cruise,
        "landing_s": max(low_down, high_down) + handover / speeds["land_speed"],
    }


def fly(config: MissionConfig, speedup: float, log_dir: Path) -> tuple[dict, float]:
    """One mission with the bundled mocks: its summary and how far the high vehicle stood
    from the start cell."""
    summary = run_mission(config, log_dir=log_dir, speedup=speedup)
    records = load_run(summary["run_dir"])[0]
    frames = next(e for e in records.events if isinstance(e, FramesEvent))
    north, east, _ = frames.origins["high"]
    return summary, math.hypot(north, east)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--speedup", type=float, default=10.0)
    parser.add_argument("--config", default="complex_01")
    parser.add_argument("--radius", type=int, default=5)
    parser.add_argument("--accel", type=float, default=2.5, help="mock acceleration, m/s^2")
    parser.add_argument("--noise", type=float, default=0.3, help="mock hover wander, m")
    args = parser.parse_args()
    base = load_config(CONFIGS / f"{args.config}.toml")
    world = dataclasses.replace(base.world, accel_m_s2=args.accel, position_noise_m=args.noise)
    base = base.replace(radius=args.radius, world=world)
    print(f"{args.config}, r = {args.radius}, bundled mocks at speedup {args.speedup:g} (accel "
          f"{args.accel:g} m/s^2, wander {args.noise:g} m), {args.runs} runs each; vehicle "
          "seconds, median (limit, ratio)")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        for autopilot in ("px4", "ardupilot"):
            config = base.replace(vehicles=dataclasses.replace(base.vehicles, autopilot=autopilot))
            speeds = autopilot_speeds(autopilot)
            flown: dict[str, list[float]] = {}
            limit: dict[str, list[float]] = {}
            for _ in range(args.runs):
                summary, high_from = fly(config, args.speedup, Path(tmp))
                assert summary["status"] == "reached", summary.get("reason")
                for phase, seconds in limits(config, summary, high_from, speeds).items():
                    flown.setdefault(phase, []).append(summary["phases"][phase])
                    limit.setdefault(phase, []).append(seconds)
            cells = []
            for phase in ("takeoff_s", "steps_s", "landing_s"):
                f, lim = statistics.median(flown[phase]), statistics.median(limit[phase])
                cells.append(f"{phase[:-2]} {f:.1f} s ({lim:.1f} s, {f / lim:.2f}x)")
            total = sum(statistics.median(v) for v in flown.values())
            bound = sum(statistics.median(v) for v in limit.values())
            print(f"{autopilot:9} " + ", ".join(cells) + f"; whole flight {total:.1f} s "
                  f"({bound:.1f} s, {total / bound:.2f}x)")  # fmt: skip


if __name__ == "__main__":
    main()
