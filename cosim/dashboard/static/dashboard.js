// slosh-cosim dashboard: one script for every page (the page is <body data-page>).
// No framework: fetch() for the JSON API, EventSource for live job events, uPlot for plots.
"use strict";

// ---------------------------------------------------------------------------------------
// common

async function api(path, options) {
  const resp = await fetch(path, Object.assign({ credentials: "same-origin" }, options || {}));
  let body = null;
  try { body = await resp.json(); } catch (e) { body = null; }
  if (resp.status === 401) { window.location.href = "/login"; throw new Error("not logged in"); }
  if (!resp.ok || !body || body.ok === false) {
    const err = new Error((body && body.message) || `${resp.status} ${resp.statusText}`);
    err.body = body;
    throw err;
  }
  return body;
}

function post(path, data) {
  return api(path, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(data || {}) });
}

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") e.className = v;
    else if (k === "text") e.textContent = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else if (v !== null && v !== undefined && v !== false) e.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

function fmt(v) {
  if (v === null || v === undefined) return "–";
  if (typeof v === "number") {
    if (!isFinite(v)) return String(v);
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(3);
    return String(Math.round(v * 1e4) / 1e4);
  }
  return String(v);
}

function setConn(state, text) {
  const c = document.getElementById("conn");
  if (!c) return;
  c.className = "conn " + state;
  c.textContent = text;
  c.dataset.state = state;
}

// Live events: EventSource reconnects by itself after a dropped connection (retry: 1000 ms);
// when the server answered with an error it gives up (CLOSED), so a new one is made.
function connectEvents(handlers) {
  let es = null;
  const open = () => {
    es = new EventSource("/api/events");
    es.addEventListener("open", () => setConn("live", "live"));
    es.addEventListener("error", () => {
      setConn("down", "reconnecting…");
      if (es.readyState === EventSource.CLOSED) setTimeout(open, 2000);
    });
    for (const [name, fn] of Object.entries(handlers)) {
      es.addEventListener(name, (ev) => fn(JSON.parse(ev.data)));
    }
  };
  open();
}

const FINAL = new Set(["complete", "incomplete", "failed", "cancelled"]);

// ---------------------------------------------------------------------------------------
// plots (uPlot): one x (time), one y scale per unit

const PALETTE = ["#1f5fbf", "#d1495b", "#2a9d8f", "#e9a03b", "#6a4c93", "#3d405b", "#8ab17d", "#c44536"];

function plotOptions(width, series, units, hooks) {
  const scales = { x: { time: false } };
  const axes = [{ label: "t [s]" }];
  units.forEach((u, i) => {
    scales[u || "-"] = { auto: true };
    axes.push({ scale: u || "-", label: u ? `[${u}]` : "", side: i % 2 === 0 ? 3 : 1, grid: { show: i === 0 } });
  });
  return {
    width, height: 380, scales, axes,
    series: [{ label: "t [s]" }].concat(series.map((s, i) => ({
      label: s.label, scale: s.unit || "-", stroke: PALETTE[i % PALETTE.length], width: 1.2, spanGaps: true,
    }))),
    cursor: { drag: { x: true, y: false } },
    hooks: hooks || {},
  };
}

function fillSignalPicker(select, filterInput, signals, chosen, onChange) {
  const render = () => {
    const q = (filterInput.value || "").toLowerCase();
    select.innerHTML = "";
    for (const s of signals) {
      if (q && !s.name.toLowerCase().includes(q) && !chosen.has(s.name)) continue;
      const o = el("option", { value: s.name, text: s.unit ? `${s.name} [${s.unit}]` : s.name });
      o.selected = chosen.has(s.name);
      select.append(o);
    }
  };
  filterInput.addEventListener("input", render);
  select.addEventListener("change", () => {
    chosen.clear();
    for (const o of select.selectedOptions) chosen.add(o.value);
    onChange();
  });
  render();
}

