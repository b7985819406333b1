// The page of `cvtsim app`: the car's inputs as sliders and fields, and its
// run, shift curve, ratio sweep and optima as the server computes them (every
// figure from cvtsim's model; nothing is computed here but the drawing). A
// request of a kind overtaken by a newer one is aborted (and the server drops
// it, answering 409); a pinned design is drawn beside the current one.

const uPlot = window.uPlot;
const $ = (id) => document.getElementById(id);

const state = {
  vehicle: null,      // {builtin: NAME} or {text, file}
  sets: {},           // the inputs set on it, by name
  described: null,    // the server's description of the car
  client: Math.random().toString(36).slice(2),
  seq: {},            // the newest request number of each kind
  controllers: {},    // the fetch of each kind in flight
  run: null, sweep: null, optimum: null, cvt: null,
  pinned: null,       // {run, sweep, inputs, name}
  charts: {},
};

const PHASE_COLOURS = ["#e76f51", "#f4a261", "#2a9d8f", "#264653", "#8d99ae"];
const CURRENT = "#1d3557", PINNED = "#9aa5b1";

// -- requests ------------------------------------------------------------------

function showMessage(text, kind) {
  const el = $("message");
  el.textContent = text || "";
  el.className = text ? kind : "";
}

async function post(path, body, kind) {
  let signal;
  if (kind) {
    if (state.controllers[kind]) state.controllers[kind].abort();
    const controller = new AbortController();
    state.controllers[kind] = controller;
    signal = controller.signal;
    state.seq[kind] = (state.seq[kind] || 0) + 1;
    body = { ...body, seq: state.seq[kind], client: state.client };
  }
  let response;
  try {
    response = await fetch(path, { method: "POST", body: JSON.stringify(body), signal,
                                   headers: { "Content-Type": "application/json" } });
  } catch (error) {
    if (error.name === "AbortError") return null;  // overtaken here
    showMessage(`cvtsim app: the server does not answer (${error.message})`, "error");
    return null;
  }
  if (response.status === 409) return null;  // overtaken at the server
  const isJson = (response.headers.get("content-type") || "").includes("json");
  const data = isJson ? await response.json() : await response.text();
  if (!response.ok) {
    showMessage(`cvtsim: error: ${data.error || data}`, "error");
    return undefined;
  }
  return data;
}

function car() {
  return { vehicle: state.vehicle, set: state.sets };
}

// -- inputs ----------------------------------------------------------------------

function format(value) {
  return Number.isFinite(value) ? String(Number(value.toPrecision(6))) : String(value);
}

function inputRow(input) {
  const row = document.createElement("div");
  row.className = "input";
  row.dataset.name = input.name;
  const title = document.createElement("label");
  title.htmlFor = `input-${input.name}`;
  title.innerHTML = `<span>${input.name.replaceAll("_", " ")}</span>` +
    `<span class="symbol">${input.symbol}</span>`;
  title.title = `${input.location}: ${input.source}; allowed: ${input.allowed.words}`;
  const slider = document.createElement("input");
  slider.type = "range";
  slider.id = `input-${input.name}`;
  slider.min = input.slider.min;
  slider.max = input.slider.max;
  slider.step = input.slider.step;
  slider.value = input.value;
  const field = document.createElement("div");
  field.className = "field";
  const text = document.createElement("input");
  text.type = "text";
  text.id = `field-${input.name}`;
  text.value = format(input.value);
  text.title = "a number in the unit shown, or a value with its unit, e.g. '550 lb'";
  const unit = document.createElement("span");
  unit.className = "unit";
  unit.textContent = input.unit === "-" ? "" : input.unit;
  field.append(text, unit);
  row.append(title, slider, field);
  slider.addEventListener("input", () => {
    text.value = slider.value;
    setInput(input.name, Number(slider.value));
  });
  text.addEventListener("change", () => {
    const number = Number(text.value);
    setInput(input.name, text.value.trim() !== "" && Number.isFinite(number) ? number : text.value);
  });
  return row;
}

