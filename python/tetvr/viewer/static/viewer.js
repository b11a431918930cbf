// tetvr view: the page. Holds the camera and the transfer function, sends a
// render request on every change (interactive while the user drags, still
// when the motion stops), shows the frames the server sends back, and keeps
// the figures a test or a benchmark reads (window.tetvr).
"use strict";

const $ = (id) => document.getElementById(id);
const view = $("view"), editor = $("tf-editor"), legend = $("legend");

const state = {
  ws: null, hello: null, field: null, fieldInfo: null, camera: null, home: null,
  tf: { colormap: "(loaded)", colors: null, range: [0, 1], opacity: [], unit_distance: 1, background: null },
  seq: 0, shownSeq: -1, inputSince: null, sentAt: new Map(), lastFrame: null, lastBlob: null,
  drag: null, stillTimer: null, pending: null, frameTimes: [], closedByUs: false,
  // The surfaces panel: the boundary, isosurfaces ({field, value, range}), one opacity for all.
  surfaces: { boundary: false, iso: [], opacity: 1 }, ranges: new Map(),
};
// What tests and benchmarks read.
window.tetvr = { connected: false, frames: 0, stills: 0, latencies: [], errors: [], last: null, state };

// --- vectors -------------------------------------------------------------
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.sqrt(dot(a, a));
const unit = (a) => mul(a, 1 / (norm(a) || 1));
// Rotates v about the unit axis k by angle t (Rodrigues).
function rotate(v, k, t) {
  const c = Math.cos(t), s = Math.sin(t);
  return add(add(mul(v, c), mul(cross(k, v), s)), mul(k, dot(k, v) * (1 - c)));
}

// --- the camera (VTK's conventions) --------------------------------------
function frameOf(cam) {
  const dir = unit(sub(cam.focal_point, cam.position));
  const right = unit(cross(dir, cam.view_up));
  const up = cross(right, dir);
  return { dir, right, up, dist: norm(sub(cam.position, cam.focal_point)) };
}
function orbit(cam, dx, dy) {
  const h = view.clientHeight || 1;
  const f = frameOf(cam);
  let d = sub(cam.position, cam.focal_point), up = f.up;
  d = rotate(d, up, -Math.PI * dx / h);  // azimuth about the view up
  const right = unit(cross(mul(d, -1), up));
  d = rotate(d, right, Math.PI * dy / h);  // elevation about the right axis
  up = rotate(up, right, Math.PI * dy / h);
  cam.position = add(cam.focal_point, d);
  cam.view_up = up;
}
function pan(cam, dx, dy) {
  const f = frameOf(cam), h = view.clientHeight || 1;
  const height = cam.parallel_projection ? 2 * cam.parallel_scale : 2 * f.dist * Math.tan(cam.view_angle * Math.PI / 360);
  const delta = add(mul(f.right, -dx * height / h), mul(f.up, dy * height / h));
  cam.position = add(cam.position, delta);
  cam.focal_point = add(cam.focal_point, delta);
}
function zoom(cam, factor) {
  if (cam.parallel_projection) cam.parallel_scale /= factor;
  else cam.position = add(cam.focal_point, mul(sub(cam.position, cam.focal_point), 1 / factor));
}
function setParallel(cam, on) {
  if (on && !cam.parallel_projection) cam.parallel_scale = frameOf(cam).dist * Math.tan(cam.view_angle * Math.PI / 360);
  cam.parallel_projection = on;
}
const copyCamera = (c) => JSON.parse(JSON.stringify(c));

// --- size --------------------------------------------------------------------
// Each side in [1, 4096], the area within the server's limit (hello.max_pixels).
function renderSize() {
  const text = $("size").value.trim().toLowerCase();
  const m = /^(\d+)\s*x\s*(\d+)$/.exec(text);
  let [w, h] = m ? [+m[1], +m[2]] : [view.clientWidth, view.clientHeight];
  w = Math.max(1, Math.min(4096, w));
  h = Math.max(1, Math.min(4096, h));
  const most = state.hello ? state.hello.max_pixels : Infinity;
  if (w * h > most) { const s = Math.sqrt(most / (w * h)); w = Math.max(1, Math.floor(w * s)); h = Math.max(1, Math.floor(h * s)); }
  return [w, h];
}

