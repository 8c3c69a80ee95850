"""A flown mission for the tools pilots use: KML (Google Earth), GeoJSON (RFC 7946) and a
QGroundControl ``.plan``.

Everything is in WGS-84: both vehicles' flown tracks (GLOBAL_POSITION_INT from the tlogs,
altitude AMSL), the map's boundary, obstacles and obstacle-boundary rings as polygons (runs
of cells along each row), the fence, the start and the target. A geo-referenced map is
placed by its ``[map] origin`` / ``heading_deg``; any other by the low vehicle's first
position, which is where the start cell's centre was (it took off from there).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from coopnav_mav.geometry import Ned
from coopnav_mav.grid import Cell, GridMap
from coopnav_mav.logs import AutopilotFenceEvent, EventRecord, FenceEvent, FramesEvent
from coopnav_mav.logs.tlog import read_tlog
from coopnav_mav.mission.frames import MissionFrame
from coopnav_mav.mission.geo import GeoGrid, LatLon
from coopnav_mav.mission.report import ReportError, RunLog, load_run, map_of

ROLES = ("low", "high")
E = TypeVar("E", bound=EventRecord)
KML_NS = "http://www.opengis.net/kml/2.2"
MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LAND, MAV_CMD_NAV_RTL, MAV_CMD_NAV_TAKEOFF = 16, 21, 20, 22
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
QGC_QUADROTOR = 2

Ring = list[LatLon]
Fix = tuple[float, float, float]
"""(lat, lon, altitude AMSL) of one GLOBAL_POSITION_INT."""


@dataclass(frozen=True)
class FlownMission:
    """A run's geometry in WGS-84, ready to be written in any of the export formats."""

    name: str
    tracks: dict[str, list[Fix]]
    boundary: Ring
    obstacles: list[Ring]
    rings: list[Ring]
    """The obstacles' boundary cells (the thesis's B cells)."""
    fence: Ring
    start: LatLon
    target: LatLon
    path: list[LatLon]
    """The centres of the cells the low vehicle reached, from the start."""
    low_altitude_m: float
    end_action: str
    autopilot: int
    """MAV_AUTOPILOT of the low vehicle's heartbeat (PX4 12, ArduPilot 3): QGroundControl's
    ``firmwareType``."""
    home: Fix


def _fixes(path: Path) -> tuple[list[Fix], int]:
    """Every GLOBAL_POSITION_INT the vehicle of one tlog sent, and its autopilot id."""
    fixes: list[Fix] = []
    autopilot = 0
    for m in read_tlog(path):
        kind = m.get_type()
        if kind == "HEARTBEAT" and m.get_srcComponent() == 1 and not autopilot:
            autopilot = m.autopilot
        elif kind == "GLOBAL_POSITION_INT" and m.get_srcComponent() == 1:
            fix = (m.lat / 1e7, m.lon / 1e7, round(m.alt / 1000.0, 3))
            if not fixes or fixes[-1] != fix:
                fixes.append(fix)
    return fixes, autopilot


def _runs(grid: GridMap, kind: Cell) -> Iterator[tuple[int, int, int]]:
    """(y, x_first, x_last) of each run of ``kind`` cells along a row."""
    for y in range(1, grid.height + 1):
        x = 1
        while x <= grid.width:
            if grid[(x, y)] == kind:
                first = x
                while x + 1 <= grid.width and grid[(x + 1, y)] == kind:
                    x += 1
                yield y, first, x
            x += 1


def flown_mission(run_dir: str | Path) -> FlownMission:
    """Read a run directory (``mission.jsonl`` and both tlogs) into WGS-84 geometry."""
    log, _ = load_run(run_dir)
    run = Path(run_dir)
    tracks, autopilots = {}, {}
    for role in ROLES:
        if not (run / f"{role}.tlog").is_file():
            raise ReportError(f"{run}: no {role}.tlog, so no flown track to export")
        tracks[role], autopilots[role] = _fixes(run / f"{role}.tlog")
    if not tracks["low"]:
        raise ReportError(
            f"{run / 'low.tlog'}: holds no GLOBAL_POSITION_INT, so the "
            "mission cannot be placed on the earth"
        )
    return _geometry(log, tracks, autopilots["low"])


