// The EasyRobots dashboard: one page over the control API (docs/api.md, docs/dashboard.md).
// States arrive on the WebSocket at 30 Hz and go into a ring buffer; the field is drawn by
// requestAnimationFrame from that buffer, so drawing never waits for the network and a replay
// is just drawing an older frame.
"use strict";

const $ = (id) => document.getElementById(id);

// ---------------------------------------------------------------- settings and the API

const HISTORY_SECONDS = 180; // the timeline and the replay reach back this far (driver time)
const HISTORY_FRAMES = 30 * HISTORY_SECONDS; // and never hold more frames than this
const TRAIL_SECONDS = 4;
const PLOT_SECONDS = 10;
const PANEL_PERIOD_MS = 200; // side panels are rebuilt at 5 Hz, not at every state
const FIELD_PERIOD_MS = 500; // field vectors are asked for twice a second while shown
const ARROW_SECONDS = 0.6; // a velocity arrow is where the robot would be this much later

// The token comes once in the URL (?token=T) and is kept for the tab's life.
const token = (() => {
  const given = new URLSearchParams(location.search).get("token");
  if (given) sessionStorage.setItem("easyrobots.token", given);
  return sessionStorage.getItem("easyrobots.token");
})();

// Set (to the server's message) when the API answered 401: the banner then says what to do.
let needToken = null;

