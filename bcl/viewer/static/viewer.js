// bcl view: the page's side. The server owns the camera math and the state (bcl/viewer/
// core.py); this script sends what the user does and draws the frames it gets back.
// Protocol: docs/viewer.md. No dependencies, no build step.
"use strict";

const $ = (id) => document.getElementById(id);
const canvas = $("view");
const ctx = canvas.getContext("2d");
// Exposed for tests and the curious: the last frame's header and how many frames arrived.
const bclView = (window.bclView = { frames: 0, last: null, info: null, errors: [] });
let nextId = 1;
let ws = null;

function send(message) {
  if (!ws || ws.readyState !== WebSocket.OPEN) return;
  message.id = nextId++;
  ws.send(JSON.stringify(message));
}

function decodeFrame(buffer) {
  const view = new DataView(buffer);
  const headLength = view.getUint32(0);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, headLength)));
  return { header, png: new Blob([new Uint8Array(buffer, 4 + headLength)], { type: "image/png" }) };
}

async function showFrame(buffer) {
  const { header, png } = decodeFrame(buffer);
  const bitmap = await createImageBitmap(png);
  const [w, h] = header.state.size;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  ctx.imageSmoothingEnabled = header.preview;
  ctx.clearRect(0, 0, w, h);
  ctx.drawImage(bitmap, 0, 0, w, h);   // a preview is scaled up to the full size
  bitmap.close();
  const c = header.state.camera;
  $("camera").textContent = `azimuth ${c.azimuth.toFixed(1)}°, elevation ` +
    `${c.elevation.toFixed(1)}°, distance ${c.distance.toFixed(3)}`;
  $("status").textContent = `${header.width}×${header.height}${header.preview ? " (preview)" : ""}` +
    `: ${header.render_ms.toFixed(1)} ms render, ${header.encode_ms.toFixed(1)} ms encode` +
    (header.build_ms > 50 ? `, ${header.build_ms.toFixed(0)} ms build` : "");
  $("device").textContent = `device: ${header.device}`;
  paneLabels(header, w / header.width);
  bclView.last = header;
  bclView.frames += 1;
}

// One label per pane: its filter, frame time and, against the analytic frame, PSNR.
function paneLabels(header, scale) {
  const css = canvas.clientWidth / canvas.width;   // image pixels to CSS pixels
  $("labels").replaceChildren(...header.panes.map((p) => {
    const label = document.createElement("div");
    label.className = "pane-label";
    label.style.left = `${p.x * scale * css}px`;
    label.style.top = `${p.y * scale * css}px`;
    const psnr = p.psnr_db === null ? "" : `, PSNR ${p.psnr_db.toFixed(2)} dB`;
    label.textContent = `${p.filter}: ${p.render_ms.toFixed(1)} ms ` +
      `(${(1000 / p.render_ms).toFixed(1)} fps)${psnr}`;
    return label;
  }));
}

function showMode(mode) {
  for (const el of document.querySelectorAll(".for-iso, .for-dvr, .for-mip")) {
    el.hidden = !el.classList.contains(`for-${mode}`);
  }
}

function sendWindow() {
  const on = $("window-on").checked;
  $("window-level").disabled = $("window-width").disabled = !on;
  send({ type: "set", window: on ? [Number($("window-level").value),
    Number($("window-width").value)] : null });
}

// The pane count select and one filter select per pane; any change sends the whole list.
function paneControls(info) {
  const names = info.filters.map((f) => f.name);
  $("panes").replaceChildren(...info.pane_counts.map((n) => new Option(n, n)));
  const update = () => {
    const n = Number($("panes").value);
    const old = [...$("pane-filters").querySelectorAll("select")].map((el) => el.value);
    $("pane-filters").replaceChildren();
    if (n === 1) return;
    for (let k = 0; k < n; k++) {
      const select = document.createElement("select");
      select.id = `pane-${k}`;
      select.replaceChildren(...names.map((name) => new Option(name, name)));
      select.value = old[k] ?? names[k % names.length];
      select.onchange = sendPanes;
      const label = document.createElement("label");
      label.append(`pane ${k + 1} `, select);
      $("pane-filters").append(label);
    }
  };
  const sendPanes = () => send({ type: "set", panes:
    [...$("pane-filters").querySelectorAll("select")].map((el) => el.value) });
  $("panes").onchange = () => { update(); sendPanes(); };
}

function paramInputs(filter, values) {
  const box = $("params");
  box.replaceChildren();
  for (const p of filter.params) {
    const label = document.createElement("label");
    label.title = p.summary;
    const input = document.createElement("input");
    Object.assign(input, { type: "number", step: "any", min: p.low, max: p.high,
      value: values[p.name] ?? p.default, id: `param-${p.name}` });
    input.addEventListener("change", () =>
      send({ type: "set", params: { [p.name]: Number(input.value) } }));
    label.append(`${p.name} `, input);
    box.append(label);
  }
}

