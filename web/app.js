// RSV viewer: the page asks the server (docs/api.md) for views and shows each progressive
// level as it finishes; a new view replaces the old one at once (the server cancels it).
'use strict';
const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.search).get('token') || '';
const session = 's' + Math.random().toString(36).slice(2, 12);
const headers = token ? { 'X-RSV-Token': token } : {};
const st = {
  info: null, view: null, home: null, seq: 0, level: -1, posting: false, dirty: false,
  showGrid: true, showHud: true, trace: false, finalBlob: null,
  stats: { requested: 0, firstMs: null, finalMs: null, level: -1, final: false, seq: 0, seconds: 0, rays: 0 },
};
window.rsv = st; // for the end-to-end test and for curious users

// ---- vectors and the camera of conventions §5 --------------------------------------------------
const add = (a, b) => a.map((v, i) => v + b[i]);
const sub = (a, b) => a.map((v, i) => v - b[i]);
const mul = (a, k) => a.map((v) => v * k);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => { const n = Math.hypot(...a); return n > 0 ? mul(a, 1 / n) : a; };
function basis(f) {
  f = norm(f);
  let u = sub([0, 0, 1], mul(f, f[2]));
  if (Math.hypot(...u) < 1e-9) u = sub([0, 1, 0], mul(f, f[1]));
  u = norm(u);
  return { f, u, r: cross(f, u) };
}
function rotate(v, axis, ang) { // Rodrigues
  axis = norm(axis);
  const c = Math.cos(ang), s = Math.sin(ang);
  return add(add(mul(v, c), mul(cross(axis, v), s)), mul(axis, dot(axis, v) * (1 - c)));
}
const centre = () => mul(add(st.info.lo, st.info.hi), 0.5);
const extent = () => Math.hypot(...sub(st.info.hi, st.info.lo));