/** A request to the API: resolves to {ok, status, body}; never throws. */
async function api(method, path, body) {
  const headers = {};
  if (token) headers.Authorization = `Bearer ${token}`;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  try {
    const r = await fetch(path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    let parsed = null;
    try {
      parsed = await r.json();
    } catch (_) {
      parsed = null;
    }
    // The message alone: the banner adds its own help (the API's says the same, for scripts).
    const refused = parsed && parsed.error && parsed.error.message;
    needToken = r.status === 401 ? refused || "HTTP 401" : needToken && !r.ok ? needToken : null;
    return { ok: r.ok, status: r.status, body: parsed };
  } catch (e) {
    return { ok: false, status: 0, body: { error: { message: `no answer from the API: ${e.message}` } } };
  }
}

/** The message of an API error answer. */
function why(r) {
  const e = r.body && r.body.error;
  if (!e) return `HTTP ${r.status}`;
  return e.help ? `${e.message} (${e.help})` : e.message;
}

// ---------------------------------------------------------------- layers (persisted)

const LAYER_DEFAULTS = { trails: true, ids: true, arrows: true, detections: false, vectors: false };
const layers = Object.assign({}, LAYER_DEFAULTS, (() => {
  try {
    return JSON.parse(localStorage.getItem("easyrobots.layers") || "{}");
  } catch (_) {
    return {};
  }
})());
for (const box of document.querySelectorAll("[data-layer]")) {
  box.checked = !!layers[box.dataset.layer];
  box.addEventListener("change", () => {
    layers[box.dataset.layer] = box.checked;
    localStorage.setItem("easyrobots.layers", JSON.stringify(layers));
    if (box.dataset.layer === "vectors") fieldVectors.clear();
  });
}

// ---------------------------------------------------------------- history

// Frames are compact copies of the states: ids once per application ("epoch"), numbers in
// typed arrays, so three minutes at 30 Hz stay a few megabytes.
let epoch = null; // {key, entities:[{id,kind,radius}], robots:[ids], behaviours:[ids], sensors:[ids]}
let frames = []; // ring buffer, oldest first (trimmed from the front in chunks)
let latest = null; // the last full state
let playhead = null; // null: live; else a driver time to replay

const STATE_CODE = { inactive: 0, active: 1, finished: 2, failed: 3 };

function epochKey(s) {
  return JSON.stringify([s.entities.map((e) => e.id), s.behaviours.map((b) => b.id), s.sensors.map((x) => x.id)]);
}

function entityKind(e) {
  return e.kind || (e.robot ? "robot" : e.id === "ball" ? "ball" : "object");
}

function toFrame(s) {
  const n = s.entities.length;
  const poses = new Float32Array(3 * n);
  for (let i = 0; i < n; i++) {
    const p = s.entities[i].pose;
    poses[3 * i] = p ? p[0] : NaN;
    poses[3 * i + 1] = p ? p[1] : NaN;
    poses[3 * i + 2] = p ? p[2] : NaN;
  }
  const twists = new Float32Array(3 * s.robots.length);
  const wheels = [];
  s.robots.forEach((r, i) => {
    twists.set(r.twist || [0, 0, 0], 3 * i);
    wheels.push(Float32Array.from(r.limited || r.wheels || []));
  });
  const beh = Uint8Array.from(s.behaviours.map((b) => STATE_CODE[b.state] ?? 0));
  const sens = Uint8Array.from(s.sensors.map((x) => (x.healthy ? 1 : 0)));
  const det = s.sensors.map((x) => (x.detections || []).map((d) => [d.entity, d.pose]));
  return { t: s.t, poses, twists, wheels, beh, sens, det };
}

function record(s) {
  const key = epochKey(s);
  if (!epoch || epoch.key !== key) {
    epoch = {
      key,
      entities: s.entities.map((e) => ({ id: e.id, kind: entityKind(e), radius: e.radius })),
      robots: s.robots.map((r) => r.id),
      behaviours: s.behaviours.map((b) => b.id),
      sensors: s.sensors.map((x) => x.id),
      index: new Map(s.entities.map((e, i) => [e.id, i])),
    };
    frames = [];
    playhead = null;
    fieldVectors.clear();
  }
  const f = toFrame(s);
  const last = frames[frames.length - 1];
  // Time going back on a new connection is another run (restarted on this address; a load
  // keeps the time): its history starts afresh, else the timeline, trails and plots would
  // mix the two runs. (An older state on the same connection was dropped in onState.)
  if (last && f.t < last.t) {
    frames = [];
    playhead = null;
  }
  // Paused: the newest frame is replaced, not added.
  if (frames.length && f.t === frames[frames.length - 1].t) frames[frames.length - 1] = f;
  else frames.push(f);
  const oldest = f.t - HISTORY_SECONDS;
  let cut = 0;
  while (cut < frames.length && (frames[cut].t < oldest || frames.length - cut > HISTORY_FRAMES)) cut++;
  if (cut > 0) frames.splice(0, cut);
}

/** The index of the last frame at or before driver time t (binary search). */
function frameAt(t) {
  let lo = 0;
  let hi = frames.length - 1;
  if (hi < 0) return -1;
  if (t <= frames[0].t) return 0;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (frames[mid].t <= t) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

// ---------------------------------------------------------------- notifications

const recentNotes = new Map(); // key → time, so an event and the state change it causes say it once

function notify(level, text, detail, key) {
  const now = performance.now();
  if (key) {
    if (now - (recentNotes.get(key) || -1e9) < 3000) return;
    recentNotes.set(key, now);
  }
  const el = document.createElement("div");
  el.className = `toast ${level}`;
  el.textContent = text;
  if (detail) {
    const pre = document.createElement("pre");
    pre.textContent = detail;
    el.appendChild(pre);
  }
  el.addEventListener("click", () => el.remove());
  const box = $("toasts");
  box.appendChild(el);
  while (box.children.length > 6) box.firstChild.remove();
  setTimeout(() => el.remove(), level === "bad" ? 15000 : 7000);
}

// This page's own load, for a few seconds: its `application` event may come before the answer
// (file not known yet) or after it.
let loading = null;

function ownLoad(file) {
  const mine = loading && performance.now() - loading.at < 5000 && (loading.file === null || loading.file === file);
  if (mine) loading = null;
  return mine;
}

function onEvent(e) {
  switch (e.event) {
    case "application":
      $("app-name").textContent = e.name || "";
      // A connection's first message names what runs (the header shows it); later ones are
      // a replacement, worth a notification, unless this page asked for it: the answer to
      // its load says it already.
      if (greeted && !ownLoad(e.file)) notify("info", `application ${e.name} running`, e.file, `app:${e.file}`);
      break;
    case "behaviour":
      if (e.state === "failed") notify("bad", `behaviour ${e.behaviour} failed`, e.error, `beh:${e.behaviour}:failed`);
      else if (e.state === "finished") notify("ok", `behaviour ${e.behaviour} finished`, null, `beh:${e.behaviour}:finished`);
      break;
    case "sensor_health":
      if (!e.healthy) notify("warn", `sensor ${e.sensor} went stale: no measurement within its stale age`, null, `sens:${e.sensor}`);
      else notify("ok", `sensor ${e.sensor} delivers again`, null, `sens:${e.sensor}:ok`);
      break;
    case "sensor_report":
      rates.set(e.sensor, e.rate_hz);
      break;
    case "stale":
      if (e.stale) notify("warn", `robot ${e.robot}: its position is stale, held at zero`, null, `stale:${e.robot}`);
      break;
    case "controller":
      if (!e.connected) notify("bad", `controller ${e.controller} disconnected`, e.last_error, `ctl:${e.controller}`);
      else notify("ok", `controller ${e.controller} connected`, null, `ctl:${e.controller}:ok`);
      break;
    default:
      break;
  }
}

/** Failures seen as state transitions (for what happened while no event reached us). */
function diffStates(prev, s) {
  if (!prev || epochKey(prev) !== epochKey(s)) {
    // A page opened after a behaviour failed was not there for its event: told now.
    for (const b of s.behaviours) {
      if (b.state === "failed") notify("bad", `behaviour ${b.id} failed`, b.error, `beh:${b.id}:failed`);
    }
    return;
  }
  s.behaviours.forEach((b, i) => {
    if (b.state === "failed" && prev.behaviours[i].state !== "failed") {
      notify("bad", `behaviour ${b.id} failed`, b.error, `beh:${b.id}:failed`);
    }
  });
  s.sensors.forEach((x, i) => {
    if (!x.healthy && prev.sensors[i].healthy) {
      notify("warn", `sensor ${x.id} went stale: no measurement within its stale age`, null, `sens:${x.id}`);
    }
  });
  const was = new Map(prev.controllers.map((c) => [c.id, c]));
  for (const c of s.controllers) {
    const p = was.get(c.id);
    if (p && p.connected && !c.connected) notify("bad", `controller ${c.id} disconnected`, c.last_error, `ctl:${c.id}`);
  }
}

// ---------------------------------------------------------------- the connection

const rates = new Map(); // sensor id → rate_hz from its last report
let socket = null;
let backoff = 500;
let everConnected = false;
let reconnected = false; // a connection opened again, its first state not seen yet
let greeted = false; // this connection's first message has come

function banner(text, level) {
  const b = $("banner");
  b.hidden = !text;
  b.textContent = text || "";
  b.className = `banner ${level || ""}`;
}

function connect() {
  const q = token ? `?token=${encodeURIComponent(token)}` : "";
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  let ws;
  try {
    ws = new WebSocket(`${proto}//${location.host}/api/events${q}`);
  } catch (e) {
    retry(`cannot open the event stream: ${e.message}`);
    return;
  }
  socket = ws;
  greeted = false;
  ws.onopen = () => {
    backoff = 500;
    if (everConnected) {
      notify("ok", "reconnected to the run", null, "conn");
      reconnected = true;
    }
    everConnected = true;
    banner(null);
  };
  ws.onmessage = (m) => {
    let msg;
    try {
      msg = JSON.parse(m.data);
    } catch (_) {
      return;
    }
    if (msg.type === "state") onState(msg.state);
    else if (msg.type === "event") onEvent(msg);
    else if (msg.type === "lagged") dash.lagged += msg.missed;
    greeted = true;
  };
  ws.onclose = (ev) => {
    if (socket !== ws) return;
    socket = null;
    // A run that ends says so in its closing handshake (1001, "the run ended"); anything
    // else is a cut: a killed process, a network gone.
    if (ev.code === 1001 && ev.reason) retry(ev.reason);
    else retry(everConnected ? "connection to the run lost" : "cannot reach the run");
  };
}

const TOKEN_HELP = "open the page as /?token=TOKEN, with the token printed at start-up or given with --token";

async function retry(text) {
  const wait = backoff;
  backoff = Math.min(backoff * 2, 8000);
  // A WebSocket refused for its token looks like any other failure: the API tells which.
  await api("GET", "/api/health");
  if (needToken) banner(`${needToken} — ${TOKEN_HELP}; trying again in ${(wait / 1000).toFixed(1)} s …`);
  else banner(`${text} — reconnecting in ${(wait / 1000).toFixed(1)} s …`);
  $("mode").textContent = "offline";
  $("mode").className = "badge";
  setTimeout(connect, wait);
}

function onState(s) {
  // A message of another shape (another version of the API) is ignored, not half drawn.
  const lists = ["entities", "robots", "sensors", "behaviours", "controllers"];
  if (!s || typeof s.t !== "number" || !lists.every((k) => Array.isArray(s[k]))) return;
  // Older than the newest on this connection (overtaken, e.g. by the fresh state after a lag):
  // stale, dropped. Only a reconnection may bring time back (another run).
  if (latest && s.t < latest.t && !reconnected) return;
  reconnected = false;
  diffStates(latest, s);
  latest = s;
  dash.states++;
  dash.state = s;
  record(s);
  updateHeader(s);
}

// ---------------------------------------------------------------- header and sim controls

function updateHeader(s) {
  $("clock").textContent = `${s.t.toFixed(2)} s`;
  const mode = s.mode || "sim";
  $("mode").textContent = s.sim && s.sim.paused ? `${mode} · paused` : mode;
  $("mode").className = `badge ${mode}`;
  const sim = mode === "sim" && s.sim;
  $("sim-controls").hidden = !sim;
  if (!sim) return;
  $("pause").textContent = s.sim.paused ? "Resume" : "Pause";
  $("pause").classList.toggle("paused", !!s.sim.paused);
  $("step").disabled = !s.sim.paused;
  const value = s.sim.speed === null ? "max" : String(s.sim.speed);
  const select = $("speed");
  if (document.activeElement !== select && select.value !== value) {
    if (![...select.options].some((o) => o.value === value)) {
      select.add(new Option(`${value}×`, value));
    }
    select.value = value;
  }
}

async function setClock(body) {
  const r = await api("POST", "/api/sim/clock", body);
  if (!r.ok) notify("bad", `cannot set the clock: ${why(r)}`);
}

$("pause").addEventListener("click", () => setClock({ paused: !(latest && latest.sim && latest.sim.paused) }));
$("step").addEventListener("click", async () => {
  const r = await api("POST", "/api/sim/step", {});
  if (!r.ok) notify("bad", `cannot step: ${why(r)}`);
});
$("speed").addEventListener("change", (e) => {
  const v = e.target.value;
  // Left focused, the select would stop following the clock (a script's change, a refusal).
  e.target.blur();
  setClock({ speed: v === "max" ? null : Number(v) });
});
$("save-scene").addEventListener("click", async () => {
  const r = await api("POST", "/api/sim/scene");
  if (r.ok) notify("ok", `scene saved: ${r.body.placed} poses written to ${r.body.path} (the old file is ${r.body.path}.bak)`);
  else notify("bad", `cannot save the scene: ${why(r)}`);
});

async function stopAll() {
  const r = await api("POST", "/api/stop");
  if (r.ok) notify("warn", "stopped: every behaviour off, every robot sent zero", null, "stop");
  else notify("bad", `stop failed: ${why(r)}`);
}
$("stop-all").addEventListener("click", stopAll);

document.addEventListener("keydown", (e) => {
  const typing = e.target instanceof HTMLInputElement && e.target.type === "text";
  if (e.key === "Escape") {
    e.preventDefault();
    stopAll();
  } else if (e.key === " " && !typing && latest && latest.sim) {
    e.preventDefault();
    // A focused button would take the Space too (on key up): focus leaves it first.
    if (document.activeElement instanceof HTMLElement) document.activeElement.blur();
    setClock({ paused: !latest.sim.paused });
  }
});

$("load-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const path = $("load-path").value.trim();
  if (!path) {
    notify("warn", "type the path of an application file to load, e.g. square-tour.xml");
    return;
  }
  const mine = { at: performance.now(), file: null };
  loading = mine;
  const r = await api("POST", "/api/load", { path });
  if (r.ok) mine.file = r.body.loaded;
  else if (loading === mine) loading = null;
  if (r.ok) notify("ok", `loaded ${r.body.name} (${r.body.loaded})`);
  else notify("bad", `cannot load ${path}: ${why(r)}`, r.body && r.body.error && r.body.error.diagnostics);
});

// ---------------------------------------------------------------- side panels

const PALETTE = ["#4aa3f0", "#f58c2a", "#b07cf0", "#3ecfc3", "#f06fa8", "#c9d94a", "#f0d24a", "#7cf08c"];
const ownerColour = (id) => {
  if (!id || !epoch) return "#c8ccd2";
  const i = epoch.behaviours.indexOf(id);
  return i < 0 ? "#c8ccd2" : PALETTE[i % PALETTE.length];
};
const SENSOR_COLOURS = ["#ff5ad1", "#5af0ff", "#ffe45a", "#9dff5a", "#ff9f5a"];

/** A keyed list in `box`: rows made once per id by `make`, refreshed by `fill` each time. */
function keyed(box, items, make, fill) {
  if (box.dataset.key !== items.map((x) => x.id).join("\u0000")) {
    box.replaceChildren();
    box.dataset.key = items.map((x) => x.id).join("\u0000");
    if (items.length === 0) {
      const p = document.createElement("div");
      p.className = "empty";
      p.textContent = "none";
      box.appendChild(p);
    }
    for (const x of items) box.appendChild(make(x));
  }
  items.forEach((x, i) => fill(box.children[i], x, i));
}

function el(tag, cls, text) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined) e.textContent = text;
  return e;
}

