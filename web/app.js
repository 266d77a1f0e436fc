// The page at `/` (README "The page"): edits a plan request, posts it to /v1/plan twice (the
// JSON for the numbers and violations, `Accept: image/svg+xml` for the server's figure), and
// adds the interactions over the figure's markup contract (src/plot/mod.rs): a time cursor
// over all panels with each leg's values, legend clicks that hide a leg, drag to zoom the time
// axis (double-click resets), the violation list, downloads. Plain ES2020, no library, nothing
// from another origin.
'use strict';

const $ = (id) => document.getElementById(id);
const SVG_NS = 'http://www.w3.org/2000/svg';
const QUANTITIES = ['slider_position', 'slider_velocity', 'slider_acceleration', 'force'];
const DEFAULT_REQUEST = {
  waypoints: [
    { pose: [0, 0, 0.93, 0, 0, 0] },
    { pose: [0.05, 0, 0.93, 0, 0, 0] },
    { pose: [0, 0, 0.93, 0, 0, 0], move: 'arc', center: [0.025, 0, 0.93] },
  ],
  limits: { velocity: [0.1, 0.1, 0.1, 1, 1, 1], acceleration: [1, 1, 1, 10, 10, 10] },
  sample_period: 0.01,
};

const state = { answer: null, answerText: '', svgText: '', hidden: new Set(), waypoints: [], robot: null, gcodeLines: null };

/// A plan whose samples at the request's period would exceed the server's whole-body limit is
/// planned again at a period the page chooses: about this many samples over its duration.
const PAGE_SAMPLES = 20000;

// ---- numbers -------------------------------------------------------------------------------

function sig(x, digits = 4) {
  if (x === null || x === undefined) return '∞';
  if (x === 0) return '0';
  const s = Number(x).toPrecision(digits);
  return s.includes('e') ? s : String(Number(s));
}

// ---- the request: JSON text <-> waypoint table and limits form ------------------------------

function readRequest() {
  try {
    const r = JSON.parse($('request').value);
    return r && typeof r === 'object' && !Array.isArray(r) ? r : null;
  } catch (e) {
    return null;
  }
}

function writeRequest(req) {
  $('request').value = JSON.stringify(req, null, 1);
}

const LIMIT_INPUTS = [['slider-velocity', 'velocity'], ['slider-acceleration', 'acceleration'], ['slider-force', 'force']];

function fillForm(req) {
  state.waypoints = Array.isArray(req.waypoints) ? req.waypoints.map((w) => Object.assign({}, w)) : [];
  const body = document.querySelector('#waypoints tbody');
  body.textContent = '';
  state.waypoints.forEach((w, i) => {
    const tr = document.createElement('tr');
    const num = document.createElement('td');
    num.textContent = String(i);
    tr.appendChild(num);
    for (let k = 0; k < 6; k++) {
      const td = document.createElement('td');
      const input = document.createElement('input');
      input.type = 'number';
      input.step = 'any';
      input.value = Array.isArray(w.pose) && w.pose[k] !== undefined ? String(w.pose[k]) : '0';
      input.addEventListener('input', () => {
        const pose = Array.isArray(w.pose) ? w.pose.slice() : [0, 0, 0, 0, 0, 0];
        pose[k] = Number(input.value);
        w.pose = pose;
        formToRequest();
      });
      td.appendChild(input);
      tr.appendChild(td);
    }
    const td = document.createElement('td');
    const sel = document.createElement('select');
    for (const m of ['linear', 'arc', 'rapid']) sel.add(new Option(m, m, false, (w.move || 'linear') === m));
    sel.addEventListener('change', () => {
      if (sel.value === 'linear') delete w.move; else w.move = sel.value;
      formToRequest();
    });
    td.appendChild(sel);
    tr.appendChild(td);
    const rm = document.createElement('td');
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = '×';
    b.title = 'remove this waypoint';
    b.addEventListener('click', () => {
      state.waypoints.splice(i, 1);
      formToRequest();
      fillForm(readRequest() || {});
    });
    rm.appendChild(b);
    tr.appendChild(rm);
    body.appendChild(tr);
  });
  if (document.activeElement !== $('gcode')) $('gcode').value = typeof req.gcode === 'string' ? req.gcode : '';
  $('timing').value = req.timing || '';
  const sl = req.slider_limits || {};
  for (const [id, key] of LIMIT_INPUTS) $(id).value = sl[key] !== undefined ? String(sl[key]) : '';
  $('sample-period').value = req.sample_period !== undefined ? String(req.sample_period) : '';
}

