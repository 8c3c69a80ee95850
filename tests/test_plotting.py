"""Pictures: thesis colours, the step views behind Figs. 3.1-4.1, the CLI's PNG and GIF."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from PIL import Image

from coopnav_mav.cli import main
from coopnav_mav.config import load_config
from coopnav_mav.grid import Cell
from coopnav_mav.plotting import missions
from coopnav_mav.plotting.maps import cell_image, draw_mission
from coopnav_mav.plotting.missions import step_view
from coopnav_mav.plotting.style import CELL_COLOURS, UNKNOWN_SHADE
from coopnav_mav.plotting.sweeps import sweep_figure
from coopnav_mav.sim import simulate

THESIS = Path(__file__).resolve().parents[1] / "mission_configs" / "thesis"
FIG3_1 = THESIS / "fig3_1.toml"


def test_cell_image_uses_thesis_colours_and_darkens_the_unknown() -> None:
    c = load_config(FIG3_1)
    known = np.zeros((c.grid.height, c.grid.width), dtype=bool)
    known[: c.grid.height // 2] = True
    img = cell_image(c.grid, known)
    for y in range(c.grid.height):
        for x in range(c.grid.width):
            colour = np.array(to_rgb(CELL_COLOURS[Cell(c.grid.types[y, x])]))
            expected = colour if known[y, x] else colour * UNKNOWN_SHADE
            assert np.allclose(img[y, x], expected)


def test_step_view_of_fig3_1_has_the_thesis_pois_and_their_trajectories() -> None:
    c = load_config(FIG3_1)
    result = simulate(c)
    view = step_view(c, result, 0)
    assert set(view.pois) == {(3, 6), (4, 11), (7, 11), (9, 11), (9, 9), (9, 5), (5, 5)}
    assert view.known.sum() == 7 * 7
    assert {t[-1] for t in view.trajectories} == set(view.pois)
    assert all(t[0] == (6, 8) for t in view.trajectories)
    assert view.chosen[0] == (6, 8) and view.chosen[-1] == result.records[0].chosen
    assert view.chosen[1] == result.path[1]


@pytest.mark.parametrize("planner", ["poi-lookahead", "dstar-lite", "frontier"])
def test_step_view_draws_the_trajectory_of_the_mission_planner(planner: str) -> None:
    c = load_config(THESIS / "optimization_issue.toml").replace(planner=planner)
    result = simulate(c)
    for step in (0, len(result.records) // 2):
        view = step_view(c, result, step)
        assert view.chosen == result.records[step].trajectory
        assert view.chosen[:2] == result.path[step : step + 2]


def test_draw_mission_draws_path_pois_and_an_edge_unlike_the_path() -> None:
    c = load_config(FIG3_1)
    result = simulate(c)
    view = step_view(c, result, 0)
    ax = Figure().subplots()
    handles = draw_mission(ax, c.grid, view.known, view.pois, result.path, c.target, start=c.start)
    labels = {h.get_label() for h in handles}
    assert {
        "free",
        "boundary",
        "obstacle",
        "free, undiscovered",
        "boundary, undiscovered",
        "obstacle, undiscovered",
        "discovered edge",
        "flown path",
        "point of interest",
        "start",
        "target",
    } <= labels
    path_line = next(ln for ln in ax.lines if len(ln.get_xdata()) == len(result.path))
    assert list(zip(path_line.get_xdata(), path_line.get_ydata(), strict=True)) == list(result.path)
    by_label = {h.get_label(): h for h in handles}
    edge, path = _look(by_label["discovered edge"]), _look(by_label["flown path"])
    assert edge != path
    assert _look(path_line) == path
    loops = [
        ln
        for ln in ax.lines
        if len(ln.get_xdata()) > 2 and (ln.get_xydata()[0] == ln.get_xydata()[-1]).all()
    ]
    assert loops and all(_look(ln) == edge for ln in loops)


@pytest.mark.parametrize("step", [0, 5, None])
def test_the_legend_has_one_swatch_per_cell_colour_drawn(step: int | None) -> None:
    c = load_config(FIG3_1)
    result = simulate(c)
    known = None if step is None else step_view(c, result, step).known
    ax = Figure().subplots()
    handles = draw_mission(ax, c.grid, known, legend=True)
    (image,) = ax.get_images()
    drawn = {tuple(np.round(px, 6)) for px in np.asarray(image.get_array()).reshape(-1, 3)}
    swatches = [h for h in handles if isinstance(h, Patch)]
    shown = [tuple(np.round(h.get_facecolor()[:3], 6)) for h in swatches]
    assert sorted(shown) == sorted(drawn)  # each colour drawn once, nothing else
    legend = ax.get_legend()
    assert {t.get_text() for t in legend.get_texts()} >= {h.get_label() for h in swatches}
    assert any("undiscovered" in h.get_label() for h in swatches) == (step is not None)


def _look(line: Line2D) -> tuple[object, str]:
    """Colour and line style: what tells two lines (or legend entries) apart."""
    return line.get_color(), line.get_linestyle()


def test_sweep_figure_has_a_curve_and_a_dashed_minimum_per_environment() -> None:
    rows = [
        {
            "config": f"env{e}",
            "planner": "thesis",
            "graph": "known",
            "free_space_threshold": "1",
            "radius": str(r),
            "reached": "True",
            "time": str(30 - r + e),
            "optimal_time": str(20 + e),
        }
        for e in range(3)
        for r in range(3, 9)
    ]
    fig = sweep_figure(rows)
    (ax,) = [a for a in fig.axes if a.get_visible()]
    curves = [ln for ln in ax.lines if ln.get_linestyle() == "-"]
    dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert len(curves) == len(dashed) == 3
    assert sorted(ln.get_ydata()[0] for ln in dashed) == [20.0, 21.0, 22.0]
    assert ax.get_xlabel() and ax.get_ylabel()
    (legend,) = fig.legends
    assert {t.get_text() for t in legend.get_texts()} == {"env0", "env1", "env2", "minimum time"}


def test_sweep_panels_share_their_scales_and_put_the_thesis_planner_last() -> None:
    rows = [
        {
            "config": "env",
            "planner": planner,
            "graph": graph,
            "free_space_threshold": "1",
            "radius": str(r),
            "reached": "True",
            "time": str(scale * (30 - r)),
            "optimal_time": "20",
        }
        for planner, scale in (("thesis", 1), ("dstar-lite", 3), ("wavefront", 2))
        for graph in ("known", "true-map")
        for r in range(3, 9)
    ]
    fig = sweep_figure(rows)  # a sweep CSV may name planners sorting after "thesis"
    axes = [a for a in fig.axes if a.get_visible()]
    assert [a.get_title() for a in axes] == [
        f"planner {p}, graph {g}, threshold 1"
        for p in ("dstar-lite", "wavefront", "thesis")
        for g in ("known", "true-map")
    ]
    assert len({a.get_ylim() for a in axes}) == len({a.get_xlim() for a in axes}) == 1
    top = max(max(ln.get_ydata()) for a in axes for ln in a.lines)
    assert axes[-1].get_ylim()[1] >= top  # the thesis panel's scale fits dstar-lite's curve
    assert all(a.get_shared_y_axes().joined(axes[0], a) for a in axes)
    assert [bool(a.get_xticklabels()[0].get_visible()) for a in axes[-2:]] == [True, True]


def test_a_sweep_with_an_odd_number_of_panels_labels_every_column() -> None:
    rows = [
        {
            "config": "env",
            "planner": p,
            "graph": "known",
            "free_space_threshold": "1",
            "radius": str(r),
            "reached": "True",
            "time": "25",
            "optimal_time": "20",
        }
        for p in ("thesis", "frontier", "oracle")
        for r in (3, 4)
    ]
    fig = sweep_figure(rows)
    axes = [a for a in fig.axes if a.get_visible()]
    assert axes[1].get_xlabel() == axes[2].get_xlabel() != ""
    assert axes[1].xaxis.get_tick_params()["labelbottom"]


def test_animation_frames_keep_the_map_in_one_place(tmp_path: Path) -> None:
    config = load_config(THESIS / "fig3_1.toml").replace(radius=3)
    boxes = []
    for fig in missions.mission_frames(config):
        fig.draw_without_rendering()
        (ax,) = fig.axes
        boxes.append(tuple(np.round(ax.get_position(original=False).bounds, 6)))
    assert len(boxes) == simulate(config).steps + 1 and len(set(boxes)) == 1
    assert missions.animate(config, tmp_path / "a.gif") == len(boxes)
    with Image.open(tmp_path / "a.gif") as gif:
        sizes = set()
        for k in range(gif.n_frames):
            gif.seek(k)
            sizes.add(gif.convert("RGB").size)
    assert sizes == {(624, 448)}


def test_cli_writes_png_and_gif(tmp_path: Path) -> None:
    config = THESIS / "fig3_1.toml"  # short: the GIF has a frame per step
    assert (
        main(
            [
                "plot",
                str(config),
                "--radius",
                "3",
                "--step",
                "3",
                "--out",
                str(tmp_path / "s.png"),
                "--animate",
                str(tmp_path / "a.gif"),
            ]
        )
        == 0
    )
    assert main(["plot", str(config), "--compare", "3,5", "--out", str(tmp_path / "p.png")]) == 0
    steps = simulate(load_config(config).replace(radius=3)).steps
    with Image.open(tmp_path / "a.gif") as gif:
        assert gif.n_frames == steps + 1
    for name in ("s.png", "p.png"):
        with Image.open(tmp_path / name) as png:
            assert png.format == "PNG" and min(png.size) > 400


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["--radius", "5"], "complex_01_r5.png"),
        (["--radius", "5", "--step", "3"], "complex_01_r5_s3.png"),
        (["--compare", "5,8"], "complex_01_r5-8.png"),
    ],
)
def test_cli_without_out_writes_a_png_named_after_the_config(
    argv: list[str],
    name: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["plot", str(THESIS / "complex_01.toml"), *argv]) == 0
    assert capsys.readouterr().out == f"wrote {name}\n"
    assert [p.name for p in tmp_path.iterdir()] == [name]
    with Image.open(name) as png:
        assert png.format == "PNG" and min(png.size) > 400


def test_cli_with_animate_alone_writes_no_png(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(missions, "animate", lambda config, out: 0)
    assert (
        main(["plot", str(THESIS / "complex_01.toml"), "--radius", "5", "--animate", "a.gif"]) == 0
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", [["--radius", "5", "--step", "999"], ["--compare", "8:5"]])
def test_cli_bad_input_exits_2(
    argv: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["plot", str(THESIS / "complex_01.toml"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coopnav: error: ") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
