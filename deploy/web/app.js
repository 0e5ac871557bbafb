// The dashboard's logic: reads the fleet, map and requests once over the HTTP API, then follows
// GET /api/v1/events (Server-Sent Events) for every change. The stream is read with fetch()
// rather than EventSource because EventSource cannot send the Authorization header; a lost
// stream reconnects from the last trace seq it saw, so nothing is missed or shown twice.
"use strict";

const state = {
  token: localStorage.getItem("hmr-token") || "",
  session: null,          // {name, role}
  fleet: null,            // GET /api/v1/fleet
  map: null,              // GET /api/v1/map
  grid: null,             // GET /api/v1/map/grid
  robots: new Map(),      // id -> {state, from: {x, y, yaw}, since: ms}
  requests: new Map(),    // id -> the request's JSON
  lastSeq: 0,
  clock: { time_s: 0, rtf: 0, at: performance.now() },
  mapImage: null,         // the walls, drawn once per canvas size
};
const MAX_SHOWN = 200;    // requests listed; the API has every one
const MOVE_MS = 500;      // robots glide to a new position over one event tick
const CLASS_COLOURS = ["#2f6fd0", "#d0652f", "#2e9d5b", "#9b3fc2", "#c2a23f", "#3fb5c2"];
const STATUS_COLOURS = { free: "#2e9d5b", busy: "#2f6fd0", charging: "#d69a00", failed: "#c8343b" };

const $ = (selector) => document.querySelector(selector);

// ---- the API ----

class ApiError extends Error {
  constructor(status, body) {
    super(body && body.error ? body.error : `HTTP ${status}`);
    this.status = status;
    this.body = body;
  }
}

function headers(extra = {}) {
  const h = { ...extra };
  if (state.token) h.Authorization = `Bearer ${state.token}`;
  return h;
}

async function api(path, options = {}) {
  const response = await fetch(path, { ...options, headers: headers(options.headers) });
  const text = await response.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch { body = null; }
  if (response.status === 401) askForToken("The server asks for a token.");
  if (!response.ok) throw new ApiError(response.status, body);
  return body;
}

function askForToken(why) {
  $("#login").hidden = false;
  $("#login-message").textContent = why;
  setLink("refused", "no token");
}

// ---- the clock ----

function fleetNow() {
  const c = state.clock;
  return c.time_s + (c.rtf * (performance.now() - c.at)) / 1000;
}

function setClock(time_s, rtf) {
  if (rtf !== undefined && rtf > 0) state.clock.rtf = rtf;
  state.clock.time_s = time_s;
  state.clock.at = performance.now();
}

function fmtSeconds(s) {
  if (s === null || s === undefined) return "–";
  return `${Number(s).toFixed(s < 100 ? 1 : 0)} s`;
}

// ---- start ----

async function start() {
  try {
    state.session = await api("/api/v1/session");
  } catch (e) {
    if (e.status !== 401) setLink("lost", e.message);
    return;
  }
  $("#login").hidden = true;
  $("#who").textContent = state.session.name ? `${state.session.name} (${state.session.role})` : state.session.role;
  $("#submit-form").hidden = state.session.role === "viewer";
  [state.fleet, state.map, state.grid] = await Promise.all(
    [api("/api/v1/fleet"), api("/api/v1/map"), api("/api/v1/map/grid")]);
  fillForm();
  const health = await api("/healthz");
  setClock(health.time_s, health.real_time_factor);
  state.lastSeq = health.trace_records;  // the stream goes on from here, after the lists below
  await loadRequests();
  for (const [id, robot] of Object.entries(await api("/api/v1/robots"))) updateRobot(id, robot, false);
  renderRobots();
  renderRequests();
  follow();
  requestAnimationFrame(draw);
}

async function loadRequests() {
  const first = await api("/api/v1/requests?limit=1");
  const offset = Math.max(0, first.total - MAX_SHOWN);
  const page = await api(`/api/v1/requests?limit=${MAX_SHOWN}&offset=${offset}`);
  for (const r of page.requests) state.requests.set(r.id, r);
}

// ---- the event stream ----

function setLink(kind, text) {
  const link = $("#link");
  link.dataset.state = kind;
  link.textContent = text;
}

async function follow() {
  for (;;) {
    try {
      const response = await fetch(`/api/v1/events?since=${state.lastSeq}`, { headers: headers() });
      if (response.status === 401) return askForToken("The server refused the token.");
      if (!response.ok) throw new Error(`HTTP ${response.status}`);
      setLink("live", "live");
      await readEvents(response.body.getReader());
      setLink("lost", "reconnecting");
    } catch (e) {
      setLink("lost", `reconnecting (${e.message})`);
    }
    await new Promise((resolve) => setTimeout(resolve, 2000));
  }
}