function formToRequest() {
  const req = readRequest() || {};
  if (state.waypoints.length || req.waypoints) req.waypoints = state.waypoints;
  // A G-code program replaces the waypoints (the plan takes exactly one of the two).
  const gcode = $('gcode').value;
  if (gcode.trim()) {
    req.gcode = gcode;
    delete req.waypoints;
  } else {
    delete req.gcode;
  }
  if ($('timing').value) req.timing = $('timing').value; else delete req.timing;
  const sl = Object.assign({}, req.slider_limits || {});
  for (const [id, key] of LIMIT_INPUTS) {
    if ($(id).value !== '') sl[key] = Number($(id).value); else delete sl[key];
  }
  if (Object.keys(sl).length) req.slider_limits = sl; else delete req.slider_limits;
  if ($('sample-period').value !== '') req.sample_period = Number($('sample-period').value); else delete req.sample_period;
  writeRequest(req);
}

// ---- the URL fragment: #request=<base64url of the JSON> -------------------------------------

function toFragment(text) {
  const bytes = new TextEncoder().encode(text);
  let bin = '';
  for (const b of bytes) bin += String.fromCharCode(b);
  return 'request=' + btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

function fromFragment(hash) {
  const m = /^#request=([A-Za-z0-9_-]*)$/.exec(hash);
  if (!m) return null;
  try {
    const bin = atob(m[1].replace(/-/g, '+').replace(/_/g, '/'));
    return new TextDecoder().decode(Uint8Array.from(bin, (c) => c.charCodeAt(0)));
  } catch (e) {
    return null;
  }
}

// ---- calling the service ---------------------------------------------------------------------

function showError(problem) {
  const box = $('error');
  box.querySelector('.title').textContent = problem.title || 'Error';
  box.querySelector('.field').textContent = problem.field ? 'field ' + problem.field + (problem.line ? ' (line ' + problem.line + ', column ' + problem.column + ')' : '') : '';
  box.querySelector('.detail').textContent = problem.detail || '';
  box.hidden = false;
}

async function post(text, accept) {
  const headers = { 'content-type': 'application/json', accept };
  const token = $('token').value.trim();
  if (token) headers.authorization = 'Bearer ' + token;
  const r = await fetch('/v1/plan', { method: 'POST', headers, body: text });
  const body = await r.text();
  if (r.ok) return body;
  let problem;
  try {
    problem = JSON.parse(body);
  } catch (e) {
    problem = { title: r.status + ' ' + r.statusText, detail: body };
  }
  throw problem;
}

/// The robot file of a request: its inline robot, or the named one from the service (null when
/// it cannot be read, e.g. a token without the robots scope: the machine view is then left out).
async function robotOf(req) {
  if (req.robot && typeof req.robot === 'object') return req.robot;
  const name = typeof req.robot === 'string' ? req.robot : 'paper';
  const headers = {};
  const token = $('token').value.trim();
  if (token) headers.authorization = 'Bearer ' + token;
  try {
    const r = await fetch('/v1/robots/' + encodeURIComponent(name), { headers });
    return r.ok ? await r.json() : null;
  } catch (e) {
    return null;
  }
}

async function plan() {
  $('error').hidden = true;
  const text = $('request').value;
  try {
    JSON.parse(text);
  } catch (e) {
    showError({ title: 'Invalid JSON', field: '', detail: e.message });
    return;
  }
  history.replaceState(null, '', '#' + toFragment(text));
  $('status').textContent = 'planning…';
  $('plan').disabled = true;
  try {
    let sent = text;
    let chosen = '';
    let json;
    try {
      json = await post(sent, 'application/json');
    } catch (problem) {
      // Too many samples for a whole answer: plan again at a period the page chooses.
      const period = problem && problem.status === 413 && problem.field === 'sample_period' ? coarserPeriod(problem.detail || '') : null;
      if (period === null) throw problem;
      const req = JSON.parse(text);
      req.sample_period = period;
      sent = JSON.stringify(req);
      chosen = ' at sample_period ' + period + ' s, chosen by the page (the request\'s period gives more samples than the server answers at once: ' + (problem.detail || '') + ')';
      json = await post(sent, 'application/json');
    }
    const svg = await post(sent, 'image/svg+xml');
    const req = JSON.parse(sent);
    const robot = await robotOf(req);
    // The answer and everything drawn from it change together (a test, or a user, that sees
    // the new answer sees its figure and lists).
    state.answerText = json;
    state.answer = JSON.parse(json);
    state.svgText = svg;
    state.robot = robot;
    state.gcodeLines = typeof req.gcode === 'string' ? req.gcode.split(/\r?\n/) : null;
    render();
    const a = state.answer;
    $('status').textContent = a.sample_count + ' samples over ' + sig(a.duration) + ' s' + chosen + (a.checks.ok ? ', no violation' : ', ' + a.checks.violations.length + ' violation(s)') + (a.warnings && a.warnings.length ? ', ' + a.warnings.length + ' warning(s)' : '');
  } catch (problem) {
    $('status').textContent = '';
    showError(problem instanceof Error ? { title: 'Request failed', detail: problem.message } : problem);
  } finally {
    $('plan').disabled = false;
  }
}

/// The sample period for about PAGE_SAMPLES samples over the duration a 413 names ("the plan
/// has N samples (D s at a sample_period of P s) ..."), rounded up to 1, 2 or 5 times a power of
/// ten; null when the message names none.
function coarserPeriod(detail) {
  const m = /\(([0-9]+(?:\.[0-9]+)?(?:e[+-]?[0-9]+)?) s at a sample_period/.exec(detail);
  const duration = m ? Number(m[1]) : NaN;
  if (!(duration > 0) || !Number.isFinite(duration)) return null;
  const raw = duration / PAGE_SAMPLES;
  const p10 = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const k of [1, 2, 5, 10]) if (k * p10 >= raw) return Number((k * p10).toPrecision(1));
  return null;
}

// ---- the figure and its interactions --------------------------------------------------------

function render() {
  const fig = $('figure');
  fig.innerHTML = state.svgText;
  for (const area of fig.querySelectorAll('g.hx-area')) {
    const line = document.createElementNS(SVG_NS, 'line');
    line.setAttribute('class', 'hx-cursor hx-hidden');
    line.setAttribute('stroke', '#b00020');
    line.setAttribute('stroke-width', '1');
    line.setAttribute('y1', area.dataset.y1);
    line.setAttribute('y2', area.dataset.y0);
    area.appendChild(line);
  }
  for (const item of fig.querySelectorAll('g.hx-legend-item')) {
    item.addEventListener('click', () => toggleLeg(item.dataset.leg));
  }
  prepareZoom();
  applyHidden();
  const list = $('violations');
  list.textContent = '';
  for (const v of state.answer.checks.violations) {
    const li = document.createElement('li');
    const who = v.leg === undefined || v.leg === null ? 'machine' : 'leg ' + (v.leg + 1);
    li.textContent = who + ' ' + v.kind + ': first at t = ' + sig(v.first_time) + ' s, worst ' + sig(v.worst_value) + ' at t = ' + sig(v.worst_time) + ' s (limit ' + sig(v.limit) + ')';
    li.dataset.t = String(v.first_time);
    li.addEventListener('click', () => {
      for (const o of list.children) o.classList.remove('on');
      li.classList.add('on');
      setCursor(v.first_time);
    });
    list.appendChild(li);
  }
  const warnings = $('warnings');
  warnings.textContent = '';
  for (const w of state.answer.warnings || []) {
    const li = document.createElement('li');
    const field = document.createElement('span');
    field.className = 'field';
    field.textContent = w.field + (w.line ? ' (line ' + w.line + (w.column ? ', column ' + w.column : '') + ')' : '');
    li.appendChild(field);
    li.appendChild(document.createTextNode(': ' + w.message + (w.count > 1 ? ' (' + w.count + ' times)' : '')));
    warnings.appendChild(li);
  }
  for (const id of ['download-json', 'download-csv', 'download-svg']) $(id).disabled = false;
  $('cursor').hidden = true;
}

/// The G-code block that runs at time t (the answer's `blocks`), or null.
function blockAt(t) {
  const blocks = state.answer && state.answer.blocks;
  if (!Array.isArray(blocks)) return null;
  let best = null;
  for (const b of blocks) {
    if (b.t_start <= t && t <= b.t_end) {
      best = b;
      if (b.t_end > b.t_start) break;
    }
  }
  return best;
}

function toggleLeg(leg) {
  if (state.hidden.has(leg)) state.hidden.delete(leg); else state.hidden.add(leg);
  applyHidden();
}

function applyHidden() {
  for (const g of $('figure').querySelectorAll('g.hx-series, circle.hx-marker')) g.classList.toggle('hx-hidden', state.hidden.has(g.dataset.leg));
  for (const g of $('figure').querySelectorAll('g.hx-legend-item')) g.classList.toggle('hx-off', state.hidden.has(g.dataset.leg));
  for (const tr of $('readout').querySelectorAll('tbody tr')) tr.classList.toggle('hx-off', state.hidden.has(tr.dataset.leg));
}

/// The index of the sample nearest to t.
function nearest(samples, t) {
  let lo = 0;
  let hi = samples.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (samples[mid].t < t) lo = mid; else hi = mid;
  }
  return Math.abs(samples[hi].t - t) < Math.abs(samples[lo].t - t) ? hi : lo;
}

