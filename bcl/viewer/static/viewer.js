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
    <div class="settings" id="settings"></div>
    <div class="note">data range <span id="range"></span></div>
    <label>size <select id="size">
      <option>256x256</option><option selected>512x512</option><option>768x768</option>
      <option>1024x1024</option></select></label>
    <label title="the same camera, a filter per pane">panes <select id="panes"></select></label>
    <div class="pane-filters" id="pane-filters"></div>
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

// Build the viewer inside `root`. `deliver(message)` delivers a protocol message; the returned
// handlers take the server's `info`, its frames (header, raw RGBA8 bytes) and its other messages.
// `record` (optional) collects the last frame's header, the frame count and the errors.
function bclMount(root, deliver, record = { frames: 0, last: null, info: null, errors: [] }) {
  root.classList.add("bcl-view");
  root.innerHTML = BCL_VIEW_HTML;
  const $ = (id) => root.querySelector(`#${id}`);
  const canvas = $("view");
  const ctx = canvas.getContext("2d");

  function showError(text) { $("error").textContent = text; record.errors.push(text); }

  // Every message gets the next id and is held to the server's sizes (info.limits) here: a
  // longer one is refused on the page, in the server's words, and the connection goes on
  // (the server closes a socket whose message is over its bound).
  let nextId = 1;
  const sentSets = new Map();   // id -> the names a recent "set" gave (undone if refused)
  function send(message) {
    message.id = nextId++;
    if (message.type === "set") {
      sentSets.set(message.id, Object.keys(message));
      if (sentSets.size > 64) sentSets.delete(sentSets.keys().next().value);
    }
    const limits = record.info?.limits;
    if (limits) {
      const text = JSON.stringify(message);
      const bound = limits.by_type[message.type] ?? limits.message_chars;
      const bytes = new TextEncoder().encode(text).length;
      if (text.length > bound || bytes > limits.socket_bytes) {
        showError(`'${message.type}' message of ${text.length} characters (at most ${bound})`);
        return;
      }
    }
    deliver(message);
  }

  // `pixels` (a Uint8Array) in header.encoding: "rgba8", header.width x header.height x 4
  // bytes of straight-alpha RGBA as ImageData holds them; "jpeg", a JPEG the browser decodes
  async function frame(header, pixels) {
    const received = performance.timeOrigin + performance.now();   // the server's clock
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
    const drawn = performance.timeOrigin + performance.now();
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
    const iso = $("iso");   // its slider spans the data range of the frame's filter
    if (iso && header.iso_range) {
      [iso.min, iso.max] = header.iso_range;
      iso.step = (header.iso_range[1] - header.iso_range[0]) / 1000 || "any";
    }
    builds(header.builds);
    paneLabels(header, w / header.width);
    record.last = header;
    record.frames += 1;
    // each frame's times on the page beside the server's (header.clock), for the benchmark
    record.log = record.log ?? [];
    record.log.push({ id: header.id, preview: header.preview, width: header.width,
      level: header.level, render_ms: header.render_ms, ...header.clock, received, drawn });
    if (record.log.length > 512) record.log.shift();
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

  // The settings' controls: one per entry of info.settings (bcl/viewer/controls.py, made
  // from the modes' setting declarations), drawn by its kind, shown in its modes; each change
  // is one "set" of that setting (null: its mode's default). A kind without a drawing here
  // gets a select where it declares `choices`, else a JSON field, checked by the server.
  const current = () => (record.last ?? record.info).state;
  // what each control shows (the state's value, or what the user last picked): the rows
  // declared `shown_when` another setting has a value follow it
  const picked = {};
  // moving: a slider being dragged (previews held to the frame budget, the full frame after)
  function setSetting(name, value, moving = false) {
    $("error").textContent = "";
    picked[name] = value;
    showWhen();
    send({ type: "set", [name]: value, ...(moving ? { moving } : {}) });
  }
  const element = (tag, props) => Object.assign(document.createElement(tag), props);
  const shown = (v) => (typeof v === "number" ? String(Number(v.toPrecision(6))) : "");

  function numberControl(row, c) {
    const field = element("input", { type: "number", step: c.whole ? 1 : "any", id: `${c.name}-value` });
    const [lo, hi] = c.slider ?? [];
    const slider = c.slider && element("input", { type: "range", id: c.name, min: lo, max: hi,
      step: c.whole ? 1 : (hi - lo) / 1000 || "any" });
    const set = (v, moving = false) => {
      field.value = v;
      if (slider) slider.value = v;
      setSetting(c.name, v === "" ? null : Number(v), moving);
    };
    field.addEventListener("change", () => set(field.value));
    if (slider) slider.addEventListener("input", () => set(slider.value, true));
    row.append(element("label", {}));
    row.firstChild.append(`${c.label} `, ...(slider ? [slider] : []), field);
    return (mode, value) => {   // empty: the default, shown as the placeholder
      field.placeholder = shown(c.default[mode]);
      field.value = value ?? "";
      if (slider) slider.value = value ?? c.default[mode];
    };
  }

  function flagControl(row, c) {
    const box = element("input", { type: "checkbox", id: c.name });
    box.addEventListener("change", () => setSetting(c.name, box.checked));
    row.append(element("label", {}));
    row.firstChild.append(box, ` ${c.label}`);
    return (mode, value) => { box.checked = value ?? c.default[mode]; };
  }

  // A lighting, per mode (c.values[mode]: false unshaded, true Blinn-Phong, a style's name):
  // a checkbox where it is off or on, else a select of its values.
  function lightingControl(row, c) {
    const box = element("input", { type: "checkbox", id: c.name });
    const select = element("select", { id: `${c.name}-style` });
    const label = (v) => (v === true ? "Blinn-Phong" : v === false ? "off" : v);
    box.addEventListener("change", () => setSetting(c.name, box.checked));
    select.addEventListener("change", () => setSetting(c.name, JSON.parse(select.value)));
    row.append(element("label", {}), element("label", {}));
    row.children[0].append(box, ` ${c.label}`);
    row.children[1].append(`${c.label} `, select);
    return (mode, value) => {
      const values = c.values[mode];
      const shown = values.includes(value) ? value : c.default[mode];
      const checkbox = values.length === 2 && values[0] === false && values[1] === true;
      row.children[0].hidden = !checkbox;
      row.children[1].hidden = checkbox;
      box.checked = shown === true;
      select.replaceChildren(...values.map((v) => new Option(label(v), JSON.stringify(v))));
      select.value = JSON.stringify(shown);
      return shown;
    };
  }

  function windowControl(row, c) {   // off: null (mip through the transfer function)
    const on = element("input", { type: "checkbox", id: `${c.name}-on` });
    const level = element("input", { type: "number", step: "any", id: `${c.name}-level` });
    const width = element("input", { type: "number", step: "any", min: 0, id: `${c.name}-width` });
    const send = () => {
      level.disabled = width.disabled = !on.checked;
      setSetting(c.name, on.checked ? [Number(level.value), Number(width.value)] : null);
    };
    for (const el of [on, level, width]) el.onchange = send;
    const [lo, hi] = record.info.value_range;
    for (const el of [level, width]) el.step = (hi - lo) / 100 || "any";
    row.append(element("label", {}), element("label", {}));
    row.children[0].append(on, ` ${c.label}`);
    row.children[1].append("level ", level, " width ", width);
    return (mode, value) => {
      on.checked = value !== null;
      [level.value, width.value] = value ?? c.default[mode];
      level.disabled = width.disabled = !on.checked;
    };
  }

  function transferControl(row, c) {   // a preset by name; a file through load_tf
    const select = element("select", { id: c.name });
    select.replaceChildren(...Object.keys(record.info.tf_presets).map((n) => new Option(n, n)));
    select.onchange = () => setSetting(c.name, select.value);
    const file = element("input", { type: "file", accept: ".json,application/json", hidden: true,
      id: `${c.name}-file` });
    const load = element("button", { type: "button", id: `${c.name}-load`, textContent: "load TF…",
      title: "a transfer function JSON file (TransferFunction.from_dict's form)" });
    const save = element("button", { type: "button", id: `${c.name}-save`, textContent: "save TF",
      title: "the current transfer function as JSON" });
    load.onclick = () => file.click();
    file.onchange = async () => {
      const f = file.files[0];
      file.value = "";
      if (!f) return;
      $("error").textContent = "";
      const most = record.info.limits.tf_file_bytes;
      if (f.size > most) {   // not read: the server would refuse it
        showError(`transfer function file ${f.name} of ${f.size} bytes is larger than ` +
                  `${most / 1024} KiB`);
        return;
      }
      send({ type: "load_tf", text: await f.text() });   // the server checks it
    };
    save.onclick = () => send({ type: "save_tf" });
    row.append(element("label", {}), element("div", {}));
    row.children[0].append(`${c.label} `, select);
    row.children[1].append(file, load, " ", save);
    return (mode, value) => { select.value = value ?? c.default[mode]; };
  }

  function choiceControl(row, c) {   // a kind declaring its `choices`; "": the default
    const select = element("select", { id: c.name });
    select.replaceChildren(new Option("(default)", ""), ...c.choices.map((v) => new Option(v, v)));
    select.onchange = () => setSetting(c.name, select.value === "" ? null : select.value);
    row.append(element("label", {}));
    row.firstChild.append(`${c.label} `, select);
    return (mode, value) => { select.value = value ?? c.default[mode] ?? ""; };
  }

  function jsonControl(row, c) {
    const field = element("input", { type: "text", id: `${c.name}-value` });
    field.onchange = () => {
      let value = field.value.trim() === "" ? null : field.value;
      try { value = JSON.parse(field.value); } catch { /* sent as text */ }
      setSetting(c.name, value);
    };
    row.append(element("label", {}));
    row.firstChild.append(`${c.label} `, field);
    return (mode, value) => {
      field.placeholder = JSON.stringify(c.default[mode] ?? null);
      field.value = value === undefined ? "" : JSON.stringify(value);
    };
  }

  const DRAW = { number: numberControl, flag: flagControl, lighting: lightingControl,
                 window: windowControl, transfer: transferControl };
  let refreshers = {};   // setting name -> (mode, state): its control shows the state's value

  function settingControls(controls) {
    refreshers = {};
    $("settings").replaceChildren(...controls.map((c) => {
      const row = element("div", { className: "setting", id: `setting-${c.name}`,
                                   title: `${c.summary}: ${c.range}` });
      row.dataset.modes = c.modes.join(" ");
      if (c.shown_when) row.dataset.shownWhen = JSON.stringify(c.shown_when);
      const draw = DRAW[c.kind] ?? (Array.isArray(c.choices) ? choiceControl : jsonControl);
      const refresh = draw(row, c);
      refreshers[c.name] = (mode, state) => {   // a lighting says what it shows (the default)
        if (!c.modes.includes(mode)) return;
        const value = state[c.name];
        picked[c.name] = refresh(mode, value) ?? value;
      };
      return row;
    }));
  }

  // Show the controls of `mode`, with the values of `state` (the mode's default where unset).
  function showMode(mode, state = current()) {
    for (const row of $("settings").children) row.dataset.inMode = row.dataset.modes.split(" ").includes(mode);
    for (const refresh of Object.values(refreshers)) refresh(mode, state);
    showWhen();
  }

  // A refused "set" left the state as it was (the error's `state`): the filter, the mode and
  // the controls it set show that again.
  function undo(refusal) {
    const names = sentSets.get(refusal.id) ?? [], state = refusal.state;
    if (names.includes("filter")) {
      $("filter").value = state.filter;
      paramInputs(record.info.filters.find((f) => f.name === state.filter), state.params);
    }
    if (names.includes("mode")) {
      $("mode").value = state.mode;
      showMode(state.mode, state);
      return;
    }
    for (const name of names) refreshers[name]?.($("mode").value, state);
    showWhen();
  }

  // A row is shown in its modes, and where it declares `shown_when`, only while each named
  // setting shows that value.
  function showWhen() {
    for (const row of $("settings").children) {
      const when = JSON.parse(row.dataset.shownWhen ?? "{}");
      row.hidden = row.dataset.inMode !== "true" ||
        !Object.entries(when).every(([name, value]) => picked[name] === value);
    }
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
    settingControls(info.settings);
    showMode(s.mode);
    $("mode").onchange = () => { showMode($("mode").value); send({ type: "set", mode: $("mode").value }); };
    paneControls(info);
    // named views from the volume's recorded LPS/RAS space; disabled, with why, without one
    $("view-name").replaceChildren(new Option("—", ""), ...info.views.map((v) => new Option(v, v)));
    $("view-name").disabled = info.views.length === 0;
    $("view-row").title = info.views_unavailable ?? "look from the patient's side";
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
    else if (msg.type === "error") {
      showError(msg.message);
      if (msg.state) undo(msg);
    }
  }

  // "save TF": the server's JSON text, downloaded through a Blob
  function download(name, text) {
    const a = document.createElement("a");
    a.href = URL.createObjectURL(new Blob([text], { type: "application/json" }));
    a.download = name;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }

  // The other controls: each change is one message; the server answers with a full frame.
  $("size").addEventListener("change", () =>
    send({ type: "set", size: $("size").value.split("x").map(Number) }));
  $("reset").addEventListener("click", () => send({ type: "reset" }));
  $("view-name").addEventListener("change", () => {
    if ($("view-name").value) send({ type: "view", name: $("view-name").value });
  });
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