// The text/event-stream format: events end at a blank line; each line is "field: value".
async function readEvents(reader) {
  const decoder = new TextDecoder();
  let buffer = "";
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer += decoder.decode(value, { stream: true });
    let end;
    while ((end = buffer.indexOf("\n\n")) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      let type = "message", data = "", id = null;
      for (const line of block.split("\n")) {
        if (line.startsWith(":")) continue;  // a comment: the keep-alive
        const colon = line.indexOf(":");
        const field = colon < 0 ? line : line.slice(0, colon);
        const text = colon < 0 ? "" : line.slice(colon + 1).replace(/^ /, "");
        if (field === "event") type = text;
        else if (field === "data") data += text;
        else if (field === "id") id = text;
      }
      if (id !== null) state.lastSeq = Number(id);
      if (data) onEvent(type, JSON.parse(data));
    }
  }
}

// "trace" events need nothing here: the request they changed came just before them.
function onEvent(type, data) {
  if (type === "hello") setClock(data.time_s, data.real_time_factor);
  else if (type === "request") {
    state.requests.set(data.id, data);
    scheduleRender();
  } else if (type === "robots") {
    let latest = 0;
    for (const [id, robot] of Object.entries(data)) {
      updateRobot(id, robot, true);
      if (robot.time_s > latest) latest = robot.time_s;
    }
    if (latest > fleetNow()) setClock(latest);
    scheduleRender();
  }
}

function updateRobot(id, robot, glide) {
  const held = state.robots.get(id);
  const from = held && glide ? position(held, performance.now()) : { x: robot.x, y: robot.y, yaw: robot.yaw };
  state.robots.set(id, { state: held ? { ...held.state, ...robot } : robot, from, since: performance.now() });
}

// Where a robot is drawn at `now`: on its way from where it was drawn to where it reported.
function position(held, now) {
  const to = held.state;
  const k = Math.min(1, (now - held.since) / MOVE_MS);
  if (!held.from || held.from.x === undefined) return { x: to.x, y: to.y, yaw: to.yaw };
  let dyaw = (to.yaw ?? 0) - (held.from.yaw ?? 0);
  dyaw = Math.atan2(Math.sin(dyaw), Math.cos(dyaw));
  return { x: held.from.x + (to.x - held.from.x) * k, y: held.from.y + (to.y - held.from.y) * k,
           yaw: (held.from.yaw ?? 0) + dyaw * k };
}

// ---- the map ----

function classOf(id) {
  const m = /^R(\d+)_/.exec(id);
  return m ? Number(m[1]) : 0;
}

function draw() {
  const canvas = $("#map");
  const g = state.grid;
  if (g) {
    const width = canvas.clientWidth;
    const scale = width / g.width;  // pixels per cell
    const height = Math.round(g.height * scale);
    const dpr = window.devicePixelRatio || 1;
    if (canvas.width !== Math.round(width * dpr) || canvas.height !== Math.round(height * dpr)) {
      canvas.width = Math.round(width * dpr);
      canvas.height = Math.round(height * dpr);
      canvas.style.height = `${height}px`;
      state.mapImage = null;
    }
    const ctx = canvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    if (!state.mapImage) state.mapImage = drawWalls(canvas, scale, dpr);
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(state.mapImage, 0, 0);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const toPixel = (x, y) => [(x - g.origin[0]) / g.resolution_m * scale,
                               height - (y - g.origin[1]) / g.resolution_m * scale];
    const now = performance.now();
    const radius = Math.max(3, scale * 0.45);
    let drawn = 0;
    for (const [id, held] of state.robots) {
      if (held.state.x === undefined) continue;
      ++drawn;
      const p = position(held, now);
      const [px, py] = toPixel(p.x, p.y);
      ctx.globalAlpha = held.state.alive === false ? 0.35 : 1;
      ctx.fillStyle = CLASS_COLOURS[classOf(id) % CLASS_COLOURS.length];
      ctx.beginPath();
      ctx.arc(px, py, radius, 0, 2 * Math.PI);
      ctx.fill();
      ctx.lineWidth = Math.max(1.5, radius * 0.35);
      ctx.strokeStyle = STATUS_COLOURS[held.state.status] || "#888";
      ctx.stroke();
      ctx.beginPath();  // the heading
      ctx.moveTo(px, py);
      ctx.lineTo(px + Math.cos(p.yaw) * radius * 1.6, py - Math.sin(p.yaw) * radius * 1.6);
      ctx.strokeStyle = "#1d2330";
      ctx.lineWidth = 1;
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
    canvas.dataset.drawn = String(drawn);  // robots on the map, for whoever checks the page
  }
  $("#clock").textContent = `fleet clock ${fleetNow().toFixed(0)} s (x${state.clock.rtf.toFixed(1)})`;
  requestAnimationFrame(draw);
}

// Walls, locations and docks on an image of their own: they never change.
function drawWalls(canvas, scale, dpr) {
  const g = state.grid;
  const image = document.createElement("canvas");
  image.width = canvas.width;
  image.height = canvas.height;
  const ctx = image.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.fillStyle = "#3a4150";
  g.rows.forEach((row, r) => {
    for (let c = 0; c < row.length; ++c)
      if (row[c] === "#") ctx.fillRect(c * scale, r * scale, Math.ceil(scale), Math.ceil(scale));
  });
  const height = g.height * scale;
  ctx.font = `${Math.max(8, Math.min(12, scale * 0.7))}px system-ui, sans-serif`;
  ctx.textAlign = "center";
  for (const l of state.map.locations) {
    const x = (l.x - g.origin[0]) / g.resolution_m * scale;
    const y = height - (l.y - g.origin[1]) / g.resolution_m * scale;
    ctx.fillStyle = l.kind === "dock" ? "#d69a00" : "#7a8191";
    if (l.kind === "dock") ctx.fillRect(x - scale * 0.4, y - scale * 0.4, scale * 0.8, scale * 0.8);
    else { ctx.beginPath(); ctx.arc(x, y, Math.max(2, scale * 0.2), 0, 2 * Math.PI); ctx.fill(); }
    ctx.fillStyle = "#5d6677";
    ctx.fillText(l.name, x, y - scale * 0.5);
  }
  return image;
}

// ---- lists ----

let renderPending = false;
function scheduleRender() {
  if (renderPending) return;
  renderPending = true;
  setTimeout(() => { renderPending = false; renderRobots(); renderRequests(); }, 100);
}

function element(tag, attributes = {}, text = "") {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attributes)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
}