function setCursor(t) {
  const samples = state.answer && state.answer.samples;
  if (!samples || !samples.length) return;
  const k = nearest(samples, t);
  const s = samples[k];
  for (const area of $('figure').querySelectorAll('g.hx-area')) {
    const d = area.dataset;
    const x = Number(d.x0) + (s.t - Number(d.t0)) / (Number(d.t1) - Number(d.t0)) * (Number(d.x1) - Number(d.x0));
    const line = area.querySelector('line.hx-cursor');
    line.setAttribute('x1', x.toFixed(1));
    line.setAttribute('x2', x.toFixed(1));
    line.classList.toggle('hx-hidden', x < Number(d.x0) - 0.5 || x > Number(d.x1) + 0.5);
  }
  drawMachine(s);
  $('cursor').hidden = false;
  $('cursor-time').textContent = 't = ' + sig(s.t, 6) + ' s (sample ' + k + ')';
  const b = blockAt(s.t);
  const lineBox = $('cursor-line');
  lineBox.textContent = '';
  if (b && state.gcodeLines) {
    lineBox.appendChild(document.createTextNode('G-code line ' + b.line + (b.n !== null && b.n !== undefined ? ' (N' + b.n + ')' : '') + ': '));
    const code = document.createElement('code');
    code.textContent = (state.gcodeLines[b.line - 1] || '').trim();
    lineBox.appendChild(code);
  }
  lineBox.hidden = !(b && state.gcodeLines);
  const body = $('readout').querySelector('tbody');
  body.textContent = '';
  for (let leg = 0; leg < 6; leg++) {
    const tr = document.createElement('tr');
    tr.dataset.leg = String(leg + 1);
    const cells = ['leg ' + (leg + 1)].concat(QUANTITIES.map((q) => sig(s[q][leg])));
    for (const c of cells) {
      const td = document.createElement('td');
      td.textContent = c;
      tr.appendChild(td);
    }
    body.appendChild(tr);
  }
  applyHidden();
}

