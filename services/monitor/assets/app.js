// handsync monitor page: one WebSocket, a hello then one frame per tick, drawn on canvases.
// Test hooks: body[data-frames] counts frames, canvas[data-points] counts points drawn,
// #svc rows carry data-service and data-status.
"use strict";

const FINGER_COLORS = ["#4c9be8", "#5fd068", "#e8c547", "#e8774c"];
const FINGERS = ["ff", "mf", "rf", "th"];
const KEEP = 600; // points per series (30 s at 20 Hz)
let hello = { commands: false, rate_hz: 20 };
// κ* as the controller reports it (its telemetry), for the κ chart's reference lines.
let kappaStar = [];
let frames = 0;
let token = sessionStorage.getItem("handsync-token") || "";

class Chart {
  constructor(name, series, opts = {}) {
    this.canvas = document.querySelector(`canvas[data-plot="${name}"]`);
    this.series = series.map((s) => ({ ...s, data: [] }));
    this.refs = opts.refs || (() => []);
    this.points = 0;
    this.canvas.dataset.points = "0";
  }
  push(t, values) {
    values.forEach((v, i) => {
      if (v === null || v === undefined || !isFinite(v)) return;
      const d = this.series[i].data;
      d.push([t, v]);
      if (d.length > KEEP) d.shift();
      this.points++;
    });
    this.canvas.dataset.points = String(this.points);
  }
  draw() {
    const c = this.canvas, g = c.getContext("2d"), w = c.width, h = c.height;
    g.clearRect(0, 0, w, h);
    let t0 = Infinity, t1 = -Infinity, lo = Infinity, hi = -Infinity;
    for (const s of this.series) for (const [t, v] of s.data) {
      t0 = Math.min(t0, t); t1 = Math.max(t1, t); lo = Math.min(lo, v); hi = Math.max(hi, v);
    }
    for (const r of this.refs()) { lo = Math.min(lo, r.v); hi = Math.max(hi, r.v); }
    if (!isFinite(t0)) { g.fillStyle = "#7a8591"; g.fillText("no data yet", 10, 20); return; }
    if (hi - lo < 1e-12) { hi += 1; lo -= 1; }
    const pad = (hi - lo) * 0.08; hi += pad; lo -= pad;
    if (t1 - t0 < 1) t0 = t1 - 1;
    const L = 48, R = 8, T = 6, B = 14;
    const x = (t) => L + ((t - t0) / (t1 - t0)) * (w - L - R);
    const y = (v) => T + (1 - (v - lo) / (hi - lo)) * (h - T - B);
    g.strokeStyle = "#262c34"; g.fillStyle = "#7a8591"; g.font = "10px system-ui";
    for (let k = 0; k <= 4; k++) {
      const v = lo + (k / 4) * (hi - lo), yy = y(v);
      g.beginPath(); g.moveTo(L, yy); g.lineTo(w - R, yy); g.stroke();
      g.fillText(v.toPrecision(3), 2, yy + 3);
    }
    g.fillText(`${(t1 - t0).toFixed(0)} s`, w - 30, h - 2);
    for (const r of this.refs()) {
      g.setLineDash([4, 4]); g.strokeStyle = r.color; g.beginPath();
      g.moveTo(L, y(r.v)); g.lineTo(w - R, y(r.v)); g.stroke(); g.setLineDash([]);
    }
    let lx = L + 4;
    for (const s of this.series) {
      g.strokeStyle = s.color; g.lineWidth = 1.4; g.beginPath();
      s.data.forEach(([t, v], i) => (i ? g.lineTo(x(t), y(v)) : g.moveTo(x(t), y(v))));
      g.stroke(); g.lineWidth = 1;
      g.fillStyle = s.color; g.fillText(s.name, lx, T + 10); lx += g.measureText(s.name).width + 10;
    }
  }
}

const perFinger = (suffix = "") => FINGERS.map((f, i) => ({ name: f + suffix, color: FINGER_COLORS[i] }));
const kfinger = document.getElementById("kfinger");
const charts = {
  err: new Chart("err", perFinger()),
  alpha: new Chart("alpha", [...perFinger(" α"), { name: "z^c", color: "#ffffff" }, { name: "z^d", color: "#9a6ce8" }]),
  tau: new Chart("tau", perFinger()),
  kappa: new Chart("kappa", ["j0", "j1", "j2", "j3"].map((n, i) => ({ name: "κ " + n, color: FINGER_COLORS[i] })), {
    refs: () => kappaStar.map((v, i) => ({ v, color: FINGER_COLORS[i] })),
  }),
  eta: new Chart("eta", [{ name: "η", color: "#5fd068" }]),
  pose: new Chart("pose", [{ name: "position (mm)", color: "#4c9be8" }, { name: "rotation (deg)", color: "#e8c547" }]),
  loop: new Chart("loop", [{ name: "compute max", color: "#4c9be8" }, { name: "jitter max", color: "#e8774c" }]),
};
kfinger.addEventListener("change", () => { charts.kappa.series.forEach((s) => (s.data = [])); });