// ---- requests -----------------------------------------------------------------------------
async function api(path, body) {
  const res = await fetch(path, body === undefined ? { headers } :
    { method: 'POST', headers: { ...headers, 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  if (!res.ok && res.status !== 204) {
    let msg = res.statusText;
    try { msg = (await res.json()).error; } catch (e) { /* not JSON */ }
    throw new Error(`${path}: ${msg}`);
  }
  return res;
}
function showError(e) { $('error').textContent = e ? String(e.message || e) : ''; }

function viewBody() {
  const v = st.view;
  return { session, width: v.size, height: v.size, eye: v.eye, forward: v.forward, fov: v.fov,
           step: v.step, radius: v.radius, threshold: v.threshold, mode: v.mode, interp: v.interp, tf: v.tf };
}

async function requestView() {
  if (st.posting) { st.dirty = true; return; }
  st.posting = true;
  try {
    st.stats.requested = performance.now();
    st.stats.firstMs = st.stats.finalMs = null;
    st.stats.final = false;
    const res = await api('/api/view', viewBody());
    st.seq = (await res.json()).seq;
    st.level = -1;
    showError(null);
  } catch (e) { showError(e); }
  st.posting = false;
  if (st.dirty) { st.dirty = false; requestView(); }
  drawOverlay();
}

async function pollFrames() {
  for (;;) {
    try {
      const res = await api(`/api/frame?session=${session}&seq=${st.seq}&level=${st.level}`);
      if (res.status !== 200) continue;
      const seq = +res.headers.get('X-RSV-Seq'), level = +res.headers.get('X-RSV-Level');
      const final = res.headers.get('X-RSV-Final') === '1';
      const blob = await res.blob();
      if (seq < st.seq) continue; // an older view: a newer one is on its way
      st.level = level;
      const bmp = await createImageBitmap(blob);
      const ctx = $('image').getContext('2d');
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(bmp, 0, 0, $('image').width, $('image').height);
      const ms = performance.now() - st.stats.requested;
      if (st.stats.firstMs === null) st.stats.firstMs = ms;
      Object.assign(st.stats, { level, final, seq, seconds: +res.headers.get('X-RSV-Seconds'),
                                device: res.headers.get('X-RSV-Device') || '',
                                rays: +res.headers.get('X-RSV-Rays') });
      // the samples this view kept (a new threshold re-filters): the box and the HUD follow
      const b = (res.headers.get('X-RSV-Bounds') || '').split(',').map(Number);
      if (b.length === 6 && b.every(Number.isFinite)) st.bounds = { lo: b.slice(0, 3), hi: b.slice(3) };
      const n = +res.headers.get('X-RSV-Samples');
      if (Number.isFinite(n) && n > 0) st.samples = n;
      if (final) { st.stats.finalMs = ms; st.finalBlob = blob; }
      drawHud();
    } catch (e) { showError(e); await new Promise((r) => setTimeout(r, 500)); }
  }
}

// ---- overlay: the bounding box with ticks, and the HUD -------------------------------------
function camera() {
  const v = st.view, b = basis(v.forward), t = Math.tan((v.fov * Math.PI) / 360);
  return { v, b, t, W: $('overlay').width };
}
function project(p, c = camera()) {
  const d = sub(p, c.v.eye), zc = dot(d, c.b.f);
  if (zc <= 1e-12) return null;
  return [(dot(d, c.b.r) / (zc * c.t) + 1) * c.W / 2, (1 - dot(d, c.b.u) / (zc * c.t)) * c.W / 2];
}
// The part [t0, t1] of p0 + t (p1 - p0) in view (in front of the eye, inside the square
// image): each side is a plane through the eye, so each test is linear in t.
function clipSegment(p0, p1, c) {
  const g = (p) => { const d = sub(p, c.v.eye), x = dot(d, c.b.r), y = dot(d, c.b.u), z = dot(d, c.b.f);
    return [1e-9 - z, x - z * c.t, -x - z * c.t, y - z * c.t, -y - z * c.t]; };
  const a = g(p0), b = g(p1);
  let lo = 0, hi = 1;
  for (let k = 0; k < 5; k++) {
    const d = b[k] - a[k];
    if (Math.abs(d) < 1e-300) { if (a[k] > 0) return null; continue; }
    const t = -a[k] / d;
    if (d > 0) hi = Math.min(hi, t); else lo = Math.max(lo, t);
  }
  return hi > lo ? [lo, hi] : null;
}
function niceStep(span, target = 4) {
  const raw = span / target, mag = Math.pow(10, Math.floor(Math.log10(raw)));
  return [1, 2, 5, 10].map((k) => k * mag).find((s) => s >= raw);
}
// ---- the frame the viewer speaks in: Q, or h, k, l of a lattice (GET /api/info's, or set in
// the Lattice panel through POST /api/lattice: the library's conversion, m = 2 pi UB and its
// inverse). A frame is a box [lo, hi] in its coordinates, toQ mapping a point to Q: with a
// lattice, the smallest box in h, k, l around the samples (the server's, as rsv render
// --annotate draws it), a parallelepiped in Q.
const matVec = (m, p) => [0, 1, 2].map((i) => m[3 * i] * p[0] + m[3 * i + 1] * p[1] + m[3 * i + 2] * p[2]);
function frame(lo, hi) {
  const L = st.lattice;
  if (!L) return { lo, hi, toQ: (c) => c.slice(), letters: 'xyz', names: ['Qx (Å⁻¹)', 'Qy (Å⁻¹)', 'Qz (Å⁻¹)'] };
  return { lo: L.lo, hi: L.hi, toQ: (c) => matVec(L.m, c), letters: 'hkl', names: ['h (r.l.u.)', 'k (r.l.u.)', 'l (r.l.u.)'] };
}
function dataFrame() { const { lo, hi } = st.bounds || st.info; return frame(lo, hi); }
// The box as the annotated PNG draws it (src/render/annotate_box.c): edges clipped to the
// view, ticks on the visible part of the edge of each axis that lies farthest out, the axis
// name beside it beyond the tick labels, no label over another (the names first).
// The slice panel's planes inside the 3D view: with "in 3D" on, the three orthogonal planes
// (of the frame) through the point at the slider's fraction of the box on every axis, the
// chosen one bright.
function drawPlanes(ctx, cam, F) {
  st.planesDrawn = 0;
  if (!$('slice-3d') || !$('slice-3d').checked) return;
  const at = +$('slice-at').value, chosen = $('slice-plane').value, { lo, hi } = F;
  for (const [name, n] of [['yz', 0], ['xz', 1], ['xy', 2]]) {
    const [a, b] = [0, 1, 2].filter((k) => k !== n), c = lo[n] + at * (hi[n] - lo[n]);
    const p = (x, y) => { const q = [0, 0, 0]; q[a] = x; q[b] = y; q[n] = c; return F.toQ(q); };
    const corners = [p(lo[a], lo[b]), p(hi[a], lo[b]), p(hi[a], hi[b]), p(lo[a], hi[b])];
    ctx.strokeStyle = name === chosen ? 'rgba(255,220,60,0.95)' : 'rgba(255,220,60,0.35)';
    ctx.lineWidth = name === chosen ? 2 : 1;
    ctx.setLineDash([6, 4]);
    ctx.beginPath();
    let drawn = 0;
    for (let k = 0; k < 4; k++) {
      const p0 = corners[k], p1 = corners[(k + 1) % 4], t = clipSegment(p0, p1, cam);
      if (!t) continue;
      const lerp = (u) => p0.map((x, i) => x + u * (p1[i] - x));
      const s0 = project(lerp(t[0]), cam), s1 = project(lerp(t[1]), cam);
      if (s0 && s1) { ctx.moveTo(...s0); ctx.lineTo(...s1); drawn++; }
    }
    ctx.stroke();
    ctx.setLineDash([]);
    if (drawn) st.planesDrawn++;
  }
}
function drawOverlay() {
  const c = $('overlay'), ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  st.overlayLabels = [];
  if (!st.showGrid || !st.info) return;
  const cam = camera(), W = c.width, F = dataFrame(), { lo, hi } = F;
  const fcorner = (k) => [0, 1, 2].map((a) => ((k >> a) & 1 ? hi[a] : lo[a]));
  const at = (p0, p1, t) => p0.map((x, k) => x + t * (p1[k] - x));
  const edges = [];
  for (let k = 0; k < 8; k++) for (let a = 0; a < 3; a++) {
    if ((k >> a) & 1) continue;
    const c0 = fcorner(k), p0 = F.toQ(c0), p1 = F.toQ(fcorner(k | (1 << a))), t = clipSegment(p0, p1, cam);
    if (!t) continue;
    const s0 = project(at(p0, p1, t[0]), cam), s1 = project(at(p0, p1, t[1]), cam);
    if (s0 && s1) edges.push({ a, c0, p0, p1, t, s0, s1 });
  }
  ctx.strokeStyle = 'rgba(255,255,255,0.6)';
  ctx.lineWidth = 1;
  ctx.beginPath();
  for (const e of edges) { ctx.moveTo(...e.s0); ctx.lineTo(...e.s1); }
  ctx.stroke();
  drawPlanes(ctx, cam, F);
  const px = Math.round(W / 70);
  ctx.font = `${px}px sans-serif`;
  const centre = project(F.toQ(mul(add(lo, hi), 0.5)), cam) || [W / 2, W / 2];
  const placed = st.overlayLabels;
  const rectOf = (x, y, nx, ny, text) => {
    const w = ctx.measureText(text).width, h = px;
    const ax = nx < -0.3 ? 1 : nx > 0.3 ? 0 : 0.5, ay = ny < -0.3 ? 1 : ny > 0.3 ? 0 : 0.5;
    return { x0: x - ax * w, y0: y - ay * h, x1: x - ax * w + w, y1: y - ay * h + h };
  };
  const meets = (e, q) => { // segment e.s0-e.s1 against rectangle q (Liang-Barsky)
    const dx = e.s1[0] - e.s0[0], dy = e.s1[1] - e.s0[1];
    const p = [-dx, dx, -dy, dy], v = [e.s0[0] - q.x0 + 1, q.x1 + 1 - e.s0[0], e.s0[1] - q.y0 + 1, q.y1 + 1 - e.s0[1]];
    let lo = 0, hi = 1;
    for (let k = 0; k < 4; k++) {
      if (p[k] === 0) { if (v[k] < 0) return false; continue; }
      const t = v[k] / p[k];
      if (p[k] < 0) lo = Math.max(lo, t); else hi = Math.min(hi, t);
    }
    return lo <= hi;
  };
  // on the canvas, 2 px from a label of the same axis, 7 px from another's (two numbers
  // never read as one), and off the box's edges unless `cross`
  const fits = (q, axis, cross) => q.x0 >= 0 && q.y0 >= 0 && q.x1 <= W && q.y1 <= W &&
    placed.every((o) => { const g = o.axis === axis ? 2 : 7; return q.x0 >= o.x1 + g || o.x0 >= q.x1 + g || q.y0 >= o.y1 + g || o.y0 >= q.y1 + g; }) &&
    (cross || edges.every((e) => !meets(e, q)));
  const put = (q, text, colour, kind, axis) => {
    ctx.lineWidth = 3; ctx.strokeStyle = 'rgba(0,0,0,0.8)'; ctx.fillStyle = colour;
    ctx.textBaseline = 'top';
    ctx.strokeText(text, q.x0, q.y0); ctx.fillText(text, q.x0, q.y0);
    placed.push({ ...q, kind, axis, text });
  };
  const chosen = [0, 1, 2].map((a) => {
    let best = null, bestD = -1;
    const lens = edges.filter((e) => e.a === a).map((e) => Math.hypot(e.s1[0] - e.s0[0], e.s1[1] - e.s0[1]));
    const longest = Math.max(0, ...lens);
    for (const e of edges) {
      if (e.a !== a) continue;
      const len = Math.hypot(e.s1[0] - e.s0[0], e.s1[1] - e.s0[1]);
      if (len < 24 || len < longest / 3) continue; // not a sliver in a corner
      const d = Math.hypot((e.s0[0] + e.s1[0]) / 2 - centre[0], (e.s0[1] + e.s1[1]) / 2 - centre[1]);
      if (d > bestD) { bestD = d; best = { ...e, len }; }
    }
    if (!best) return null;
    let nx = -(best.s1[1] - best.s0[1]) / best.len, ny = (best.s1[0] - best.s0[0]) / best.len;
    const mx = (best.s0[0] + best.s1[0]) / 2 - centre[0], my = (best.s0[1] + best.s1[1]) / 2 - centre[1];
    if (nx * mx + ny * my < 0) { nx = -nx; ny = -ny; }
    const qa = lo[a] + best.t[0] * (hi[a] - lo[a]), qb = lo[a] + best.t[1] * (hi[a] - lo[a]);
    const step = niceStep(qb - qa, Math.min(6, Math.max(3, Math.floor(best.len / 70))));
    const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    const ticks = [];
    for (let k = Math.ceil(qa / step); k * step <= qb + 1e-9 * step; k++) ticks.push(Math.abs(k) < 1e-12 ? 0 : k * step);
    const texts = ticks.map((t) => t.toFixed(digits));
    const reach = 10 + Math.max(0, ...texts.map((t) => Math.abs(nx) * ctx.measureText(t).width + Math.abs(ny) * px));
    return { ...best, nx, ny, ticks, texts, reach };
  });
  chosen.forEach((e, a) => { // the names first: they must be there
    if (!e) return;
    const name = F.names[a], gap = Math.max(e.reach + 6, 24);
    for (const cross of [false, true]) for (const side of [1, -1]) for (const f of [0.5, 0.3, 0.7, 0.15, 0.85]) {
      const x = e.s0[0] + f * (e.s1[0] - e.s0[0]) + (side > 0 ? gap : 12) * side * e.nx;
      const y = e.s0[1] + f * (e.s1[1] - e.s0[1]) + (side > 0 ? gap : 12) * side * e.ny;
      const q = rectOf(x, y, side * e.nx, side * e.ny, name);
      if (fits(q, F.letters[a], cross)) { put(q, name, '#fd6', 'name', F.letters[a]); return; }
    }
  });
  chosen.forEach((e, a) => {
    if (!e) return;
    e.ticks.forEach((t, k) => {
      const c = e.c0.slice(); c[a] = t;
      const s = project(F.toQ(c), cam);
      if (!s || s[0] < 0 || s[1] < 0 || s[0] > W || s[1] > W) return;
      ctx.strokeStyle = '#fff'; ctx.lineWidth = 1;
      ctx.beginPath(); ctx.moveTo(...s); ctx.lineTo(s[0] + 6 * e.nx, s[1] + 6 * e.ny); ctx.stroke();
      const q = rectOf(s[0] + 10 * e.nx, s[1] + 10 * e.ny, e.nx, e.ny, e.texts[k]);
      if (fits(q, F.letters[a], false)) put(q, e.texts[k], '#fff', 'tick', F.letters[a]);
    });
  });
}
function drawHud() {
  const s = st.stats, v = st.view;
  $('hud').textContent = !st.showHud ? '' :
    `level ${s.level}${s.final ? ' (final)' : ''}  ${v.size}x${v.size}\n` +
    `render ${(s.seconds * 1000).toFixed(0)} ms${s.device ? ' on the ' + s.device.toUpperCase() : ''}` + (s.final && s.seconds > 0 ? `  ${(s.rays / s.seconds / 1e6).toFixed(2)} Mrays/s` : '') + '\n' +
    `first preview ${s.firstMs === null ? '-' : s.firstMs.toFixed(0) + ' ms'}  final ${s.finalMs === null ? '-' : s.finalMs.toFixed(0) + ' ms'}\n` +
    `${(st.samples || st.info.samples).toLocaleString()} samples  ${v.interp}  r ${v.radius.toPrecision(3)}  ${v.mode}` +
    (st.trace ? '\nTRACE: click a pixel' : '');
}

// ---- the transfer-function editor ----------------------------------------------------------
function colourAt(x) { // the preset's colour at x
  const pts = st.info.colormaps[$('preset').value] || st.info.colormaps[st.info.colormap_names[0]];
  let k = 0;
  while (k < pts.length - 2 && pts[k + 1][0] < x) k++;
  const a = pts[k], b = pts[k + 1], w = Math.min(1, Math.max(0, (x - a[0]) / (b[0] - a[0] || 1)));
  return [1, 2, 3].map((c) => a[c] * (1 - w) + b[c] * w);
}
// A preset arrives with many points (65); the editor works with 17, sampled from it.
function thin(tf, n = 17) {
  if (tf.length <= 24) return tf.map((p) => p.slice());
  const at = (x) => {
    let k = 0;
    while (k < tf.length - 2 && tf[k + 1][0] < x) k++;
    const a = tf[k], b = tf[k + 1], w = Math.min(1, Math.max(0, (x - a[0]) / (b[0] - a[0] || 1)));
    return a.map((v, c) => (c === 0 ? x : v * (1 - w) + b[c] * w));
  };
  return Array.from({ length: n }, (_, i) => at(i / (n - 1)));
}
function recolour() { st.view.tf = st.view.tf.map((p) => [p[0], ...colourAt(p[0]), p[4]]); }
// The decades of intensity (counts) on the TF's scale s = log I / log I_max (conventions §4):
// [s, label] for 1, 10, 100, ... up to I_max.
function decades() {
  const top = st.info.intensity_max, out = [];
  if (!(top > 1)) return out;
  for (let d = 0; Math.pow(10, d) <= top * 1.0001; d++) out.push([d / Math.log10(top), d === 0 ? '1' : `1e${d}`]);
  return out;
}
// the colour bar beside the view: the TF's colours from s = 0 (bottom) to 1, ticks in counts
function drawColorbar() {
  const c = $('colorbar'), ctx = c.getContext('2d'), W = c.width, H = c.height;
  ctx.clearRect(0, 0, W, H);
  const grad = ctx.createLinearGradient(0, H, 0, 0);
  st.view.tf.forEach((p) => grad.addColorStop(Math.min(1, Math.max(0, p[0])), `rgba(${p[1]},${p[2]},${p[3]},${Math.max(0.15, p[4] / 255)})`));
  ctx.fillStyle = grad;
  ctx.fillRect(4, 0, 16, H);
  ctx.fillStyle = '#ddd'; ctx.strokeStyle = '#ddd'; ctx.font = '20px sans-serif'; ctx.textBaseline = 'middle';
  const ticks = decades();
  st.colorbarTicks = ticks.map((t) => t[1]); // what the bar says, for the end-to-end test
  for (const [sv, label] of ticks) {
    const y = H - sv * H;
    ctx.beginPath(); ctx.moveTo(20, y); ctx.lineTo(26, y); ctx.stroke();
    ctx.fillText(label, 28, Math.min(H - 10, Math.max(10, y)));
  }
}
function drawTf() {
  drawColorbar();
  const c = $('tf'), ctx = c.getContext('2d'), W = c.width, H = c.height, h = st.histogram || st.info.histogram;
  ctx.clearRect(0, 0, W, H);
  const top = Math.log1p(Math.max(...h));
  ctx.fillStyle = '#444';
  h.forEach((n, i) => { const bh = (Math.log1p(n) / top) * H; ctx.fillRect((i * W) / h.length, H - bh, W / h.length - 1, bh); });
  const grad = ctx.createLinearGradient(0, 0, W, 0);
  st.view.tf.forEach((p) => grad.addColorStop(p[0], `rgb(${p[1]},${p[2]},${p[3]})`));
  ctx.fillStyle = grad;
  ctx.fillRect(0, H - 6, W, 6);
  ctx.strokeStyle = '#fff';
  ctx.beginPath();
  st.view.tf.forEach((p, i) => { const x = p[0] * W, y = H - (p[4] / 255) * H; i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
  ctx.stroke();
  st.view.tf.forEach((p) => { ctx.fillStyle = `rgb(${p[1]},${p[2]},${p[3]})`; ctx.beginPath(); ctx.arc(p[0] * W, H - (p[4] / 255) * H, 5, 0, 7); ctx.fill(); ctx.stroke(); });
  // the x axis in counts: the decades along the top
  ctx.fillStyle = '#aaa'; ctx.strokeStyle = '#777'; ctx.font = '10px sans-serif'; ctx.textBaseline = 'top';
  const ticks = decades(), every = Math.max(1, Math.ceil(ticks.length / 8));
  st.tfTicks = [];
  ticks.forEach(([sv, label], k) => {
    const x = sv * W;
    ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, 4); ctx.stroke();
    if (k % every === 0) { ctx.textAlign = k === 0 ? 'left' : x > W - 20 ? 'right' : 'center'; ctx.fillText(label, x, 5); st.tfTicks.push(label); }
  });
  ctx.textAlign = 'left';
}
function tfEditor() {
  const c = $('tf');
  let drag = -1, selected = -1;
  const hex = (p) => '#' + [1, 2, 3].map((k) => Math.round(p[k]).toString(16).padStart(2, '0')).join('');
  $('tf-colour').addEventListener('input', () => {
    const p = st.view.tf[selected];
    if (!p) return;
    const v = $('tf-colour').value;
    p[1] = parseInt(v.slice(1, 3), 16); p[2] = parseInt(v.slice(3, 5), 16); p[3] = parseInt(v.slice(5, 7), 16);
    drawTf(); requestView();
  });
  const at = (e) => { const r = c.getBoundingClientRect(); return [(e.clientX - r.left) / r.width, 1 - (e.clientY - r.top) / r.height]; };
  const hit = (x, y) => st.view.tf.findIndex((p) => Math.abs(p[0] - x) < 0.03 && Math.abs(p[4] / 255 - y) < 0.08);
  c.addEventListener('mousedown', (e) => {
    const [x, y] = at(e);
    drag = hit(x, y);
    if (drag >= 0) { selected = drag; $('tf-colour').value = hex(st.view.tf[drag]); }
    if (drag < 0) { // add a point
      const tf = st.view.tf, a = Math.round(Math.min(1, Math.max(0, y)) * 255);
      const k = tf.findIndex((p) => p[0] > x);
      if (k <= 0) return;
      tf.splice(k, 0, [x, ...colourAt(x), a]);
      drag = selected = k;
      $('tf-colour').value = hex(tf[k]);
      drawTf(); requestView();
    }
  });
  window.addEventListener('mousemove', (e) => {
    if (drag < 0) return;
    const [x, y] = at(e), tf = st.view.tf, p = tf[drag];
    const lo = drag > 0 ? tf[drag - 1][0] + 1e-3 : 0, hi = drag < tf.length - 1 ? tf[drag + 1][0] - 1e-3 : 1;
    p[0] = drag === 0 ? 0 : drag === tf.length - 1 ? 1 : Math.min(hi, Math.max(lo, x));
    p[4] = Math.round(Math.min(1, Math.max(0, y)) * 255);
    drawTf(); requestView();
  });
  window.addEventListener('mouseup', () => { drag = -1; });
  c.addEventListener('dblclick', (e) => {
    const [x, y] = at(e), k = hit(x, y);
    if (k > 0 && k < st.view.tf.length - 1) { st.view.tf.splice(k, 1); drawTf(); requestView(); }
  });
}

// ---- camera controls -------------------------------------------------------------------------
function orbit(dx, dy) {
  const v = st.view, c = centre(), b = basis(v.forward);
  let off = sub(v.eye, c);
  off = rotate(off, [0, 0, 1], -dx * 0.01);
  const side = cross(norm(off), [0, 0, 1]);
  const tilted = rotate(off, side, dy * 0.01);
  if (Math.abs(norm(tilted)[2]) < 0.995) off = tilted;
  v.eye = add(c, off);
  v.forward = norm(sub(c, v.eye));
  void b;
}
function pan(dx, dy) {
  const v = st.view, b = basis(v.forward), k = Math.hypot(...sub(v.eye, centre())) * Math.tan((v.fov * Math.PI) / 360) * 2 / $('image').clientWidth;
  v.eye = add(v.eye, add(mul(b.r, -dx * k), mul(b.u, dy * k)));
}
function cameraControls() {
  const img = $('image');
  let last = null, mode = null, start = null;
  img.addEventListener('contextmenu', (e) => e.preventDefault());
  img.addEventListener('mousedown', (e) => {
    img.focus();
    if (st.trace) return trace(e);
    last = [e.clientX, e.clientY];
    mode = e.ctrlKey ? 'rect' : e.shiftKey || e.button === 2 ? 'pan' : 'orbit';
    start = last;
  });
  img.addEventListener('mousemove', (e) => { if (!last) readoutAt(e); });
  img.addEventListener('mouseleave', () => { $('readout').textContent = ''; });
  window.addEventListener('mousemove', (e) => {
    if (!last) return;
    const dx = e.clientX - last[0], dy = e.clientY - last[1];
    if (mode === 'rect') {
      const r = img.getBoundingClientRect(), box = $('rect');
      Object.assign(box.style, { display: 'block', left: `${Math.min(start[0], e.clientX) - r.left}px`, top: `${Math.min(start[1], e.clientY) - r.top}px`,
        width: `${Math.abs(e.clientX - start[0])}px`, height: `${Math.abs(e.clientY - start[1])}px` });
      return;
    }
    last = [e.clientX, e.clientY];
    if (mode === 'orbit') orbit(dx, dy); else pan(dx, dy);
    requestView();
  });
  window.addEventListener('mouseup', (e) => {
    if (mode === 'rect' && start) { // zoom into the rectangle: aim at its centre, narrow the view
      $('rect').style.display = 'none';
      const r = img.getBoundingClientRect(), v = st.view, b = basis(v.forward), t = Math.tan((v.fov * Math.PI) / 360);
      const cx = ((start[0] + e.clientX) / 2 - r.left) / r.width * 2 - 1, cy = 1 - ((start[1] + e.clientY) / 2 - r.top) / r.height * 2;
      const frac = Math.max(Math.abs(e.clientX - start[0]) / r.width, Math.abs(e.clientY - start[1]) / r.height, 0.02);
      v.forward = norm(add(b.f, add(mul(b.r, cx * t), mul(b.u, cy * t))));
      v.fov = Math.max(0.5, (2 * Math.atan(t * frac) * 180) / Math.PI);
      requestView();
    }
    last = null; mode = null;
  });
  img.addEventListener('wheel', (e) => {
    e.preventDefault();
    const v = st.view, k = Math.exp(Math.sign(e.deltaY) * 0.12);
    v.eye = add(centre(), mul(sub(v.eye, centre()), k));
    requestView();
  }, { passive: false });
  window.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
    const v = st.view, b = basis(v.forward), s = extent() * 0.03, turn = 0.05;
    const moves = { w: b.f, s: mul(b.f, -1), d: b.r, a: mul(b.r, -1), q: b.u, z: mul(b.u, -1) };
    if (moves[e.key]) v.eye = add(v.eye, mul(moves[e.key], s));
    else if (e.key === 'ArrowLeft') v.forward = rotate(v.forward, [0, 0, 1], turn);
    else if (e.key === 'ArrowRight') v.forward = rotate(v.forward, [0, 0, 1], -turn);
    else if (e.key === 'ArrowUp') v.forward = rotate(v.forward, b.r, turn);
    else if (e.key === 'ArrowDown') v.forward = rotate(v.forward, b.r, -turn);
    else if (e.key === 'x') v.fov = Math.max(1, v.fov / 1.1);
    else if (e.key === 'c') v.fov = Math.min(170, v.fov * 1.1);
    else if (e.key === 'X') Object.assign(v, { eye: st.home.eye.slice(), forward: st.home.forward.slice(), fov: st.home.fov });
    else if (e.key === 'g' || e.key === 'n') { st.showGrid = !st.showGrid; drawOverlay(); return; }
    else if (e.key === 'h') { st.showHud = !st.showHud; drawHud(); return; }
    else if (e.key === 'b') { savePng(); return; }
    else if (e.key === 't') { st.trace = !st.trace; drawHud(); return; }
    else return;
    e.preventDefault();
    requestView();
  });
}

// ---- the readout under the cursor: the first point along the pixel's ray that the TF shows
let readoutTimer = null, readoutPixel = null;
function readoutAt(e) {
  const r = $('image').getBoundingClientRect(), v = st.view;
  const i = Math.floor(((e.clientX - r.left) / r.width) * v.size), j = Math.floor(((e.clientY - r.top) / r.height) * v.size);
  if (i < 0 || j < 0 || i >= v.size || j >= v.size) return;
  readoutPixel = [i, j];
  if (readoutTimer) return; // one request at a time, the latest pixel when it is sent
  readoutTimer = setTimeout(async () => {
    const px = readoutPixel;
    try {
      const lattice = st.lattice ? { ub: st.lattice.ub } : {};
      const res = await (await api('/api/trace', { ...viewBody(), ...lattice, pixel: px })).json();
      const h = res.hit, f = (x) => (+x).toPrecision(5);
      st.readout = h ? { pixel: px, q: h.q, hkl: h.hkl || null, value: h.value } : { pixel: px, q: null, value: null };
      $('readout').textContent = h ? `Q (${h.q.map(f).join(', ')}) ${st.info.units}` +
        (h.hkl ? `   HKL (${h.hkl.map(f).join(', ')})` : '') + `   I ${(+h.value).toPrecision(4)} counts`
        : `pixel ${px[0]},${px[1]}: nothing visible along the ray`;
    } catch (err) { /* a readout that fails says nothing; the view goes on */ }
    readoutTimer = null;
  }, 120);
}

// ---- trace, slice, files ---------------------------------------------------------------------
async function trace(e) {
  const r = $('image').getBoundingClientRect(), v = st.view;
  const i = Math.floor(((e.clientX - r.left) / r.width) * v.size), j = Math.floor(((e.clientY - r.top) / r.height) * v.size);
  try {
    const pts = (await (await api('/api/trace', { ...viewBody(), pixel: [i, j] })).json()).points;
    const c = $('trace'), ctx = c.getContext('2d'), W = c.width, H = c.height;
    ctx.clearRect(0, 0, W, H);
    if (!pts.length) { ctx.fillStyle = '#aaa'; ctx.fillText(`pixel ${i},${j}: the ray misses the data`, 8, 20); return; }
    const t0 = pts[0][0], t1 = pts[pts.length - 1][0] || t0 + 1;
    // the plot between margins: t along the bottom (1/A from the eye), 0-1 (s, opacity) on the
    // left, the value's log scale (counts) on the right
    const L = 22, R = W - 40, T = 14, B = H - 14;
    const X = (t) => L + ((t - t0) / (t1 - t0 || 1)) * (R - L), Y = (f) => B - f * (B - T);
    const line = (col, f) => { ctx.strokeStyle = col; ctx.beginPath(); pts.forEach((p, k) => { const x = X(p[0]), y = Y(f(p)); k ? ctx.lineTo(x, y) : ctx.moveTo(x, y); }); ctx.stroke(); };
    const top = Math.max(...pts.map((p) => p[1])), vmax = Math.log1p(top);
    line('#6cf', (p) => Math.log1p(p[1]) / (vmax || 1)); line('#fc6', (p) => p[2]); line('#f66', (p) => p[3]);
    ctx.strokeStyle = '#888'; ctx.strokeRect(L, T, R - L, B - T);
    ctx.fillStyle = '#ddd';
    ctx.fillText(`pixel ${i},${j}: value (log, blue), s (yellow), opacity (red)`, 4, 10);
    const num = (x) => (Math.abs(x) >= 1e4 || (Math.abs(x) < 1e-2 && x !== 0) ? x.toExponential(1) : +x.toPrecision(3)).toString();
    ctx.textAlign = 'center';
    for (const t of [t0, (t0 + t1) / 2, t1]) ctx.fillText(num(t), X(t), H - 2);
    ctx.textAlign = 'right';
    ctx.fillText('1', L - 3, T + 8); ctx.fillText('0', L - 3, B);
    ctx.textAlign = 'left';
    ctx.fillStyle = '#6cf';
    ctx.fillText(num(top), R + 3, T + 8); ctx.fillText('0', R + 3, B);
    ctx.fillStyle = '#ddd';
    ctx.fillText('t, 1/Å', R + 3, H - 2);
    st.traceAxes = { t: [t0, (t0 + t1) / 2, t1].map(num), value: num(top) }; // what the axes say
  } catch (err) { showError(err); }
}
// the TF editor's histogram of the samples the threshold keeps
async function updateHistogram(threshold) {
  try {
    const j = await (await api(`/api/histogram?threshold=${encodeURIComponent(threshold)}`)).json();
    st.histogram = j.histogram; st.histogramSamples = j.samples; drawTf();
  } catch (e) { showError(e); }
}
// the slice panel's plane: of the frame's box (in h, k, l with a lattice), as the 3D planes
async function showSlice() {
  const { lo, hi } = dataFrame(), plane = $('slice-plane').value, at = +$('slice-at').value;
  const axes = { xy: [0, 1, 2], xz: [0, 2, 1], yz: [1, 2, 0] }[plane], [a, b, n] = axes;
  const origin = lo.slice(); origin[n] = lo[n] + at * (hi[n] - lo[n]);
  const u = [0, 0, 0], v = [0, 0, 0]; u[a] = hi[a] - lo[a]; v[b] = hi[b] - lo[b];
  const lattice = st.lattice ? { ub: st.lattice.ub } : {};
  try {
    const res = await api('/api/slice', { view: viewBody(), origin, u, v, width: 300, height: 300, colormap: $('preset').value, ...lattice });
    // where the field lies in the figure, so that a click maps to its point of the plane
    const plot = (res.headers.get('X-RSV-Plot') || '').split(',').map(Number);
    st.slice = { origin, u, v, lattice, plot: plot.length === 4 ? plot : null, picks: [] };
    $('slice').src = URL.createObjectURL(await res.blob());
  } catch (e) { showError(e); }
}
// The line-profile tool: two clicks on the slice, then the field along the line between them
function slicePoint(e) {
  const sl = st.slice, img = $('slice');
  if (!sl || !sl.plot || !img.naturalWidth) return null;
  const r = img.getBoundingClientRect();
  const x = ((e.clientX - r.left) / r.width) * img.naturalWidth, y = ((e.clientY - r.top) / r.height) * img.naturalHeight;
  const [L, T, W, H] = sl.plot, a = (x - L) / W, b = 1 - (y - T) / H;
  if (a < 0 || a > 1 || b < 0 || b > 1) return null;
  return add(sl.origin, add(mul(sl.u, a), mul(sl.v, b)));
}
async function sliceClick(e) {
  const q = slicePoint(e);
  if (!q) return;
  const sl = st.slice;
  sl.picks.push(q);
  if (sl.picks.length < 2) { $('profile-note').textContent = 'click the line\'s other end'; return; }
  const [from, to] = sl.picks;
  sl.picks = [];
  try {
    const j = await (await api('/api/profile', { view: viewBody(), from, to, n: 200, ...sl.lattice })).json();
    st.profile = { from, to, hkl: !!sl.lattice.ub, s: j.s, value: j.value };
    drawProfile();
  } catch (err) { showError(err); }
}
function drawProfile() {
  const p = st.profile, c = $('profile'), ctx = c.getContext('2d'), W = c.width, H = c.height;
  ctx.clearRect(0, 0, W, H);
  const vals = p.value.filter((v) => v > 0), f = (x) => (+x).toPrecision(3);
  $('profile-note').textContent = `(${p.from.map(f).join(', ')}) to (${p.to.map(f).join(', ')})${p.hkl ? ' r.l.u.' : ''}`;
  if (!vals.length) { ctx.fillStyle = '#aaa'; ctx.fillText('no sample within r along the line', 8, 20); return; }
  const d0 = Math.floor(Math.log10(Math.min(...vals))), d1 = Math.max(d0 + 1, Math.ceil(Math.log10(Math.max(...vals))));
  const L = 34, R = W - 8, T = 8, B = H - 18, smax = p.s[p.s.length - 1];
  const X = (sv) => L + (sv / smax) * (R - L), Y = (v) => B - ((Math.log10(v) - d0) / (d1 - d0)) * (B - T);
  ctx.strokeStyle = '#555'; ctx.strokeRect(L, T, R - L, B - T);
  ctx.fillStyle = '#aaa'; ctx.font = '10px sans-serif';
  for (let d = d0; d <= d1; d++) { ctx.fillText(`1e${d}`, 2, Y(Math.pow(10, d)) + 3); }
  ctx.fillText('0', L, H - 4); ctx.textAlign = 'right'; ctx.fillText(`${f(smax)} ${st.info.units}`, R, H - 4); ctx.textAlign = 'left';
  ctx.strokeStyle = '#6cf'; ctx.beginPath();
  let pen = false;
  p.value.forEach((v, i) => { if (!(v > 0)) { pen = false; return; } const x = X(p.s[i]), y = Y(v); pen ? ctx.lineTo(x, y) : ctx.moveTo(x, y); pen = true; });
  ctx.stroke();
  st.profileAxes = { decades: [d0, d1], length: smax };
}
function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob); a.download = name;
  document.body.appendChild(a); a.click(); a.remove();
}
// the field of the current settings on a grid over the data's box (rsv grid's .npy)
async function saveVolume() {
  const n = +$('volume-size').value;
  try {
    const blob = await (await api('/api/grid', { view: viewBody(), shape: [n, n, n] })).blob();
    download(`rsv-volume-${n}.npy`, blob);
  } catch (e) { showError(e); }
}
function savePng() { if (st.finalBlob) download('rsv.png', st.finalBlob); else showError('the full-resolution image is not ready yet'); }
async function saveLegacy() {
  try {
    const j = await (await api('/api/settings/export', viewBody())).json();
    download('config.txt', new Blob([j.config], { type: 'text/plain' }));
    download('color.txt', new Blob([j.color], { type: 'text/plain' }));
  } catch (e) { showError(e); }
}
async function load(files) {
  try {
    const body = {};
    for (const f of files) {
      const text = await f.text();
      if (f.name.endsWith('.json')) { Object.assign(st.view, JSON.parse(text)); continue; }
      if (/^\s*[A-Z_]+\s*=/m.test(text)) body.config = text; else body.color = text;
    }
    if (body.config || body.color) {
      const v = (await (await api('/api/settings/parse', body)).json()).view;
      if (v.width) v.size = v.width;
      delete v.width; delete v.height;
      Object.assign(st.view, v);
    }
    syncControls(); drawTf(); requestView();
  } catch (e) { showError(e); }
}