const num = (x, d = 2) => (x === null || x === undefined || !Number.isFinite(x) ? "–" : x.toFixed(d));
const ms = (s) => (s === null || s === undefined ? "never" : s < 1 ? `${Math.round(s * 1000)} ms` : `${s.toFixed(1)} s`);

function behaviourRow(b) {
  const row = el("div", "row");
  row.dataset.behaviour = b.id;
  const name = el("div", "name");
  name.append(el("span", "swatch"), el("span", "", b.id), el("span", "state"));
  const sw = el("label", "switch");
  sw.title = `activate or deactivate ${b.id}`;
  const box = el("input");
  box.type = "checkbox";
  box.dataset.toggle = b.id;
  box.addEventListener("change", async () => {
    const verb = box.checked ? "activate" : "deactivate";
    // Until the answer, states taken before the switch would flip it back: they are not shown.
    box.dataset.pending = "1";
    const r = await api("POST", `/api/strategies/${encodeURIComponent(b.id)}/${verb}`);
    delete box.dataset.pending;
    if (!r.ok) {
      box.checked = !box.checked;
      notify("bad", `cannot ${verb} ${b.id}: ${why(r)}`);
    }
  });
  sw.append(box, el("span"));
  row.append(name, sw, el("div", "sub clamp"), el("div", "err"));
  return row;
}