def _geometry(log: RunLog, tracks: dict[str, list[Fix]], autopilot: int) -> FlownMission:
    setup = log.setup
    size, start = setup.cell_size_m, setup.start
    if setup.origin is not None:
        geo = GeoGrid(setup.origin, setup.heading_deg, size)
    else:  # the low vehicle took off from the start cell's centre
        lat, lon, _ = tracks["low"][0]
        geo = GeoGrid.through(start, (lat, lon), 0.0, size)
    frame = MissionFrame(start, size, geo)
    grid = map_of(setup)
    autopilot_fence = _last(log.events, AutopilotFenceEvent)
    mission_fence = _last(log.events, FenceEvent)
    fence: Ring
    if autopilot_fence is not None:
        fence = list(autopilot_fence.polygon)
    elif mission_fence is not None:
        box = mission_fence.mission
        (s, n), (w, e) = box.north, box.east
        fence = [frame.to_wgs84(Ned(a, b, 0.0)) for a, b in ((s, w), (s, e), (n, e), (n, w))]
    else:
        fence = []
    frames = _last(log.events, FramesEvent)
    low_altitude = frames.altitudes["low"] if frames is not None else 2.0

    def cells(kind: Cell) -> list[Ring]:
        return [
            geo.ring_wgs84(geo.corners(x0 - 1, y - 1, x1, y)) for y, x0, x1 in _runs(grid, kind)
        ]

    return FlownMission(
        name=setup.name,
        tracks=tracks,
        boundary=geo.ring_wgs84(geo.corners(0, 0, grid.width, grid.height)),
        obstacles=cells(Cell.OBSTACLE),
        rings=cells(Cell.BOUNDARY),
        fence=fence,
        start=geo.cell_wgs84(start),
        target=geo.cell_wgs84(setup.target),
        path=[geo.cell_wgs84(c) for c in log.path],
        low_altitude_m=low_altitude,
        end_action=setup.end_action,
        autopilot=autopilot,
        home=tracks["low"][0],
    )


def _last(events: Iterable[EventRecord], kind: type[E]) -> E | None:
    """The last event of class ``kind`` (the one that held at the end)."""
    return next((e for e in reversed(list(events)) if isinstance(e, kind)), None)


def _closed(ring: Ring) -> list[list[float]]:
    """A ring as GeoJSON positions ([lon, lat]), first position repeated last."""
    return [[lon, lat] for lat, lon in [*ring, ring[0]]]


def to_geojson(f: FlownMission) -> dict[str, Any]:
    """An RFC 7946 FeatureCollection: tracks (LineString, [lon, lat, alt AMSL]), the map's
    boundary and fence (Polygon), obstacles and boundary rings (MultiPolygon), start and
    target (Point); each feature's ``name`` and ``kind`` in its properties. Exterior rings
    run counter-clockwise, as RFC 7946 asks."""

    def feature(kind: str, name: str, geometry: dict[str, Any]) -> dict[str, Any]:
        return {"type": "Feature", "properties": {"name": name, "kind": kind}, "geometry": geometry}

    features = [
        feature(
            "track",
            f"{role} vehicle",
            {"type": "LineString", "coordinates": [[lon, lat, alt] for lat, lon, alt in fixes]},
        )
        for role, fixes in f.tracks.items()
        if len(fixes) >= 2
    ]
    features.append(
        feature("boundary", "map", {"type": "Polygon", "coordinates": [_closed(f.boundary)]})
    )
    for kind, rings in (("obstacles", f.obstacles), ("rings", f.rings)):
        if rings:
            features.append(
                feature(
                    kind,
                    kind,
                    {"type": "MultiPolygon", "coordinates": [[_closed(r)] for r in rings]},
                )
            )
    if f.fence:
        features.append(
            feature("fence", "fence", {"type": "Polygon", "coordinates": [_closed(f.fence)]})
        )
    for kind, (lat, lon) in (("start", f.start), ("target", f.target)):
        features.append(feature(kind, kind, {"type": "Point", "coordinates": [lon, lat]}))
    return {"type": "FeatureCollection", "name": f.name, "features": features}


