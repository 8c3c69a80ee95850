"""Flight-time benchmark: how close the step cycle flies to the physical limit.

Flies the ten complex thesis maps at r = 5 and 8 with the bundled mocks made realistic
(acceleration limit, hover wander), once as the ground station flew before pass-through
steps (``pass_through = false`` and the old 0.3 m ``acceptance_radius_m``: each step stops
at the cell's centre) and once with pass-through steps (the default), and prints, per run
and in the mean, ``steps_s / (path_length_m / speed_m_s)``: the time the steps took in
vehicle seconds over the ideal at cruise speed. Goal <= 1.3.

    python benchmarks/flight_time.py                      # 40 missions, a few minutes
    python benchmarks/flight_time.py --maps 3 --radii 5   # a quick look
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
from pathlib import Path

from coopnav_mav.config import load_config
from coopnav_mav.mission.run import run_mission

CONFIGS = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis"
OLD_ACCEPTANCE_M = 0.3
"""The arrival tolerance every step waited for before pass-through steps."""


def ratio(
    config_path: Path,
    radius: int,
    pass_through: bool,
    accel: float,
    noise: float,
    speedup: float,
    log_dir: str,
) -> tuple[float, dict[str, float]]:
    """Fly one mission; steps_s over the ideal, and its phases."""
    config = load_config(config_path)
    world = dataclasses.replace(config.world, accel_m_s2=accel, position_noise_m=noise)
    gs = dataclasses.replace(
        config.ground_station,
        pass_through=pass_through,
        speedup=speedup,
        acceptance_radius_m=None if pass_through else OLD_ACCEPTANCE_M,
    )
    config = config.replace(radius=radius, world=world, ground_station=gs)
    summary = run_mission(config, log_dir=log_dir)
    ideal = summary["path_length_m"] / config.world.speed_m_s
    return summary["phases"]["steps_s"] / ideal, summary["phases"]


def main() -> None:
    """Print the table: map, radius, stop-and-go ratio, pass-through ratio; then the means."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=10, help="how many complex maps (1-10)")
    parser.add_argument("--radii", default="5,8", help="radii, comma-separated")
    parser.add_argument("--accel", type=float, default=2.5, help="mock acceleration, m/s^2")
    parser.add_argument("--noise", type=float, default=0.3, help="mock hover wander, m")
    parser.add_argument("--speedup", type=float, default=10.0)
    args = parser.parse_args()
    radii = [int(r) for r in args.radii.split(",")]
    maps = sorted(CONFIGS.glob("complex_*.toml"))[: args.maps]
    print(
        f"mocks: accel {args.accel:g} m/s^2, wander {args.noise:g} m, speedup "
        f"{args.speedup:g}; steps_s / (path_length_m / speed_m_s)"
    )
    print(f"{'map':<12} {'r':>2} {'stop-and-go':>12} {'pass-through':>13}")
    rows: dict[bool, list[float]] = {False: [], True: []}
    with tempfile.TemporaryDirectory() as logs:
        for path in maps:
            for r in radii:
                got = {
                    mode: ratio(path, r, mode, args.accel, args.noise, args.speedup, logs)[0]
                    for mode in (False, True)
                }
                for mode, value in got.items():
                    rows[mode].append(value)
                print(f"{path.stem:<12} {r:>2} {got[False]:>12.2f} {got[True]:>13.2f}", flush=True)
    print(
        f"{'mean':<12} {'':>2} {statistics.mean(rows[False]):>12.2f} "
        f"{statistics.mean(rows[True]):>13.2f}"
    )
    print(f"{'max':<12} {'':>2} {max(rows[False]):>12.2f} {max(rows[True]):>13.2f}")


if __name__ == "__main__":
    main()