// A run's signals as uPlot data [t, s1, s2, ...]: decimated for the view, every sample of
// [t0, t1] when that range is small enough (the server decides, RunDir.series).
async function fetchSignals(ref, names, t0, t1) {
  let q = `/api/runs/${encodeURIComponent(ref)}/signals?points=2000&names=${names.map(encodeURIComponent).join(",")}`;
  if (t0 !== undefined) q += `&t0=${t0}&t1=${t1}`;
  const r = await api(q);
  return [r.t, ...names.map((n) => r.series[n])];
}

const DEFAULT_SIGNALS = ["liquid_Mx_Nm", "observer_modal-kf_Mx_Nm", "LTR_trailer", "fluid_surface_angle_rad"];

// ---------------------------------------------------------------------------------------
// jobs page

function jobsPage() {
  const jobs = new Map();
  const selected = new Set();
  const tbody = document.querySelector("#jobs tbody");
  const compare = document.getElementById("compare");

  const progress = (j) => {
    if (j.state !== "running" || !j.stop_time_s) return j.state === "complete" ? "done" : "";
    const f = Math.max(0, Math.min(1, j.t_s / j.stop_time_s));
    const bar = el("span", { class: "bar" }, el("span", { style: `width:${(100 * f).toFixed(1)}%` }));
    const rate = j.rate ? `${j.rate.toFixed(1)}x real time` : "";
    const eta = j.eta_s !== null && j.eta_s !== undefined ? `ETA ${j.eta_s.toFixed(1)} s` : "";
    return el("span", {}, bar, ` ${j.t_s.toFixed(2)} / ${j.stop_time_s.toFixed(2)} s ${rate} ${eta}`);
  };
  const render = () => {
    const rows = [...jobs.values()].sort((a, b) => (b.submitted_utc || "").localeCompare(a.submitted_utc || ""));
    tbody.innerHTML = "";
    for (const j of rows) {
      const finished = FINAL.has(j.state);
      const box = el("input", { type: "checkbox", "data-job": j.id, disabled: !finished });
      box.checked = selected.has(j.id);
      box.addEventListener("change", () => {
        if (box.checked) selected.add(j.id); else selected.delete(j.id);
        compare.disabled = selected.size < 2;
      });
      const actions = el("td", {});
      if (!finished) {
        actions.append(el("button", { class: "cancel", "data-job": j.id, text: "Cancel", onclick: async () => {
          try { await post(`/api/jobs/${encodeURIComponent(j.id)}/cancel`); } catch (e) { alert(e.message); }
        } }));
      } else {
        actions.append(el("a", { href: `/run/job~${encodeURIComponent(j.id)}`, class: "open", text: "open" }));
      }
      tbody.append(el("tr", { "data-job": j.id, "data-state": j.state },
        el("td", {}, box), el("td", { text: j.id }), el("td", { text: j.name }),
        el("td", { class: `state state-${j.state}`, text: j.state }), el("td", { class: "progress" }, progress(j)),
        el("td", { text: j.message || "" }), actions));
    }
  };
  compare.addEventListener("click", () => {
    window.location.href = "/compare?runs=" + [...selected].map((id) => `job~${id}`).join(",");
  });

  const refresh = async () => {
    const r = await api("/api/jobs");
    jobs.clear();
    for (const j of r.jobs) jobs.set(j.id, j);
    render();
  };
  connectEvents({
    jobs: (d) => { jobs.clear(); for (const j of d.jobs) jobs.set(j.id, j); render(); },
    job: (ev) => {
      const j = jobs.get(ev.job_id);
      if (!j) { refresh().catch(() => {}); return; }
      Object.assign(j, { state: ev.state, t_s: ev.t_s || j.t_s, stop_time_s: ev.stop_time_s || j.stop_time_s,
                         rate: ev.rate, eta_s: ev.eta_s, message: ev.message || j.message });
      if (FINAL.has(ev.state)) refresh().catch(() => {});  // run directory, final message
      render();
    },
    service: (d) => setConn("down", d.message || "service down"),
  });

  // submission
  const errBox = document.getElementById("submit-error");
  const okBox = document.getElementById("submit-ok");
  const show = (e) => {
    okBox.hidden = true;
    errBox.hidden = false;
    const problems = e.body && e.body.problems;
    errBox.textContent = problems && problems.length
      ? problems.map((p) => `${p.file}:${p.line ?? "?"}: ${p.field}: ${p.message}`).join("\n")
      : e.message;
  };
  const submitted = (r) => {
    errBox.hidden = true;
    okBox.hidden = false;
    okBox.textContent = `submitted ${r.job.name} as job ${r.job.id}`;
    jobs.set(r.job.id, r.job);
    render();
  };
  api("/api/scenarios").then((r) => {
    const sel = document.getElementById("scenario");
    for (const s of r.scenarios) sel.append(el("option", { value: s, text: s }));
  }).catch(show);
  document.getElementById("submit-scenario").addEventListener("click", async () => {
    try { submitted(await post("/api/submit", { scenario: document.getElementById("scenario").value })); }
    catch (e) { show(e); }
  });
  document.getElementById("submit-upload").addEventListener("click", async () => {
    const f = document.getElementById("upload").files[0];
    if (!f) { show(new Error("choose a YAML file first")); return; }
    try { submitted(await post("/api/submit", { yaml: await f.text(), filename: f.name })); }
    catch (e) { show(e); }
  });
}