function choiceRow(choice) {
  const row = document.createElement("div");
  row.className = "input";
  const label = document.createElement("label");
  label.textContent = choice.name.replaceAll("_", " ");
  label.title = choice.source;
  const select = document.createElement("select");
  select.id = `input-${choice.name}`;
  for (const option of choice.options) select.add(new Option(option, option));
  select.value = choice.value;
  select.addEventListener("change", () => setInput(choice.name, select.value));
  row.append(label, select);
  return row;
}

function buildInputs(described) {
  state.described = described;
  $("vehicle-name").textContent = described.name;
  const main = $("inputs"), parts = $("parts");
  main.replaceChildren();
  parts.replaceChildren();
  for (const input of described.inputs) {
    (input.group === "parts" ? parts : main).append(inputRow(input));
  }
  for (const choice of described.choices) parts.append(choiceRow(choice));
  $("parts-title").hidden = !described.has_parts;
}

function showValues(values) {
  // The car's inputs as the server read them (a field's "550 lb" as kg).
  for (const input of state.described.inputs) {
    if (!(input.name in values)) continue;
    const slider = $(`input-${input.name}`), text = $(`field-${input.name}`);
    if (document.activeElement !== text) text.value = format(values[input.name]);
    if (document.activeElement !== slider) slider.value = values[input.name];
  }
}

function setInput(name, value) {
  state.sets[name] = value;
  update(name !== "gearbox_ratio");
}

// -- the summary ------------------------------------------------------------

const LIMITS = { governor: "governor-limited", resistance: "resistance-limited",
                 phase_boundary: "held at a phase boundary", none: "the car does not move" };

function speedText(v) {
  return v == null ? "-" : `${v.toFixed(3)} m/s`;
}

function showSummary(prefix, summary) {
  const t = summary.traversal_time;
  $(`${prefix}traversal-time`).textContent = t == null ? "-" : t.toFixed(4);
  const limit = LIMITS[summary.top_speed_limit] || summary.top_speed_limit;
  $(`${prefix}top-speed`).textContent = summary.top_speed_limit === "none" ? limit
    : `${speedText(summary.top_speed)}, ${limit}`;
  const first = summary.slips && summary.slips[0];
  $(`${prefix}slip`).textContent = summary.wheel_slip
    ? `yes: ${summary.slip_time.toFixed(4)} s` +
      (first ? `, first at ${first.start_time.toFixed(4)} s (${first.start_speed.toFixed(3)} m/s)` : "")
    : "no";
}

function showRun(run) {
  state.run = run;
  showSummary("", run.summary);
  const summary = run.summary;
  $("status").textContent = summary.status === "completed" ? ""
    : `status: ${summary.status}: ${summary.message}`;
  $("summary").dataset.ratio = String(summary.gearbox_ratio);
  showValues(run.inputs);
  showDifferences();
  drawRun();
  drawSweep();
}

function showOptimum(optimum) {
  state.optimum = optimum;
  const f = (x, d) => (x == null ? "-" : x.toFixed(d));
  $("opt-analytic").textContent = f(optimum.analytic_ratio, 4);
  $("opt-analytic-time").textContent = f(optimum.analytic_traversal_time, 4);
  $("opt-traction").textContent = f(optimum.traction_limited_ratio, 4);
  $("opt-traction-time").textContent = f(optimum.traction_limited_traversal_time, 4);
  $("opt-least").textContent = f(optimum.min_time_ratio, 4);
  $("opt-least-time").textContent = f(optimum.min_time_traversal_time, 4);
  drawSweep();
}