def to_kml(f: FlownMission) -> bytes:
    """A KML 2.2 document: one Placemark per track (absolute altitude), polygon and point."""
    ET.register_namespace("", KML_NS)

    def el(parent: ET.Element, tag: str, text: str | None = None) -> ET.Element:
        e = ET.SubElement(parent, f"{{{KML_NS}}}{tag}")
        if text is not None:
            e.text = text
        return e

    def coords(points: list[tuple[float, ...]]) -> str:
        return " ".join(",".join(f"{v:.8f}".rstrip("0").rstrip(".") for v in p) for p in points)

    def polygon(parent: ET.Element, ring: Ring) -> None:
        outer = el(el(el(parent, "Polygon"), "outerBoundaryIs"), "LinearRing")
        el(outer, "coordinates", coords([(lon, lat) for lat, lon in [*ring, ring[0]]]))

    root = ET.Element(f"{{{KML_NS}}}kml")
    doc = el(root, "Document")
    el(doc, "name", f.name)
    for role, fixes in f.tracks.items():
        mark = el(doc, "Placemark")
        el(mark, "name", f"{role} vehicle")
        line = el(mark, "LineString")
        el(line, "altitudeMode", "absolute")
        el(line, "coordinates", coords([(lon, lat, alt) for lat, lon, alt in fixes]))
    for name, rings in (
        ("map", [f.boundary]),
        ("fence", [f.fence] if f.fence else []),
        ("obstacles", f.obstacles),
        ("rings", f.rings),
    ):
        if not rings:
            continue
        mark = el(doc, "Placemark")
        el(mark, "name", name)
        parent = el(mark, "MultiGeometry") if len(rings) > 1 else mark
        for ring in rings:
            polygon(parent, ring)
    for name, (lat, lon) in (("start", f.start), ("target", f.target)):
        mark = el(doc, "Placemark")
        el(mark, "name", name)
        el(el(mark, "Point"), "coordinates", coords([(lon, lat)]))
    return ET.tostring(root, xml_declaration=True, encoding="UTF-8")


def _item(seq: int, command: int, at: LatLon, altitude: float) -> dict[str, Any]:
    """One QGroundControl SimpleItem (relative altitude)."""
    return {
        "AMSLAltAboveTerrain": None,
        "Altitude": altitude,
        "AltitudeMode": 1,
        "autoContinue": True,
        "command": command,
        "doJumpId": seq + 1,
        "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
        "params": [0, 0, 0, None, at[0], at[1], altitude],
        "type": "SimpleItem",
    }


def to_plan(f: FlownMission) -> dict[str, Any]:
    """A QGroundControl plan (fileType Plan, version 1): the flown low-vehicle path as a
    mission (take-off at the start, a waypoint per reached cell, land at the target or
    return to launch) and the fence as an inclusion polygon."""
    alt = f.low_altitude_m
    items = [_item(0, MAV_CMD_NAV_TAKEOFF, f.start, alt)]
    items += [_item(i + 1, MAV_CMD_NAV_WAYPOINT, p, alt) for i, p in enumerate(f.path)]
    end = MAV_CMD_NAV_LAND if f.end_action == "land" else MAV_CMD_NAV_RTL
    items.append(_item(len(items), end, f.target if end == MAV_CMD_NAV_LAND else (0, 0), 0))
    polygons = (
        [{"inclusion": True, "polygon": [[lat, lon] for lat, lon in f.fence], "version": 1}]
        if f.fence
        else []
    )
    return {
        "fileType": "Plan",
        "groundStation": "QGroundControl",
        "version": 1,
        "mission": {
            "version": 2,
            "firmwareType": f.autopilot,
            "vehicleType": QGC_QUADROTOR,
            "cruiseSpeed": 15,
            "hoverSpeed": 5,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": list(f.home),
            "items": items,
        },
        "geoFence": {"version": 2, "circles": [], "polygons": polygons},
        "rallyPoints": {"version": 2, "points": []},
    }


def export_run(
    run_dir: str | Path,
    *,
    kml: str | Path | None = None,
    geojson: str | Path | None = None,
    plan: str | Path | None = None,
) -> None:
    """Write the asked-for exports of one run (a missing folder is created)."""
    flown = flown_mission(run_dir)
    outputs = (
        (kml, lambda: to_kml(flown)),
        (geojson, lambda: json.dumps(to_geojson(flown), indent=1).encode()),
        (plan, lambda: json.dumps(to_plan(flown), indent=4).encode()),
    )
    for path, render in outputs:
        if path is None:
            continue
        out = Path(path)
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(render())
        except OSError as exc:
            raise ReportError(f"cannot write {out}: {exc.strerror or exc}") from None
