// bcl view: the controls and the canvas, shared by the page (page.js, over a WebSocket) and
// the Jupyter widget (widget.js, over the kernel's comm). The server owns the camera math and
// the state (bcl/viewer/core.py); this sends what the user does and draws the frames it gets
// back. Protocol: docs/viewer.md. No dependencies, no build step, no module syntax (the
// widget's ESM is this file followed by widget.js).
"use strict";

const BCL_VIEW_HTML = `
  <div class="stage">
    <canvas id="view" width="512" height="512" title="drag: orbit, shift-drag: pan, wheel: zoom"></canvas>
    <div class="labels" id="labels"></div>
  </div>
  <form onsubmit="return false">
    <h1>bcl view <span id="volume"></span></h1>
    <label>filter <select id="filter"></select></label>
    <div id="params"></div>
    <label id="mode-row" hidden>mode <select id="mode"></select></label>
    <label class="for-iso">iso-value <input id="iso" type="range" step="any">
      <input id="iso-value" type="number" step="any"></label>
    <label class="for-dvr for-mip" title="colormap and opacity ramp over the data range">transfer function
      <select id="tf"></select></label>
    <label class="for-mip" title="off: the maximum through the transfer function">
      <input id="window-on" type="checkbox" checked> grey window</label>
    <label class="for-mip">level <input id="window-level" type="number" step="any">
      width <input id="window-width" type="number" step="any" min="0"></label>
    <div class="note">data range <span id="range"></span></div>
    <label>step <input id="step" type="number" step="any" min="0"></label>
    <label>size <select id="size">
      <option>256x256</option><option selected>512x512</option><option>768x768</option>
      <option>1024x1024</option></select></label>
    <label title="the same camera, a filter per pane">panes <select id="panes"></select></label>
    <div class="pane-filters" id="pane-filters"></div>
    <div class="for-dvr for-mip">
      <input id="tf-file" type="file" accept=".json,application/json" hidden>
      <button id="tf-load" type="button" title="a transfer function JSON file (TransferFunction.from_dict's form)">load TF…</button>
      <button id="tf-save" type="button" title="the current transfer function as JSON">save TF</button></div>
    <label id="view-row">view <select id="view-name"><option value="">—</option></select></label>
    <button id="reset" type="button">reset camera</button>
    <button id="snapshot" type="button" hidden
      title="write a PNG and its camera JSON into the server's --snapshots folder">snapshot</button>
    <div class="note" id="camera"></div>
    <div class="note" id="status">connecting…</div>
    <div class="note" id="device"></div>
    <div class="note" id="builds"></div>
    <div class="error" id="error"></div>
  </form>`;

