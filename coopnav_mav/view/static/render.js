// The map in SVG, one user unit per cell: the true map (undiscovered cells dimmed), the
// discovered edge, the step's POIs, the chosen trajectory, the flown path and the vehicles.
// Grid cell (x, y) is 1-based, y up; its centre is at (x - 0.5, height - y + 0.5).

const NS = "http://www.w3.org/2000/svg";

function node(tag, attrs = {}, parent = null) {
  const n = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) n.setAttribute(k, v);
  if (parent) parent.appendChild(n);
  return n;
}

function dim(hex, shade) {
  const c = [1, 3, 5].map((i) => Math.round(parseInt(hex.slice(i, i + 2), 16) * shade));
  return `rgb(${c.join(",")})`;
}

function points(world, cells) {
  return cells.map(([x, y]) => `${x - 0.5},${world.height - y + 0.5}`).join(" ");
}

function star(cx, cy, r) {
  const pts = [];
  for (let i = 0; i < 10; i++) {
    const a = (Math.PI / 5) * i - Math.PI / 2;
    const rr = i % 2 ? r * 0.45 : r;
    pts.push(`${cx + rr * Math.cos(a)},${cy + rr * Math.sin(a)}`);
  }
  return pts.join(" ");
}

/** Build the static layers for `world`; the handles `draw` updates. */
export function createMap(svg, world) {
  svg.replaceChildren();
  svg.setAttribute("viewBox", `-0.7 -0.7 ${world.width + 1.4} ${world.height + 1.4}`);  // room for labels
  const { cells: colours, unknown_shade: shade } = world.palette;
  const cellLayer = node("g", { class: "cells" }, svg);
  const cells = [];
  // rows are top first: row i holds y = height - i
  world.rows.forEach((row, i) => {
    const y = world.height - i;
    [...row].forEach((ch, j) => {
      const rect = node("rect", {
        class: "cell", x: j, y: i, width: 1.02, height: 1.02,
        "data-x": j + 1, "data-y": y, "data-type": ch, "data-known": "0",
        fill: dim(colours[ch], shade),
      }, cellLayer);
      cells[(y - 1) * world.width + j] = { rect, bright: colours[ch], dark: dim(colours[ch], shade) };
    });
  });
  const layers = {};
  for (const name of ["edge", "trajectory", "path", "pois", "marks", "vehicles"]) {
    layers[name] = node("g", { class: name }, svg);
  }
  const [sx, sy] = world.start;
  node("rect", { class: "start", x: sx - 0.8, y: world.height - sy + 0.2, width: 0.6, height: 0.6 }, layers.marks);
  const [tx, ty] = world.target;
  node("polygon", { class: "target", points: star(tx - 0.5, world.height - ty + 0.5, 0.45) }, layers.marks);
  const halo = node("polyline", { class: "path-halo" }, layers.path);
  const path = node("polyline", { id: "path", class: "path", "data-cells": "[]" }, layers.path);
  const chosen = node("polyline", {
    id: "chosen", class: "trajectory", stroke: world.palette.chosen, "data-cells": "[]",
  }, layers.trajectory);
  return { svg, world, cells, layers, halo, path, chosen, known: "", vehicles: {} };
}

function drawKnown(map, known) {
  if (known === map.known) return;
  for (let i = 0; i < map.cells.length; i++) {
    const bit = known ? known[i] : "0";
    if (bit !== (map.known[i] || "0")) {
      const c = map.cells[i];
      c.rect.setAttribute("fill", bit === "1" ? c.bright : c.dark);
      c.rect.dataset.known = bit;
    }
  }
  map.known = known || "";
}

function drawVehicle(map, name, v) {
  let g = map.vehicles[name];
  if (!g) {
    g = node("g", { class: "vehicle", "data-name": name }, map.layers.vehicles);
    node("circle", { class: "body", r: name === "high" ? 0.36 : 0.22 }, g);
    node("text", { "text-anchor": "middle" }, g);
    map.vehicles[name] = g;
  }
  const shown = v && v.x !== undefined;
  g.style.display = shown ? "" : "none";
  if (!shown) return;
  const cx = v.x - 0.5;
  const cy = map.world.height - v.y + 0.5;
  g.setAttribute("transform", `translate(${cx},${cy})`);
  Object.assign(g.dataset, { x: v.x, y: v.y, alt: v.alt, mode: v.mode ?? "", alive: v.alive ?? true });
  const label = `${name} ${v.alt.toFixed(1)} m${v.mode ? " " + v.mode : ""}`;
  const text = g.querySelector("text");
  text.textContent = label;
  text.setAttribute("y", name === "high" ? -0.5 : 0.62);
}

/** Draw `frame` (null: before the first step) with the path so far and `vehicles`. */
export function draw(map, frame, path, vehicles) {
  const world = map.world;
  drawKnown(map, frame ? frame.known : "");
  map.layers.edge.replaceChildren();
  for (const loop of frame ? frame.edge : []) {
    node("polygon", { class: "edge", points: points(world, loop) }, map.layers.edge);
  }
  const trajectory = frame ? frame.trajectory : [];
  map.chosen.setAttribute("points", points(world, trajectory));
  map.chosen.dataset.cells = JSON.stringify(trajectory);
  map.path.setAttribute("points", points(world, path));
  map.halo.setAttribute("points", points(world, path));
  map.path.dataset.cells = JSON.stringify(path);
  map.layers.pois.replaceChildren();
  for (const [x, y] of frame ? frame.pois : []) {
    const chosen = frame.chosen && frame.chosen[0] === x && frame.chosen[1] === y;
    node("circle", {
      class: chosen ? "poi chosen" : "poi", cx: x - 0.5, cy: world.height - y + 0.5,
      r: chosen ? 0.26 : 0.18, "data-x": x, "data-y": y,
      ...(chosen ? { style: `fill: ${world.palette.chosen}` } : {}),
    }, map.layers.pois);
  }
  for (const name of ["high", "low"]) drawVehicle(map, name, vehicles[name]);
}

/** The legend, in the thesis's colours. */
export function legend(el, world) {
  const p = world.palette;
  const items = [
    ["free", p.cells["."]], ["boundary", p.cells["+"]], ["obstacle", p.cells["#"]],
    ["undiscovered", dim(p.cells["."], p.unknown_shade)], ["chosen trajectory", p.chosen],
    ["point of interest", "#fff"], ["flown path", "#000"],
  ];
  el.replaceChildren(...items.map(([label, colour]) => {
    const s = document.createElement("span");
    s.style.setProperty("--swatch", colour);
    s.textContent = label;
    return s;
  }));
}