// --- requests ----------------------------------------------------------------
function tfSpec() {
  const t = state.tf;
  const spec = { opacity: t.opacity.map((p) => [p[0], p[1]]), unit_distance: t.unit_distance, range: t.range };
  if (t.colormap === "(loaded)") spec.colors = t.colors; else spec.colormap = t.colormap;
  if (t.background) spec.background = t.background;
  return spec;
}
// Marks a change: an input event starts a latency measurement.
function changed(quality) {
  if (state.inputSince === null) state.inputSince = performance.now();
  if (state.pending !== "still") state.pending = quality;
  if (!state.raf) state.raf = requestAnimationFrame(flush);
  clearTimeout(state.stillTimer);
  if (quality === "interactive") state.stillTimer = setTimeout(() => { if (!state.drag) changed("still"); }, 250);
}
function flush() {
  state.raf = 0;
  const quality = state.pending;
  state.pending = null;
  if (!quality || !state.ws || state.ws.readyState !== 1 || !state.camera) return;
  const seq = ++state.seq;
  state.sentAt.set(seq, state.inputSince ?? performance.now());
  state.inputSince = null;
  send({ type: "render", seq, quality, field: state.field, camera: state.camera, tf: tfSpec(), size: renderSize(),
    surfaces: surfaceSpec() });
}
function surfaceSpec() {
  const s = state.surfaces;
  // An isosurface whose field's range has not come yet has no value: it joins when it has.
  const iso = s.iso.filter((i) => i.value !== null).map((i) => ({ field: i.field, value: i.value }));
  return { boundary: s.boundary, iso, opacity: s.opacity };
}
function send(msg) { if (state.ws && state.ws.readyState === 1) state.ws.send(JSON.stringify(msg)); }

// --- frames --------------------------------------------------------------------
let header = null;
async function onFrame(h, blob) {
  if (h.seq < state.shownSeq) return;  // an older request's frame: a newer one is shown
  const bitmap = await createImageBitmap(blob);
  if (h.seq < state.shownSeq) return;
  state.shownSeq = h.seq;
  const ctx = view.getContext("2d");
  const W = view.clientWidth, H = view.clientHeight;
  if (view.width !== W || view.height !== H) { view.width = W; view.height = H; }
  ctx.fillStyle = "#1b1c22";
  ctx.fillRect(0, 0, W, H);
  // Letterboxed to the view; the interactive frame is scaled up.
  const s = Math.min(W / h.width, H / h.height), fw = h.width * s, fh = h.height * s;
  const [iw, ih] = renderSize(), exact = h.quality === "still" && iw === W && ih === H && h.width === W;
  ctx.imageSmoothingEnabled = !exact;
  ctx.drawImage(bitmap, exact ? 0 : (W - fw) / 2, exact ? 0 : (H - fh) / 2, exact ? W : fw, exact ? H : fh);
  bitmap.close();
  const now = performance.now();
  const t0 = state.sentAt.get(h.seq);
  for (const k of state.sentAt.keys()) if (k <= h.seq) state.sentAt.delete(k);
  window.tetvr.frames++;
  if (t0 !== undefined) window.tetvr.latencies.push({ seq: h.seq, quality: h.quality, ms: now - t0, render_ms: 1000 * h.render_s, size: [h.width, h.height] });
  state.frameTimes.push(now);
  while (state.frameTimes.length && now - state.frameTimes[0] > 1000) state.frameTimes.shift();
  if (h.quality === "still") {
    state.lastFrame = h;
    state.lastBlob = blob;
    window.tetvr.stills++;
    window.tetvr.last = { seq: h.seq, width: h.width, height: h.height, field: h.field, camera: h.camera, tf: h.tf };
    updateCommand();
  }
  $("timing").textContent = `${h.quality} ${h.width}×${h.height}  render ${(1000 * h.render_s).toFixed(0)} ms` +
    (t0 !== undefined ? `  latency ${(now - t0).toFixed(0)} ms` : "") + `  ${state.frameTimes.length} fps` +
    `  ${state.hello ? state.hello.ranks : 1} rank(s)`;
  drawLegend(h.legend, h.field);
  for (const id of ["save-png", "save-camera", "save-tf"]) $(id).disabled = !state.lastFrame;
}

