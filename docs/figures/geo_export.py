"""Draw a `coopnav report --geojson` export: map, obstacles, fence, both tracks, start, target."""

import json
import math
import sys

from matplotlib.figure import Figure

with open(sys.argv[1], encoding="utf-8") as file:
    features = json.load(file)["features"]
fig = Figure(figsize=(6.4, 6.4), layout="constrained")
ax = fig.subplots()
style = {
    "boundary": dict(fc="none", ec="black", lw=1.2),
    "obstacles": dict(fc="dimgray", ec="none"),
    "rings": dict(fc="lightgray", ec="none"),
    "fence": dict(fc="none", ec="tab:red", ls="--", lw=1.2),
}
for f in features:
    kind, g = f["properties"]["kind"], f["geometry"]
    if g["type"] in ("Polygon", "MultiPolygon"):
        polygons = [g["coordinates"]] if g["type"] == "Polygon" else g["coordinates"]
        for poly in polygons:
            lon, lat = zip(*poly[0], strict=True)
            ax.fill(lon, lat, label=kind if poly is polygons[0] else None, **style[kind])
    elif g["type"] == "LineString":
        lon, lat, _ = zip(*g["coordinates"], strict=True)
        ax.plot(lon, lat, lw=1.5, label=f["properties"]["name"] + " track")
    else:
        ax.plot(*g["coordinates"], "o" if kind == "start" else "*", ms=10, label=kind)
lat0 = features[-1]["geometry"]["coordinates"][1]
ax.set_aspect(1 / math.cos(math.radians(lat0)))
ax.set_xlabel("longitude (deg)")
ax.set_ylabel("latitude (deg)")
ax.ticklabel_format(useOffset=False)
ax.tick_params(axis="x", labelrotation=30)
ax.legend(fontsize=8, loc="lower right")
ax.set_title("complex_01, heading 30 deg, end_action rtl (GeoJSON export)", fontsize=10)
fig.savefig(sys.argv[2], dpi=110)