function onMove(e) {
  const plot = e.target.closest && e.target.closest('svg.hx-plot');
  if (!plot || !state.answer) return;
  const area = plot.querySelector('g.hx-area');
  const r = area.querySelector('rect.hx-frame').getBoundingClientRect();
  if (r.width <= 0) return;
  const f = Math.min(1, Math.max(0, (e.clientX - r.left) / r.width));
  const d = area.dataset;
  setCursor(Number(d.t0) + f * (Number(d.t1) - Number(d.t0)));
}

// ---- the machine at the cursor: an orthographic wireframe of rails, sliders, links, platform --

const LEG_COLOURS = ['#000000', '#e69f00', '#56b4e9', '#009e73', '#0072b2', '#d55e00'];

/// Eq. 1: R = R_Y(theta) R_X(psi) R_z(phi), rows.
function rotation(psi, theta, phi) {
  const [sp, cp, st, ct, sf, cf] = [Math.sin(psi), Math.cos(psi), Math.sin(theta), Math.cos(theta), Math.sin(phi), Math.cos(phi)];
  return [
    [ct * cf + sp * st * sf, -ct * sf + sp * st * cf, cp * st],
    [cp * sf, cp * cf, -sp],
    [-st * cf + sp * ct * sf, st * sf + sp * ct * cf, cp * ct],
  ];
}