function renderRobots() {
  const list = $("#robots");
  const items = [];
  let alive = 0;
  const ids = [...state.robots.keys()].sort((a, b) => a.localeCompare(b, undefined, { numeric: true }));
  for (const id of ids) {
    const r = state.robots.get(id).state;
    if (r.alive !== false) ++alive;
    const cls = state.fleet && state.fleet.classes[classOf(id)];
    const full = cls ? cls.initial_energy_j : 0;
    const share = full > 0 && r.energy_j !== undefined ? Math.max(0, Math.min(1, r.energy_j / full)) : null;
    const li = element("li", { "data-robot": id, "data-status": r.status || "", "data-alive": String(r.alive !== false) });
    li.append(element("strong", {}, id), ` ${cls ? cls.name : ""} ${r.alive === false ? "gone" : r.status || "?"} `);
    const battery = element("span", { class: "battery", title: share === null ? "" : `${Math.round(share * 100)} %` });
    const fill = element("span");
    fill.style.width = `${share === null ? 0 : Math.round(share * 100)}%`;
    battery.append(fill);
    li.append(battery, ` ${share === null ? "" : Math.round(share * 100) + " %"} · ${(r.load_kg ?? 0).toFixed(1)} kg`);
    if (r.location) li.append(element("div", {}, r.location));
    items.push(li);
  }
  list.replaceChildren(...items);
  $("#robots-count").textContent = `${alive} alive of ${ids.length}`;
  $("#legend").textContent = state.fleet
    ? state.fleet.classes.map((c) => `${c.name}: ${c.speed_mps} m/s, ${c.capacity_kg} kg, ${c.types.join(" ")}`).join(" · ")
    : "";
}

function mayCancel(r) {
  if (!(r.status === "pending" || (r.status === "in_progress" && r.picked_up_time === null))) return false;
  const s = state.session;
  return s && (s.role === "operator" || (s.role === "device" && r.submitted_by === s.name));
}