function bars(name, groups, labels) {
  // groups: per finger an array of values or null
  const c = document.querySelector(`canvas[data-plot="${name}"]`), g = c.getContext("2d"), w = c.width, h = c.height;
  g.clearRect(0, 0, w, h);
  const all = groups.flat().filter((v) => v !== null && isFinite(v));
  c.dataset.points = String((Number(c.dataset.points) || 0) + all.length);
  if (!all.length) { g.fillStyle = "#7a8591"; g.fillText("no data yet", 10, 20); return; }
  const m = Math.max(1e-9, ...all.map(Math.abs)), mid = h / 2, gw = (w - 20) / groups.length;
  g.strokeStyle = "#3a434e"; g.beginPath(); g.moveTo(10, mid); g.lineTo(w - 10, mid); g.stroke();
  groups.forEach((vals, i) => {
    g.fillStyle = "#aeb8c2"; g.fillText(FINGERS[i], 14 + i * gw, h - 4);
    if (!vals) return;
    const bw = (gw - 20) / vals.length;
    vals.forEach((v, k) => {
      g.fillStyle = ["#4c9be8", "#5fd068", "#e8c547"][k % 3];
      const bh = (v / m) * (mid - 14);
      g.fillRect(14 + i * gw + k * bw, mid - Math.max(bh, 0), bw - 2, Math.abs(bh));
    });
  });
  g.fillStyle = "#7a8591"; g.fillText(labels + ` (max |·| ${m.toPrecision(3)})`, 10, 12);
}

function normals(contacts) {
  const c = document.querySelector('canvas[data-plot="normals"]'), g = c.getContext("2d"), w = c.width, h = c.height;
  g.clearRect(0, 0, w, h);
  const live = contacts.map((k, i) => [k, i]).filter(([k]) => k);
  c.dataset.points = String((Number(c.dataset.points) || 0) + live.length);
  if (!live.length) { g.fillStyle = "#7a8591"; g.fillText("no contact frame yet", 10, 20); return; }
  const views = [[0, 1, "x–y"], [0, 2, "x–z"]];
  let cx = [0, 0, 0], span = 0.02;
  for (const [k] of live) k.point.forEach((v, a) => (cx[a] += v / live.length));
  for (const [k] of live) k.point.forEach((v, a) => (span = Math.max(span, Math.abs(v - cx[a]) * 1.6)));
  views.forEach(([a, b, label], vi) => {
    const ox = vi * (w / 2) + w / 4, oy = h / 2, s = (h / 2 - 16) / span;
    g.strokeStyle = "#262c34"; g.strokeRect(vi * (w / 2) + 4, 4, w / 2 - 8, h - 8);
    g.fillStyle = "#7a8591"; g.fillText(label, vi * (w / 2) + 10, 16);
    for (const [k, i] of live) {
      const px = ox + (k.point[a] - cx[a]) * s, py = oy - (k.point[b] - cx[b]) * s;
      const L = 30;
      g.strokeStyle = FINGER_COLORS[i]; g.fillStyle = FINGER_COLORS[i]; g.lineWidth = k.touching ? 2 : 1;
      g.beginPath(); g.arc(px, py, 3, 0, 7); g.fill();
      g.beginPath(); g.moveTo(px, py); g.lineTo(px + k.normal[a] * L, py - k.normal[b] * L); g.stroke();
      g.lineWidth = 1;
    }
  });
}

function fmt(v, d = 1) { return v === null || v === undefined ? "–" : Number(v).toFixed(d); }

function services(list) {
  const tb = document.querySelector("#svc tbody");
  tb.replaceChildren(...list.map((s) => {
    const tr = document.createElement("tr");
    tr.dataset.service = s.name; tr.dataset.status = s.status;
    const cells = [s.name, s.status, s.state, s.health_age_s === null ? "–" : fmt(s.health_age_s) + " s",
      fmt(s.uptime_s, 0) + " s", s.received, s.published, s.dropped];
    cells.forEach((v, i) => { const td = document.createElement("td"); td.textContent = v; if (i === 1) td.className = "st"; tr.append(td); });
    tr.title = s.detail;
    return tr;
  }));
}

// Every bus string goes in as text (textContent / DOM nodes), never as markup.
function el(tag, cls, text) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined) e.textContent = text;
  return e;
}

function bar(fraction) {
  const b = el("div", "bar"), fill = el("div");
  const pct = Number.isFinite(fraction) ? Math.min(100, Math.max(0, 100 * fraction)) : 0;
  fill.style.width = `${pct}%`;
  b.append(fill);
  return b;
}

function jobs(list) {
  const box = document.getElementById("jobs");
  if (!list.length) return;
  box.replaceChildren(...list.map((j) => {
    const d = el("div");
    d.dataset.job = j.id;
    const line = el("div", "", `${j.id}: ${j.state} ${j.done}/${j.total} trials, best log-lik ${fmt(j.best_ll, 1)} `);
    line.append(el("span", "muted", j.message));
    d.append(line, bar(j.total ? j.done / j.total : 0));
    return d;
  }));
}