function fillBehaviour(row, b) {
  row.querySelector(".swatch").style.background = ownerColour(b.id);
  const st = row.querySelector(".state");
  st.textContent = b.state;
  st.className = `state ${b.state}`;
  const box = row.querySelector("input");
  // Not "unless focused": a clicked switch keeps the focus, and then showed on after a stop.
  if (!box.dataset.pending) box.checked = b.state === "active";
  const parts = [b.kind, b.controlled && b.controlled.length ? `→ ${b.controlled.join(", ")}` : null,
    `${b.ticks} ticks`, b.status].filter(Boolean);
  const sub = row.querySelector(".sub");
  sub.textContent = parts.join(" · ");
  sub.title = sub.textContent;
  row.querySelector(".err").textContent = b.error || "";
}

function robotRow(r) {
  const row = el("div", "row");
  row.dataset.robot = r.id;
  const name = el("div", "name");
  name.append(el("span", "swatch"), el("span", "", r.id), el("span", "tag sat", "saturated"), el("span", "tag bad stale", "stale"));
  const plot = el("canvas", "plot");
  row.append(name, el("span", "muted owner"), el("div", "sub twist"), el("div", "sub wheels"), plot);
  return row;
}

function fillRobot(row, r, i) {
  row.querySelector(".swatch").style.background = ownerColour(r.owner);
  row.querySelector(".owner").textContent = r.owner ? `by ${r.owner}` : "idle";
  row.querySelector(".sat").hidden = !r.saturated;
  row.querySelector(".stale").hidden = !r.stale;
  const t = r.twist || [0, 0, 0];
  row.querySelector(".twist").textContent = `twist vx ${num(t[0])}  vy ${num(t[1])} m/s  ω ${num(t[2])} rad/s`;
  const w = r.limited || r.wheels;
  row.querySelector(".wheels").textContent = w ? `wheels ${w.map((x) => num(x, 1)).join("  ")} rad/s` : "wheels – (no command yet)";
  plotWheels(row.querySelector(".plot"), i);
}

/** Sizes a canvas's pixels to its box on screen at the display's density; its box in CSS pixels. */
function fitCanvas(c) {
  const dpr = window.devicePixelRatio || 1;
  const w = c.clientWidth;
  const h = c.clientHeight;
  if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
    c.width = Math.round(w * dpr);
    c.height = Math.round(h * dpr);
  }
  return { w, h, dpr };
}

/** The robot's limited wheel speeds over the last seconds, one line per wheel. */
function plotWheels(c, robot) {
  const { w, h, dpr } = fitCanvas(c);
  const g = c.getContext("2d");
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  g.fillStyle = "#161b21";
  g.fillRect(0, 0, w, h);
  if (frames.length < 2) return;
  const end = frames[frames.length - 1].t;
  const start = frameAt(end - PLOT_SECONDS);
  let max = 1;
  for (let k = start; k < frames.length; k++) {
    for (const v of frames[k].wheels[robot] || []) max = Math.max(max, Math.abs(v));
  }
  g.strokeStyle = "#39424d";
  g.beginPath();
  g.moveTo(0, h / 2);
  g.lineTo(w, h / 2);
  g.stroke();
  const nw = (frames[frames.length - 1].wheels[robot] || []).length;
  for (let j = 0; j < nw; j++) {
    g.strokeStyle = PALETTE[(j + 3) % PALETTE.length];
    g.beginPath();
    for (let k = start; k < frames.length; k++) {
      const x = ((frames[k].t - (end - PLOT_SECONDS)) / PLOT_SECONDS) * w;
      const v = (frames[k].wheels[robot] || [])[j] || 0;
      const y = h / 2 - (v / max) * (h / 2 - 2);
      if (k === start) g.moveTo(x, y);
      else g.lineTo(x, y);
    }
    g.stroke();
  }
  g.fillStyle = "#8a96a3";
  g.font = "10px sans-serif";
  g.fillText(`±${max.toFixed(0)} rad/s · ${PLOT_SECONDS} s`, 4, 10);
}

function sensorRow(x) {
  const row = el("div", "row");
  row.dataset.sensor = x.id;
  const name = el("div", "name");
  name.append(el("span", "dot"), el("span", "", x.id));
  row.append(name, el("span", "muted health"), el("div", "sub"));
  return row;
}

// Late: no measurement for three of the sensor's own frame periods, and at least 100 ms, so a
// 5 Hz camera between two frames is not called late. The report's rate counts measurements,
// one per entity seen, so the frame rate is that over the entities it sees.
function lateAfter(x) {
  const rate = rates.get(x.id);
  const seen = Math.max(1, (x.detections || []).length);
  return rate > 0 ? Math.max(0.1, (3 * seen) / rate) : 0.1;
}

function fillSensor(row, x, i) {
  const late = x.age !== null && x.age > lateAfter(x);
  row.querySelector(".dot").className = `dot ${!x.healthy ? "bad" : late ? "warn" : "ok"}`;
  row.querySelector(".health").textContent = !x.healthy ? "stale" : late ? "late" : "healthy";
  const rate = rates.get(x.id);
  const parts = [`rate ${rate === undefined ? "–" : rate.toFixed(0)} Hz`, `age ${ms(x.age)}`, `${x.delivered} delivered`];
  if (x.dropped) parts.push(`${x.dropped} dropped`);
  if (x.detections && x.detections.length) parts.push(`sees ${x.detections.length}`);
  row.querySelector(".sub").textContent = parts.join(" · ");
  row.querySelector(".dot").style.outline = layers.detections ? `2px solid ${SENSOR_COLOURS[i % SENSOR_COLOURS.length]}` : "";
}