const add = (a, b) => a.map((x, i) => x + b[i]);
const sub3 = (a, b) => a.map((x, i) => x - b[i]);
const scale = (a, k) => a.map((x) => x * k);
const norm = (a) => Math.hypot(a[0], a[1], a[2]);

/// The machine's points at a sample: the rails' ends, A_i = A0_i + lambda_i a_i and
/// B_i = C + R CB'_i (base frame, z along gravity).
function machinePoints(robot, s) {
  const R = rotation(s.pose[3], s.pose[4], s.pose[5]);
  const c = s.pose.slice(0, 3);
  return robot.legs.map((leg, i) => {
    const axis = sub3(leg.rail_end, leg.rail_start);
    const a = add(leg.rail_start, scale(axis, s.slider_position[i] / norm(axis)));
    const p = leg.platform_joint;
    const b = add(c, R.map((row) => row[0] * p[0] + row[1] * p[1] + row[2] * p[2]));
    return { a0: leg.rail_start, a1: leg.rail_end, a, b };
  });
}

/// Orthographic view from azimuth 35 degrees, 25 degrees above; gravity points down the page.
function project(p) {
  const [az, el] = [35 * Math.PI / 180, 25 * Math.PI / 180];
  const x = Math.cos(az) * p[0] - Math.sin(az) * p[1];
  const depth = Math.sin(az) * p[0] + Math.cos(az) * p[1];
  return [x, -p[2] * Math.cos(el) - depth * Math.sin(el)];
}

function drawMachine(s) {
  const box = $('machine');
  const robot = state.robot;
  if (!robot || !s.pose) {
    box.hidden = true;
    return;
  }
  box.hidden = false;
  const pts = machinePoints(robot, s);
  // The frame fits the rails and the platform at home, so that it stays put along the plan.
  const home = machinePoints(robot, { pose: robot.home, slider_position: s.slider_position });
  const all = home.flatMap((q) => [q.a0, q.a1, q.b]).map(project);
  const xs = all.map((q) => q[0]);
  const ys = all.map((q) => q[1]);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const size = 280;
  const k = (size - 30) / Math.max(x1 - x0, y1 - y0, 1e-9);
  const view = (p) => {
    const q = project(p);
    return [15 + (q[0] - x0) * k, size - 15 - (q[1] - y0) * k];
  };
  const svg = box.querySelector('svg');
  svg.textContent = '';
  svg.setAttribute('viewBox', '0 0 ' + size + ' ' + size);
  const line = (cls, leg, p, q, extra) => {
    const [u, v] = [view(p), view(q)];
    svg.appendChild(svgEl('line', Object.assign({ class: cls, 'data-leg': String(leg + 1), x1: u[0].toFixed(1), y1: u[1].toFixed(1), x2: v[0].toFixed(1), y2: v[1].toFixed(1) }, extra)));
  };
  pts.forEach((q, i) => line('hx-rail', i, q.a0, q.a1, { stroke: '#999', 'stroke-width': '3' }));
  const corners = pts.map((q) => view(q.b).map((v) => v.toFixed(1)).join(',')).join(' ');
  svg.appendChild(svgEl('polygon', { class: 'hx-platform', points: corners, fill: '#1f3b57', 'fill-opacity': '0.15', stroke: '#1f3b57' }));
  pts.forEach((q, i) => {
    const hidden = state.hidden.has(String(i + 1));
    line('hx-link' + (hidden ? ' hx-off' : ''), i, q.a, q.b, { stroke: LEG_COLOURS[i], 'stroke-width': '2', 'data-length': String(norm(sub3(q.b, q.a))) });
    const u = view(q.a);
    svg.appendChild(svgEl('circle', { class: 'hx-slider', 'data-leg': String(i + 1), cx: u[0].toFixed(1), cy: u[1].toFixed(1), r: '4', fill: LEG_COLOURS[i] }));
  });
  $('machine-caption').textContent = 'C = (' + s.pose.slice(0, 3).map((v) => sig(v)).join(', ') + ') m';
}

