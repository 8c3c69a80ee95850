"""The camera pipeline against the exact window (issue 23; docs/perception.md).

    nice -n 19 python benchmarks/perception.py            (about 3 minutes on 2 cores)
    python benchmarks/perception.py --maps 5              (a quicker look)
    nice -n 19 python benchmarks/perception.py --footprint frame   (the whole image)

The ten complex thesis maps and the first ``--maps`` held-out maps of the ``boxes``
family, at r = 5 and 8, with the window and with the 640 x 480 camera at noise none / low
/ high (the thesis planner, graph known; ``[sensor] footprint`` from ``--footprint``).
Per noise level: reach rate, collisions, time / optimal over the window's time / optimal
(mean and worst), final map accuracy (mean and worst), looks again. Then the per-frame
processing time (check, classify, project, fuse; rendering excluded) over frames of
complex_01 rendered at every noise level. Goals: 0 collisions; time / optimal within
1.05 x the window's at low noise, 1.2 x at high; median processing under 10 ms.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
import tomllib
from pathlib import Path

import numpy as np

from coopnav_mav.config import MissionConfig, load_config, parse_config
from coopnav_mav.families import FAMILIES, family_map
from coopnav_mav.perception.camera import Pose, altitude_cells
from coopnav_mav.perception.classify import synthetic_classifier
from coopnav_mav.perception.fusion import fuse_frame
from coopnav_mav.perception.render import NOISE, degrade, render, world_texture
from coopnav_mav.sim import simulate

ROOT = Path(__file__).resolve().parent.parent
RADII = (5, 8)
NOISES = ("none", "low", "high")
GOALS = {"none": 1.05, "low": 1.05, "high": 1.2}


def maps(count: int) -> list[MissionConfig]:
    """The ten complex maps and ``count`` held-out boxes maps."""
    thesis = [
        load_config(p) for p in sorted((ROOT / "mission_configs/thesis").glob("complex_*.toml"))
    ]
    seeds = list(FAMILIES["boxes"].held_out)[:count]
    boxes = [
        parse_config(tomllib.loads(family_map("boxes", s).text), name=family_map("boxes", s).stem)
        for s in seeds
    ]
    return thesis + boxes


def camera(config: MissionConfig, noise: str, roi: str = "window") -> MissionConfig:
    """``config`` seen by the default 640 x 480 camera at ``noise`` with footprint ``roi``."""
    sensor = dataclasses.replace(config.sensor, kind="camera", noise=noise, footprint=roi)
    return config.replace(sensor=sensor)


def missions(configs: list[MissionConfig], planner: str, roi: str) -> None:
    """Print the table of reach, collisions, time ratio and accuracy per noise level."""
    rows: dict[str, list[tuple[bool, int, float, float, int, float, float]]] = {
        n: [] for n in NOISES
    }
    for config in configs:
        for r in RADII:
            base = config.replace(radius=r, planner=planner)
            window = simulate(base)
            for noise in NOISES:
                res = simulate(camera(base, noise, roi))
                p = res.perception
                assert p is not None
                rows[noise].append(
                    (
                        res.reached,
                        len(p.collisions),
                        res.ratio / window.ratio,
                        p.map_accuracy,
                        p.holds,
                        res.time,
                        window.time,
                    )
                )
                for step, cell in p.collisions:
                    print(f"  collision: {config.name} r={r} noise {noise} move {step} at {cell}")
    print(
        f"{len(configs)} maps x r = {', '.join(map(str, RADII))}, 640 x 480 camera, "
        f"footprint {roi}, planner {planner}; "
        "time/window: the camera run's time/optimal over the window's"
    )
    print(
        "noise  runs  reached  collisions  time/window mean  median  worst  total  goal   "
        "accuracy mean  worst  looks"
    )
    for noise, rs in rows.items():
        ratio = [x[2] for x in rs]
        acc = [x[3] for x in rs]
        total = sum(x[5] for x in rs) / sum(x[6] for x in rs)
        print(
            f"{noise:5}  {len(rs):4}  {sum(x[0] for x in rs):7}  {sum(x[1] for x in rs):10}  "
            f"{statistics.mean(ratio):16.3f}  {statistics.median(ratio):6.3f}  "
            f"{max(ratio):5.2f}  {total:5.3f}  {GOALS[noise]:4.2f}   "
            f"{statistics.mean(acc):13.3f}  {min(acc):5.3f}  "
            f"{statistics.mean(x[4] for x in rs):5.2f}"
        )


def frame_times(config: MissionConfig, repeats: int, roi: str) -> None:
    """Median and p95 per-frame processing of 640 x 480 frames, rendering excluded."""
    s = camera(config, "none", roi).sensor
    texture = world_texture(config.grid.types == 2, s.seed)
    log_odds = np.zeros((config.grid.height, config.grid.width))
    times = []
    for noise in NOISES:
        for r in RADII:
            z = altitude_cells(s, r)
            for i, (x, y) in enumerate(simulate(config.replace(radius=r)).path):
                rng = np.random.default_rng([i, r])
                pose = Pose(x - 0.5, y - 0.5, z, *rng.normal(0, NOISE[noise].wobble_deg, 2))
                image = degrade(render(texture, s, pose), NOISE[noise], rng)
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    log_odds, _seen = fuse_frame(log_odds, image, pose, s, synthetic_classifier, r)
                    times.append(time.perf_counter() - t0)
    ms = sorted(1e3 * t for t in times)
    print(
        f"per-frame processing, 640 x 480, {len(ms)} frames: "
        f"median {statistics.median(ms):.2f} ms, "
        f"p95 {ms[int(0.95 * (len(ms) - 1))]:.2f} ms, max {ms[-1]:.2f} ms (goal: median < 10 ms)"
    )


def main() -> None:
    """Run the benchmark and print its figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", type=int, default=10, help="held-out boxes maps (default 10)")
    ap.add_argument("--repeats", type=int, default=3, help="timings per frame (default 3)")
    ap.add_argument("--planner", default="thesis", help="the planner (default thesis)")
    ap.add_argument(
        "--footprint",
        choices=("window", "frame"),
        default="window",
        help="[sensor] footprint of the camera runs (default window)",
    )
    args = ap.parse_args()
    t0 = time.perf_counter()
    configs = maps(args.maps)
    missions(configs, args.planner, args.footprint)
    frame_times(configs[0], args.repeats, args.footprint)
    print(f"wall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