function controllerRow(c) {
  const row = el("div", "row");
  const name = el("div", "name");
  name.append(el("span", "dot"), el("span", "", c.id));
  row.append(name, el("span", "muted health"), el("div", "sub"), el("div", "err"));
  return row;
}

function fillController(row, c) {
  // In sim the simulator moves the robots and no link is started: not a link to wait for.
  if (latest && latest.mode === "sim" && !c.reported) {
    row.querySelector(".dot").className = "dot";
    row.querySelector(".health").textContent = "not used in sim";
    row.querySelector(".sub").textContent = "the simulator drives its robots; the link runs in `run`";
    row.querySelector(".err").textContent = "";
    return;
  }
  const state = !c.reported ? "waiting" : c.connected ? "connected" : "disconnected";
  row.querySelector(".dot").className = `dot ${!c.reported ? "warn" : c.connected ? "ok" : "bad"}`;
  row.querySelector(".health").textContent = state;
  row.querySelector(".sub").textContent = `${c.sent} sent · ${c.dropped} dropped · ${c.connects} connects`;
  row.querySelector(".err").textContent = c.last_error || "";
}

function updatePanels() {
  if (!latest) return;
  keyed($("behaviours"), latest.behaviours, behaviourRow, fillBehaviour);
  keyed($("robots"), latest.robots, robotRow, fillRobot);
  keyed($("sensors"), latest.sensors, sensorRow, fillSensor);
  keyed($("controllers"), latest.controllers, controllerRow, fillController);
}
setInterval(updatePanels, PANEL_PERIOD_MS);

// ---------------------------------------------------------------- field vectors

const fieldVectors = new Map(); // behaviour id → {points, step, at}
let fieldAsking = false;

async function refreshFieldVectors() {
  if (!layers.vectors || !latest || fieldAsking) return;
  fieldAsking = true;
  try {
    for (const b of latest.behaviours) {
      if (!b.field || b.state !== "active") {
        fieldVectors.delete(b.id);
        continue;
      }
      const r = await api("GET", `/api/strategies/${encodeURIComponent(b.id)}/field?step=0.25`);
      if (r.ok) fieldVectors.set(b.id, r.body);
      else fieldVectors.delete(b.id);
    }
  } finally {
    fieldAsking = false;
  }
}
setInterval(refreshFieldVectors, FIELD_PERIOD_MS);

// ---------------------------------------------------------------- the field view

const canvas = $("field");
const g = canvas.getContext("2d");
let view = { scale: 50, cx: 0, cy: 0, w: 0, h: 0 }; // pixels per metre, centre pixel
let bounds = null; // {x0, x1, y0, y1} in metres: the walls, or what the entities span

function fieldBounds() {
  const f = latest && latest.field;
  if (f && f.length > 0 && f.width > 0) {
    return { x0: -f.length / 2, x1: f.length / 2, y0: -f.width / 2, y1: f.width / 2, walls: true };
  }
  // No field given (a run without geometry): what the entities span, grown, never shrunk.
  const b = bounds && !bounds.walls ? { ...bounds } : { x0: -2, x1: 2, y0: -1.5, y1: 1.5, walls: false };
  if (latest) {
    for (const e of latest.entities) {
      if (!e.pose) continue;
      b.x0 = Math.min(b.x0, e.pose[0] - 0.5);
      b.x1 = Math.max(b.x1, e.pose[0] + 0.5);
      b.y0 = Math.min(b.y0, e.pose[1] - 0.5);
      b.y1 = Math.max(b.y1, e.pose[1] + 0.5);
    }
  }
  return b;
}

function layout() {
  const { w, h, dpr } = fitCanvas(canvas);
  bounds = fieldBounds();
  const margin = 0.35; // metres of surround, for the walls and the labels
  const bw = bounds.x1 - bounds.x0 + 2 * margin;
  const bh = bounds.y1 - bounds.y0 + 2 * margin;
  view = {
    scale: Math.min(w / bw, h / bh),
    cx: w / 2 - ((bounds.x0 + bounds.x1) / 2) * Math.min(w / bw, h / bh),
    cy: h / 2 + ((bounds.y0 + bounds.y1) / 2) * Math.min(w / bw, h / bh),
    w,
    h,
    dpr,
  };
}

// World (metres, y up) to canvas pixels (y down), and back.
const px = (x) => view.cx + x * view.scale;
const py = (y) => view.cy - y * view.scale;
const wx = (p) => (p - view.cx) / view.scale;
const wy = (p) => (view.cy - p) / view.scale;