// ---------------------------------------------------------------------------------------
// run page

function drawTank(canvas, tank, theta, offset, polyline) {
  const ctx = canvas.getContext("2d");
  const W = canvas.width, H = canvas.height, m = 12;
  const s = Math.min((W - 2 * m) / (2 * tank.a_m), (H - 2 * m) / (2 * tank.b_m));
  const cx = W / 2, cy = H / 2;
  // seen from behind the vehicle: +y (left) on the image left, +z up
  const px = (y, z) => [cx - y * s, cy - z * s];
  ctx.clearRect(0, 0, W, H);
  ctx.save();
  ctx.beginPath();
  ctx.ellipse(cx, cy, tank.a_m * s, tank.b_m * s, 0, 0, 2 * Math.PI);
  ctx.clip();
  ctx.fillStyle = "#eef3fb";
  ctx.fillRect(0, 0, W, H);
  ctx.beginPath();
  if (polyline && polyline.length >= 4) {  // the recorded free surface, from wall to wall
    const n = polyline.length / 2;
    ctx.moveTo(...px(polyline[0], polyline[1]));
    for (let i = 1; i < n; i++) ctx.lineTo(...px(polyline[2 * i], polyline[2 * i + 1]));
    const yEnd = polyline[2 * n - 2], yStart = polyline[0];
    ctx.lineTo(px(yEnd, 0)[0], H + 10);
    ctx.lineTo(px(yStart, 0)[0], H + 10);
  } else {  // the straight surface -sin(t) y + cos(t) z = offset
    const Y = 2 * tank.a_m, c = Math.cos(theta), sn = Math.sin(theta);
    const zAt = (y) => (offset + sn * y) / c;
    ctx.moveTo(...px(-Y, zAt(-Y)));
    const [x1, y1] = px(Y, zAt(Y));
    ctx.lineTo(x1, y1);
    ctx.lineTo(x1, H + 10);
    ctx.lineTo(px(-Y, 0)[0], H + 10);
  }
  ctx.closePath();
  ctx.fillStyle = "#3b7dd8";
  ctx.fill();
  ctx.restore();
  ctx.beginPath();
  ctx.ellipse(cx, cy, tank.a_m * s, tank.b_m * s, 0, 0, 2 * Math.PI);
  ctx.strokeStyle = "#1d2330";
  ctx.lineWidth = 2;
  ctx.stroke();
}