function showDifferences() {
  const list = $("differences");
  list.replaceChildren();
  if (!state.pinned || !state.run) return;
  const before = state.pinned.inputs, now = state.run.inputs;
  const units = state.described.units || {};
  const names = [...new Set([...Object.keys(before), ...Object.keys(now)])];
  for (const name of names) {
    if (JSON.stringify(before[name]) === JSON.stringify(now[name])) continue;
    const item = document.createElement("li");
    const unit = units[name] && units[name] !== "-" ? ` ${units[name]}` : "";
    const show = (v) => (v === undefined ? "(none)" : typeof v === "number" ? format(v) : JSON.stringify(v));
    item.textContent = `${name}: ${show(before[name])} \u2192 ${show(now[name])}${unit}`;
    list.append(item);
  }
  if (state.pinned.name !== state.run.name) {
    const item = document.createElement("li");
    item.textContent = `name: ${state.pinned.name} \u2192 ${state.run.name}`;
    list.append(item);
  }
  if (!list.children.length) list.append(Object.assign(document.createElement("li"),
                                                       { textContent: "(none)" }));
}

// -- charts -------------------------------------------------------------------

function table(xs, columns) {
  // [x, ...columns] sorted by x, each x once (uPlot needs x ascending).
  const order = xs.map((_, i) => i).sort((a, b) => xs[a] - xs[b]);
  const out = [[], ...columns.map(() => [])];
  let last = null;
  for (const i of order) {
    if (xs[i] === last) continue;
    last = xs[i];
    out[0].push(xs[i]);
    columns.forEach((c, k) => out[k + 1].push(c[i]));
  }
  return out;
}

function chart(id, series, data, options = {}) {
  const el = $(id);
  const old = state.charts[id];
  const width = Math.max(320, el.clientWidth || 430);
  const opts = {
    width, height: options.height || 220, series, scales: { x: { time: false }, ...options.scales },
    axes: options.axes, hooks: options.hooks, legend: { show: true },
    cursor: { drag: { x: false, y: false } },
  };
  if (old && old.series.length === series.length && !options.rebuild) {
    old.setData(data);
    return old;
  }
  if (old) old.destroy();
  state.charts[id] = new uPlot(opts, data, el);
  return state.charts[id];
}

function line(label, colour, extra = {}) {
  return { label, stroke: colour, width: 1.5, points: { show: false }, spanGaps: false, ...extra };
}

function runTables(column) {
  const tables = [table(state.run.series.time, [state.run.series[column]])];
  if (state.pinned) tables.push(table(state.pinned.run.series.time, [state.pinned.run.series[column]]));
  return tables.length > 1 ? uPlot.join(tables) : tables[0];
}

function drawRun() {
  const pinned = state.pinned != null;
  const dashed = { dash: [6, 4] };
  const time = { label: "time [s]" };
  chart("chart-speed", [time, line("speed [m/s]", CURRENT),
    ...(pinned ? [line("pinned [m/s]", PINNED, dashed)] : [])], runTables("speed"));
  chart("chart-engine", [time, line("engine speed [rpm]", CURRENT),
    ...(pinned ? [line("pinned [rpm]", PINNED, dashed)] : [])], runTables("engine_speed"));
  const s = state.run.series;
  const accel = [table(s.time, [s.acceleration, s.traction_limit])];
  if (pinned) {
    const p = state.pinned.run.series;
    accel.push(table(p.time, [p.acceleration]));
  }
  chart("chart-acceleration", [time, line("acceleration [m/s\u00b2]", CURRENT),
    line("traction limit [m/s\u00b2]", "#c0392b", { dash: [2, 3] }),
    ...(pinned ? [line("pinned [m/s\u00b2]", PINNED, dashed)] : [])],
    accel.length > 1 ? uPlot.join(accel) : accel[0]);
  drawShift();
}

