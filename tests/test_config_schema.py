"""The config schema is the dataclasses: every key's type and default come from its field,
validation is a step of its own, and the feasibility search runs once per map, start and
target, not on every ``replace()``."""

from __future__ import annotations

import dataclasses
import tomllib
import typing

import pytest
from test_config import GOOD, write

import coopnav_mav.config.checks as checks_module
from coopnav_mav.config import (
    ConfigError,
    GeoReference,
    GroundStationConfig,
    MissionConfig,
    VehicleRoleConfig,
    VehiclesConfig,
    WorldConfig,
    load_config,
    parse_config,
    validated,
)
from coopnav_mav.config.checks import RANGES, check_feasible, validate
from coopnav_mav.config.reading import MISSION_KEYS
from coopnav_mav.grid import GridMap, Obstacle
from coopnav_mav.planning import Weights

INTEGER, NUMBER, STRING, BOOL = "an integer", "a number", "a string", "true or false"
CELL = "[x, y] with integer x and y"
ROLE = {
    "url": STRING,
    "backend": STRING,
    "altitude_m": NUMBER,
    "fov_deg": NUMBER,
    "sysid": INTEGER,
    "max_lead_cells": INTEGER,
}

KINDS: dict[str, dict[str, str]] = {
    "mission": {
        "start": CELL,
        "target": CELL,
        "radius": INTEGER,
        "free_space_threshold": INTEGER,
        "graph": STRING,
        "planner": STRING,
        "max_steps": INTEGER,
        "end_action": STRING,
    },
    "map": {"origin": "[lat, lon] (two numbers)", "heading_deg": NUMBER},
    "weights": {"free": NUMBER, "boundary": NUMBER, "obstacle": NUMBER},
    "vehicles": {"autopilot": STRING},
    "vehicles.low": ROLE,
    "vehicles.high": ROLE,
    "world": {
        "cell_size_m": NUMBER,
        "speed_m_s": NUMBER,
        "home": "[lat, lon, alt] (three numbers)",
        "accel_m_s2": NUMBER,
        "position_noise_m": NUMBER,
    },
    "ground_station": {
        **dict.fromkeys(
            (
                "heartbeat_timeout_s",
                "link_loss_timeout_s",
                "link_grace_s",
                "acceptance_radius_m",
                "capture_distance_m",
                "step_timeout_s",
                "preflight_timeout_s",
                "separation_m",
                "speedup",
                "fence_margin_m",
                "max_altitude_m",
                "max_speed_m_s",
                "jump_margin_m",
                "telemetry_timeout_s",
                "landing_timeout_s",
                "max_transit_m",
                "horizontal_separation_m",
                "mode_confirm_s",
                "preflight_min_battery",
                "handover_altitude_m",
                "energy_reserve",
            ),
            NUMBER,
        ),
        **dict.fromkeys(
            (
                "reengage_attempts",
                "gcs_sysid",
                "preflight_min_fix_type",
                "preflight_min_satellites",
            ),
            INTEGER,
        ),
        **dict.fromkeys(("abort_action", "log_dir", "signing_key", "high_landing"), STRING),
        **dict.fromkeys(
            (
                "pass_through",
                "allow_other_gcs",
                "require_signed",
                "autopilot_fence",
                "configure_failsafes",
                "restore_failsafes",
            ),
            BOOL,
        ),
    },
}
"""What each TOML key must be, written out by hand: a field whose type changes fails here."""

WRONG = {INTEGER: 1.5, NUMBER: "2", STRING: 3, BOOL: 1}
"""A value of another kind for each scalar kind (a list key gets a list one item short)."""

TABLES = {
    "[mission]": (MissionConfig, MISSION_KEYS),
    "[map]": (GeoReference, None),
    "[weights]": (Weights, None),
    "[world]": (WorldConfig, None),
    "[vehicles.low]": (VehicleRoleConfig, None),
    "[ground_station]": (GroundStationConfig, None),
}