function onMessage(ev) {
  if (typeof ev.data !== "string") {
    if (header) { const h = header; header = null; onFrame(h, new Blob([ev.data], { type: `image/${h.format}` })); }
    return;
  }
  const msg = JSON.parse(ev.data);
  if (msg.type === "frame") header = msg;
  else if (msg.type === "hello") onHello(msg);
  else if (msg.type === "field") onField(msg);
  else if (msg.type === "range") onRange(msg);
  else if (msg.type === "camera") { state.camera = msg.camera; $("parallel").checked = msg.camera.parallel_projection; changed("still"); }
  else if (msg.type === "error") showError(msg.message);
}
function showError(text) {
  window.tetvr.errors.push(text);
  const m = $("message");
  m.textContent = text;
  m.hidden = false;
  clearTimeout(m.timer);
  m.timer = setTimeout(() => { m.hidden = true; }, 5000);
}

// --- set-up --------------------------------------------------------------------
function loadTf(tf, info) {
  state.fieldInfo = info;
  state.tf.colors = tf.colors;
  state.tf.colormap = "(loaded)";
  state.tf.opacity = tf.opacity.map((p) => [p[0], p[1]]);
  state.tf.unit_distance = tf.unit_distance;
  state.tf.background = tf.background || null;
  state.tf.range = [tf.colors[0][0], tf.colors[tf.colors.length - 1][0]];
  $("colormap").value = "(loaded)";
  $("range-lo").value = state.tf.range[0];
  $("range-hi").value = state.tf.range[1];
  $("unit-distance").value = tf.unit_distance;
  drawEditor();
}
function onHello(h) {
  state.hello = h;
  state.field = h.field;
  state.camera = copyCamera(h.camera);
  state.home = copyCamera(h.camera);
  $("title").textContent = h.title;
  document.title = `tetvr view: ${h.title}`;
  const fs = $("field");
  fs.replaceChildren(...h.fields.map((f) => new Option(f, f)));
  fs.value = h.field;
  const cm = $("colormap");
  cm.replaceChildren(new Option("(loaded)", "(loaded)"), ...h.colormaps.map((c) => new Option(c, c)));
  if (!h.fit) $("size").value = `${h.size[0]}x${h.size[1]}`;
  $("parallel").checked = !!h.camera.parallel_projection;
  loadTf(h.tf, h.field_info);
  $("iso-add").disabled = !h.iso_fields.length;
  window.tetvr.connected = true;
  changed("still");
}
function onField(m) {
  state.field = m.field;
  loadTf(m.tf, m.field_info);
  changed("still");
}
// The session's token came in the page's URL (as `tetvr view` printed it); the
// WebSocket presents it. wss where the page itself came over https (a proxy).
const token = new URLSearchParams(location.search).get("token") || "";
function connect() {
  const scheme = location.protocol === "https:" ? "wss:" : "ws:";
  const ws = new WebSocket(`${scheme}//${location.host}/ws?token=${encodeURIComponent(token)}`);
  ws.binaryType = "blob";
  ws.onmessage = onMessage;
  let opened = false;
  ws.onopen = () => { opened = true; };
  ws.onclose = (ev) => {
    window.tetvr.connected = false;
    if (state.ws !== ws || state.closedByUs) return;
    if (!opened) {  // refused at the handshake (a wrong token, too many tabs), or the server is gone
      $("timing").textContent = "cannot connect: retrying…";
      if (!state.refusedShown) showError("The server refused this page or is not running: open the URL that `tetvr view` printed (with its token).");
      state.refusedShown = true;
      setTimeout(connect, 3000);
      return;
    }
    state.refusedShown = false;
    if (ev.code === 1009) showError("A message was too large for the server; it closed the connection.");
    $("timing").textContent = "disconnected: reconnecting…";
    setTimeout(connect, 1000);
  };
  state.ws = ws;
  state.shownSeq = -1;
}