function drawShift() {
  const s = state.run.series;
  const names = state.run.phase_names;
  const present = [...new Set(s.phase)].sort();
  const columns = present.map((p) => s.phase.map((q, i) => (q === p ? s.engine_speed[i] : null)));
  const tables = [table(s.speed, columns)];
  const series = [{ label: "road speed [m/s]" },
    ...present.map((p) => line(`${names[p]} [rpm]`, PHASE_COLOURS[p % PHASE_COLOURS.length]))];
  if (state.cvt) {
    const rows = state.cvt.shift_curve;
    tables.push(table(rows.map((r) => r.road_speed), [rows.map((r) => r.engine_speed_rpm)]));
    series.push(line("parts' shift curve [rpm]", "#6c4ab6",
                     { dash: [3, 3], points: { show: true, size: 5 } }));
  }
  if (state.pinned) {
    const p = state.pinned.run.series;
    tables.push(table(p.speed, [p.engine_speed]));
    series.push(line("pinned [rpm]", PINNED, { dash: [6, 4] }));
  }
  chart("chart-shift", series, tables.length > 1 ? uPlot.join(tables) : tables[0],
        { rebuild: true });
}

function markers(u) {
  // The current ratio and the three optima, as vertical lines.
  const ctx = u.ctx;
  const marks = [];
  if (state.run) marks.push([state.run.summary.gearbox_ratio, CURRENT, "this design"]);
  if (state.optimum) {
    marks.push([state.optimum.analytic_ratio, "#8d99ae", "eq 8"]);
    marks.push([state.optimum.traction_limited_ratio, "#2a9d8f", "traction-limited"]);
    marks.push([state.optimum.min_time_ratio, "#e76f51", "least time"]);
  }
  ctx.save();
  ctx.font = `${11 * devicePixelRatio}px system-ui, sans-serif`;
  marks.forEach(([x, colour, label], k) => {
    if (x == null) return;
    const px = u.valToPos(x, "x", true);
    ctx.strokeStyle = colour;
    ctx.fillStyle = colour;
    ctx.lineWidth = 1.5 * devicePixelRatio;
    ctx.setLineDash(k === 0 ? [] : [4, 3]);
    ctx.beginPath();
    ctx.moveTo(px, u.bbox.top);
    ctx.lineTo(px, u.bbox.top + u.bbox.height);
    ctx.stroke();
    ctx.fillText(label, px + 3, u.bbox.top + (12 + 12 * k) * devicePixelRatio);
  });
  ctx.restore();
}

function drawSweep() {
  if (!state.sweep) return;
  const rows = state.sweep.rows;
  const ratio = rows.map((r) => r.gearbox_ratio);
  const grip = rows.map((r) => (r.wheel_slip ? null : r.traversal_time));
  const slip = rows.map((r) => (r.wheel_slip ? r.traversal_time : null));
  const tables = [table(ratio, [grip, slip])];
  const series = [{ label: "gearbox ratio" }, line("time, grip [s]", CURRENT),
    line("time, slip [s]", "#c0392b", { points: { show: true, size: 4 } })];
  if (state.pinned && state.pinned.sweep) {
    const p = state.pinned.sweep.rows;
    tables.push(table(p.map((r) => r.gearbox_ratio), [p.map((r) => r.traversal_time)]));
    series.push(line("pinned [s]", PINNED, { dash: [6, 4] }));
  }
  chart("chart-sweep", series, tables.length > 1 ? uPlot.join(tables) : tables[0],
        { rebuild: true, height: 260, hooks: { draw: [markers] } });
}

// -- updates ------------------------------------------------------------------

function pending(id, waiting) {
  // A figure greyed out while its newer answer is being computed.
  $(id).classList.toggle("pending", waiting);
}

function markBad(message) {
  // The input a refusal names ("mass = -5: ..."), marked in its row.
  const name = (message || "").split(" = ")[0];
  document.querySelectorAll(".input").forEach((row) => {
    row.classList.toggle("bad", message != null && row.dataset.name === name);
  });
}