WALLED = GridMap.from_obstacles(8, 6, [Obstacle((6, 1), 1, 6)])
"""GOOD's 8 x 6 map with a wall from bottom to top at x = 6: (1, 1) cannot reach (8, 6)."""


def data() -> dict[str, typing.Any]:
    """GOOD, parsed, with a geo-reference (so [map] origin and heading_deg are in play)."""
    d = tomllib.loads(GOOD)
    d["map"].update(origin=[47.5, 8.0], heading_deg=15.0)
    return d


def set_key(d: dict[str, typing.Any], table: str, key: str, value: object) -> None:
    node = d
    for part in table.split("."):
        node = node.setdefault(part, {})
    node[key] = value


def test_the_type_table_covers_every_key_the_dataclasses_define():
    # A field added to a config dataclass without a line above would go untested.
    for where, (cls, keys) in TABLES.items():
        names = {f.name for f in dataclasses.fields(cls) if keys is None or f.name in keys}
        assert names == set(KINDS[where.strip("[]")]), where
    assert {f.name for f in dataclasses.fields(VehiclesConfig)} == {"autopilot", "low", "high"}


CASES = [(t, k, kind) for t, keys in KINDS.items() for k, kind in keys.items()]


@pytest.mark.parametrize(("table", "key", "kind"), CASES, ids=[f"{t}.{k}" for t, k, _ in CASES])
def test_each_key_of_the_wrong_type_is_one_sentence_naming_table_and_key(table, key, kind):
    d = data()
    current = d.get(table, {}).get(key) if "." not in table else None
    wrong = current[:-1] if isinstance(current, list) else WRONG.get(kind, [1])
    set_key(d, table, key, wrong)
    with pytest.raises(ConfigError) as info:
        parse_config(d)
    assert str(info.value) == f"[{table}] {key} must be {kind}, not {wrong!r}"


@pytest.mark.parametrize(
    ("table", "key"),
    [("mission", "radius"), ("ground_station", "gcs_sysid"), ("vehicles.high", "max_lead_cells")],
)
def test_a_boolean_is_not_an_integer(table, key):
    d = data()
    set_key(d, table, key, True)
    with pytest.raises(ConfigError, match=rf"\[{table}\] {key} must be an integer, not True"):
        parse_config(d)


def test_a_sub_table_that_is_not_a_table_is_named_with_its_parent():
    d = data()
    d["vehicles"] = {"low": 3}
    with pytest.raises(ConfigError, match=r"^\[vehicles\] low must be a table$"):
        parse_config(d)


def test_a_missing_required_key_is_named():
    d = data()
    del d["mission"]["target"]
    with pytest.raises(ConfigError, match=r"^\[mission\] target is missing$"):
        parse_config(d)
    d = data()
    d["map"]["obstacles"][0].pop("length")
    with pytest.raises(ConfigError, match=r"^\[map\] obstacles\[1\] length is missing$"):
        parse_config(d)


def test_integers_given_for_numbers_become_floats():
    d = data()
    set_key(d, "world", "home", [37, -122, 5])
    set_key(d, "vehicles.high", "fov_deg", 60)
    c = parse_config(d)
    assert c.world.home == (37.0, -122.0, 5.0) and type(c.world.home[0]) is float
    assert type(c.vehicles.high.fov_deg) is float and type(c.geo.heading_deg) is float


def test_every_default_comes_from_the_dataclass(tmp_path):
    c = load_config(write(tmp_path, GOOD))
    assert (c.weights, c.vehicles, c.world, c.ground_station) == (
        Weights(),
        VehiclesConfig(),
        WorldConfig(),
        GroundStationConfig(),
    )
    defaults = {
        f.name: f.default
        for f in dataclasses.fields(MissionConfig)
        if f.name in MISSION_KEYS and f.default is not dataclasses.MISSING
    }
    assert set(defaults) == set(MISSION_KEYS) - {"start", "target"}
    assert {k: getattr(c, k) for k in defaults} == defaults