function renderRequests() {
  const all = [...state.requests.values()].sort((a, b) => b.id - a.id);
  const counts = {};
  for (const r of all) counts[r.status] = (counts[r.status] || 0) + 1;
  $("#counts").textContent = ["pending", "in_progress", "completed", "rejected", "cancelled"]
    .filter((s) => counts[s]).map((s) => `${s.replace("_", " ")} ${counts[s]}`).join(" · ");
  const rows = all.slice(0, MAX_SHOWN).map((r) => {
    const row = element("div", { class: "req", "data-request": String(r.id), "data-status": r.status });
    row.append(element("span", { class: "id" }, `#${r.id}`),
               element("span", { class: "route" }, `${r.type} ${r.pickup} → ${r.dropoff} · ${r.demand_kg} kg`),
               element("span", { class: "status" }, r.status.replace("_", " ")));
    const parts = [`${r.constraint} deadline ${fmtSeconds(r.deadline)}`];
    if (r.priority && r.priority !== "routine") parts.unshift(r.priority);
    if (r.robot) parts.push(`robot ${r.robot}`);
    if (r.delivered_time !== null) parts.push(`delivered ${fmtSeconds(r.delivered_time)}`);
    else if (r.picked_up_time !== null) parts.push(`picked up ${fmtSeconds(r.picked_up_time)}`);
    if (r.penalty_s !== null) parts.push(`penalty ${fmtSeconds(r.penalty_s)}`);
    if (r.reason) parts.push(r.reason);
    row.append(element("span", { class: "detail" }, parts.join(" · ")));
    if (mayCancel(r)) {
      const button = element("button", { type: "button", "data-cancel": String(r.id) }, "Cancel");
      button.addEventListener("click", () => cancel(r.id));
      row.append(button);
    }
    return row;
  });
  $("#requests").replaceChildren(...rows);
}

// ---- actions ----

function fillForm() {
  const form = $("#submit-form");
  const services = state.map.locations.filter((l) => l.kind === "service").map((l) => l.name).sort();
  for (const name of ["pickup", "dropoff"]) {
    form.elements[name].replaceChildren(...services.map((s) => element("option", { value: s }, s)));
  }
  if (services.length > 1) form.elements.dropoff.value = services[1];
  form.elements.type.replaceChildren(...state.fleet.request_types.map(
    (t) => element("option", { value: t.name }, `${t.name} ${t.description}`)));
}

function showMessage(text, kind = "info") {
  const m = $("#message");
  m.textContent = text;
  m.dataset.kind = kind;
}

function randomKey() {
  const bytes = new Uint8Array(16);
  crypto.getRandomValues(bytes);
  return "dashboard-" + [...bytes].map((b) => b.toString(16).padStart(2, "0")).join("");
}

async function submit(event) {
  event.preventDefault();
  const form = event.target;
  for (const e of form.querySelectorAll(".field-error")) e.remove();
  const f = form.elements;
  const body = {
    pickup: f.pickup.value, dropoff: f.dropoff.value, type: f.type.value,
    demand_kg: Number(f.demand_kg.value), constraint: f.constraint.value, priority: f.priority.value,
    deadline: Math.round(fleetNow() + Number(f.deadline_in_s.value)),
  };
  $("#submit-button").disabled = true;
  try {
    const created = await api("/api/v1/requests", {
      method: "POST", body: JSON.stringify(body),
      headers: { "Content-Type": "application/json", "Idempotency-Key": randomKey() },
    });
    showMessage(`Request #${created.id} accepted (${created.status}).`);
    // Shown at once; the event stream brings its award, pickup and delivery.
    const r = await api(created.link);
    state.requests.set(r.id, r);
    renderRequests();
  } catch (e) {
    const fields = (e.body && e.body.fields) || [];
    showMessage(`Refused: ${e.message}${fields.length ? "" : e.body && e.body.reason ? " – " + e.body.reason : ""}`, "error");
    for (const { field, reason } of fields) {
      const input = f[field === "deadline" ? "deadline_in_s" : field];
      const note = element("span", { class: "field-error" }, `${field} ${reason}`);
      if (input && input.closest("label")) input.closest("label").append(note);
      else $("#message").append(" ", note);
    }
  } finally {
    $("#submit-button").disabled = false;
  }
}

async function cancel(id) {
  try {
    const r = await api(`/api/v1/requests/${id}`, { method: "DELETE" });
    state.requests.set(r.id, r);
    showMessage(`Request #${id} cancelled.`);
    renderRequests();
  } catch (e) {
    showMessage(`Request #${id} not cancelled: ${(e.body && e.body.reason) || e.message}`, "error");
  }
}

document.addEventListener("DOMContentLoaded", () => {
  $("#submit-form").addEventListener("submit", submit);
  $("#token-button").addEventListener("click", () => askForToken("Paste a token."));
  $("#login").addEventListener("submit", (event) => {
    event.preventDefault();
    state.token = $("#token").value.trim();
    localStorage.setItem("hmr-token", state.token);
    location.reload();
  });
  // A token in the address (#token=...) is taken once and removed from it, so a wall screen can
  // be set up by opening one link.
  const fromHash = /(?:^#|&)token=([^&]+)/.exec(location.hash);
  if (fromHash) {
    state.token = decodeURIComponent(fromHash[1]);
    localStorage.setItem("hmr-token", state.token);
    history.replaceState(null, "", location.pathname);
  }
  window.addEventListener("resize", () => { state.mapImage = null; });
  start();
});