// ---- zoom: drag across a panel to zoom every panel's time axis, double-click to reset -------

/// Ticks of 1, 2 or 5 x 10^k inside [lo, hi] (the renderer's rule, src/plot/ticks.rs).
function niceTicks(lo, hi, target) {
  const nice = (x, round) => {
    const e = Math.floor(Math.log10(x));
    const f = x / 10 ** e;
    const m = round ? (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) : (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10);
    return m * 10 ** e;
  };
  const step = nice(nice(hi - lo, false) / (target - 1), true);
  const values = [];
  for (let i = Math.ceil(lo / step - 1e-9); i <= Math.floor(hi / step + 1e-9); i++) values.push(i * step);
  return { values, decimals: Math.max(0, -Math.floor(Math.log10(step) + 1e-9)) };
}

function svgEl(name, attrs) {
  const e = document.createElementNS(SVG_NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  return e;
}

/// Moves each panel's bands, series and markers into a clipped group that zoom() transforms.
function prepareZoom() {
  let n = 0;
  for (const area of $('figure').querySelectorAll('g.hx-area')) {
    const d = area.dataset;
    d.t0full = d.t0;
    d.t1full = d.t1;
    const frame = area.querySelector('rect.hx-frame');
    const clip = svgEl('clipPath', { id: 'hx-clip-' + n++ });
    clip.appendChild(svgEl('rect', { x: frame.getAttribute('x'), y: frame.getAttribute('y'), width: frame.getAttribute('width'), height: frame.getAttribute('height') }));
    area.appendChild(clip);
    // The clip outside the transform: a clip path is in the user space of the element it clips.
    const outer = svgEl('g', { class: 'hx-clip', 'clip-path': 'url(#' + clip.id + ')' });
    const g = svgEl('g', { class: 'hx-zoomed' });
    for (const e of area.querySelectorAll('rect.hx-violation, g.hx-series, circle.hx-marker')) g.appendChild(e);
    for (const p of g.querySelectorAll('polyline')) p.setAttribute('vector-effect', 'non-scaling-stroke');
    outer.appendChild(g);
    area.insertBefore(outer, area.querySelector('line.hx-cursor'));
  }
}

/// Shows [ta, tb] of the answer on every panel (the full span: no zoom).
function zoom(ta, tb) {
  for (const area of $('figure').querySelectorAll('g.hx-area')) {
    const d = area.dataset;
    const [t0, t1, x0, x1] = [Number(d.t0full), Number(d.t1full), Number(d.x0), Number(d.x1)];
    const full = ta <= t0 && tb >= t1;
    const [a, b] = full ? [t0, t1] : [Math.max(ta, t0), Math.min(tb, t1)];
    const k = (t1 - t0) / (b - a);
    const e = x0 - k * (x0 + (a - t0) / (t1 - t0) * (x1 - x0));
    const g = area.querySelector('g.hx-zoomed');
    if (full) g.removeAttribute('transform'); else g.setAttribute('transform', 'matrix(' + k + ' 0 0 1 ' + e + ' 0)');
    d.t0 = String(a);
    d.t1 = String(b);
    for (const el of area.querySelectorAll('text.hx-tick-t, line.hx-grid-t, circle.hx-marker')) el.classList.toggle('hx-zoomhide', !full);
    const old = area.querySelector('g.hx-zoom-ticks');
    if (old) old.remove();
    if (full) continue;
    const ticks = svgEl('g', { class: 'hx-zoom-ticks', 'font-size': 10, fill: '#333333' });
    const ts = niceTicks(a, b, 9);
    for (const t of ts.values) {
      const x = (x0 + (t - a) / (b - a) * (x1 - x0)).toFixed(1);
      ticks.appendChild(svgEl('line', { x1: x, x2: x, y1: d.y1, y2: d.y0, stroke: '#e6e6e6' }));
      const label = svgEl('text', { x, y: Number(d.y0) + 13, 'text-anchor': 'middle' });
      label.textContent = t.toFixed(ts.decimals);
      ticks.appendChild(label);
    }
    area.insertBefore(ticks, area.querySelector('g.hx-clip'));
  }
}

const drag = { area: null, x: 0 };

function timeAt(area, clientX) {
  const r = area.querySelector('rect.hx-frame').getBoundingClientRect();
  const f = Math.min(1, Math.max(0, (clientX - r.left) / r.width));
  return Number(area.dataset.t0) + f * (Number(area.dataset.t1) - Number(area.dataset.t0));
}

function onDown(e) {
  const plot = e.target.closest && e.target.closest('svg.hx-plot');
  if (!plot || e.button !== 0) return;
  e.preventDefault();
  drag.area = plot.querySelector('g.hx-area');
  drag.x = e.clientX;
}

function onUp(e) {
  const area = drag.area;
  drag.area = null;
  if (!area || Math.abs(e.clientX - drag.x) < 6) return;
  const [ta, tb] = [timeAt(area, drag.x), timeAt(area, e.clientX)].sort((p, q) => p - q);
  if (tb > ta) zoom(ta, tb);
}

// ---- downloads -------------------------------------------------------------------------------

function download(name, type, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => {
    URL.revokeObjectURL(a.href);
    a.remove();
  }, 0);
}