def test_a_partial_table_keeps_the_dataclass_defaults_of_the_keys_left_out(tmp_path):
    c = load_config(
        write(tmp_path, GOOD + "[ground_station]\nspeedup = 10\n[vehicles.high]\nfov_deg = 60\n")
    )
    assert c.ground_station == dataclasses.replace(GroundStationConfig(), speedup=10.0)
    assert c.vehicles == VehiclesConfig(high=VehicleRoleConfig(fov_deg=60.0))


def test_integer_ranges_are_exactly_the_integer_fields():
    for cls, rules in RANGES.items():
        hints = typing.get_type_hints(cls)
        for key, rule in rules.items():
            for part in rule if isinstance(rule, tuple) else (rule,):
                assert part.integer == ("int" in str(hints[key])), f"{cls.__name__}.{key}"


# --- validation apart from construction, the search once per config -------------------


@pytest.fixture
def searches(monkeypatch) -> list[int]:
    """Every feasibility search the config checks run (the source cell's index each time)."""
    calls: list[int] = []
    real = checks_module.free_space_distances

    def counting(grid, source):
        calls.append(source)
        return real(grid, source)

    monkeypatch.setattr(checks_module, "free_space_distances", counting)
    return calls


def test_loading_searches_once_and_replace_does_not_search_again(tmp_path, searches):
    c = load_config(write(tmp_path, GOOD))
    assert searches == [c.grid.index(c.start)]
    searches.clear()
    gs = dataclasses.replace(c.ground_station, speedup=5.0)
    d = c.replace(radius=5).replace(planner="oracle").replace(ground_station=gs, graph="true-map")
    assert (d.radius, d.planner, d.ground_station.speedup, d.graph) == (
        5,
        "oracle",
        5.0,
        "true-map",
    )
    assert searches == []


def test_replace_still_validates_every_other_field(tmp_path, searches):
    c = load_config(write(tmp_path, GOOD))
    searches.clear()
    with pytest.raises(ConfigError, match=r"^\[mission\] radius must be an integer >= 1, not 0$"):
        c.replace(radius=0)
    with pytest.raises(ConfigError, match=r"^\[mission\] planner must be one of "):
        c.replace(planner="nope")
    assert searches == []


def test_replace_searches_again_when_the_map_start_or_target_change(tmp_path, searches):
    c = load_config(write(tmp_path, GOOD))
    searches.clear()
    assert c.replace(target=(2, 6)).target == (2, 6)
    assert c.replace(start=(8, 1)).start == (8, 1)
    assert searches == [c.grid.index((1, 1)), c.grid.index((8, 1))]
    with pytest.raises(
        ConfigError,
        match=r"^no feasible path from start \[1, 1\] to target "
        r"\[8, 6\]",
    ):
        c.replace(grid=WALLED)
    assert len(searches) == 3


def test_construction_does_not_validate_and_validate_does_not_search(tmp_path, searches):
    c = load_config(write(tmp_path, GOOD))
    searches.clear()
    bad = dataclasses.replace(c, radius=0, target=(1, 6))
    with pytest.raises(ConfigError, match=r"^\[mission\] radius must be an integer >= 1, not 0$"):
        validate(bad)
    validate(dataclasses.replace(bad, radius=3))
    assert searches == []
    check_feasible(bad)
    assert searches == [c.grid.index(c.start)]


def test_a_config_built_in_code_is_checked_by_validated(tmp_path):
    c = load_config(write(tmp_path, GOOD))
    built = MissionConfig("built", c.grid, (1, 1), (8, 6), radius=2)
    assert validated(built) is built
    with pytest.raises(ConfigError, match=r"^\[mission\] target \[3, 3\] is inside an obstacle"):
        validated(MissionConfig("built", c.grid, (1, 1), (3, 3)))
    with pytest.raises(ConfigError, match=r"^no feasible path from start \[1, 1\]"):
        validated(MissionConfig("sealed", WALLED, (1, 1), (8, 6)))


def test_a_loaded_config_names_its_file_for_a_type_error(tmp_path):
    path = write(tmp_path, GOOD + "[world]\nhome = [1, 2]\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value) == (
        f"{path}: [world] home must be [lat, lon, alt] (three numbers), not [1, 2]"
    )
