"""Separation benchmark: how close our two vehicles come, mission after mission.

Flies every bundled thesis mission at the given radii on both mock personalities (made
realistic: acceleration limit and hover wander, as in ``flight_time.py``) and prints per
personality the closest approach (the ground station's ``closest_approach_m``, 3-D from
telemetry), the phase it happened in, how far apart the vehicles landed, and the landing
phase in vehicle seconds. The rule: never below ``separation_m`` (3 m).

    python benchmarks/separation.py                        # 17 maps x 3 radii x 2, minutes
    python benchmarks/separation.py --maps 3 --radii 5     # a quick look
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import statistics
import tempfile
from pathlib import Path

from coopnav_mav.config import load_config
from coopnav_mav.mission.exits import RunError
from coopnav_mav.mission.run import run_mission

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"


def main() -> None:
    """Fly the missions; one line per personality and the overall minimum."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=0, help="how many maps (0: all)")
    parser.add_argument("--radii", default="3,5,8", help="radii, comma-separated")
    parser.add_argument("--accel", type=float, default=2.5, help="mock acceleration, m/s^2")
    parser.add_argument("--noise", type=float, default=0.3, help="mock hover wander, m")
    args = parser.parse_args()
    paths = sorted(CONFIGS.glob("*.toml"))[: args.maps or None]
    radii = [int(r) for r in args.radii.split(",")]
    rows: dict[str, list[dict]] = collections.defaultdict(list)
    with tempfile.TemporaryDirectory() as log_dir:
        for autopilot in ("px4", "ardupilot"):
            for path in paths:
                for radius in radii:
                    config = load_config(path)
                    world = dataclasses.replace(
                        config.world, accel_m_s2=args.accel, position_noise_m=args.noise
                    )
                    vehicles = dataclasses.replace(config.vehicles, autopilot=autopilot)
                    config = config.replace(radius=radius, world=world, vehicles=vehicles)
                    try:
                        summary = run_mission(config, log_dir=log_dir)
                    except RunError as exc:
                        summary = exc.summary or {}
                    rows[autopilot].append(summary)
                    print(
                        f"{autopilot:9} {path.stem:18} r={radius}: {summary.get('status')}, "
                        f"closest {summary.get('closest_approach_m')} m "
                        f"({(summary.get('approach') or {}).get('phase')}), landed "
                        f"{summary.get('landed_apart_m')} m apart",
                        flush=True,
                    )
    print()
    for autopilot, runs in rows.items():
        closest = [r["closest_approach_m"] for r in runs if r.get("closest_approach_m")]
        apart = [r["landed_apart_m"] for r in runs if r.get("landed_apart_m") is not None]
        landing = [r["phases"]["landing_s"] for r in runs if r.get("phases")]
        phases = collections.Counter((r.get("approach") or {}).get("phase") for r in runs)
        print(
            f"{autopilot}: {len(runs)} missions, {sum(r.get('status') == 'reached' for r in runs)}"
            f" reached; closest approach min {min(closest):.2f} m, median "
            f"{statistics.median(closest):.2f} m (phase: {dict(phases)}); landed apart min "
            f"{min(apart):.2f} m; landing median {statistics.median(landing):.1f} s"
        )


if __name__ == "__main__":
    main()
