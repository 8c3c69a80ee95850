// The page: one EventSource on /events. A `state` message (sent on every connection, so a
// reload or a reconnection redraws everything) replaces what the page holds; `update`
// messages add frames and events and replace the summary and the vehicles; `end` means
// the server closed (the mission is over): the page keeps what it shows.

import { createMap, draw, legend } from "./render.js";

const PLAY_MS = 400;
const ALARMS = ["abort", "failsafe", "heartbeat_lost", "refused", "not_landed",
  "telemetry_rejected", "stray_acks"];
const $ = (id) => document.getElementById(id);
const page = { world: null, map: null, frames: [], events: [], summary: null, vehicles: null,
  index: -1, follow: true, timer: null };

function setConnection(text) {
  document.body.dataset.connection = text;
  $("connection").textContent = text;
}

function setWorld(world) {
  if (!world || JSON.stringify(world) === JSON.stringify(page.world)) return;
  page.world = world;
  page.map = createMap($("map"), world);
  legend($("legend"), world);
  $("title").textContent = `${world.name}: r = ${world.radius}, planner ${world.planner}`;
  document.title = `coopnav: ${world.name}`;
}

function replace(state) {
  setWorld(state.world);
  page.frames = state.frames;
  page.events = state.events;
  page.summary = state.summary;
  page.vehicles = state.vehicles;
  show();
}

function merge(delta) {
  setWorld(delta.world);
  page.frames.push(...delta.frames);
  page.events.push(...delta.events);
  page.summary = delta.summary;
  page.vehicles = delta.vehicles;
  show();
}

function last() { return page.frames.length - 1; }

function fmt(value, digits = 2) {
  return typeof value === "number" ? value.toFixed(digits) : "-";
}

function cell(c) { return c ? `(${c[0]}, ${c[1]})` : "-"; }

function showVehicles(live) {
  const rows = [];
  const frame = page.frames[page.index];
  const source = live ? page.vehicles : (frame ? frame.commanded : {});
  for (const name of ["low", "high"]) {
    const v = (source || {})[name] || {};
    const tr = document.createElement("tr");
    tr.dataset.name = name;
    const link = v.alive === undefined ? "-" : v.alive ? "ok" : "lost";
    for (const [text, cls] of [[name], [fmt(v.x)], [fmt(v.y)], [fmt(v.alt, 1)], [v.mode ?? "-"],
      [v.armed === undefined ? "-" : v.armed ? "yes" : "no"], [link, link === "lost" ? "lost" : ""]]) {
      const td = document.createElement("td");
      td.textContent = text;
      if (cls) td.className = cls;
      tr.appendChild(td);
    }
    rows.push(tr);
  }
  $("vehicles").tBodies[0].replaceChildren(...rows);
  $("source").textContent = live ? "reported positions (telemetry)" : "commanded positions at this step";
  return source || {};
}

function showFacts(frame) {
  const facts = frame ? [
    ["cell", `${cell(frame.cell)} → ${cell(frame.reached)}`], ["observed from", cell(frame.observed)],
    ["known cells", frame.known_count], ["POIs", frame.pois.length],
    ["chosen", `${cell(frame.chosen)} J = ${fmt(frame.chosen_cost)}`],
    ["plan", `${fmt(frame.plan_ms, 1)} ms`], ["setpoints out", `${fmt(frame.setpoint_latency_ms, 1)} ms`],
  ] : [];
  $("facts").replaceChildren(...facts.flatMap(([k, v]) => {
    const dt = document.createElement("dt");
    dt.textContent = k;
    const dd = document.createElement("dd");
    dd.textContent = v;
    dd.dataset.fact = k;
    return [dt, dd];
  }));
}

function showEvents(atEnd) {
  const t0 = page.world ? page.world.t0 : 0;
  const shown = page.events.filter((e) => atEnd || e.at_step <= page.index);
  $("events").replaceChildren(...shown.map((e) => {
    const li = document.createElement("li");
    const detail = e.reason ?? e.mode ?? (e.altitude_m !== undefined ? `${fmt(e.altitude_m, 1)} m` : "");
    li.textContent = `+${(e.t - t0).toFixed(1)} s ${e.event}${e.vehicle ? " " + e.vehicle : ""}${detail ? ": " + detail : ""}`;
    li.dataset.event = e.event;
    if (ALARMS.includes(e.event)) li.className = "alarm";
    return li;
  }));
  $("events").scrollTop = $("events").scrollHeight;
}

function showResult(atEnd) {
  const s = page.summary;
  const status = $("status");
  if (s && atEnd) {
    status.textContent = s.status;
    status.className = `badge ${s.status}`;
    const parts = [`${s.status}: ${s.reached ? "target reached" : "target not reached"}`,
      `${s.steps ?? "-"} steps`];
    if (s.time !== undefined) parts.push(`grid time ${fmt(s.time)} (minimum ${fmt(s.optimal_time)})`);
    if (s.flight_time_s !== undefined) parts.push(`flight ${fmt(s.flight_time_s, 1)} s`);
    if (s.abort_reason) parts.push(s.abort_reason);
    $("result").textContent = parts.join(", ");
    $("result").dataset.status = s.status;
    $("result").dataset.steps = s.steps ?? "";
  } else {
    status.textContent = page.summary ? "replaying" : page.frames.length ? "flying" : "starting";
    status.className = "badge";
    $("result").textContent = page.summary ? "shown at the last step" : "the mission is not over";
    delete $("result").dataset.status;
  }
}

function show() {
  if (!page.map) return;
  if (page.follow) page.index = last();
  page.index = Math.min(page.index, last());
  const frame = page.frames[page.index] || null;
  const atEnd = page.index === last();
  const start = page.world.start;
  const path = [start, ...page.frames.slice(0, page.index + 1).map((f) => f.reached)];
  const live = page.follow && page.vehicles && !page.summary;
  const vehicles = showVehicles(live);
  draw(page.map, frame, path, vehicles);
  const step = $("step");
  step.textContent = frame ? `step ${page.index + 1} of ${page.frames.length}` : "no step yet";
  step.dataset.index = page.index;
  step.dataset.steps = page.frames.length;
  const slider = $("slider");
  slider.max = Math.max(last(), 0);
  slider.value = Math.max(page.index, 0);
  slider.disabled = page.frames.length < 2;
  $("play").disabled = page.frames.length < 2;
  $("follow").checked = page.follow;
  showFacts(frame);
  showEvents(atEnd);
  showResult(atEnd);
}

function pause() {
  clearInterval(page.timer);
  page.timer = null;
  $("play").textContent = "Play";
}

function play() {
  page.follow = false;
  if (page.index >= last()) page.index = -1;
  $("play").textContent = "Pause";
  page.timer = setInterval(() => {
    page.index += 1;
    if (page.index >= last()) {
      page.index = last();
      pause();
    }
    show();
  }, PLAY_MS);
  page.index = Math.max(page.index, 0);
  show();
}

$("play").addEventListener("click", () => (page.timer ? pause() : play()));
$("slider").addEventListener("input", (e) => {
  pause();
  page.follow = false;
  page.index = Number(e.target.value);
  show();
});
$("follow").addEventListener("change", (e) => {
  pause();
  page.follow = e.target.checked;
  show();
});

const source = new EventSource("/events");
source.addEventListener("state", (e) => { replace(JSON.parse(e.data)); setConnection("live"); });
source.addEventListener("update", (e) => merge(JSON.parse(e.data)));
source.addEventListener("end", () => { source.close(); setConnection("closed"); });
source.addEventListener("error", () => {
  if (source.readyState !== EventSource.CLOSED) setConnection("reconnecting");
});
