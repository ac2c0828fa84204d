// drill_env console: the page. One WebSocket to the server; strip charts drawn with uPlot (shipped, MIT).
// Messages from the server: hello (choices, recent rows), frame (new rows as columns, one part per chart
// generation, with the state), state, and errors inside the state. Commands go back as {cmd: ..., id: n}.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const C = { set: "#757575", naive: "#ef6c00", corr: "#1565c0", truth: "#111111", est: "#1565c0",
              raw: "#ffb74d", surf: "#ef6c00", bit: "#2e7d32", eps: "#6d4c41" };
  // chart -> series [frame key, label (simulator), label (log) or null to hide in a log, colour, dashed]
  // chart -> series [frame key, label (simulator), label (log) or null to hide in a log, colour, dashed];
  // drawn in this order, so the truth lies underneath and the setpoint on top
  const CHARTS = [
    { id: "wob", title: "WOB [kN]", series: [
      ["wob_true_kn", "true (downhole)", null, C.truth],
      ["wob_surface_naive_kn", "surface (naive)", "surface (log)", C.naive],
      ["wob_corrected_kn", "corrected (eqs. 3–9)", null, C.corr],
      ["wob_setpoint_kn", "setpoint", null, C.set, true]] },
    { id: "rpm", title: "Rotary speed [rpm]", series: [
      ["bit_speed_mean_rpm", "bit (mean)", null, C.bit],
      ["topdrive_rpm", "surface", "surface (log)", C.surf],
      ["rpm_setpoint", "setpoint", null, C.set, true]] },
    { id: "torque", title: "Surface torque [kN·m]", series: [
      ["surface_torque_true_knm", "true (mean)", null, C.truth],
      ["surface_torque_knm", "sensed", "log", C.surf]] },
    { id: "hookload", title: "Hook load [kN]", series: [["hookload_kn", "sensed", "log", C.surf]] },
    { id: "rop", title: "ROP [m/h]", band: true, series: [
      ["rop_measured_m_per_h", "raw (measured)", "log ROP", C.raw],
      ["rop_true_m_per_h", "true", null, C.truth],
      ["rop_est_m_per_h", "estimate ± 2σ", "estimate ± 2σ", C.est]] },
    { id: "depth", title: "Depth [m]", series: [
      ["bit_depth_true_m", "true (bit)", "hole depth (log)", C.truth],
      ["md_measured_m", "measured", "measured", C.naive],
      ["md_corrected_m", "corrected (eq. 24)", "corrected", C.corr]] },
    { id: "deptherr", title: "Depth error [m]", series: [
      ["md_error_uncorrected_m", "measured − true", null, C.naive],
      ["md_error_corrected_m", "corrected − true", null, C.corr]] },
    { id: "ssi", title: "Stick-slip index [-]", series: [["stick_slip_index", "SSI", null, C.truth]] },
    { id: "eps", title: "Rock at the bit: ε [MPa]", series: [["rock_energy_mpa", "ε", null, C.eps]] },
  ];
  const READOUTS = [
    ["wob_setpoint_kn", "WOB set", "kN", 1], ["wob_true_kn", "WOB true", "kN", 1],
    ["wob_surface_naive_kn", "WOB surface", "kN", 1], ["rpm_setpoint", "RPM set", "rpm", 0],
    ["topdrive_rpm", "RPM surface", "rpm", 0], ["bit_speed_mean_rpm", "RPM bit", "rpm", 0],
    ["surface_torque_knm", "torque", "kN·m", 2], ["hookload_kn", "hook load", "kN", 0],
    ["rop_true_m_per_h", "ROP true", "m/h", 1], ["rop_est_m_per_h", "ROP est.", "m/h", 1],
    ["rop_est_std_m_per_h", "ROP σ", "m/h", 1], ["md_measured_m", "MD measured", "m", 2],
    ["md_corrected_m", "MD corrected", "m", 2], ["bit_depth_true_m", "bit depth", "m", 2],
    ["stick_slip_index", "SSI", "-", 2],
  ];
  let ws = null, gen = null, kind = null, lastState = null, dirty = false, stateDirty = false, cmdId = 0;
  let reconnectMs = 500;
  let keys = [], data = {}, charts = [], windowS = 600, dragging = null;
  const sent = new Map();             // command id -> {t0, ackStep, effect}
  const stats = { frames: 0, draws: 0, ackMs: [], effectMs: [], drawTimes: [], fps: 0, bytes: 0 };
  window.consoleStats = stats;
  window.consoleData = data;
  window.consoleCharts = () => charts.map((c) => ({ id: c.def.id, u: c.u }));  // for tests and screenshots

  // ------------------------------------------------------------------ charts
  function chartWidth() {
    const el = document.querySelector(".chart");
    return Math.max(300, (el ? el.clientWidth : 420) - 10);
  }
  function buildCharts() {
    const box = $("charts");
    charts.forEach((c) => c.u.destroy());
    charts = [];
    box.innerHTML = "";
    for (const def of CHARTS) {
      const div = document.createElement("div");
      div.className = "chart";
      div.id = "chart-" + def.id;
      box.appendChild(div);
      const series = [{ label: "t [s]", value: (u, v) => (v == null ? "–" : v.toFixed(0)) }];
      const used = [];
      for (const [key, simLabel, logLabel, colour, dash] of def.series) {
        const label = kind === "log" ? logLabel : simLabel;
        if (label == null) continue;
        used.push(key);
        series.push({ label, stroke: colour, width: key.startsWith("rop_est") ? 2 : 1.25,
                      dash: dash ? [6, 4] : undefined, spanGaps: false, points: { show: false },
                      value: (u, v) => (v == null ? "–" : v.toFixed(Math.abs(v) < 10 ? 2 : 1)) });
      }
      const opts = { title: def.title, width: chartWidth(), height: 190, series,
                     scales: { x: { time: false } }, legend: { live: true },
                     axes: [{ label: kind === "log" ? "time in the log [s]" : "time [s]", size: 34, labelSize: 14 },
                            { size: axisSize }],
                     cursor: { y: false, drag: { x: false, y: false }, sync: { key: "drill_env" } } };  // one time cursor on all
      if (def.band) {  // the observer's ±2σ band: two more series, filled between and left out of the legend
        series.push({ label: "+2σ", stroke: "rgba(21,101,192,0.25)", width: 1, points: { show: false } });
        series.push({ label: "−2σ", stroke: "rgba(21,101,192,0.25)", width: 1, points: { show: false } });
        const n = series.length;
        opts.bands = [{ series: [n - 2, n - 1], fill: "rgba(21,101,192,0.15)" }];
      }
      const u = new uPlot(opts, emptyData(series.length), div);
      if (def.band) {
        const rows = u.root.querySelectorAll(".u-legend .u-series");
        rows.forEach((r, i) => { if (i >= series.length - 2) r.style.display = "none"; });
      }
      charts.push({ def, u, used });
    }
    dirty = true;
  }
  function axisSize(u, values) {  // room for the longest tick label (depths of 4,000 m and more)
    const n = values ? Math.max(0, ...values.map((v) => String(v).length)) : 4;
    return Math.max(50, 22 + 8 * n);  // tick (10) + gap (5) + the text at ~8 px a character
  }
  function emptyData(n) { return Array.from({ length: n }, () => []); }
  function chartData(c) {
    const t = data.time_s || [];
    const out = [t];
    for (const k of c.used) out.push(data[k] || []);
    if (c.def.band) {
      const m = data.rop_est_m_per_h || [], s = data.rop_est_std_m_per_h || [];
      out.push(m.map((v, i) => (v == null || s[i] == null ? null : v + 2 * s[i])));
      out.push(m.map((v, i) => (v == null || s[i] == null ? null : v - 2 * s[i])));
    }
    return out;
  }
  function draw() {
    requestAnimationFrame(draw);
    if (stateDirty) { stateDirty = false; showState(lastState); }  // one paint per animation frame, at most
    if (!dirty) return;
    dirty = false;
    const t0 = performance.now();
    for (const c of charts) c.u.setData(chartData(c));
    showReadouts();
    const now = performance.now();
    stats.draws++;
    stats.drawTimes.push(now);
    while (stats.drawTimes.length && now - stats.drawTimes[0] > 2000) stats.drawTimes.shift();
    stats.fps = stats.drawTimes.length / 2;
    if (now - (stats.shownAt || 0) > 500) { put("fps", stats.fps.toFixed(0)); stats.shownAt = now; }
    queueMicrotask(() => { stats.lastDrawMs = performance.now() - t0; });  // after uPlot's own (queued first)
    for (const [id, p] of sent) {
      if (p.effect) { stats.effectMs.push(now - p.t0); sent.delete(id); }
    }
  }
  window.addEventListener("resize", () => { const w = chartWidth(); charts.forEach((c) => c.u.setSize({ width: w, height: 190 })); });

  // ------------------------------------------------------------------ data
  function clearData() { for (const k of keys) data[k] = []; dirty = true; }
  function append(cols) {
    for (const k of keys) { const v = cols[k]; if (v) Array.prototype.push.apply(data[k], v); }
    const t = data.time_s;
    if (!t.length) return;
    const tmin = t[t.length - 1] - windowS;
    let i = 0;
    while (i < t.length && t[i] < tmin) i++;
    if (i > 0) for (const k of keys) data[k].splice(0, i);
    dirty = true;
  }
  function applyParts(parts) {
    for (const p of parts) {
      if (p.gen !== gen) { gen = p.gen; clearData(); }
      append(p.cols);
    }
  }

  // ------------------------------------------------------------------ state -> page
  function fmt(v, d) { return v == null ? "–" : Number(v).toFixed(d); }
  function setOptions(sel, values, label) {
    sel.innerHTML = "";
    for (const v of values) {
      const o = document.createElement("option");
      o.value = String(v); o.textContent = label ? label(v) : String(v);
      sel.appendChild(o);
    }
  }
  const shown = {};  // what the page shows now: write the DOM only where it changes (each write costs a paint)
  function put(id, text) { if (shown[id] !== text) { shown[id] = text; $(id).textContent = text; } }
  function onState(st) {  // at arrival: the latency probes; the page itself is updated at the next animation frame
    lastState = st;
    stateDirty = true;
    if (st.source !== kind) { kind = st.source; buildCharts(); }
    // the state right after a command carries its id (ack) and the step count then (ack_step)
    for (const [id, p] of sent) {
      if (p.ackStep == null && st.ack >= id) {
        p.ackStep = st.ack === id ? st.ack_step : -1;
        stats.ackMs.push(performance.now() - p.t0);
        if (p.ackStep < 0 || !p.track) sent.delete(id);
      } else if (p.ackStep != null && st.step > p.ackStep) {
        p.effect = true;  // rows stepped with the command applied are now on their way to the charts
      }
    }
  }
  function showState(st) {
    put("step-count", String(st.step));
    put("episode", st.source === "log" ? "log" : `${st.episode} (${st.step_in_episode})`);
    put("sim-time", fmt(st.time_s, 0));
    put("layer", st.source === "log" ? "–" : st.layer);
    put("source", st.source === "log" ? "replay" : st.task);
    put("rate", fmt(st.steps_per_s, 0));
    put("clients", String(st.clients));
    put("busy", st.busy ? st.busy + " …" : "");
    $("busy").classList.toggle("hidden", !st.busy);
    put("run-toggle", st.paused ? "Run" : "Pause");
    const sel = (id, v) => { const el = $(id); if (document.activeElement !== el && el.value !== v) el.value = v; };
    sel("speed", String(st.speed));
    sel("task", st.task);
    sel("observer", st.observer);
    sel("seed", String(st.seed));
    if ($("pause-at-end").checked !== !!st.pause_at_end) $("pause-at-end").checked = !!st.pause_at_end;
    put("mode", st.source === "log" ? "log replay" : st.mode === "agent" ? "agent: " + st.agent : "manual");
    const modeClass = "mode " + (st.source === "log" ? "log" : st.mode);
    if ($("mode").className !== modeClass) $("mode").className = modeClass;
    const log = st.source === "log";
    for (const [id, key, range] of [["wob", "wob_kn", "wob_range_kn"], ["rpm", "rpm", "rpm_range"]]) {
      const el = $(id);
      if (el.min !== String(st[range][0])) el.min = String(st[range][0]);
      if (el.max !== String(st[range][1])) el.max = String(st[range][1]);
      if (dragging !== id && Number(el.value) !== st[key]) el.value = String(st[key]);
      put(id + "-out", fmt(dragging === id ? el.value : st[key], 0));
      if (el.disabled !== log) el.disabled = log;
    }
    for (const id of ["task", "agent", "agent-btn", "manual-btn", "reset-btn", "seed"]) if ($(id).disabled !== log) $(id).disabled = log;
    put("log-info", st.log ? `${st.log.summary}; row ${st.log.i} of ${st.log.n}` : "");
    put("message-text", st.error || "");
    $("message").classList.toggle("hidden", !st.error);
    const events = JSON.stringify(st.events);
    if (shown.events !== events) {
      shown.events = events;
      const ev = $("events");
      ev.innerHTML = "";
      for (const e of st.events.slice().reverse()) { const li = document.createElement("li"); li.textContent = e; ev.appendChild(li); }
    }
    const recent = stats.ackMs.slice(-20).sort((a, b) => a - b);
    if (recent.length) put("latency", recent[Math.floor(recent.length / 2)].toFixed(0));
  }
  function showReadouts() {
    const tb = $("readouts");
    const n = data.time_s ? data.time_s.length : 0;
    for (const [key, label, unit, d] of READOUTS) {
      let row = $("val-" + key);
      if (!row) {
        const tr = document.createElement("tr");
        tr.innerHTML = `<td>${label}</td><td class="v" id="val-${key}">–</td><td class="u">${unit}</td>`;
        tb.appendChild(tr);
        row = $("val-" + key);
      }
      const arr = data[key];
      put("val-" + key, n && arr && arr.length ? fmt(arr[arr.length - 1], d) : "–");
    }
  }

  // ------------------------------------------------------------------ server connection
  function send(msg, track) {
    if (!ws || ws.readyState !== WebSocket.OPEN) { showConn("not connected: the command was not sent"); return; }
    msg.id = ++cmdId;
    sent.set(msg.id, { t0: performance.now(), ackStep: null, effect: false, track: !!track });
    if (sent.size > 200) sent.delete(sent.keys().next().value);
    ws.send(JSON.stringify(msg));
  }
  function showConn(text) { const c = $("conn"); c.textContent = text; c.classList.toggle("hidden", !text); }
  function decodeFrame(buf) {  // uint32 header length, JSON header (padded to 8), float64 rows (NaN: missing)
    const n = new DataView(buf).getUint32(0, true);
    const msg = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
    const f64 = new Float64Array(buf, 4 + n);
    const K = keys.length;
    let at = 0;
    for (const part of msg.parts) {
      const cols = {};
      keys.forEach((k, j) => {
        const col = new Array(part.n);
        for (let i = 0; i < part.n; i++) { const v = f64[at + i * K + j]; col[i] = Number.isNaN(v) ? null : v; }
        cols[k] = col;
      });
      part.cols = cols;
      at += part.n * K;
    }
    return msg;
  }
  function onMessage(ev) {
    const binary = typeof ev.data !== "string";
    stats.bytes += binary ? ev.data.byteLength : ev.data.length;
    const msg = binary ? decodeFrame(ev.data) : JSON.parse(ev.data);
    if (msg.type === "hello") {
      keys = msg.fields.map((f) => f[0]);
      setOptions($("task"), msg.tasks);
      setOptions($("observer"), msg.observers);
      setOptions($("speed"), msg.speeds, (s) => (s === "max" ? "max" : "×" + s));
      const dl = $("agent-list"); dl.innerHTML = "";
      for (const a of msg.agents) { const o = document.createElement("option"); o.value = a; dl.appendChild(o); }
      const ds = $("dataset");
      setOptions(ds, ["", ...msg.datasets.map((d) => d.name)], (v) => (v ? "shipped: " + v : "shipped logs…"));
      ds.onchange = () => {
        const d = msg.datasets.find((x) => x.name === ds.value);
        if (d) { $("log-path").value = d.path; $("log-mapping").value = d.mapping; }
      };
      kind = msg.state.source;
      buildCharts();
      gen = msg.gen;
      clearData();
      append(msg.cols);
      onState(msg.state);
    } else if (msg.type === "frame") {
      stats.frames++;
      applyParts(msg.parts);
      onState(msg.state);
    } else if (msg.type === "state") {
      onState(msg.state);
    }
  }
  function connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    if (location.protocol === "file:") { showConn("open this page through drill-env console (http://127.0.0.1:PORT/)"); return; }
    ws = new WebSocket(`${proto}//${location.host}/ws`);
    ws.binaryType = "arraybuffer";
    ws.onopen = () => { showConn(""); reconnectMs = 500; };
    ws.onmessage = onMessage;
    ws.onclose = () => {
      showConn("connection to the console server lost: reconnecting … (is `drill-env console` still running?)");
      setTimeout(connect, reconnectMs);
      reconnectMs = Math.min(reconnectMs * 2, 5000);
    };
  }

  // ------------------------------------------------------------------ controls
  let lastSet = 0, setTimer = null;
  function sendSetpoints(final) {
    const now = performance.now();
    const go = () => { lastSet = performance.now(); send({ cmd: "set", wob_kn: Number($("wob").value), rpm: Number($("rpm").value) }, true); };
    clearTimeout(setTimer);
    if (final || now - lastSet > 40) go(); else setTimer = setTimeout(go, 40);
  }
  for (const id of ["wob", "rpm"]) {
    const el = $(id);
    el.addEventListener("input", () => { dragging = id; $(id + "-out").textContent = el.value; sendSetpoints(false); });
    el.addEventListener("change", () => { sendSetpoints(true); dragging = null; });
  }
  $("run-toggle").onclick = () => send({ cmd: lastState && lastState.paused ? "run" : "pause" });
  $("step-btn").onclick = () => send({ cmd: "step" });
  $("speed").onchange = () => send({ cmd: "speed", speed: $("speed").value });
  $("pause-at-end").onchange = () => send({ cmd: "pause_at_end", value: $("pause-at-end").checked });
  $("task").onchange = () => send({ cmd: "task", name: $("task").value });
  $("observer").onchange = () => send({ cmd: "observer", spec: $("observer").value });
  $("reset-btn").onclick = () => send({ cmd: "reset", seed: Number($("seed").value) });
  $("agent-btn").onclick = () => send({ cmd: "agent", spec: $("agent").value });
  $("manual-btn").onclick = () => send({ cmd: "manual" });
  $("replay-btn").onclick = () => send({ cmd: "replay", path: $("log-path").value, mapping: $("log-mapping").value });
  $("sim-btn").onclick = () => send({ cmd: "sim" });
  $("message-close").onclick = () => send({ cmd: "dismiss" });
  $("window").onchange = () => { windowS = Number($("window").value); dirty = true; };
  document.addEventListener("keydown", (e) => {
    const tag = (e.target.tagName || "").toLowerCase();
    if ((tag === "input" && e.target.type !== "range") || tag === "select" || tag === "textarea") return;
    const step = e.shiftKey ? 1 : 5;
    const nudge = (id, d) => { const el = $(id); el.value = String(Number(el.value) + d); $(id + "-out").textContent = el.value; sendSetpoints(true); };
    if (e.key === "ArrowUp") nudge("wob", step);
    else if (e.key === "ArrowDown") nudge("wob", -step);
    else if (e.key === "ArrowRight") nudge("rpm", step);
    else if (e.key === "ArrowLeft") nudge("rpm", -step);
    else if (e.key === " ") $("run-toggle").click();
    else if (e.key === "s") $("step-btn").click();
    else return;
    e.preventDefault();
  });
  requestAnimationFrame(draw);
  connect();
})();
