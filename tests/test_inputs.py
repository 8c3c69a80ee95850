"""Hostile inputs: every number finite and in range, maps bounded before they are built,
ports 1..65535, the ceiling a flight's radius must fit under. Each is one sentence naming
the field or flag, exit status 2, no traceback, and nothing done before it."""

from __future__ import annotations

import dataclasses
import math
import tracemalloc
from pathlib import Path

import pytest
from test_config import GOOD, write

from coopnav_mav.cli import main
from coopnav_mav.config import (
    ConfigError,
    GroundStationConfig,
    MissionConfig,
    VehicleRoleConfig,
    WorldConfig,
    check_ceiling,
    load_config,
)
from coopnav_mav.config.checks import RANGES
from coopnav_mav.config.ranges import MAX_MAP_SIDE, Range
from coopnav_mav.mavlink.urls import UrlError, normalize_url
from coopnav_mav.mission.frames import Altitudes, high_altitude
from coopnav_mav.planning import Weights


def refused(argv: list[str], capsys: pytest.CaptureFixture) -> str:
    """Run ``coopnav ARGV``; it must exit 2 with one ``coopnav: error:`` line, nothing on
    stdout; the message."""
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("coopnav: error: ") and err.count("\n") == 1, err
    return err.removeprefix("coopnav: error: ").strip()


@pytest.mark.parametrize(
    ("table", "line", "message"),
    [
        (
            "ground_station",
            "link_grace_s = nan",
            "[ground_station] link_grace_s must be a finite number > 0 and <= 86400, not nan",
        ),
        (
            "ground_station",
            "step_timeout_s = 1e9",
            "[ground_station] step_timeout_s must be a finite number > 0 and <= 86400, not 1000000000.0",
        ),
        (
            "ground_station",
            "speedup = inf",
            "[ground_station] speedup must be a finite number > 0 and <= 1000",
        ),
        ("ground_station", "max_altitude_m = -inf", "[ground_station] max_altitude_m must be"),
        ("ground_station", "fence_margin_m = nan", "[ground_station] fence_margin_m must be"),
        ("ground_station", "jump_margin_m = -1", "[ground_station] jump_margin_m must be"),
        (
            "ground_station",
            "telemetry_timeout_s = 0",
            "[ground_station] telemetry_timeout_s must be",
        ),
        ("ground_station", "landing_timeout_s = inf", "[ground_station] landing_timeout_s must be"),
        ("ground_station", "max_speed_m_s = nan", "[ground_station] max_speed_m_s must be"),
        (
            "ground_station",
            "gcs_sysid = 256",
            "[ground_station] gcs_sysid must be an integer >= 1 and <= 255, not 256",
        ),
        (
            "ground_station",
            "reengage_attempts = -1",
            "[ground_station] reengage_attempts must be an integer >= 0",
        ),
        (
            "ground_station",
            "allow_other_gcs = 1",
            "[ground_station] allow_other_gcs must be true or false",
        ),
        (
            "vehicles.low",
            "altitude_m = nan",
            "[vehicles.low] altitude_m must be a finite number > 0 and <= 10000, not nan",
        ),
        (
            "vehicles.high",
            "fov_deg = 180",
            "[vehicles.high] fov_deg must be a finite number > 0 and < 180",
        ),
        (
            "vehicles.high",
            "sysid = 0",
            "[vehicles.high] sysid must be an integer >= 1 and <= 255, not 0",
        ),
        (
            "world",
            "cell_size_m = nan",
            "[world] cell_size_m must be a finite number > 0 and <= 1000, not nan",
        ),
        (
            "world",
            "speed_m_s = inf",
            "[world] speed_m_s must be a finite number > 0 and <= 100, not inf",
        ),
        (
            "world",
            "home = [nan, -122.0, 0.0]",
            "[world] home latitude must be a finite number >= -89 and <= 89 (at a pole north "
            "and east have no direction), not nan",
        ),
        ("world", "home = [37.0, 180.5, 0.0]", "[world] home longitude must be"),
        (
            "world",
            "home = [37.0, -122.0, 1e6]",
            "[world] home altitude must be a finite number >= -500 and <= 10000",
        ),
        (
            "world",
            "accel_m_s2 = 0",
            "[world] accel_m_s2 must be a finite number > 0 and <= 100, not 0.0",
        ),
        (
            "world",
            "position_noise_m = -0.5",
            "[world] position_noise_m must be a finite number >= 0",
        ),
        ("weights", "free = inf", "[weights] free must be a finite number > 0"),
        (
            "mission",
            "max_steps = 100000000000",
            "[mission] max_steps must be an integer >= 1 and <= 20971520",
        ),
    ],
)
def test_a_number_out_of_its_physical_range_names_file_and_field(tmp_path, table, line, message):
    # [mission] is GOOD's last table, so its line is simply appended
    path = write(tmp_path, GOOD + (f"{line}\n" if table == "mission" else f"[{table}]\n{line}\n"))
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value).startswith(f"{path}: {message}")