/// The samples as CSV, in the columns of `hexaslide plan --csv`: t, the pose state when the
/// answer has it, then each leg's slider motion and force.
function csv(answer) {
  const first = answer.samples[0] || {};
  const poseKeys = ['pose', 'velocity', 'acceleration'].filter((k) => Array.isArray(first[k]));
  const names = { pose: ['x', 'y', 'z', 'psi', 'theta', 'phi'], velocity: ['vx', 'vy', 'vz', 'vpsi', 'vtheta', 'vphi'], acceleration: ['ax', 'ay', 'az', 'apsi', 'atheta', 'aphi'] };
  const head = ['t'];
  for (const k of poseKeys) head.push(...names[k]);
  for (const q of QUANTITIES) for (let leg = 1; leg <= 6; leg++) head.push(q + '_' + leg);
  const lines = [head.join(',')];
  for (const s of answer.samples) {
    const row = [s.t];
    for (const k of poseKeys) row.push(...s[k]);
    for (const q of QUANTITIES) row.push(...s[q]);
    lines.push(row.join(','));
  }
  return lines.join('\n') + '\n';
}

// ---- start -----------------------------------------------------------------------------------

function loadFragment() {
  const text = fromFragment(location.hash);
  if (text === null) return false;
  $('request').value = text;
  const req = readRequest();
  if (req) fillForm(req);
  plan();
  return true;
}

document.addEventListener('DOMContentLoaded', () => {
  $('plan').addEventListener('click', plan);
  $('request').addEventListener('input', () => {
    const req = readRequest();
    if (req) fillForm(req);
  });
  $('add-row').addEventListener('click', () => {
    const last = state.waypoints[state.waypoints.length - 1];
    state.waypoints.push({ pose: last && Array.isArray(last.pose) ? last.pose.slice() : [0, 0, 0.93, 0, 0, 0] });
    formToRequest();
    fillForm(readRequest() || {});
  });
  for (const id of ['gcode', 'timing', 'slider-velocity', 'slider-acceleration', 'slider-force', 'sample-period']) {
    $(id).addEventListener('input', formToRequest);
  }
  $('figure').addEventListener('mousemove', onMove);
  $('figure').addEventListener('mousedown', onDown);
  window.addEventListener('mouseup', onUp);
  $('figure').addEventListener('dblclick', () => zoom(-Infinity, Infinity));
  $('download-json').addEventListener('click', () => download('plan.json', 'application/json', state.answerText));
  $('download-csv').addEventListener('click', () => download('plan.csv', 'text/csv', csv(state.answer)));
  $('download-svg').addEventListener('click', () => download('plan.svg', 'image/svg+xml', state.svgText));
  window.addEventListener('hashchange', loadFragment);
  if (!loadFragment()) {
    writeRequest(DEFAULT_REQUEST);
    fillForm(DEFAULT_REQUEST);
  }
});