function drawField() {
  g.fillStyle = "#0f1317";
  g.fillRect(0, 0, view.w, view.h);
  const b = bounds;
  const m = 0.3;
  g.fillStyle = "#1f6b3a";
  g.fillRect(px(b.x0 - m), py(b.y1 + m), (b.x1 - b.x0 + 2 * m) * view.scale, (b.y1 - b.y0 + 2 * m) * view.scale);
  // Stripes every metre, a faint grid, then the lines.
  for (let x = Math.ceil(b.x0); x < b.x1; x++) {
    if (x % 2 === 0) continue;
    g.fillStyle = "rgba(255,255,255,0.035)";
    g.fillRect(px(x), py(b.y1), (Math.min(x + 1, b.x1) - x) * view.scale, (b.y1 - b.y0) * view.scale);
  }
  g.strokeStyle = "rgba(255,255,255,0.08)";
  g.lineWidth = 1;
  g.beginPath();
  for (let x = Math.ceil(b.x0); x <= b.x1; x++) {
    g.moveTo(px(x), py(b.y0));
    g.lineTo(px(x), py(b.y1));
  }
  for (let y = Math.ceil(b.y0); y <= b.y1; y++) {
    g.moveTo(px(b.x0), py(y));
    g.lineTo(px(b.x1), py(y));
  }
  g.stroke();
  g.strokeStyle = b.walls ? "rgba(255,255,255,0.9)" : "rgba(255,255,255,0.35)";
  g.lineWidth = b.walls ? 3 : 1.5;
  if (!b.walls) g.setLineDash([8, 6]);
  g.strokeRect(px(b.x0), py(b.y1), (b.x1 - b.x0) * view.scale, (b.y1 - b.y0) * view.scale);
  g.setLineDash([]);
  g.strokeStyle = "rgba(255,255,255,0.45)";
  g.lineWidth = 1.5;
  g.beginPath();
  g.moveTo(px(0), py(b.y0));
  g.lineTo(px(0), py(b.y1));
  g.stroke();
  g.beginPath();
  g.arc(px(0), py(0), 0.5 * view.scale, 0, 2 * Math.PI);
  g.stroke();
  // Scale: a metre bar in the corner.
  g.fillStyle = "rgba(255,255,255,0.7)";
  g.font = "11px sans-serif";
  g.fillRect(px(b.x0), py(b.y0 - 0.18), view.scale, 3);
  g.fillText("1 m", px(b.x0) + view.scale + 6, py(b.y0 - 0.18) + 5);
  if (!b.walls) g.fillText("no field size known: showing what the entities span", px(b.x0) + view.scale + 40, py(b.y0 - 0.18) + 5);
}

function arrow(x0, y0, x1, y1, head) {
  const a = Math.atan2(y1 - y0, x1 - x0);
  g.beginPath();
  g.moveTo(x0, y0);
  g.lineTo(x1, y1);
  g.lineTo(x1 - head * Math.cos(a - 0.45), y1 - head * Math.sin(a - 0.45));
  g.moveTo(x1, y1);
  g.lineTo(x1 - head * Math.cos(a + 0.45), y1 - head * Math.sin(a + 0.45));
  g.stroke();
}

function drawVectors() {
  for (const [id, f] of fieldVectors) {
    if (!f || !Array.isArray(f.points)) continue;
    let max = 1e-9;
    for (const p of f.points) max = Math.max(max, Math.hypot(p[2], p[3]));
    const len = f.step * 0.85;
    g.strokeStyle = ownerColour(id);
    g.globalAlpha = 0.55;
    g.lineWidth = 1;
    for (const p of f.points) {
      const v = Math.hypot(p[2], p[3]);
      if (v < 1e-9) continue;
      const k = (len * Math.sqrt(v / max)) / v; // square root: small vectors stay visible
      arrow(px(p[0]), py(p[1]), px(p[0] + p[2] * k), py(p[1] + p[3] * k), 3);
    }
    g.globalAlpha = 1;
  }
}

function drawTrails(at) {
  const start = frameAt(frames[at].t - TRAIL_SECONDS);
  const n = epoch.entities.length;
  g.lineWidth = 2;
  for (let i = 0; i < n; i++) {
    const kind = epoch.entities[i].kind;
    if (kind !== "robot" && kind !== "ball") continue;
    const colour = kind === "ball" ? "255,160,60" : "230,236,242";
    // Segments grouped in a few alpha steps: old ones faint, new ones strong.
    const steps = 6;
    for (let s = 0; s < steps; s++) {
      const a = start + Math.floor(((at - start) * s) / steps);
      const z = start + Math.floor(((at - start) * (s + 1)) / steps);
      g.strokeStyle = `rgba(${colour},${(0.08 + (0.5 * (s + 1)) / steps).toFixed(3)})`;
      g.beginPath();
      let pen = false;
      for (let k = a; k <= z; k++) {
        const x = frames[k].poses[3 * i];
        const y = frames[k].poses[3 * i + 1];
        if (Number.isNaN(x)) {
          pen = false;
          continue;
        }
        // A jump of over half a metre between two states is a teleport (a drag), not a path.
        const jumped = k > a && Math.hypot(x - frames[k - 1].poses[3 * i], y - frames[k - 1].poses[3 * i + 1]) > 0.5;
        if (!pen || jumped) g.moveTo(px(x), py(y));
        else g.lineTo(px(x), py(y));
        pen = true;
      }
      g.stroke();
    }
  }
}

const KIND_FILL = { ball: "#ff8c1a", obstacle: "#6b7480", object: "#b07cf0" };
const OLD_SECONDS = 0.5;

function drawEntities(f) {
  const live = latest;
  const robotIndex = new Map(epoch.robots.map((id, i) => [id, i]));
  const owners = new Map((live ? live.robots : []).map((r) => [r.id, r]));
  const labels = [];
  // Robots first, then the rest: a ball beside a robot stays visible.
  const order = [...epoch.entities.keys()].sort(
    (a, b) => (epoch.entities[a].kind === "robot" ? 0 : 1) - (epoch.entities[b].kind === "robot" ? 0 : 1)
  );
  for (const i of order) {
    const e = epoch.entities[i];
    const x = f.poses[3 * i];
    const y = f.poses[3 * i + 1];
    const th = f.poses[3 * i + 2];
    if (Number.isNaN(x)) continue;
    const dragged = drag && drag.id === e.id;
    const X = dragged ? drag.x : x;
    const Y = dragged ? drag.y : y;
    // Not measured for half a second (live view): drawn faded, it is where it was last seen.
    const age = playhead === null && live && live.entities[i] ? live.entities[i].age : null;
    g.globalAlpha = age !== null && age > OLD_SECONDS ? 0.4 : 1;
    const radius = e.radius || (e.kind === "robot" ? 0.09 : e.kind === "ball" ? 0.0215 : 0.1);
    const r = Math.max(radius * view.scale, e.kind === "ball" ? 4 : 6);
    if (e.kind === "robot") {
      const robot = owners.get(e.id);
      const ri = robotIndex.get(e.id);
      if (layers.arrows && ri !== undefined) {
        const vx = f.twists[3 * ri];
        const vy = f.twists[3 * ri + 1];
        if (Math.hypot(vx, vy) > 1e-3) {
          g.strokeStyle = "#ffe14a";
          g.lineWidth = 2.5;
          arrow(px(X), py(Y), px(X + vx * ARROW_SECONDS), py(Y + vy * ARROW_SECONDS), 7);
        }
      }
      g.fillStyle = ownerColour(robot && robot.owner);
      g.beginPath();
      g.arc(px(X), py(Y), r, 0, 2 * Math.PI);
      g.fill();
      g.lineWidth = 2;
      g.strokeStyle = robot && robot.stale ? "#ef4b4b" : "#0d1114";
      if (robot && robot.stale) g.setLineDash([4, 3]);
      g.stroke();
      g.setLineDash([]);
      // Heading: a line from the centre to the rim, and a notch of dark at the front.
      g.strokeStyle = "#0d1114";
      g.lineWidth = 3;
      g.beginPath();
      g.moveTo(px(X), py(Y));
      g.lineTo(px(X) + r * Math.cos(th), py(Y) - r * Math.sin(th));
      g.stroke();
    } else {
      g.fillStyle = KIND_FILL[e.kind] || KIND_FILL.object;
      g.beginPath();
      g.arc(px(X), py(Y), r, 0, 2 * Math.PI);
      g.fill();
      g.lineWidth = 1.5;
      g.strokeStyle = e.kind === "ball" ? "#3a1c00" : "#1b1f24";
      g.stroke();
    }
    if (dragged) {
      g.strokeStyle = "#fff";
      g.setLineDash([3, 3]);
      g.beginPath();
      g.arc(px(X), py(Y), r + 5, 0, 2 * Math.PI);
      g.stroke();
      g.setLineDash([]);
    }
    if (layers.ids) labels.push({ text: e.id, x: px(X), y: py(Y), r });
  }
  g.globalAlpha = 1;
  drawLabels(labels);
}