// ---- controls and start ----------------------------------------------------------------------
function syncControls() {
  const v = st.view;
  for (const k of ['interp', 'mode']) $(k).value = v[k];
  for (const k of ['radius', 'step', 'threshold']) $(k).value = +Number(v[k]).toPrecision(4);
  $('size').value = v.size;
}
function bindControls() {
  for (const k of ['interp', 'mode']) $(k).addEventListener('change', () => { st.view[k] = $(k).value; requestView(); });
  for (const k of ['radius', 'step', 'threshold']) $(k).addEventListener('change', () => {
    const x = +$(k).value;
    if (Number.isFinite(x) && (k === 'threshold' || x > 0)) { st.view[k] = x; requestView(); } else showError(`${k}: not a valid number`);
    if (k === 'threshold' && Number.isFinite(x)) updateHistogram(x);
  });
  $('size').addEventListener('change', () => { st.view.size = +$('size').value; for (const c of ['image', 'overlay']) { $(c).width = $(c).height = st.view.size; } drawOverlay(); requestView(); });
  $('preset').addEventListener('change', () => { recolour(); drawTf(); requestView(); });
  $('tf-reset').addEventListener('click', () => { st.view.tf = thin(st.info.view.tf); drawTf(); requestView(); });
  $('save-png').addEventListener('click', savePng);
  // the view object of docs/api.md (what `rsv render --view rsv-view.json` reads)
  $('save-json').addEventListener('click', () => { const { session: _s, ...v } = viewBody();
    download('rsv-view.json', new Blob([JSON.stringify(v, null, 1)], { type: 'application/json' })); });
  $('save-legacy').addEventListener('click', saveLegacy);
  $('load').addEventListener('change', (e) => load([...e.target.files]));
  $('slice-show').addEventListener('click', showSlice);
  $('save-volume').addEventListener('click', saveVolume);
  $('slice').addEventListener('click', sliceClick);
  for (const id of ['slice-3d', 'slice-at', 'slice-plane']) $(id).addEventListener('input', drawOverlay);
  $('lattice-apply').addEventListener('click', applyLattice);
  $('lattice-clear').addEventListener('click', () => setLattice(null));
}
// ---- the lattice panel: a cell (6 numbers, with an optional orientation U) or a UB (9)
function setLattice(L) {
  st.lattice = L;
  const names = L ? { xy: 'hk', xz: 'hl', yz: 'kl' } : { xy: 'xy', xz: 'xz', yz: 'yz' };
  for (const o of $('slice-plane').options) o.textContent = names[o.value];
  $('lattice-note').textContent = L ? `in h, k, l (r.l.u.): UB (${L.ub.map((x) => (Math.abs(x) < 1e-12 ? 0 : +x.toPrecision(4))).join(', ')})`
    : 'in Q: the box, readout, slices and profiles';
  drawOverlay();
}
async function applyLattice() {
  const nums = (id) => $(id).value.trim() ? $(id).value.trim().split(/[\s,]+/).map(Number) : [];
  const given = nums('lattice'), u = nums('lattice-u');
  if (given.length !== 6 && given.length !== 9) { showError('lattice: give a cell (a, b, c, α, β, γ: 6 numbers) or a UB (9 numbers)'); return; }
  const body = given.length === 6 ? { cell: given } : { ub: given };
  if (u.length) body.orientation = u;
  try { setLattice(await (await api('/api/lattice', body)).json()); showError(null); } catch (e) { showError(e); }
}
async function start() {
  try {
    st.info = await (await api('/api/info')).json();
  } catch (e) { showError(e); return; }
  const d = st.info.view;
  st.view = { size: d.width, eye: d.eye, forward: d.forward, fov: d.fov, radius: d.radius, step: d.step,
              threshold: d.threshold, mode: d.mode, interp: d.interp, tf: thin(d.tf) };
  st.home = { eye: d.eye.slice(), forward: d.forward.slice(), fov: d.fov };
  for (const c of ['image', 'overlay']) { $(c).width = $(c).height = st.view.size; }
  $('source').textContent = `${st.info.source} · ${st.info.samples.toLocaleString()} samples`;
  // the library's colormaps, in its order: the page has no list of its own
  for (const name of st.info.colormap_names) $('preset').add(new Option(name));
  syncControls(); bindControls(); tfEditor(); cameraControls(); drawTf(); drawHud();
  setLattice(st.info.lattice || null);
  requestView();
  pollFrames();
}
start();