def test_every_numeric_field_of_every_table_has_a_range():
    # A field added later without a range would escape validation altogether.
    for cls in (VehicleRoleConfig, WorldConfig, GroundStationConfig, Weights):
        for f in dataclasses.fields(cls):
            if any(t in str(f.type) for t in ("int", "float")) and "bool" not in str(f.type):
                assert f.name in RANGES[cls], f"{cls.__name__}.{f.name} has no range"
    assert set(RANGES[MissionConfig]) == {"radius", "free_space_threshold", "max_steps"}


def test_the_defaults_and_the_bounds_themselves_are_accepted(tmp_path):
    extra = (
        "\n[world]\nhome = [-89, 180, -500]\ncell_size_m = 1000\nspeed_m_s = 100\n"
        "position_noise_m = 0\n[ground_station]\nspeedup = 1000\nheartbeat_timeout_s = 86400\n"
        "max_speed_m_s = 100\ngcs_sysid = 1\nreengage_attempts = 0\n"
    )
    config = load_config(write(tmp_path, GOOD + extra))
    assert config.world.home == (-89.0, 180.0, -500.0) and config.ground_station.speedup == 1000
    assert load_config(write(tmp_path, GOOD, "plain.toml")).ground_station.max_altitude_m == 120


def test_range_rejects_wrong_kinds_and_open_ends():
    fov = Range(0, 180, low_open=True, high_open=True)
    assert fov.contains(90) and fov.contains(179.9)
    assert not any(fov.contains(v) for v in (0, 180, math.nan, math.inf, True, "90", None))
    count = Range(1, math.inf, integer=True)
    assert count.contains(10**30) and not count.contains(2.0)
    assert count.describe() == "an integer >= 1"


def test_max_speed_below_the_cruise_speed_is_refused(tmp_path):
    text = GOOD + "[world]\nspeed_m_s = 30\n"
    with pytest.raises(
        ConfigError,
        match=r"\[ground_station\] max_speed_m_s 15 is below "
        r"\[world\] speed_m_s 30",
    ):
        load_config(write(tmp_path, text))