/** Ids over everything, each above its entity, or below, right or left when that is taken. */
function drawLabels(labels) {
  g.font = "600 12px sans-serif";
  g.textAlign = "center";
  g.textBaseline = "middle";
  g.lineWidth = 3;
  const taken = [];
  const overlaps = (a) => taken.some((b) => a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1);
  for (const l of labels) {
    const w = g.measureText(l.text).width + 4;
    const h = 14;
    const spots = [
      [l.x, l.y - l.r - 9],
      [l.x, l.y + l.r + 9],
      [l.x + l.r + 4 + w / 2, l.y],
      [l.x - l.r - 4 - w / 2, l.y],
    ];
    let box = null;
    for (const [cx, cy] of spots) {
      box = { x0: cx - w / 2, x1: cx + w / 2, y0: cy - h / 2, y1: cy + h / 2, cx, cy };
      if (!overlaps(box)) break;
    }
    taken.push(box);
    g.strokeStyle = "rgba(0,0,0,0.6)";
    g.strokeText(l.text, box.cx, box.cy);
    g.fillStyle = "#fff";
    g.fillText(l.text, box.cx, box.cy);
  }
  g.textAlign = "start";
  g.textBaseline = "alphabetic";
}

function drawDetections(f) {
  f.det.forEach((list, si) => {
    const colour = SENSOR_COLOURS[si % SENSOR_COLOURS.length];
    g.strokeStyle = colour;
    g.lineWidth = 1.5;
    for (const [id, p] of list) {
      const i = epoch.index.get(id);
      const sx = px(p[0]);
      const sy = py(p[1]);
      const k = 5;
      g.beginPath();
      g.moveTo(sx - k, sy - k);
      g.lineTo(sx + k, sy + k);
      g.moveTo(sx - k, sy + k);
      g.lineTo(sx + k, sy - k);
      // The line to the believed pose shows how far this camera disagrees with the filter.
      if (i !== undefined && !Number.isNaN(f.poses[3 * i])) {
        g.moveTo(sx, sy);
        g.lineTo(px(f.poses[3 * i]), py(f.poses[3 * i + 1]));
      }
      g.stroke();
    }
  });
}

// Frames drawn, for the fps figure and for the browser test (window.dash).
const dash = { frames: 0, states: 0, lagged: 0, fps: 0, replaying: false, drawnT: null, drawMs: 0, state: null };
window.dash = dash;
let fpsSince = performance.now();
let fpsFrames = 0;

function draw(now) {
  requestAnimationFrame(draw);
  const began = performance.now();
  try {
    drawFrame(now);
  } finally {
    dash.drawMs += performance.now() - began;
  }
}

function drawFrame(now) {
  dash.frames++;
  fpsFrames++;
  if (now - fpsSince >= 1000) {
    dash.fps = (fpsFrames * 1000) / (now - fpsSince);
    $("fps").textContent = `${dash.fps.toFixed(0)} fps`;
    fpsSince = now;
    fpsFrames = 0;
  }
  layout();
  drawField();
  if (!epoch || frames.length === 0) {
    g.fillStyle = "#8a96a3";
    g.font = "16px sans-serif";
    g.fillText("waiting for the first state …", view.w / 2 - 100, view.h / 2);
    drawTimeline();
    return;
  }
  const at = playhead === null ? frames.length - 1 : frameAt(playhead);
  dash.replaying = playhead !== null;
  const f = frames[at];
  dash.drawnT = f.t;
  if (layers.vectors && playhead === null) drawVectors();
  if (layers.trails) drawTrails(at);
  drawEntities(f);
  if (layers.detections) drawDetections(f);
  const label = $("replay-label");
  label.hidden = playhead === null;
  if (playhead !== null) label.textContent = `replay: t = ${f.t.toFixed(2)} s (${(f.t - frames[frames.length - 1].t).toFixed(1)} s)`;
  drawTimeline();
}

// ---------------------------------------------------------------- dragging (sim only)

let drag = null; // {id, x, y, theta, sent}

function hit(mx, my) {
  if (!latest || !epoch || playhead !== null) return null;
  const f = frames[frames.length - 1];
  let best = null;
  for (let i = 0; i < epoch.entities.length; i++) {
    const x = f.poses[3 * i];
    if (Number.isNaN(x)) continue;
    const e = epoch.entities[i];
    const r = Math.max((e.radius || 0.09) * view.scale, 8) + 4;
    const d = Math.hypot(px(x) - mx, py(f.poses[3 * i + 1]) - my);
    if (d <= r && (!best || d < best.d)) best = { d, id: e.id, theta: f.poses[3 * i + 2] };
  }
  return best;
}