function lab(l) {
  if (!l) return;
  const box = document.getElementById("lab");
  const what = `${l.experiment}: ${l.object}${l.task ? " " + l.task : ""} (${l.controller}), attempt ${l.attempt} of at most ${l.max_attempts}, ${l.successes}/${l.replicates} held, ${l.phase}`;
  const d = el("div");
  d.append(el("div", "what", what), bar(l.replicates ? l.successes / l.replicates : 0),
    el("div", "muted", l.verdict ? `last trial: ${l.verdict}` : ""));
  box.replaceChildren(d);
}

function onFrame(f) {
  frames++;
  document.body.dataset.frames = String(frames);
  document.getElementById("clock").textContent = `t ${f.t.toFixed(1)} s, frame ${f.seq}, ${f.bus.messages} messages`;
  const c = f.controller;
  if (c) {
    kappaStar = Array.isArray(c.kappa_star) ? c.kappa_star : [];
    const fs = c.fingers;
    charts.err.push(f.t, fs.map((x) => x.err_max * 1e3));
    charts.alpha.push(f.t, [...fs.map((x) => x.alpha), c.zc, c.zd]);
    charts.tau.push(f.t, fs.map((x) => Math.hypot(...x.tau)));
    const k = fs[Number(kfinger.value)].kappa;
    charts.kappa.push(f.t, [0, 1, 2, 3].map((j) => (k.length > j ? k[j] : null)));
    charts.loop.push(f.t, [c.loop_us_max, c.jitter_us_max]);
    document.getElementById("misses").textContent = `deadline misses ${c.misses} (+${c.misses_new})`;
    document.getElementById("ctl").textContent = `${c.source} ${c.law} ${c.mode}, ${c.rate_hz.toFixed(0)} Hz`;
  }
  if (f.grasp) {
    charts.eta.push(f.t, [f.grasp.eta]);
    document.getElementById("gstatus").textContent = `${f.grasp.status}${f.grasp.stale ? " (stale)" : ""}`;
    bars("lambda", f.grasp.lambda, "λ n̂ t̂ ô");
  }
  normals(f.contacts);
  if (f.object) {
    charts.pose.push(f.t, [f.object.pos_err_mm, f.object.rot_err_deg]);
    document.getElementById("goal").textContent = f.object.goal ? `(${f.object.goal})` : "(no goal yet)";
  }
  services(f.services);
  jobs(f.jobs);
  lab(f.lab);
}

function draw() { for (const c of Object.values(charts)) c.draw(); requestAnimationFrame(draw); }

function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  const conn = document.getElementById("conn");
  ws.onopen = () => { conn.textContent = "live"; conn.className = "good"; document.body.dataset.connected = "true"; };
  ws.onclose = () => { conn.textContent = "disconnected, retrying"; conn.className = "bad"; document.body.dataset.connected = "false"; setTimeout(connect, 1000); };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "hello") { hello = m; document.getElementById("hand").textContent = `hand ${m.hand}`; operator(); }
    else if (m.type === "frame") onFrame(m);
  };
}

// Operator: commands only with a token, checked by the server on every POST.
function operator() {
  const st = document.getElementById("opstate");
  const forms = document.querySelectorAll(".cmd");
  if (!hello.commands) { st.textContent = "read-only (no operator token configured on the monitor)"; document.getElementById("login").style.display = "none"; forms.forEach((f) => f.classList.add("off")); return; }
  const unlocked = token !== "";
  st.textContent = unlocked ? "operator: commands enabled" : "locked: enter the operator token";
  forms.forEach((f) => f.classList.toggle("off", !unlocked));
}
async function post(path, body) {
  const r = await fetch(path, { method: "POST", headers: { "content-type": "application/json", authorization: `Bearer ${token}` }, body: JSON.stringify(body) });
  const text = r.status === 204 ? "" : await r.text();
  document.getElementById("opresult").textContent = `${r.status} ${text}`;
  return r;
}
document.getElementById("login").addEventListener("submit", async (e) => {
  e.preventDefault();
  token = document.getElementById("token").value.trim();
  const r = await post("/api/login", {});
  if (r.status !== 204) token = "";
  sessionStorage.setItem("handsync-token", token);
  operator();
});
document.getElementById("goalform").addEventListener("submit", (e) => {
  e.preventDefault();
  const f = new FormData(e.target);
  post("/api/goal", { name: f.get("name"), z_desired: Number(f.get("z_desired")) });
});
document.getElementById("distform").addEventListener("submit", (e) => {
  e.preventDefault();
  const f = new FormData(e.target);
  const body = { kind: f.get("kind"), duration_s: Number(f.get("duration_s")), vector: f.get("vector").split(",").map(Number) };
  if (f.get("finger")) body.finger = f.get("finger");
  post("/api/disturbance", body);
});

operator();
connect();
requestAnimationFrame(draw);
