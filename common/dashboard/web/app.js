// The live dashboard of derivlab-monitor: GET /api/state once, then /api/events (Server-Sent
// Events). Every string from the server reaches the page through textContent, never as HTML.
"use strict";
(() => {
  const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
                  "#7f7f7f", "#bcbd22", "#17becf"];
  const $ = (id) => document.getElementById(id);
  const groups = new Map();   // "channel/j" -> {channel, deriv, ids: [], plot, err, el}
  const series = new Map();   // variant id -> {channel, deriv, ring}
  const truth = new Map();    // channel -> ring of d[] rows
  const plotted = {};         // variant id -> points received for its plot (cumulative)
  const kMaxPoints = 12000, kDrawHz = 10;
  let bucketS = 0.02, points = 500, dirty = false, frames = 0;
  let variantRows = [], serviceRows = [];

  // A ring of the last `points` buckets, indexed by bucket number k.
  function Ring() { return { k: new Float64Array(points + 64).fill(NaN), v: new Array(points + 64).fill(null), top: -Infinity }; }
  function put(ring, k, v) {
    const i = ((k % ring.k.length) + ring.k.length) % ring.k.length;
    ring.k[i] = k; ring.v[i] = v;
    if (k > ring.top) ring.top = k;
  }
  function get(ring, k) {
    const i = ((k % ring.k.length) + ring.k.length) % ring.k.length;
    return ring.k[i] === k ? ring.v[i] : null;
  }

  function addSeries(s) {
    if (!s) return;
    if (s.bucket_s) { bucketS = s.bucket_s; points = Math.round(s.window_s / s.bucket_s); $("window-note").textContent = `(last ${s.window_s} s)`; }
    for (const [ch, t] of Object.entries(s.truth || {})) {
      if (!truth.has(ch)) truth.set(ch, Ring());
      const r = truth.get(ch);
      t.k.forEach((k, i) => put(r, k, t.d[i]));
      if (t.k.length) dirty = true;
    }
    for (const [id, v] of Object.entries(s.variants || {})) {
      let e = series.get(id);
      if (!e || e.channel !== v.channel || e.deriv !== v.deriv) {
        e = { channel: v.channel, deriv: v.deriv, val: Ring(), err: Ring() };
        series.set(id, e);
        placeInGroup(id, e);
      }
      v.k.forEach((k, i) => { put(e.val, k, v.v[i]); put(e.err, k, v.e[i]); });
      plotted[id] = (plotted[id] || 0) + v.k.length;
      if (v.k.length) dirty = true;
    }
  }

  function placeInGroup(id, e) {
    for (const g of groups.values()) {
      const i = g.ids.indexOf(id);
      if (i >= 0 && (g.channel !== e.channel || g.deriv !== e.deriv)) { g.ids.splice(i, 1); rebuild(g); }
    }
    const key = `${e.channel}/${e.deriv}`;
    let g = groups.get(key);
    if (!g) {
      const el = document.createElement("div");
      el.className = "group";
      const h = document.createElement("h3");
      h.textContent = `channel ${e.channel}, derivative ${e.deriv}: truth and estimates; error (estimate − truth of the same sample)`;
      el.appendChild(h);
      $("plots").appendChild(el);
      g = { channel: e.channel, deriv: e.deriv, ids: [], el, plot: null, err: null };
      groups.set(key, g);
    }
    if (!g.ids.includes(id)) { g.ids.push(id); rebuild(g); }
  }

  function plotOpts(title, labels, withTruth) {
    const width = Math.max(320, Math.min(900, (document.body.clientWidth - 60) / 2));
    const s = [{ label: "t (s)" }];
    if (withTruth) s.push({ label: "truth", stroke: "#000", width: 2 });
    labels.forEach((id, i) => s.push({ label: id, stroke: COLORS[i % COLORS.length], width: 1, spanGaps: true }));
    return { title, width, height: 260, series: s, scales: { x: { time: false } },
             legend: { show: labels.length <= 16 }, cursor: { drag: { x: false, y: false } } };
  }

  function rebuild(g) {
    if (g.plot) { g.plot.destroy(); g.err.destroy(); }
    const n = g.ids.length;
    g.plot = new uPlot(plotOpts("estimates", g.ids, true), [[], [], ...g.ids.map(() => [])], g.el);
    g.err = new uPlot(plotOpts("error", g.ids, false), [[], ...g.ids.map(() => [])], g.el);
    g.n = n;
    dirty = true;
  }

  function draw() {
    for (const g of groups.values()) {
      let top = -Infinity;
      for (const id of g.ids) top = Math.max(top, series.get(id).val.top);
      const tr = truth.get(g.channel);
      if (tr) top = Math.max(top, tr.top);
      if (!isFinite(top)) continue;
      // Many variants: every stride-th bucket, so that a plot draws at most kMaxPoints points
      // (the canvas's raster work, not the arrays, limits the frame rate).
      const stride = Math.max(1, Math.ceil(((g.ids.length + 1) * points) / kMaxPoints));
      const from = Math.floor((top - points + 1) / stride) * stride;
      const n = Math.floor((top - from) / stride) + 1;
      const xs = new Array(n), tv = new Array(n);
      for (let i = 0; i < n; ++i) {
        const k = from + i * stride;
        xs[i] = k * bucketS;
        const row = tr ? get(tr, k) : null;
        tv[i] = row && row[g.deriv] != null ? row[g.deriv] : null;
      }
      const vals = [], errs = [];
      for (const id of g.ids) {
        const e = series.get(id), a = new Array(n), b = new Array(n);
        for (let i = 0; i < n; ++i) { a[i] = get(e.val, from + i * stride); b[i] = get(e.err, from + i * stride); }
        vals.push(a); errs.push(b);
      }
      g.plot.setData([xs, tv, ...vals]);
      g.err.setData([xs, ...errs]);
    }
  }

  // Redrawn at most kDrawHz times a second: the events come at 12.5 Hz, and a redraw less often
  // leaves the browser time for its other frames.
  let lastDraw = 0;
  function frame(now) {
    frames++;
    if (dirty && now - lastDraw >= 1000 / kDrawHz) { dirty = false; lastDraw = now; draw(); }
    requestAnimationFrame(frame);
  }

  // Tables: built from text nodes only.
  function cell(tr, text, cls) {
    const td = document.createElement("td");
    td.textContent = text == null ? "" : String(text);
    if (cls) td.className = cls;
    tr.appendChild(td);
    return td;
  }
  const ms = (s) => (s == null || !isFinite(s) ? "–" : (s * 1e3).toFixed(2));
  const num = (x, d = 4) => (x == null || !isFinite(x) ? "–" : Number(x).toPrecision(d));

  function renderVariants(rows) {
    variantRows = rows;
    const body = document.querySelector("#variants tbody");
    body.replaceChildren();
    const ids = $("variant-ids");
    ids.replaceChildren();
    for (const v of rows) {
      const tr = document.createElement("tr");
      tr.dataset.variant = v.id;
      cell(tr, v.id, "id");
      cell(tr, v.estimator || "");
      cell(tr, `${v.family} j=${v.deriv}${v.params ? " " + v.params : ""}`);
      cell(tr, v.order, "order");
      cell(tr, v.window_s);
      cell(tr, ms(v.delay_predicted_s), "delay-predicted");
      cell(tr, ms(v.delay_measured_s), "delay-measured");
      cell(tr, num(v.noise_std_predicted));
      cell(tr, num(v.noise_std_measured));
      cell(tr, num(v.rmse));
      cell(tr, v.deadline_misses);
      cell(tr, v.sequence_gaps);
      cell(tr, `${ms(v.latency_p50_s)} / ${ms(v.latency_p99_s)}`);
      cell(tr, v.liveliness, "state-" + String(v.liveliness).replace(/[^A-Za-z]/g, ""));
      const segs = (v.segments || []).map((s, i) =>
        `#${i + 1} ${s.family} M=${s.order} T=${s.window_s}: delay ${ms(s.delay_predicted_s)}/${ms(s.delay_measured_s)} ms, RMSE ${num(s.rmse)}`);
      cell(tr, segs.join(" · "), "segments");
      body.appendChild(tr);
      const o = document.createElement("option");
      o.value = v.id;
      ids.appendChild(o);
    }
  }

  function renderServices(rows) {
    serviceRows = rows;
    const body = document.querySelector("#services tbody");
    body.replaceChildren();
    for (const h of rows) {
      const tr = document.createElement("tr");
      const rejected = ["rejected_non_finite", "rejected_duplicate", "rejected_out_of_order", "rejected_other",
                        "rejected_bad_time", "rejected_out_of_range", "rejected_unknown_id"]
        .reduce((a, k) => a + (h[k] || 0), 0);
      cell(tr, h.service); cell(tr, h.kind); cell(tr, h.state, "state-" + String(h.state).replace(/[^A-Za-z]/g, ""));
      cell(tr, num(h.uptime_s, 3)); cell(tr, h.samples_in); cell(tr, h.samples_out); cell(tr, rejected);
      cell(tr, h.gaps); cell(tr, h.deadline_missed); cell(tr, h.liveliness_lost); cell(tr, h.version);
      body.appendChild(tr);
    }
  }

  // The newest truth row of a channel (d[0], d[1], ...), or null.
  function newestTruth(ch) {
    const r = truth.get(ch);
    return r && isFinite(r.top) ? get(r, r.top) : null;
  }

  function renderPendulum(p) {
    if (p) {
      if (p.phase) $("phase").textContent = p.phase;
      const faults = $("faults");
      faults.replaceChildren();
      for (const f of p.faults || []) {
        const h = document.createElement("h3");
        h.textContent = `fault report from ${f.source} (#${f.seq}): ${f.kind}` +
          (f.estimate != null ? `, estimate ${num(f.estimate)}` : "") +
          (f.decision_t_s != null ? ` at t = ${num(f.decision_t_s)} s` : "");
        const t = document.createElement("table");
        const head = document.createElement("tr");
        for (const c of ["residual", "mean", "variance", "predicted variance", "ratio"]) {
          const th = document.createElement("th"); th.textContent = c; head.appendChild(th);
        }
        t.appendChild(head);
        for (const r of f.residuals || []) {
          const tr = document.createElement("tr");
          cell(tr, r.name); cell(tr, num(r.mean)); cell(tr, num(r.var)); cell(tr, num(r.var_predicted));
          cell(tr, r.var != null && r.var_predicted ? num(r.var / r.var_predicted, 3) : "–");
          t.appendChild(tr);
        }
        faults.append(h, t);
      }
      const ol = $("events");
      ol.replaceChildren();
      for (const e of (p.events || []).slice(-12)) {
        const li = document.createElement("li");
        li.textContent = `${e.source}: ${e.text}`;
        ol.appendChild(li);
      }
      if (p.phase || (p.faults || []).length || (p.events || []).length) $("pendulum").hidden = false;
    }
    const phi = newestTruth("phi"), x = newestTruth("x");
    if (phi || x) $("pendulum").hidden = false;
    if (phi && phi[0] != null) $("angle").textContent = `${phi[0].toFixed(3)} rad (${(phi[0] * 180 / Math.PI).toFixed(1)}°)`;
    if (x && x[0] != null) $("cart").textContent = `${x[0].toFixed(3)} m`;
  }

  function apply(msg) {
    if (msg.monitor) $("monitor-name").textContent = msg.monitor;
    if (msg.uptime_s != null) $("uptime").textContent = `up ${msg.uptime_s.toFixed(1)} s`;
    if (msg.series) addSeries(msg.series);
    if (msg.variants) renderVariants(msg.variants);
    if (msg.services) renderServices(msg.services);
    renderPendulum(msg.pendulum);
  }

  // The control token: from the address (#token=...), kept for this tab.
  const form = $("control");
  const fromHash = new URLSearchParams(location.hash.slice(1)).get("token");
  if (fromHash) sessionStorage.setItem("derivlab-token", fromHash);
  form.token.value = sessionStorage.getItem("derivlab-token") || "";

  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    const reply = $("control-reply");
    const body = {};
    for (const name of ["id", "estimator", "channel", "family", "at"]) {
      const v = form[name].value.trim();
      if (v !== "") body[name] = v;
    }
    for (const name of ["deriv", "order", "window_s"]) {
      const v = form[name].value.trim();
      if (v !== "") body[name] = isFinite(Number(v)) ? Number(v) : v;  // the server names a bad value
    }
    const action = form.action.value;
    if (action !== "change") body[action] = true;
    sessionStorage.setItem("derivlab-token", form.token.value.trim());
    reply.className = "reply";
    reply.textContent = "sent, waiting for the estimator…";
    try {
      const res = await fetch("api/variants", {
        method: "POST",
        headers: { "Content-Type": "application/json", "X-Derivlab-Token": form.token.value.trim() },
        body: JSON.stringify(body),
      });
      const answer = await res.json().catch(() => ({ ok: false, message: `HTTP ${res.status}` }));
      reply.className = "reply " + (answer.ok ? "ok" : "bad");
      reply.textContent = (answer.ok ? "" : `refused (HTTP ${res.status}): `) + answer.message;
    } catch (e) {
      reply.className = "reply bad";
      reply.textContent = "no answer from the monitor: " + e;
    }
  });

  function connect() {
    const es = new EventSource("api/events");
    es.onopen = () => { $("conn").textContent = "live"; $("conn").className = "conn ok"; };
    es.onmessage = (ev) => apply(JSON.parse(ev.data));
    es.onerror = () => { $("conn").textContent = "disconnected (retrying)"; $("conn").className = "conn bad"; };
  }

  // For tests and benchmarks: what is plotted and how many frames were drawn.
  window.derivlabDashboard = {
    plotted: () => ({ ...plotted }),
    frames: () => frames,
    variants: () => variantRows.map((v) => ({ id: v.id, order: v.order, delay_predicted_s: v.delay_predicted_s })),
    services: () => serviceRows.map((s) => s.service),
  };

  // The stream first, then the history: no point falls between the two (a point that comes in
  // both lands in the same bucket).
  connect();
  fetch("api/state").then((r) => r.json()).then((s) => {
    if (variantRows.length) delete s.variants;  // an event already brought a newer table
    if (serviceRows.length) delete s.services;
    apply(s);
  }).catch((e) => { $("conn").textContent = "cannot read the state: " + e; $("conn").className = "conn bad"; });
  requestAnimationFrame(frame);
})();