@pytest.mark.parametrize(
    ("map_table", "message"),
    [
        (
            "width = 100000\nheight = 100000",
            "[map] width must be an integer >= 1 and <= 1024 (maps are at most 1024 x 1024 cells), "
            "not 100000",
        ),
        ("width = 5\nheight = 1025", "[map] height must be an integer >= 1 and <= 1024"),
        (
            "rows = [" + ", ".join(['"' + "." * 1025 + '"'] * 2) + "]",
            "[map] width (the length of row 1) must be an integer >= 1 and <= 1024",
        ),
        (
            "rows = [" + ", ".join(['"..."'] * 1025) + "]",
            "[map] height (the number of rows) must be an integer >= 1 and <= 1024",
        ),
    ],
)
def test_a_map_too_large_is_refused_before_it_is_allocated(tmp_path, map_table, message):
    path = write(tmp_path, f"[map]\n{map_table}\n[mission]\nstart = [1, 1]\ntarget = [2, 1]\n")
    tracemalloc.start()
    try:
        with pytest.raises(ConfigError) as info:
            load_config(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert message in str(info.value)
    assert peak < 20 * 2**20  # the 100000 x 100000 map alone would be 9.3 GiB


def test_the_longest_map_side_is_accepted(tmp_path):
    path = write(
        tmp_path,
        f"[map]\nwidth = {MAX_MAP_SIDE}\nheight = 1\n[mission]\n"
        f"start = [1, 1]\ntarget = [{MAX_MAP_SIDE}, 1]\n",
    )
    assert load_config(path).grid.width == MAX_MAP_SIDE


@pytest.mark.parametrize("path", ["folder", "/dev/null"])
def test_a_config_that_is_not_a_regular_file_is_one_sentence(tmp_path, path, capsys):
    (tmp_path / "folder").mkdir()
    target = tmp_path / path if path == "folder" else Path(path)
    message = refused(["sim", str(target)], capsys)
    assert message.startswith(f"{target}: ") and "not a config file" in message


# --- flags: named as flags, never blamed on the config file ---------------------------


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sim", "{cfg}", "--radius", "0"], "--radius must be an integer >= 1, not 0"),
        (
            ["pois", "{cfg}", "--at", "1,1", "--radius", "-3"],
            "--radius must be an integer >= 1, not -3",
        ),
        (
            ["sim", "{cfg}", "--free-space-threshold", "0"],
            "--free-space-threshold must be an integer >= 1, not 0",
        ),
        (
            ["run", "{cfg}", "--speedup", "1e308", "--log-dir", "{tmp}"],
            "--speedup must be a finite number > 0 and <= 1000, not 1e+308",
        ),
        (
            ["run", "{cfg}", "--low", "udpin:127.0.0.1:99999", "--log-dir", "{tmp}"],
            "--low: connection URL 'udpin:127.0.0.1:99999' names port 99999; ports are 1..65535",
        ),
        (
            ["run", "{cfg}", "--high", "udpin://:0", "--log-dir", "{tmp}"],
            "--high: connection URL 'udpin://:0' names port 0; ports are 1..65535",
        ),
        (
            ["sweep", "{cfg}", "--radius", "3", "--jobs", "100000", "--out", "{tmp}/s.csv"],
            "--jobs must be an integer >= 1 and <= 256, not 100000",
        ),
        (
            ["sweep", "{cfg}", "--radius", "3", "--max-steps", "0", "--out", "{tmp}/s.csv"],
            "--max-steps must be an integer >= 1 and <= 20971520, not 0",
        ),
        (
            [
                "sweep",
                "{cfg}",
                "--radius",
                "3",
                "--free-space-threshold",
                "4,0",
                "--out",
                "{tmp}/s.csv",
            ],
            "--free-space-threshold must be an integer >= 1, not 0",
        ),
        (
            ["sweep", "{cfg}", "--radius", "0:3", "--out", "{tmp}/s.csv"],
            "--radius must be an integer >= 1, not 0",
        ),
        (
            ["sweep", "{cfg}", "--radius", "1:100000000000", "--out", "{tmp}/s.csv"],
            "--radius 1:100000000000 names 100000000000 radii; at most 1024",
        ),
        (
            ["plot", "{cfg}", "--compare", "1:17", "--out", "{tmp}/p.png"],
            "--compare 1:17 names 17 radii; one picture draws at most 16",
        ),
        (
            ["plot", "{cfg}", "--compare", "0,3", "--out", "{tmp}/p.png"],
            "--compare must be an integer >= 1, not 0",
        ),
    ],
)
def test_a_bad_flag_is_named_as_the_flag_and_nothing_is_written(tmp_path, capsys, argv, message):
    cfg = write(tmp_path, GOOD)
    runs = tmp_path / "runs"
    runs.mkdir()
    argv = [a.format(cfg=cfg, tmp=runs) for a in argv]
    assert refused(argv, capsys) == message
    assert list(runs.iterdir()) == []


def test_a_config_url_with_a_bad_port_names_the_field(tmp_path):
    with pytest.raises(
        ConfigError,
        match=r"\[vehicles.high\] url: connection URL "
        r"'udpout:127.0.0.1:65536' names port 65536",
    ):
        load_config(write(tmp_path, GOOD + "[vehicles.high]\nurl = 'udpout:127.0.0.1:65536'\n"))