async function update(all) {
  const run = post("/api/run", car(), "run");
  if (all) {
    pending("chart-sweep", true);
    pending("optima", true);
    post("/api/sweep", car(), "sweep").then((data) => {
      if (data !== null) pending("chart-sweep", false);
      if (data) { state.sweep = data; drawSweep(); }
    });
    post("/api/optimum", car(), "optimum").then((data) => {
      if (data !== null) pending("optima", false);
      if (data) showOptimum(data);
    });
    if (state.described.has_parts) {
      post("/api/cvt", car(), "cvt").then((data) => {
        if (data) { state.cvt = data; if (state.run) drawShift(); }
      });
    }
  }
  const data = await run;
  if (data === undefined) {
    markBad($("message").textContent.replace("cvtsim: error: ", ""));
    return;
  }
  if (data === null) return;
  markBad(null);
  showMessage(data.warnings ? `cvtsim: warning: ${data.warnings.join("; ")}` : "",
              data.warnings ? "warning" : "");
  showRun(data);
}

async function load(body) {
  const data = body ? await post("/api/load", body) : await (await fetch("/api/start")).json();
  if (!data || data.error) {
    if (data && data.error) showMessage(`cvtsim: error: ${data.error}`, "error");
    return;
  }
  state.vehicle = data.vehicle;
  state.sets = {};
  state.cvt = null;
  state.sweep = null;
  state.optimum = null;
  buildInputs(data);
  if (data.vehicle.builtin) $("builtin").value = data.vehicle.builtin;
  showMessage("", "");
  await update(true);
}

function download(name, blob) {
  const link = document.createElement("a");
  link.href = URL.createObjectURL(blob);
  link.download = name;
  link.click();
  setTimeout(() => URL.revokeObjectURL(link.href), 1000);
}

async function saveVehicle() {
  const data = await post("/api/save", car());
  if (!data) return;
  const blob = new Blob([data.text], { type: "text/plain" });
  if (window.showSaveFilePicker) {  // the browser asks where, and before replacing a file
    try {
      const handle = await window.showSaveFilePicker({ suggestedName: data.file,
        types: [{ description: "vehicle file", accept: { "text/plain": [".toml"] } }] });
      const stream = await handle.createWritable();
      await stream.write(blob);
      await stream.close();
      showMessage(`saved ${handle.name}`, "");
    } catch (error) {
      if (error.name !== "AbortError") showMessage(`cvtsim app: not saved (${error.message})`, "error");
    }
    return;
  }
  download(data.file, blob);
}

async function downloadCsv() {
  const text = await post("/api/csv", car());
  if (typeof text === "string") download("run.csv", new Blob([text], { type: "text/csv" }));
}

function togglePin() {
  if (state.pinned) {
    state.pinned = null;
    $("pin").textContent = "pin this design";
  } else if (state.run) {
    state.pinned = { run: state.run, sweep: state.sweep, inputs: state.run.inputs,
                     name: state.run.name };
    $("pin").textContent = "unpin";
    showSummary("pinned-", state.run.summary);
  }
  $("pinned-summary").hidden = !state.pinned;
  showDifferences();
  if (state.run) { drawRun(); drawSweep(); }
}

function buildPinnedSummary() {
  // The pinned design's figures: the current design's list, its ids "pinned-".
  const figures = $("summary").querySelector("dl").cloneNode(true);
  figures.querySelectorAll("[id]").forEach((el) => { el.id = `pinned-${el.id}`; });
  $("pinned-figures").replaceChildren(...figures.children);
}

async function start() {
  buildPinnedSummary();
  const list = await (await fetch("/api/vehicles")).json();
  for (const v of list.vehicles) $("builtin").add(new Option(v.name, v.name));
  $("builtin").addEventListener("change", (e) => load({ vehicle: { builtin: e.target.value } }));
  $("open-file").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    await load({ vehicle: { text: await file.text(), file: file.name } });
    e.target.value = "";
  });
  $("save").addEventListener("click", saveVehicle);
  $("csv").addEventListener("click", downloadCsv);
  $("pin").addEventListener("click", togglePin);
  await load(null);
  document.body.dataset.ready = "true";
}

start();