// Build the viewer inside `root`. `send(message)` delivers a protocol message; the returned
// handlers take the server's `info`, its frames (header, raw RGBA8 bytes) and its other messages.
// `record` (optional) collects the last frame's header, the frame count and the errors.
function bclMount(root, send, record = { frames: 0, last: null, info: null, errors: [] }) {
  root.classList.add("bcl-view");
  root.innerHTML = BCL_VIEW_HTML;
  const $ = (id) => root.querySelector(`#${id}`);
  const canvas = $("view");
  const ctx = canvas.getContext("2d");

  // `pixels` (a Uint8Array) in header.encoding: "rgba8", header.width x header.height x 4
  // bytes of straight-alpha RGBA as ImageData holds them; "jpeg", a JPEG the browser decodes
  async function frame(header, pixels) {
    let image;
    if (header.encoding === "jpeg") {
      image = new Blob([pixels], { type: "image/jpeg" });
    } else {
      const data = new Uint8ClampedArray(pixels.buffer, pixels.byteOffset, pixels.byteLength);
      image = new ImageData(data, header.width, header.height);
    }
    const bitmap = await createImageBitmap(image);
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
      `, step ${header.step.toPrecision(3)}, level ${header.level}` +
      `: ${header.render_ms.toFixed(1)} ms render` +
      (header.reference_ms > 0 ? ` (+ ${header.reference_ms.toFixed(0)} ms analytic reference)` : "") +
      `, ${header.encode_ms.toFixed(1)} ms encode` +
      (header.build_ms > 50 ? `, ${header.build_ms.toFixed(0)} ms build` : "");
    $("device").textContent = `device: ${header.device}`;
    builds(header.builds);
    paneLabels(header, w / header.width);
    record.last = header;
    record.frames += 1;
  }

  // One label per pane: its filter, frame time and, against the analytic frame, PSNR.
  function paneLabels(header, scale) {
    const css = canvas.clientWidth / canvas.width;   // image pixels to CSS pixels
    $("labels").replaceChildren(...header.panes.map((p) => {
      const label = document.createElement("div");
      label.className = "pane-label";
      label.style.left = `${p.x * scale * css}px`;
      label.style.top = `${p.y * scale * css}px`;
      label.style.maxWidth = `${p.width * scale * css - 8}px`;
      const psnr = p.psnr_db === null ? "" : ` · PSNR ${p.psnr_db.toFixed(2)} dB`;
      label.textContent = `${p.filter} · ${p.render_ms.toFixed(0)} ms ` +
        `(${(1000 / p.render_ms).toFixed(1)} fps)${psnr}`;
      return label;
    }));
  }

  function showMode(mode) {
    for (const el of root.querySelectorAll(".for-iso, .for-dvr, .for-mip")) {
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
    const selects = () => [...$("pane-filters").querySelectorAll("select")];
    const sendPanes = () => send({ type: "set", panes: selects().map((el) => el.value) });
    $("panes").onchange = () => {
      const n = Number($("panes").value), old = selects().map((el) => el.value);
      $("pane-filters").replaceChildren();
      for (let k = 0; k < n && n > 1; k++) {
        const select = document.createElement("select");
        select.id = `pane-${k}`;
        select.replaceChildren(...names.map((name) => new Option(name, name)));
        select.value = old[k] ?? names[k % names.length];
        select.onchange = sendPanes;
        const label = document.createElement("label");
        label.append(`pane ${k + 1} `, select);
        $("pane-filters").append(label);
      }
      sendPanes();
    };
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

  function info(info) {
    record.info = info;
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
    // named views from the volume's recorded LPS/RAS space; disabled, with why, without one
    $("view-name").replaceChildren(new Option("—", ""), ...info.views.map((v) => new Option(v, v)));
    $("view-name").disabled = info.views.length === 0;
    $("view-row").title = info.views_unavailable ?? "look from the patient's side";
    $("step").placeholder = info.default_step.toPrecision(3);
    $("size").value = s.size.join("x");
    $("snapshot").hidden = !info.snapshots;
    builds(info.builds);
    send({ type: "render" });
  }

  // The background builds (bcl/viewer/builds.py): what is still building, and the filters
  // whose build failed, marked unavailable in the filter menu with the build's first error.
  function builds(status) {
    if (!status) return;
    record.builds = status;
    const failed = status.failed.map((f) => `${f.filter} (${f.mode}): ${f.error}`);
    $("builds").textContent = (status.building.length ?
      `building ${status.building.length} programs: ${status.building.slice(0, 3).join(", ")}` +
      (status.building.length > 3 ? ", …" : "") : "") +
      (failed.length ? ` unavailable: ${failed.join("; ")}` : "");
    for (const option of $("filter").options) {
      const why = status.failed.filter((f) => f.filter === option.value);
      option.disabled = why.length === record.info.modes.length;
      option.title = why.map((f) => `unavailable in ${f.mode}: ${f.error}`).join("\n");
      option.textContent = option.value + (why.length ? " (unavailable)" : "");
    }
  }

  function message(msg) {
    if (msg.type === "builds") { builds(msg); return; }
    if (msg.type === "tf") { download(msg.name, msg.json); return; }
    if (msg.type === "snapshot") $("status").textContent = `wrote ${msg.image}, ${msg.camera}`;
    else if (msg.type === "error") { $("error").textContent = msg.message; record.errors.push(msg.message); }
  }

  // "save TF": the server's JSON text, downloaded through a Blob
  function download(name, text) {
    const a = document.createElement("a");
    a.href = URL.createObjectURL(new Blob([text], { type: "application/json" }));
    a.download = name;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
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
  $("view-name").addEventListener("change", () => {
    if ($("view-name").value) send({ type: "view", name: $("view-name").value });
  });
  $("tf-load").addEventListener("click", () => $("tf-file").click());
  $("tf-file").addEventListener("change", async () => {
    const file = $("tf-file").files[0];
    $("tf-file").value = "";
    if (!file) return;
    $("error").textContent = "";
    send({ type: "load_tf", text: await file.text() });   // the server checks it (size too)
  });
  $("tf-save").addEventListener("click", () => send({ type: "save_tf" }));
  $("snapshot").addEventListener("click", () => send({ type: "snapshot" }));

  // The camera: drag orbits, shift-drag pans, the wheel zooms. Moves ask for previews; the
  // end of a gesture asks for the full frame.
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

  return { info, frame, message, status: (text) => { $("status").textContent = text; } };
}
