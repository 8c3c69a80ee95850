"""Sweeps: rows agree with `coopnav sim`, worker count and Dask change nothing, resume."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from coopnav_mav import sweep
from coopnav_mav.cli import main
from coopnav_mav.cli.common import parse_radii, save_maps
from coopnav_mav.errors import UserError
from coopnav_mav.families import generate_maps

THESIS = Path(__file__).resolve().parents[1] / "mission_configs" / "thesis"
COMPLEX = [str(THESIS / f"complex_{i:02d}.toml") for i in (1, 5, 9)]


def read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_rows_match_coopnav_sim(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "c.csv"
    assert (
        main(
            [
                "sweep",
                *COMPLEX,
                "--radius",
                "3:16:4",
                "--graph",
                "known,true-map",
                "--free-space-threshold",
                "1,4",
                "--jobs",
                "2",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    rows = read(out)
    assert len(rows) == 3 * 4 * 2 * 2
    capsys.readouterr()
    for row in rows[::7]:
        main(
            [
                "sim",
                row["config"],
                "--radius",
                row["radius"],
                "--graph",
                row["graph"],
                "--free-space-threshold",
                row["free_space_threshold"],
                "--json",
            ]
        )
        sim = json.loads(capsys.readouterr().out)
        for k in (
            "reached",
            "steps",
            "time",
            "cost",
            "optimal_time",
            "optimal_cost",
            "shortest_time",
            "status",
            "revisits",
            "back_and_forth",
        ):
            assert row[k] == str(sim[k]), k
        assert float(row["ratio"]) == pytest.approx(sim["time"] / sim["optimal_time"])


def test_csv_is_identical_for_one_and_two_jobs(tmp_path: Path) -> None:
    maps = save_maps(
        generate_maps("rects", 1, 3, 20) + generate_maps("maze", 1, 2, 17), tmp_path / "maps"
    )
    args = ["sweep", *COMPLEX[:2], str(tmp_path / "maps"), "--radius", "3,5,9", "--quiet"]
    assert main([*args, "--jobs", "1", "--out", str(tmp_path / "one.csv")]) == 0
    assert main([*args, "--jobs", "2", "--out", str(tmp_path / "two.csv")]) == 0
    one = (tmp_path / "one.csv").read_bytes()
    assert one == (tmp_path / "two.csv").read_bytes()
    assert len(read(tmp_path / "one.csv")) == (2 + len(maps)) * 3


def test_resume_runs_only_missing_rows(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    tasks = sweep.make_tasks([Path(p) for p in COMPLEX], [3, 6], [None], [None], [None])
    full, part = tmp_path / "full.csv", tmp_path / "part.csv"
    sweep.run_sweep(tasks, full)
    lines = full.read_text().splitlines(keepends=True)
    kept = (3, 1)  # two rows, out of order, as an interrupted parallel run leaves them
    part.write_text("".join([lines[0], *(lines[1 + i] for i in kept)]))
    ran = []
    real = sweep.run_task
    monkeypatch.setattr(sweep, "run_task", lambda t, timing: ran.append(t.key) or real(t))
    sweep.run_sweep(tasks, part)
    assert sorted(ran) == sorted(t.key for i, t in enumerate(tasks) if i not in kept)
    assert part.read_bytes() == full.read_bytes()


def test_dask_local_cluster_gives_the_local_csv(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    tasks = sweep.make_tasks(
        [Path(p) for p in COMPLEX], [3, 7], [None], ["known", "true-map"], [None]
    )
    sweep.run_sweep(tasks, tmp_path / "local.csv", jobs=1)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        sweep.run_sweep(tasks, tmp_path / "dask.csv", scheduler=cluster.scheduler_address)
    assert (tmp_path / "dask.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()


def test_each_planner_named_gets_its_own_rows(tmp_path: Path) -> None:
    # The thesis's oscillation scenario, where the two planners fly differently.
    out = tmp_path / "p.csv"
    assert (
        main(
            [
                "sweep",
                str(THESIS / "optimization_issue.toml"),
                "--radius",
                "3",
                "--planner",
                "thesis,poi-lookahead",
                "--jobs",
                "1",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    thesis, look = read(out)
    assert (thesis["planner"], look["planner"]) == ("thesis", "poi-lookahead")
    assert int(thesis["back_and_forth"]) > 0 and look["back_and_forth"] == "0"
    assert float(look["ratio"]) < float(thesis["ratio"])


def test_timing_columns_only_on_request(tmp_path: Path) -> None:
    tasks = sweep.make_tasks([Path(COMPLEX[0])], [4], [None], [None], [None])
    (row,) = sweep.run_sweep(tasks, tmp_path / "t.csv", timing=True)
    assert float(row["wall_ms"]) > 0 and float(row["ms_per_step"]) > 0
    assert 0 < float(row["plan_ms_per_step"]) < float(row["ms_per_step"])
    with pytest.raises(UserError, match="columns"):
        sweep.run_sweep(tasks, tmp_path / "t.csv")


@pytest.mark.parametrize(
    ("text", "radii"), [("3:6", [3, 4, 5, 6]), ("3:16:5", [3, 8, 13]), ("4,2,9", [4, 2, 9])]
)
def test_parse_radii(text: str, radii: list[int]) -> None:
    assert parse_radii(text) == radii


@pytest.mark.parametrize(
    "argv",
    [
        ["--radius", "6:3"],
        ["--radius", "x"],
        ["--radius", "3", "--graph", "magic"],
        ["--radius", "3", "--free-space-threshold", "0"],
        ["--radius", "3", "--jobs", "0"],
    ],
)
def test_bad_input_is_one_sentence_and_exit_2(
    tmp_path: Path, argv: list[str], capsys: pytest.CaptureFixture
) -> None:
    assert main(["sweep", COMPLEX[0], *argv, "--out", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coopnav: error: ") and err.count("\n") == 1
