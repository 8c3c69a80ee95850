"""Output files of plot, sweep and report: any format matplotlib writes, missing folders
created, and a folder, an unknown suffix or an unwritable path refused in one sentence
before any work is done."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image
from simulated_log import simulated_log, write_log
from test_config import GOOD, write
from test_inputs import refused

from coopnav_mav.cli import main
from coopnav_mav.config import load_config

MAGIC = {
    "png": b"\x89PNG",
    "jpg": b"\xff\xd8\xff",
    "pdf": b"%PDF",
    "svg": b"<?xml",
    "tiff": b"II*\x00",
    "webp": b"RIFF",
}


@pytest.fixture
def cfg(tmp_path: Path) -> Path:
    return write(tmp_path, GOOD)


def run_dir(tmp_path: Path, cfg: Path) -> Path:
    """A run directory as ``coopnav run`` leaves it, from the simulated mission."""
    d = tmp_path / "run"
    d.mkdir()
    write_log(d / "mission.jsonl", simulated_log(load_config(cfg)))
    return d


@pytest.mark.parametrize("suffix", sorted(MAGIC))
def test_plot_writes_any_format_matplotlib_writes(tmp_path, cfg, suffix, capsys):
    out = tmp_path / f"p.{suffix}"
    assert main(["plot", str(cfg), "--out", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    assert out.read_bytes().startswith(MAGIC[suffix])


def test_png_output_is_the_same_bytes_twice(tmp_path, cfg):
    for name in ("a.png", "b.png"):
        assert main(["plot", str(cfg), "--out", str(tmp_path / name)]) == 0
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_sweep_plot_as_jpeg(tmp_path, cfg):
    out = tmp_path / "curves.jpg"
    assert (
        main(
            [
                "sweep",
                str(cfg),
                "--radius",
                "2,3",
                "--jobs",
                "1",
                "--quiet",
                "--out",
                str(tmp_path / "s.csv"),
                "--plot",
                str(out),
            ]
        )
        == 0
    )
    with Image.open(out) as img:
        assert img.format == "JPEG"


def test_report_plot_creates_a_missing_folder_and_writes_any_format(tmp_path, cfg, capsys):
    d = run_dir(tmp_path, cfg)
    for name in ("new/deeper/flown.png", "flown.svg"):
        out = tmp_path / name
        assert main(["report", str(d), "--plot", str(out), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["matches_summary"] is True
        assert out.read_bytes().startswith(MAGIC[out.suffix[1:]])


def test_plot_and_animate_create_missing_folders(tmp_path, cfg):
    out, gif = tmp_path / "a" / "b" / "p.png", tmp_path / "c" / "anim.gif"
    assert main(["plot", str(cfg), "--out", str(out), "--animate", str(gif)]) == 0
    assert out.is_file()
    with Image.open(gif) as img:
        assert img.format == "GIF" and img.n_frames > 1


def _cases(tmp_path: Path, cfg: Path, d: Path) -> list[tuple[list[str], str]]:
    """Commands with a bad output path and the start of their message."""
    folder = tmp_path / "folder"
    a_file = tmp_path / "a_file"
    csv = ["sweep", str(cfg), "--radius", "3", "--quiet"]
    return [
        (["plot", str(cfg), "--out", str(folder)], f"--out {folder} is a folder; name a file"),
        (
            ["plot", str(cfg), "--out", str(tmp_path / "p.xyz")],
            f"--out {tmp_path / 'p.xyz'} has suffix .xyz; use one of .avif, .eps",
        ),
        (
            ["plot", str(cfg), "--out", str(tmp_path / "p")],
            f"--out {tmp_path / 'p'} has no suffix; use one of",
        ),
        (
            ["plot", str(cfg), "--out", str(tmp_path / "p.pgf")],
            f"--out {tmp_path / 'p.pgf'} has suffix .pgf",
        ),
        (
            ["plot", str(cfg), "--out", str(a_file / "p.png")],
            f"--out {a_file / 'p.png'} cannot be written (",
        ),
        (
            ["plot", str(cfg), "--animate", str(tmp_path / "a.jpg")],
            f"--animate {tmp_path / 'a.jpg'} has suffix .jpg; use one of .apng, .gif, .png, .webp",
        ),
        (["plot", str(cfg), "--animate", str(folder)], f"--animate {folder} is a folder"),
        ([*csv, "--out", str(folder)], f"--out {folder} is a folder; name a file"),
        ([*csv, "--out", str(a_file / "s.csv")], f"--out {a_file / 's.csv'} cannot be written ("),
        (
            [*csv, "--out", str(tmp_path / "s.csv"), "--plot", str(tmp_path / "c.doc")],
            f"--plot {tmp_path / 'c.doc'} has suffix .doc",
        ),
        (
            [*csv, "--out", str(tmp_path / "s.csv"), "--plot", str(folder)],
            f"--plot {folder} is a folder",
        ),
        (["report", str(d), "--plot", str(folder)], f"--plot {folder} is a folder"),
        (
            ["report", str(d), "--plot", str(tmp_path / "r.txt")],
            f"--plot {tmp_path / 'r.txt'} has suffix .txt",
        ),
        (
            ["report", str(d), "--plot", str(a_file / "r.png")],
            f"--plot {a_file / 'r.png'} cannot be written (",
        ),
    ]


def test_a_bad_output_path_is_one_sentence_before_any_work(tmp_path, cfg, capsys):
    d = run_dir(tmp_path, cfg)
    (tmp_path / "folder").mkdir()
    (tmp_path / "a_file").write_text("a file, not a folder")
    before = sorted(tmp_path.rglob("*"))
    for argv, start in _cases(tmp_path, cfg, d):
        assert refused(argv, capsys).startswith(start), argv
        assert sorted(tmp_path.rglob("*")) == before, f"{argv} left files behind"


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_an_error_while_writing_is_one_sentence(tmp_path, cfg, capsys):
    # opens fine, fails on the first write: the disk-full case
    full = tmp_path / "full.png"
    full.symlink_to("/dev/full")
    assert refused(["plot", str(cfg), "--out", str(full)], capsys) == (
        f"{full} cannot be written (No space left on device)"
    )


def test_sweep_into_a_file_that_is_not_a_csv_is_one_sentence(tmp_path, cfg, capsys):
    out = tmp_path / "picture.csv"
    out.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe binary")
    message = refused(["sweep", str(cfg), "--radius", "3", "--quiet", "--out", str(out)], capsys)
    assert message == f"{out} is not a sweep CSV; write to another --out or delete it"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (
            b'{"type": "config", "config": {"name": "x"}}\n',
            "line 1: a config record has no field 'urls'; not a mission log this version",
        ),
        (
            b'{"type": "config", "config": {"name": "x"}, "urls": {}, "time_scale": 1}\n',
            "line 1: the logged config has no field 'rows'",
        ),
        (b'[1, 2]\n{"type": "config"}\n', "line 1: not a JSON object"),
        (b'\xff\xfe{"type": "config"}\n', "not UTF-8 text, so not a mission log"),
        (
            b'{"type": "config", "config": {"name": "x", "map": {"rows": ["."]}, "mission": {"start": 5}},'
            b' "urls": {}, "time_scale": 1}\n',
            "line 1: field 'start' of the logged config is 5, not a",
        ),
    ],
)
def test_a_mangled_mission_log_is_one_sentence(tmp_path, content, message, capsys):
    d = tmp_path / "run"
    d.mkdir()
    (d / "mission.jsonl").write_bytes(content)
    assert message in refused(["report", str(d)], capsys)
    assert message in refused(["report", str(d), "--plot", str(tmp_path / "r.png")], capsys)
    assert not (tmp_path / "r.png").exists()