// --- the mouse and the keys ---------------------------------------------------------
view.addEventListener("contextmenu", (e) => e.preventDefault());
view.addEventListener("pointerdown", (e) => {
  view.setPointerCapture(e.pointerId);
  state.drag = { x: e.clientX, y: e.clientY, mode: e.button === 2 || e.shiftKey || e.button === 1 ? "pan" : "orbit" };
  view.classList.add("dragging");
});
view.addEventListener("pointermove", (e) => {
  if (!state.drag || !state.camera) return;
  const dx = e.clientX - state.drag.x, dy = e.clientY - state.drag.y;
  if (!dx && !dy) return;
  state.drag.x = e.clientX;
  state.drag.y = e.clientY;
  (state.drag.mode === "pan" ? pan : orbit)(state.camera, dx, dy);
  changed("interactive");
});
const endDrag = () => { if (state.drag) { state.drag = null; view.classList.remove("dragging"); changed("still"); } };
view.addEventListener("pointerup", endDrag);
view.addEventListener("pointercancel", endDrag);
view.addEventListener("wheel", (e) => {
  e.preventDefault();
  if (!state.camera) return;
  zoom(state.camera, Math.pow(1.1, -e.deltaY / 100));
  changed("interactive");
}, { passive: false });
view.addEventListener("dblclick", () => { if (state.home) { state.camera = copyCamera(state.home); $("parallel").checked = state.camera.parallel_projection; changed("still"); } });
function preset(v) {
  const [w, h] = renderSize();
  send({ type: "preset", view: v, parallel: $("parallel").checked, aspect: w / h, field: state.field });
}
document.addEventListener("keydown", (e) => {
  if (e.target.tagName === "INPUT" || e.target.tagName === "SELECT") return;
  const k = e.key.toLowerCase();
  if ("xyz".includes(k) && k.length === 1) preset((e.shiftKey ? "-" : "+") + k);
  else if (k === "i") preset("iso");
  else if (k === "r") view.dispatchEvent(new MouseEvent("dblclick"));
});
for (const b of document.querySelectorAll("[data-view]")) b.addEventListener("click", () => preset(b.dataset.view));
$("parallel").addEventListener("change", (e) => { setParallel(state.camera, e.target.checked); changed("still"); });
$("size").addEventListener("change", () => changed("still"));
$("field").addEventListener("change", (e) => send({ type: "field", field: e.target.value }));
$("colormap").addEventListener("change", (e) => { state.tf.colormap = e.target.value; changed("still"); });
for (const id of ["range-lo", "range-hi"]) $(id).addEventListener("change", () => {
  const lo = parseFloat($("range-lo").value), hi = parseFloat($("range-hi").value);
  if (Number.isFinite(lo) && Number.isFinite(hi) && hi > lo) {
    state.tf.range = [lo, hi];
    if (state.tf.colormap === "(loaded)") {  // stretch the loaded colours onto the new range
      const c = state.tf.colors, a = c[0][0], b = c[c.length - 1][0] - a || 1;
      state.tf.colors = c.map((p) => [lo + (hi - lo) * (p[0] - a) / b, p[1], p[2], p[3]]);
    }
    changed("still");
  }
});
$("unit-distance").addEventListener("change", (e) => {
  const u = parseFloat(e.target.value);
  if (u > 0) { state.tf.unit_distance = u; changed("still"); }
});
let resizeTimer = 0;
window.addEventListener("resize", () => { clearTimeout(resizeTimer); resizeTimer = setTimeout(() => changed("still"), 150); });

// --- the surfaces panel: what `tetvr render --surface ... --surface-opacity` draws ----------------
const ISO_COLORS = ["#f28c1a", "#33ccd9", "#cc40bf", "#33b340"];  // the CLI's iso colours, by the spec's place
function drawIsoList() {
  const list = $("iso-list");
  list.replaceChildren();
  state.surfaces.iso.forEach((iso, k) => {
    const box = document.createElement("div");
    box.className = "iso";
    box.style.borderLeftColor = ISO_COLORS[(k + (state.surfaces.boundary ? 1 : 0)) % 4];
    const field = selectOf(state.hello.iso_fields, iso.field);
    field.className = "iso-field";
    const slider = document.createElement("input");
    slider.type = "range";
    slider.className = "iso-value";
    const [lo, hi] = iso.range || [0, 1];
    slider.min = lo; slider.max = hi; slider.step = (hi - lo) / 200 || 1e-6; slider.value = iso.value;
    const out = document.createElement("output");
    out.textContent = Number(iso.value.toPrecision(6));
    const remove = document.createElement("button");
    remove.textContent = "×";
    remove.title = "remove this isosurface";
    remove.className = "iso-remove";
    field.addEventListener("change", () => { iso.field = field.value; iso.range = null; iso.value = null; askRange(iso); });
    slider.addEventListener("input", () => { iso.value = parseFloat(slider.value); out.textContent = Number(iso.value.toPrecision(6)); changed("interactive"); });
    slider.addEventListener("change", () => changed("still"));
    remove.addEventListener("click", () => { state.surfaces.iso.splice(k, 1); drawIsoList(); changed("still"); });
    const row = document.createElement("div");
    row.className = "row";
    row.append(field, remove);
    box.append(row, slider, out);
    list.append(box);
  });
  $("iso-add").disabled = !state.hello || !state.hello.iso_fields.length || state.surfaces.iso.length >= 4;
}
function selectOf(options, value) {
  const s = document.createElement("select");
  s.replaceChildren(...options.map((o) => new Option(o, o)));
  s.value = value;
  return s;
}
// The value slider spans the field's range, which the server knows.
function askRange(iso) {
  const r = state.ranges.get(iso.field);
  if (r) { iso.range = r; iso.value = Math.min(r[1], Math.max(r[0], iso.value ?? (r[0] + r[1]) / 2)); drawIsoList(); changed("still"); return; }
  send({ type: "range", field: iso.field });
}
function onRange(m) {
  state.ranges.set(m.field, m.range);
  for (const iso of state.surfaces.iso) if (iso.field === m.field && !iso.range) askRange(iso);
}
$("surface-boundary").addEventListener("change", (e) => { state.surfaces.boundary = e.target.checked; drawIsoList(); changed("still"); });
$("iso-add").addEventListener("click", () => {
  if (!state.hello || state.surfaces.iso.length >= 4) return;
  const f = state.hello.iso_fields.includes(state.field) ? state.field : state.hello.iso_fields[0];
  const iso = { field: f, value: null, range: null };
  state.surfaces.iso.push(iso);
  askRange(iso);
});
$("surface-opacity").addEventListener("input", (e) => {
  state.surfaces.opacity = parseFloat(e.target.value);
  $("surface-opacity-value").textContent = state.surfaces.opacity;
  changed("interactive");
});
$("surface-opacity").addEventListener("change", () => changed("still"));

