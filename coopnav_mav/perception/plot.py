"""The picture of a camera mission: fused confidence, camera footprints, the flown path.

``coopnav plot`` draws it for a config with ``[sensor] kind = "camera"`` (the window's step
pictures stay in ``plotting.py``). The left panel is the final P(obstacle) of every seen
cell (unseen cells blank) with the true obstacles at the end outlined and the cells of
``[map] changes`` hatched; the right one every frame's footprint, as the vehicle reported
its pose, over the same path.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle

from coopnav_mav.config import MissionConfig
from coopnav_mav.grid import Cell
from coopnav_mav.perception.fusion import probability
from coopnav_mav.perception.mission import CameraMission
from coopnav_mav.plotting.missions import outcome_text
from coopnav_mav.sim import run_grid


def perception_figure(config: MissionConfig) -> Figure:
    """Two panels of one camera mission: the fused confidence and the footprints."""
    mission = CameraMission(config)
    run_grid(mission)
    result = mission.result()
    report = mission.report()
    fig = Figure(figsize=(11, 5.2), layout="constrained")
    left, right = fig.subplots(1, 2)
    p = np.where(mission.seen, probability(mission.log_odds), np.nan)
    g = config.grid
    shown = left.imshow(
        p, origin="lower", cmap="RdYlGn_r", vmin=0, vmax=1, extent=(0, g.width, 0, g.height)
    )
    fig.colorbar(shown, ax=left, label="fused P(obstacle)", shrink=0.85)
    for ax in (left, right):
        _world(ax, mission)
        xs, ys = zip(*[(x - 0.5, y - 0.5) for x, y in result.path], strict=True)
        ax.plot(xs, ys, "-o", color="tab:blue", ms=3, lw=1.5, label="low vehicle")
        ax.plot(*(np.array(config.target) - 0.5), "*", color="gold", ms=14, mec="k")
        ax.set_xlim(0, g.width)
        ax.set_ylim(0, g.height)
        ax.set_aspect("equal")
    for corners in mission.footprints:
        right.add_patch(
            Polygon(corners, closed=True, fill=False, lw=0.6, alpha=0.5, ec="tab:purple")
        )
    s = config.sensor
    left.set_title(
        f"fused confidence: accuracy {report.map_accuracy:.3f}, {len(report.collisions)} collisions"
    )
    right.set_title(
        f"{report.frames} camera footprints ({s.width_px} x {s.height_px}, noise {s.noise})"
    )
    ref = result.reference
    fig.suptitle(
        f"{config.name}, r = {config.radius}, planner {config.planner}: "
        + outcome_text(result.status, result.time, ref.optimal_time, result.ratio)
    )
    return fig


def _world(ax: Axes, mission: CameraMission) -> None:
    """The true obstacles at the end, outlined, and the changed cells hatched."""
    world = mission.world
    for y, x in zip(*np.nonzero(world.types == Cell.OBSTACLE), strict=True):
        ax.add_patch(Rectangle((x, y), 1, 1, fill=False, ec="black", lw=0.8))
    for ch in mission.config.changes:
        x, y = ch.corner
        ax.add_patch(
            Rectangle((x - 1, y - 1), ch.length, ch.height, fill=False, hatch="//", ec="tab:red")
        )