function setUp(info) {
  bclView.info = info;
  const s = info.state;
  $("volume").textContent = info.volume;
  $("device").textContent = `device: ${info.device}`;
  const [lo, hi] = info.value_range;
  $("range").textContent = `[${lo.toPrecision(6)}, ${hi.toPrecision(6)}]`;
  for (const el of [$("iso"), $("iso-value")]) {
    Object.assign(el, { min: lo, max: hi, step: (hi - lo) / 1000 || "any", value: s.iso });
  }
  const filters = $("filter");
  filters.replaceChildren(...info.filters.map((f) => new Option(f.name, f.name)));
  filters.value = s.filter;
  const byName = Object.fromEntries(info.filters.map((f) => [f.name, f]));
  paramInputs(byName[s.filter], s.params);
  filters.onchange = () => {
    paramInputs(byName[filters.value], {});
    send({ type: "set", filter: filters.value });
  };
  $("mode").replaceChildren(...info.modes.map((m) => new Option(m, m)));
  $("mode-row").hidden = info.modes.length < 2;
  $("mode").value = s.mode;
  showMode(s.mode);
  $("mode").onchange = () => { showMode($("mode").value); send({ type: "set", mode: $("mode").value }); };
  $("tf").replaceChildren(...Object.keys(info.tf_presets).map((n) => new Option(n, n)));
  $("tf").value = s.tf;
  $("tf").onchange = () => send({ type: "set", tf: $("tf").value });
  $("window-on").checked = s.window !== null;
  const [level, width] = s.window ?? [(lo + hi) / 2, hi - lo];
  Object.assign($("window-level"), { value: level, step: (hi - lo) / 100 || "any" });
  Object.assign($("window-width"), { value: width, step: (hi - lo) / 100 || "any" });
  for (const id of ["window-on", "window-level", "window-width"]) $(id).onchange = sendWindow;
  paneControls(info);
  $("step").placeholder = info.default_step.toPrecision(3);
  $("size").value = s.size.join("x");
  $("snapshot").hidden = !info.snapshots;
  send({ type: "render" });
}

function connect() {
  ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  ws.binaryType = "arraybuffer";
  ws.onmessage = (event) => {
    if (typeof event.data !== "string") { showFrame(event.data); return; }
    const msg = JSON.parse(event.data);
    if (msg.type === "info") setUp(msg);
    else if (msg.type === "snapshot") $("status").textContent = `wrote ${msg.image}, ${msg.camera}`;
    else if (msg.type === "error") { $("error").textContent = msg.message; bclView.errors.push(msg.message); }
  };
  ws.onclose = () => { $("status").textContent = "disconnected from the server"; };
}

// Controls: each change is one "set"; the server answers with a full frame.
function sendIso(value) {
  $("iso").value = value; $("iso-value").value = value;
  $("error").textContent = "";
  send({ type: "set", iso: Number(value) });
}
$("iso").addEventListener("input", () => sendIso($("iso").value));
$("iso-value").addEventListener("change", () => sendIso($("iso-value").value));
$("step").addEventListener("change", () =>
  send({ type: "set", step: $("step").value === "" ? null : Number($("step").value) }));
$("size").addEventListener("change", () =>
  send({ type: "set", size: $("size").value.split("x").map(Number) }));
$("reset").addEventListener("click", () => send({ type: "reset" }));
$("snapshot").addEventListener("click", () => send({ type: "snapshot" }));

// The camera: drag orbits, shift-drag pans, the wheel zooms. Moves ask for previews; the end
// of a gesture asks for the full frame.
let drag = null;
canvas.addEventListener("pointerdown", (e) => {
  drag = { x: e.clientX, y: e.clientY };
  canvas.setPointerCapture(e.pointerId);
});
canvas.addEventListener("pointermove", (e) => {
  if (!drag) return;
  const scale = canvas.width / canvas.clientWidth;   // CSS pixels to image pixels
  const dx = (e.clientX - drag.x) * scale, dy = (e.clientY - drag.y) * scale;
  drag = { x: e.clientX, y: e.clientY };
  if (dx || dy) send({ type: e.shiftKey ? "pan" : "orbit", dx, dy });
});
const endDrag = () => { if (drag) { drag = null; send({ type: "render" }); } };
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);
let wheelTimer = null;
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  send({ type: "zoom", delta: e.deltaY });
  clearTimeout(wheelTimer);
  wheelTimer = setTimeout(() => send({ type: "render" }), 200);
}, { passive: false });

connect();