function runPage() {
  const ref = decodeURIComponent(window.location.pathname.split("/").pop());
  const chosen = new Set();
  let plot = null, signals = [], full = null, anim = null, animIdx = 0, playing = false;

  const fetchSeries = (t0, t1) => fetchSignals(ref, [...chosen], t0, t1);
  const cursorLine = (u) => {
    if (!anim) return;
    const x = u.valToPos(anim.t[animIdx], "x", true);
    const ctx = u.ctx;
    ctx.save();
    ctx.strokeStyle = "#d1495b";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(x, u.bbox.top);
    ctx.lineTo(x, u.bbox.top + u.bbox.height);
    ctx.stroke();
    ctx.restore();
  };
  let zoomTimer = null;
  const onScale = (u, key) => {
    if (key !== "x" || !full) return;
    clearTimeout(zoomTimer);
    zoomTimer = setTimeout(async () => {  // full resolution for the zoomed range
      const { min, max } = u.scales.x;
      if (min === null || max === null) return;
      u.setData(await fetchSeries(min, max), false);
      const box = document.getElementById("plot");
      box.dataset.points = String(u.data[0].length);
      box.dataset.range = `${min.toFixed(3)},${max.toFixed(3)}`;
    }, 150);
  };
  const onCursor = (u) => {
    if (playing || !anim || u.cursor.idx === null || u.cursor.idx === undefined) return;
    const t = u.data[0][u.cursor.idx];
    setFrame(Math.max(0, Math.min(anim.t.length - 1, Math.round((t - anim.t[0]) * anim.fps))), false);
  };
  const rebuild = async () => {
    const box = document.getElementById("plot");
    if (plot) { plot.destroy(); plot = null; }
    if (!chosen.size) return;
    const info = [...chosen].map((n) => signals.find((s) => s.name === n) || { name: n, unit: "" });
    const units = [...new Set(info.map((s) => s.unit))];
    full = await fetchSeries();
    plot = new uPlot(plotOptions(box.clientWidth || 900, info.map((s) => ({ label: s.name, unit: s.unit })), units,
                                 { draw: [cursorLine], setScale: [onScale], setCursor: [onCursor] }), full, box);
    box.dataset.points = String(full[0].length);
    box.dataset.series = String(chosen.size);
  };
  document.getElementById("reset-zoom").addEventListener("click", () => {
    if (plot && full) plot.setData(full, true);
  });
  const pan = (dir) => {  // half a view width, kept inside the run
    if (!plot || !full) return;
    const { min, max } = plot.scales.x;
    const t0 = full[0][0], t1 = full[0][full[0].length - 1], w = max - min;
    const lo = Math.max(t0, Math.min(t1 - w, min + dir * w / 2));
    plot.setScale("x", { min: lo, max: lo + w });
  };
  document.getElementById("pan-left").addEventListener("click", () => pan(-1));
  document.getElementById("pan-right").addEventListener("click", () => pan(1));

  const canvas = document.getElementById("tank");
  const slider = document.getElementById("time");
  const setFrame = (i, fromPlayer) => {
    animIdx = i;
    slider.value = String(i);
    canvas.dataset.frame = String(i);
    drawTank(canvas, anim.tank, anim.theta_rad[i], anim.offset_m[i], anim.surface ? anim.surface[i] : null);
    canvas.dataset.surface = anim.surface ? "recorded" : "plane";
    document.getElementById("anim-t").textContent = anim.t[i].toFixed(2);
    document.getElementById("anim-theta").textContent = (anim.theta_rad[i] * 180 / Math.PI).toFixed(1);
    if (plot) plot.redraw(false);
    if (!fromPlayer && playing) playing = false;
  };
  slider.addEventListener("input", () => { playing = false; setFrame(Number(slider.value), false); });
  const playBtn = document.getElementById("play");
  playBtn.addEventListener("click", () => {
    if (!anim) return;
    playing = !playing;
    playBtn.textContent = playing ? "Pause" : "Play";
    if (!playing) return;
    if (animIdx >= anim.t.length - 1) animIdx = 0;
    let last = performance.now();
    const step = (now) => {
      if (!playing) return;
      const adv = Math.floor((now - last) / 1000 * anim.fps);  // real time
      if (adv > 0) {
        last += adv * 1000 / anim.fps;
        const i = Math.min(anim.t.length - 1, animIdx + adv);
        setFrame(i, true);
        if (i >= anim.t.length - 1) { playing = false; playBtn.textContent = "Play"; return; }
      }
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  });

  api(`/api/runs/${encodeURIComponent(ref)}`).then(async (r) => {
    document.title = `${r.name} · slosh-cosim`;
    document.getElementById("title").textContent = `${r.name} (${ref})`;
    document.getElementById("status").textContent =
      `${r.status}${r.message ? ": " + r.message : ""} · ${fmt(r.simulated_time_s)} s simulated in ${fmt(r.wall_time_s)} s`;
    const mt = document.querySelector("#metrics tbody");
    for (const [k, v] of Object.entries(r.metrics)) mt.append(el("tr", {}, el("td", { text: k }), el("td", { class: "num", text: fmt(v) })));
    const et = document.querySelector("#expect tbody");
    for (const e of r.expectations) {
      et.append(el("tr", {}, el("td", { text: e.metric }), el("td", { text: e.message }),
        el("td", { class: e.passed ? "pass" : "fail", text: e.passed ? "ok" : "FAIL" })));
    }
    const files = document.getElementById("files");
    for (const f of r.files) {
      files.append(el("li", {}, el("a", { href: `/api/runs/${encodeURIComponent(ref)}/files/${f.name}`, download: f.name, text: f.name }),
        ` (${(f.bytes / 1024).toFixed(0)} KiB)`));
    }
    document.getElementById("scenario-yaml").textContent = r.scenario_yaml;
    signals = r.signals.filter((s) => s.name !== "time_s");
    for (const n of DEFAULT_SIGNALS) if (signals.some((s) => s.name === n)) chosen.add(n);
    if (!chosen.size && signals.length) chosen.add(signals[0].name);
    fillSignalPicker(document.getElementById("signals"), document.getElementById("filter"), signals, chosen, rebuild);
    await rebuild();
    try {
      anim = await api(`/api/runs/${encodeURIComponent(ref)}/animation`);
      slider.max = String(anim.t.length - 1);
      setFrame(0, false);
    } catch (e) {
      canvas.dataset.error = e.message;
    }
    document.body.dataset.loaded = "1";
  }).catch((e) => {
    document.getElementById("status").textContent = e.message;
    document.body.dataset.loaded = "error";
  });
}

// ---------------------------------------------------------------------------------------
// compare page

function comparePage() {
  const refs = (new URLSearchParams(window.location.search).get("runs") || "").split(",").filter(Boolean);
  const chosen = new Set();
  let plot = null, runs = [];

  const rebuild = async () => {
    const box = document.getElementById("plot");
    if (plot) { plot.destroy(); plot = null; }
    if (!chosen.size || !runs.length) return;
    const names = [...chosen];
    const tables = await Promise.all(runs.map((r) => fetchSignals(r.ref, names)));
    const data = uPlot.join(tables);
    const series = [];
    runs.forEach((r) => names.forEach((n) => {
      const unit = (r.signals.find((s) => s.name === n) || {}).unit || "";
      series.push({ label: `${r.ref}: ${n}`, unit });
    }));
    const units = [...new Set(series.map((s) => s.unit))];
    plot = new uPlot(plotOptions(box.clientWidth || 900, series, units), data, box);
    box.dataset.series = String(series.length);
  };

  Promise.all(refs.map((ref) => api(`/api/runs/${encodeURIComponent(ref)}`))).then(async (all) => {
    runs = all;
    document.getElementById("runs").textContent = all.map((r) => `${r.ref} (${r.name}, ${r.status})`).join(" vs ");
    const thead = document.querySelector("#metrics thead");
    const head = el("tr", {}, el("th", { text: "metric" }));
    all.forEach((r, i) => {
      head.append(el("th", { text: r.ref }));
      if (i > 0) head.append(el("th", { text: `Δ vs ${all[0].ref}` }));
    });
    thead.append(head);
    const inAll = (k) => all.every((r) => r.metrics[k] !== undefined && r.metrics[k] !== null);
    const union = [...new Set(all.flatMap((r) => Object.keys(r.metrics)))].sort();
    const keys = union.filter(inAll).concat(union.filter((k) => !inAll(k)));  // comparable ones first
    const tbody = document.querySelector("#metrics tbody");
    for (const k of keys) {
      const tr = el("tr", { "data-metric": k }, el("td", { text: k }));
      const base = all[0].metrics[k];
      all.forEach((r, i) => {
        const v = r.metrics[k];
        tr.append(el("td", { class: "num", text: fmt(v) }));
        if (i > 0) {
          let d = "";
          if (typeof v === "number" && typeof base === "number") {
            d = fmt(v - base) + (base !== 0 ? ` (${(100 * (v - base) / Math.abs(base)).toFixed(1)} %)` : "");
          }
          tr.append(el("td", { class: "num diff", text: d }));
        }
      });
      tbody.append(tr);
    }
    const common = all[0].signals.filter((s) => s.name !== "time_s" && all.every((r) => r.signals.some((t) => t.name === s.name)));
    for (const n of DEFAULT_SIGNALS) if (common.some((s) => s.name === n)) { chosen.add(n); break; }
    fillSignalPicker(document.getElementById("signals"), document.getElementById("filter"), common, chosen, rebuild);
    await rebuild();
    document.body.dataset.loaded = "1";
  }).catch((e) => {
    document.getElementById("runs").textContent = e.message;
    document.body.dataset.loaded = "error";
  });
}

// ---------------------------------------------------------------------------------------
// sweeps

function sweepsPage() {
  api("/api/sweeps").then((r) => {
    const tbody = document.querySelector("#sweeps tbody");
    for (const s of r.sweeps) {
      tbody.append(el("tr", {}, el("td", {}, el("a", { href: `/sweep/${encodeURIComponent(s.name)}`, text: s.name })),
        el("td", { class: "num", text: fmt(s.cases) })));
    }
    document.body.dataset.loaded = "1";
  });
}

function sweepPage() {
  const name = decodeURIComponent(window.location.pathname.split("/").pop());
  api(`/api/sweeps/${encodeURIComponent(name)}`).then((r) => {
    document.getElementById("title").textContent = `Sweep ${r.name}`;
    if (r.plot) {
      const img = document.getElementById("sweep-plot");
      img.src = `/api/sweeps/${encodeURIComponent(name)}/plot`;
      img.hidden = false;
    }
    // the run link, the case and its overrides (dotted paths), status, then every metric
    const skip = new Set(["run", "hash", "ran", "case", "status", "error"]);
    const keys = [...new Set(r.rows.flatMap((row) => Object.keys(row)))].filter((k) => !skip.has(k));
    const cols = ["case", ...keys.filter((k) => k.includes(".")), "status", "error", ...keys.filter((k) => !k.includes("."))];
    document.querySelector("#rows thead").append(el("tr", {}, el("th", { text: "run" }), ...cols.map((c) => el("th", { text: c }))));
    const tbody = document.querySelector("#rows tbody");
    for (const row of r.rows) {
      tbody.append(el("tr", {}, el("td", {}, row.run ? el("a", { href: `/run/${encodeURIComponent(row.run)}`, class: "case", text: "open" }) : ""),
        ...cols.map((c) => el("td", { class: typeof row[c] === "number" ? "num" : "", text: fmt(row[c]) }))));
    }
    document.body.dataset.loaded = "1";
  });
}

// ---------------------------------------------------------------------------------------

const PAGES = { jobs: jobsPage, run: runPage, compare: comparePage, sweeps: sweepsPage, sweep: sweepPage };
document.addEventListener("DOMContentLoaded", () => {
  const name = document.body.dataset.page;
  const page = PAGES[name];
  if (page) page();
  if (name !== "jobs" && page) connectEvents({});  // the live indicator on every page
});
