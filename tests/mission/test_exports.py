"""``coopnav report RUN --kml --geojson --plan``: a flown mission opened by libraries — KML
parsed with lxml, GeoJSON validated with the geojson library (and RFC 7946's ring
orientation), the .plan checked against QGroundControl's documented plan-file format."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import geojson
import jsonschema
import pytest
from flying import mission
from lxml import etree
from test_geo_flight import centre, geo_mission, metres

from coopnav_mav.cli import main

pytestmark = pytest.mark.integration
KML = "{http://www.opengis.net/kml/2.2}"

SIMPLE_ITEM = {
    "type": "object",
    "required": ["type", "command", "frame", "params", "autoContinue", "doJumpId"],
    "properties": {
        "type": {"const": "SimpleItem"},
        "command": {"type": "integer"},
        "frame": {"type": "integer"},
        "autoContinue": {"type": "boolean"},
        "doJumpId": {"type": "integer"},
        "params": {
            "type": "array",
            "minItems": 7,
            "maxItems": 7,
            "items": {"type": ["number", "null"]},
        },
        "Altitude": {"type": "number"},
        "AltitudeMode": {"type": "integer"},
    },
}
LAT_LON = {"type": "array", "minItems": 2, "maxItems": 2, "items": {"type": "number"}}
PLAN_SCHEMA = {  # QGroundControl developer guide, "Plan File Format" (version 1)
    "type": "object",
    "required": ["fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"],
    "properties": {
        "fileType": {"const": "Plan"},
        "version": {"const": 1},
        "groundStation": {"type": "string"},
        "mission": {
            "type": "object",
            "required": [
                "version",
                "firmwareType",
                "vehicleType",
                "cruiseSpeed",
                "hoverSpeed",
                "plannedHomePosition",
                "items",
            ],
            "properties": {
                "version": {"const": 2},
                "firmwareType": {"type": "integer"},
                "vehicleType": {"type": "integer"},
                "cruiseSpeed": {"type": "number"},
                "hoverSpeed": {"type": "number"},
                "plannedHomePosition": {
                    "type": "array",
                    "minItems": 3,
                    "maxItems": 3,
                    "items": {"type": "number"},
                },
                "items": {"type": "array", "items": SIMPLE_ITEM},
            },
        },
        "geoFence": {
            "type": "object",
            "required": ["version", "circles", "polygons"],
            "properties": {
                "version": {"const": 2},
                "circles": {"type": "array"},
                "polygons": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "required": ["inclusion", "polygon", "version"],
                        "properties": {
                            "inclusion": {"type": "boolean"},
                            "version": {"const": 1},
                            "polygon": {"type": "array", "minItems": 3, "items": LAT_LON},
                        },
                    },
                },
            },
        },
        "rallyPoints": {
            "type": "object",
            "required": ["version", "points"],
            "properties": {"version": {"const": 2}, "points": {"type": "array"}},
        },
    },
}


def export(run_dir: str, tmp_path: Path) -> tuple[Path, Path, Path]:
    files = tmp_path / "out" / "m.kml", tmp_path / "out" / "m.geojson", tmp_path / "m.plan"
    assert (
        main(
            [
                "report",
                run_dir,
                "--kml",
                str(files[0]),
                "--geojson",
                str(files[1]),
                "--plan",
                str(files[2]),
            ]
        )
        == 0
    )
    return files


def signed_area(ring: list[list[float]]) -> float:
    """Shoelace area of a closed [lon, lat] ring: > 0 counter-clockwise."""
    return sum(a[0] * b[1] - b[0] * a[1] for a, b in itertools.pairwise(ring)) / 2


@pytest.mark.timeout(180)
def test_exports_of_a_geo_referenced_run_open_in_the_libraries(fly, tmp_path):
    config = geo_mission(30.0)
    summary, _ = fly(config, speedup=25.0)
    kml, gj, plan = export(summary["run_dir"], tmp_path)
    size, capture = config.world.cell_size_m, 0.4 * config.world.cell_size_m

    checked = geojson.loads(gj.read_text())  # (it rounds coordinates to 6 decimals)
    assert checked.is_valid, checked.errors()
    collection = json.loads(gj.read_text())
    features = {
        f["properties"]["kind"]: f
        for f in collection["features"]
        if f["properties"]["kind"] != "track"
    }
    tracks = {
        f["properties"]["name"]: f["geometry"]
        for f in collection["features"]
        if f["properties"]["kind"] == "track"
    }
    assert set(tracks) == {"low vehicle", "high vehicle"}
    low = tracks["low vehicle"]["coordinates"]
    assert all(len(p) == 3 for p in low)
    home = config.world.home
    assert metres((low[0][1], low[0][0]), home[:2]) < 0.1  # the track starts at launch
    assert max(p[2] for p in low) == pytest.approx(home[2] + 2.0, abs=0.3)  # low altitude
    lon, lat = features["start"]["geometry"]["coordinates"]
    assert metres((lat, lon), centre(config.geo, size, config.start)) < 0.01
    lon, lat = features["target"]["geometry"]["coordinates"]
    assert metres((lat, lon), centre(config.geo, size, config.target)) < 0.01
    assert metres((low[-1][1], low[-1][0]), (lat, lon)) < capture  # landed there
    obstacles = features["obstacles"]["geometry"]["coordinates"]
    assert len(obstacles) == 5  # a run of cells along a row each: five single cells
    for kind in ("boundary", "fence"):
        assert signed_area(features[kind]["geometry"]["coordinates"][0]) > 0
    corner = features["boundary"]["geometry"]["coordinates"][0][0]
    assert metres((corner[1], corner[0]), config.geo.origin) < 0.01

    root = etree.parse(str(kml)).getroot()
    assert root.tag == f"{KML}kml"
    marks = {m.findtext(f"{KML}name"): m for m in root.iter(f"{KML}Placemark")}
    assert {
        "low vehicle",
        "high vehicle",
        "map",
        "fence",
        "obstacles",
        "rings",
        "start",
        "target",
    } <= set(marks)
    line = marks["high vehicle"].find(f"{KML}LineString")
    assert line.findtext(f"{KML}altitudeMode") == "absolute"
    points = [tuple(map(float, p.split(","))) for p in line.findtext(f"{KML}coordinates").split()]
    assert max(p[2] for p in points) > home[2] + 5.0  # the high vehicle flew high

    document = json.loads(plan.read_text())
    jsonschema.validate(document, PLAN_SCHEMA)
    items = document["mission"]["items"]
    assert [i["command"] for i in items] == [22] + [16] * (summary["steps"] + 1) + [21]
    last = items[-2]["params"]
    assert metres((last[4], last[5]), centre(config.geo, size, config.target)) < 0.01
    fence = document["geoFence"]["polygons"][0]
    assert fence["inclusion"] and len(fence["polygon"]) >= 4
    assert document["mission"]["firmwareType"] == 12  # PX4


@pytest.mark.timeout(120)
def test_a_run_without_an_origin_is_placed_where_the_low_vehicle_took_off(fly, tmp_path):
    config = mission("simple_example", 3)
    summary, _ = fly(config, "ardupilot")
    _, gj, plan = export(summary["run_dir"], tmp_path)
    collection = geojson.loads(gj.read_text())
    assert collection.is_valid
    kinds = {f["properties"]["kind"]: f["geometry"] for f in collection["features"]}
    lon, lat = kinds["start"]["coordinates"]
    assert metres((lat, lon), config.world.home[:2]) < 0.05
    document = json.loads(plan.read_text())
    jsonschema.validate(document, PLAN_SCHEMA)
    assert document["mission"]["firmwareType"] == 3  # ArduPilot


def test_exporting_a_folder_without_tlogs_is_one_sentence(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "mission.jsonl").write_text(
        json.dumps({"type": "config", "config": {"name": "x"}}) + "\n"
    )
    assert main(["report", str(run), "--kml", str(tmp_path / "x.kml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coopnav: error: ") and "Traceback" not in err