@pytest.mark.parametrize(
    "url",
    [
        "udpin:127.0.0.1:0",
        "udpin:127.0.0.1:65536",
        "tcp:h:1000000",
        "udpin://0.0.0.0:70000",
        "tcpout://h:" + "9" * 5000,
    ],
)
def test_ports_outside_1_to_65535_are_refused(url):
    with pytest.raises(UrlError, match=r"names port \d+; ports are 1..65535"):
        normalize_url(url)


@pytest.mark.parametrize(
    ("url", "device"),
    [
        ("udpin:0.0.0.0:1", "udpin:0.0.0.0:1"),
        ("udpout://127.0.0.1:65535", "udpout:127.0.0.1:65535"),
    ],
)
def test_ports_at_the_ends_of_the_range_are_accepted(url, device):
    assert normalize_url(url) == device


# --- the ceiling: a flight's high altitude must fit under max_altitude_m -------------


def test_a_radius_flag_above_the_ceiling_names_the_flag_and_the_largest_radius(tmp_path, capsys):
    cfg = write(tmp_path, GOOD)
    message = refused(
        ["run", str(cfg), "--radius", "1000000000", "--log-dir", str(tmp_path / "runs")], capsys
    )
    assert message == (
        f"--radius 1000000000 puts the high vehicle at 2000000000 m, above "
        f"[ground_station] max_altitude_m 120 m of {cfg}; the largest radius "
        "that fits is 59"
    )
    assert not (tmp_path / "runs").exists()


def test_the_largest_radius_named_is_the_largest_that_fits(tmp_path):
    # 3 m cells and a 60 degree camera: h = r * 3 / tan(30 deg) = 5.196 r, so r = 23 at most.
    config = load_config(
        write(
            tmp_path,
            GOOD + "radius = 30\n[vehicles.high]\nfov_deg = 60\n[world]\ncell_size_m = 3\n",
        )
    )
    with pytest.raises(ConfigError) as info:
        check_ceiling(config)
    assert str(info.value).startswith("[mission] radius 30 puts the high vehicle at 155.885 m")
    assert str(info.value).endswith("the largest radius that fits is 23")
    assert high_altitude(23, 3, 60, 2, 3) <= 120 < high_altitude(24, 3, 60, 2, 3)
    check_ceiling(config.replace(radius=23))


def test_the_radius_named_fits_exactly_as_the_fence_compares(tmp_path):
    # 2 m cells, 90 degrees: r = 60 comes out at 120.00000000000001 m (tan 45 deg < 1 in
    # floats), above a 120 m ceiling compared exactly, so 59 is the largest that fits.
    config = load_config(write(tmp_path, GOOD + "radius = 61\n"))
    with pytest.raises(ConfigError, match=r"the largest radius that fits is 59$"):
        check_ceiling(config)
    assert (
        Altitudes.of(config.replace(radius=59)).high
        <= 120
        < Altitudes.of(config.replace(radius=60)).high
    )
    check_ceiling(config.replace(radius=59))


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            "[vehicles.high]\naltitude_m = 150\n",
            "[vehicles.high] altitude_m 150 is above [ground_station] max_altitude_m 120 m",
        ),
        (
            "[vehicles.low]\naltitude_m = 130\n",
            "the low vehicle's altitude 130 m ([vehicles.low] altitude_m) is above",
        ),
        ("[ground_station]\nmax_altitude_m = 4\n", "the high vehicle must fly at least 5 m"),
        ("[world]\ncell_size_m = 1000\n", "no radius fits"),
    ],
)
def test_other_altitudes_above_the_ceiling_name_their_field(tmp_path, extra, message):
    config = load_config(write(tmp_path, GOOD + extra))
    with pytest.raises(
        ConfigError, match=message.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")
    ):
        check_ceiling(config)


def test_the_simulator_has_no_ceiling(tmp_path, capsys):
    assert main(["sim", str(write(tmp_path, GOOD)), "--radius", "1000000000", "--json"]) == 0
    assert '"reached": true' in capsys.readouterr().out