const canDrag = () => latest && (latest.mode || "sim") === "sim" && latest.sim;

async function sendPose(final) {
  if (!drag) return;
  const d = drag;
  const now = performance.now();
  if (!final && now - d.sent < 100) return;
  d.sent = now;
  const r = await api("POST", `/api/sim/entities/${encodeURIComponent(d.id)}/pose`, { pose: [d.x, d.y, d.theta] });
  if (!r.ok && final) notify("bad", `cannot move ${d.id}: ${why(r)}`);
}

canvas.addEventListener("pointerdown", (e) => {
  if (!canDrag()) return;
  const rect = canvas.getBoundingClientRect();
  const h = hit(e.clientX - rect.left, e.clientY - rect.top);
  if (!h) return;
  drag = { id: h.id, x: wx(e.clientX - rect.left), y: wy(e.clientY - rect.top), theta: h.theta, sent: 0 };
  canvas.setPointerCapture(e.pointerId);
  canvas.classList.add("drag");
});
canvas.addEventListener("pointermove", (e) => {
  const rect = canvas.getBoundingClientRect();
  const mx = e.clientX - rect.left;
  const my = e.clientY - rect.top;
  if (!drag) {
    canvas.classList.toggle("can-drag", !!(canDrag() && hit(mx, my)));
    return;
  }
  drag.x = wx(mx);
  drag.y = wy(my);
  sendPose(false);
});
const endDrag = async () => {
  if (!drag) return;
  await sendPose(true);
  drag = null;
  canvas.classList.remove("drag");
};
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);

// ---------------------------------------------------------------- the timeline

const tl = $("timeline");
const tg = tl.getContext("2d");
const TL_LABEL = 110; // pixels for the row names
const BEH_COLOURS = ["#3a424c", "#3ecf6e", "#4aa3f0", "#ef4b4b"]; // inactive, active, finished, failed

function tlRange() {
  const end = frames[frames.length - 1].t;
  return { t0: Math.max(frames[0].t, end - HISTORY_SECONDS), t1: end };
}

function drawTimeline() {
  const { w, h, dpr } = fitCanvas(tl);
  tg.setTransform(dpr, 0, 0, dpr, 0, 0);
  tg.clearRect(0, 0, w, h);
  if (!epoch || frames.length < 2) return;
  const { t0, t1 } = tlRange();
  const span = Math.max(t1 - t0, 1e-6);
  const rows = [
    ...epoch.behaviours.map((id, i) => ({ name: id, value: (f) => BEH_COLOURS[f.beh[i]] || BEH_COLOURS[0] })),
    ...epoch.sensors.map((id, i) => ({ name: `◉ ${id}`, value: (f) => (f.sens[i] ? "#2e8f55" : "#ef4b4b") })),
  ];
  const rh = Math.max(6, Math.min(16, (h - 14) / Math.max(rows.length, 1)));
  const plotW = w - TL_LABEL;
  // One rectangle per run of equal value per pixel column: cheap whatever the frame count.
  rows.forEach((row, r) => {
    const y = r * rh;
    tg.fillStyle = "#8a96a3";
    tg.font = "11px sans-serif";
    tg.fillText(row.name.slice(0, 16), 2, y + rh - 3);
    let runStart = TL_LABEL;
    let runColour = null;
    const columns = Math.max(1, Math.floor(plotW));
    for (let c = 0; c <= columns; c++) {
      const colour = c < columns ? row.value(frames[frameAt(t0 + (c / columns) * span)]) : null;
      if (colour !== runColour) {
        if (runColour) {
          tg.fillStyle = runColour;
          tg.fillRect(runStart, y + 1, TL_LABEL + c - runStart, rh - 2);
        }
        runColour = colour;
        runStart = TL_LABEL + c;
      }
    }
  });
  // Time ticks every ten (or sixty) seconds of driver time.
  const tick = span > 120 ? 30 : span > 30 ? 10 : span > 8 ? 2 : 1;
  tg.fillStyle = "#8a96a3";
  for (let t = Math.ceil(t0 / tick) * tick; t <= t1; t += tick) {
    const x = TL_LABEL + ((t - t0) / span) * plotW;
    tg.fillRect(x, h - 12, 1, 4);
    tg.fillText(`${t.toFixed(0)}s`, x + 2, h - 2);
  }
  const at = playhead === null ? t1 : playhead;
  const x = TL_LABEL + ((at - t0) / span) * plotW;
  tg.fillStyle = playhead === null ? "#3ecf6e" : "#f0b429";
  tg.fillRect(x - 1, 0, 2, h);
  $("timeline-range").textContent = `${(t1 - t0).toFixed(0)} s of driver time, ${frames.length} frames`;
}

function scrubTo(clientX) {
  if (!epoch || frames.length < 2) return;
  const rect = tl.getBoundingClientRect();
  const { t0, t1 } = tlRange();
  const u = (clientX - rect.left - TL_LABEL) / (rect.width - TL_LABEL);
  if (u >= 0.995) {
    goLive();
    return;
  }
  playhead = t0 + Math.max(0, u) * (t1 - t0);
  $("live").classList.remove("on");
  $("live").textContent = "▶ back to live";
}

function goLive() {
  playhead = null;
  $("live").classList.add("on");
  $("live").textContent = "● live";
}

let scrubbing = false;
tl.addEventListener("pointerdown", (e) => {
  scrubbing = true;
  tl.setPointerCapture(e.pointerId);
  scrubTo(e.clientX);
});
tl.addEventListener("pointermove", (e) => scrubbing && scrubTo(e.clientX));
tl.addEventListener("pointerup", () => (scrubbing = false));
$("live").addEventListener("click", goLive);

// ---------------------------------------------------------------- start

connect();
api("GET", "/api/state").then((r) => {
  // Only if the stream has not been quicker: an older state would look like a restarted run.
  if (r.ok && !latest) onState(r.body);
  else if (needToken) banner(`${needToken} — ${TOKEN_HELP}`);
});
requestAnimationFrame(draw);