// --- the transfer-function editor ------------------------------------------------------
const PAD = 6;
function editorX(s) { const [lo, hi] = state.fieldInfo.range, d = hi - lo || 1; return PAD + (editor.width - 2 * PAD) * (s - lo) / d; }
function editorS(x) { const [lo, hi] = state.fieldInfo.range, d = hi - lo || 1; return lo + d * (x - PAD) / (editor.width - 2 * PAD); }
function editorY(a) { return editor.height - PAD - (editor.height - 2 * PAD) * a; }
function editorA(y) { return Math.max(0, Math.min(1, (editor.height - PAD - y) / (editor.height - 2 * PAD))); }
function drawEditor() {
  const ctx = editor.getContext("2d"), W = editor.width, H = editor.height;
  ctx.clearRect(0, 0, W, H);
  if (!state.fieldInfo) return;
  const hist = state.fieldInfo.histogram, top = Math.log1p(Math.max(1, ...hist));
  ctx.fillStyle = "#3b3f4d";
  const bw = (W - 2 * PAD) / hist.length;
  hist.forEach((c, i) => { const hgt = (H - 2 * PAD) * Math.log1p(c) / top; ctx.fillRect(PAD + i * bw, H - PAD - hgt, Math.max(1, bw - 1), hgt); });
  const pts = state.tf.opacity;
  ctx.strokeStyle = "#f0f0f0";
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  pts.forEach((p, i) => { const x = editorX(p[0]), y = editorY(p[1]); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
  ctx.stroke();
  ctx.fillStyle = "#ffb347";
  for (const p of pts) { ctx.beginPath(); ctx.arc(editorX(p[0]), editorY(p[1]), 4, 0, 2 * Math.PI); ctx.fill(); }
}
function pointAt(x, y) {
  return state.tf.opacity.findIndex((p) => Math.hypot(editorX(p[0]) - x, editorY(p[1]) - y) <= 7);
}
editor.addEventListener("contextmenu", (e) => e.preventDefault());
editor.addEventListener("pointerdown", (e) => {
  if (!state.fieldInfo) return;
  const x = e.offsetX, y = e.offsetY;
  let i = pointAt(x, y);
  if (e.button === 2) { if (i >= 0 && state.tf.opacity.length > 1) { state.tf.opacity.splice(i, 1); drawEditor(); changed("still"); } return; }
  if (i < 0) {  // a new point
    state.tf.opacity.push([editorS(x), editorA(y)]);
    state.tf.opacity.sort((a, b) => a[0] - b[0]);
    i = pointAt(x, y);
    drawEditor();
    changed("interactive");
  }
  editor.setPointerCapture(e.pointerId);
  state.tfDrag = state.tf.opacity[i];
});
editor.addEventListener("pointermove", (e) => {
  const p = state.tfDrag;
  if (!p) return;
  p[0] = editorS(Math.max(PAD, Math.min(editor.width - PAD, e.offsetX)));
  p[1] = editorA(e.offsetY);
  state.tf.opacity.sort((a, b) => a[0] - b[0]);
  drawEditor();
  changed("interactive");
});
const endTfDrag = () => { if (state.tfDrag) { state.tfDrag = null; changed("still"); } };
editor.addEventListener("pointerup", endTfDrag);
editor.addEventListener("pointercancel", endTfDrag);
editor.addEventListener("dblclick", (e) => {
  const i = pointAt(e.offsetX, e.offsetY);
  if (i >= 0 && state.tf.opacity.length > 1) { state.tf.opacity.splice(i, 1); drawEditor(); changed("still"); }
});

// --- the legend: colours, the opacity curve, the field's name and range ----------------------
function drawLegend(samples, field) {
  if (!samples || !state.fieldInfo) return;
  const ctx = legend.getContext("2d"), W = legend.width, H = legend.height;
  ctx.clearRect(0, 0, W, H);
  ctx.fillStyle = "rgba(10,10,14,0.7)";
  ctx.fillRect(0, 0, W, H);
  const x0 = 8, bw = W - 16, curveTop = 20, curveH = 26, barY = curveTop + curveH, barH = 10, n = samples.length;
  const amax = Math.max(1e-12, ...samples.map((s) => s[3]));
  const rgb = (s) => `rgb(${Math.round(255 * s[0])},${Math.round(255 * s[1])},${Math.round(255 * s[2])})`;
  for (let i = 0; i < bw; i++) {
    const s = samples[Math.min(n - 1, Math.floor(i * n / bw))], a = s[3] / amax;
    ctx.fillStyle = rgb(s);
    ctx.fillRect(x0 + i, barY, 1, barH);
    ctx.globalAlpha = 0.55;
    ctx.fillRect(x0 + i, barY - a * curveH, 1, a * curveH);
    ctx.globalAlpha = 1;
  }
  ctx.strokeStyle = "#f2f2f2";
  ctx.beginPath();
  for (let i = 0; i < bw; i++) {
    const s = samples[Math.min(n - 1, Math.floor(i * n / bw))], y = barY - (s[3] / amax) * curveH;
    i ? ctx.lineTo(x0 + i, y) : ctx.moveTo(x0 + i, y);
  }
  ctx.stroke();
  ctx.fillStyle = "#eee";
  ctx.font = "12px system-ui, sans-serif";
  ctx.fillText(field, x0, 14);
  const [lo, hi] = state.fieldInfo.range, fmt = (v) => Number(v.toPrecision(4)).toString();
  ctx.fillText(fmt(lo), x0, H - 6);
  ctx.textAlign = "right";
  ctx.fillText(fmt(hi), x0 + bw, H - 6);
  ctx.textAlign = "left";
}

// --- saving: the formats `tetvr render --camera --tf` read ------------------------------
function download(name, blob) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
const json = (o) => new Blob([JSON.stringify(o, null, 2) + "\n"], { type: "application/json" });
$("save-png").addEventListener("click", () => state.lastBlob && download("tetvr_view.png", state.lastBlob));
$("save-camera").addEventListener("click", () => state.lastFrame && download("camera.json", json(state.lastFrame.camera)));
$("save-tf").addEventListener("click", () => state.lastFrame && download("tf.json", json(state.lastFrame.tf)));
// A word for a POSIX shell: as it is when safe, else single-quoted.
const shellWord = (w) => /^[\w@%+=:,./-]+$/.test(w) ? w : `'${w.replace(/'/g, "'\\''")}'`;
// The frame's surfaces as the CLI's options (the server wrote the specs: they are what it drew).
function surfaceOptions(f) {
  const words = [];
  for (const s of f.surfaces || []) words.push("--surface", shellWord(s));
  if ((f.surfaces || []).length && f.surface_opacity !== 1) words.push("--surface-opacity", String(f.surface_opacity));
  return words.length ? " " + words.join(" ") : "";
}
function updateCommand() {
  const f = state.lastFrame;
  $("command").textContent = `tetvr render ${shellWord(state.hello.title)} --field ${shellWord(f.field)} --size ${f.width}x${f.height}` +
    ` --camera camera.json --tf tf.json${surfaceOptions(f)} --out tetvr_view.png`;
  window.tetvr.command = $("command").textContent;
}
for (const id of ["save-png", "save-camera", "save-tf"]) $(id).disabled = true;

connect();
