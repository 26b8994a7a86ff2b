// relievo studio: the page. Talks to the server of crates/studio (src/server.rs):
// GET /api/graph, GET /api/events (server-sent events), POST /api/param, GET|POST /api/cues,
// GET /api/file. GETs carry the session cookie; POSTs the X-Relievo-Token header.
import * as THREE from 'three';
import { GLTFLoader } from '/static/vendor/three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from '/static/vendor/three/examples/jsm/controls/OrbitControls.js';

const TOKEN = document.querySelector('meta[name=relievo-token]').content;
const SVGNS = 'http://www.w3.org/2000/svg';
const $ = (sel) => document.querySelector(sel);

// Everything a test (or a curious person in the console) may want to look at.
const studio = window.studio = {
  graph: null, states: {}, passes: 0, lastPass: null, selected: null,
  timings: [], pending: null, reliefLoads: 0, cueSaves: 0, ready: false,
};

function el(tag, attrs = {}, ...kids) {
  const e = tag.startsWith('svg:') ? document.createElementNS(SVGNS, tag.slice(4)) : document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.setAttribute('class', v);
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (v !== null && v !== undefined) e.setAttribute(k, v);
  }
  for (const k of kids) if (k !== null && k !== undefined) e.append(k);
  return e;
}

async function post(path, body) {
  const r = await fetch(path, {
    method: 'POST', body: JSON.stringify(body),
    headers: { 'Content-Type': 'application/json', 'X-Relievo-Token': TOKEN },
  });
  let data = null;
  try { data = await r.json(); } catch (_) { data = { error: `HTTP ${r.status}` }; }
  return { ok: r.ok, status: r.status, data };
}

function ronString(s) {
  return '"' + s.replace(/\\/g, '\\\\').replace(/"/g, '\\"').replace(/\n/g, '\\n').replace(/\t/g, '\\t') + '"';
}

// ---------------------------------------------------------------- graph diagram
const W = 136, H = 44, DX = 160, DY = 56, PAD = 10;

function drawDiagram(g) {
  const svg = $('#diagram');
  svg.replaceChildren();
  const pos = {};
  let maxX = 0, maxY = 0;
  for (const n of g.nodes) {
    const x = PAD + n.layer * DX, y = PAD + n.row * DY;
    pos[n.id] = { x, y };
    maxX = Math.max(maxX, x + W); maxY = Math.max(maxY, y + H);
  }
  // The whole graph in view: drawn to the card's width (never above natural size).
  svg.setAttribute('viewBox', `0 0 ${maxX + PAD} ${maxY + PAD}`);
  svg.style.width = '100%';
  svg.style.maxWidth = `${maxX + PAD}px`;
  for (const n of g.nodes) {
    for (const e of n.inputs) {
      const a = pos[e.from], b = pos[n.id];
      if (!a) continue;
      const x1 = a.x + W, y1 = a.y + H / 2, x2 = b.x, y2 = b.y + H / 2, mx = (x1 + x2) / 2;
      svg.append(el('svg:path', { class: 'edge', d: `M${x1},${y1} C${mx},${y1} ${mx},${y2} ${x2},${y2}` },
        el('svg:title', {}, `${e.from}.${e.from_port} → ${n.id}.${e.port}`)));
    }
  }
  for (const n of g.nodes) {
    const { x, y } = pos[n.id];
    const grp = el('svg:g', { class: 'node', 'data-id': n.id, transform: `translate(${x},${y})`,
      onclick: () => select(n.id) },
      el('svg:rect', { width: W, height: H }),
      el('svg:rect', { class: 'prog', width: 0, height: H }),
      el('svg:rect', { class: 'bar', width: 6, height: H }),
      el('svg:text', { x: 12, y: 16 }, n.id),
      el('svg:text', { class: 'kind', x: 12, y: 30 }, n.kind),
      el('svg:text', { class: 'time', x: W - 6, y: 40, 'text-anchor': 'end' }, ''),
      el('svg:title', {}, ''));
    svg.append(grp);
    applyState(n.id, studio.states[n.id]);
  }
  markSelected();
}

function applyState(id, s) {
  const g = document.querySelector(`#diagram .node[data-id="${CSS.escape(id)}"]`);
  if (!g || !s) return;
  g.setAttribute('class', `node ${s.state}${studio.selected === id ? ' selected' : ''}`);
  const t = g.querySelector('text.time');
  t.textContent = s.state === 'computing' ? 'computing…' : `${s.state} ${s.ms !== undefined ? fmtMs(s.ms) : ''}`;
  g.querySelector('title').textContent = s.error ? `${s.state}: ${s.error}` : s.state;
  if (s.state !== 'computing') g.querySelector('.prog').setAttribute('width', 0);
}

function fmtMs(ms) { return ms >= 1000 ? `${(ms / 1000).toFixed(2)} s` : `${ms.toFixed(0)} ms`; }

function markSelected() {
  for (const g of document.querySelectorAll('#diagram .node')) {
    g.classList.toggle('selected', g.dataset.id === studio.selected);
  }
}

// ---------------------------------------------------------------- node panel
function select(id) {
  studio.selected = id;
  markSelected();
  drawPanel();
}

function errorsFor(id) {
  return (studio.graph?.errors || []).filter((e) => e.node === id);
}

function drawPanel() {
  const g = studio.graph, panel = $('#panel');
  const n = g?.nodes.find((m) => m.id === studio.selected);
  if (!n) return;
  const s = studio.states[n.id];
  const kids = [
    el('h3', {}, n.id, ' ', el('span', { class: 'kind' }, n.kind)),
    el('div', { class: 'hint' }, `line ${n.line}` + (s ? ` · ${s.state}${s.ms !== undefined ? ' in ' + fmtMs(s.ms) : ''}` : '')),
  ];
  if (s?.error) kids.push(el('p', { class: 'error node-error' }, s.error));
  kids.push(el('p', { class: 'doc' }, n.doc));
  if (n.inputs.length) kids.push(el('div', {}, 'inputs: ', n.inputs.map((e) => `${e.port} ← ${e.from}.${e.from_port}`).join(', ')));
  if (n.outputs.length) kids.push(el('div', {}, 'outputs: ', n.outputs.map((o) => `${o.name} (${o.ty})`).join(', ')));
  const loose = errorsFor(n.id).filter((e) => !e.param || !n.params.some((p) => p.name === e.param));
  for (const e of loose) kids.push(el('p', { class: 'error' }, e.text));
  for (const p of n.params) kids.push(paramControl(n, p));
  const old = [...panel.querySelectorAll('figure')];
  for (const f of n.files) {
    if (f.ext === 'png' && f.version) kids.push(figure(f, old));
  }
  panel.replaceChildren(...kids);
}

function paramControl(n, p) {
  const c = p.control, id = `param-${p.name}`;
  let input;
  const send = (ron) => editParam(n.id, p.name, ron, box);
  if (c.type === 'bool') {
    input = el('input', { type: 'checkbox', id, name: p.name });
    input.checked = p.value === true;
    input.addEventListener('change', () => send(input.checked ? 'true' : 'false'));
  } else if (c.type === 'enum') {
    input = el('select', { id, name: p.name }, ...c.options.map((o) => el('option', { value: o }, o)));
    input.value = p.value;
    input.addEventListener('change', () => send(input.value));
  } else if (c.type === 'integer' || c.type === 'number') {
    input = el('input', { type: 'number', id, name: p.name, step: c.type === 'integer' ? 1 : 'any',
      min: c.min, max: c.max });
    input.value = p.value;
    input.addEventListener('change', () => send(input.value.trim() === '' ? 'x' : input.value.trim()));
  } else if (c.type === 'path' || c.type === 'string') {
    input = el('input', { type: 'text', id, name: p.name });
    input.value = p.value ?? '';
    input.addEventListener('change', () => send(ronString(input.value)));
  } else {
    input = el('input', { type: 'text', id, name: p.name });
    input.value = p.ron;
    input.addEventListener('change', () => send(input.value));
  }
  const err = el('div', { class: 'error param-error', 'data-param': p.name });
  for (const e of errorsFor(n.id).filter((e) => e.param === p.name)) err.textContent = e.text;
  const box = el('div', { class: `param${p.written ? '' : ' default'}`, 'data-param': p.name },
    el('label', { for: id }, p.name), el('span', { class: 'ty' }, p.ty + (p.constraint ? `, ${p.constraint}` : '') + (p.written ? '' : ` (default ${p.default})`)),
    input, err, p.doc ? el('div', { class: 'pdoc' }, p.doc) : null);
  return box;
}

async function editParam(node, param, value, box) {
  const err = box.querySelector('.param-error');
  err.textContent = '';
  const t0 = performance.now();
  // Pending before the request: the watcher's pass can reach the page before the reply does.
  const pend = { what: `${node}.${param} = ${value}`, t0, pass: null };
  studio.pending = pend;
  const r = await post('/api/param', { node, param, value });
  if (r.ok) {
    setStatus(`saved ${node}.${param}; re-running…`);
  } else {
    if (studio.pending === pend) studio.pending = null;
    const errs = r.data.errors || [];
    err.textContent = errs.length ? errs.map((e) => e.text).join('\n') : (r.data.error || `HTTP ${r.status}`);
  }
}

// ---------------------------------------------------------------- outputs
// Keeps the <img> of a file whose version did not change, so only new pictures load.
function figure(f, old) {
  const keep = old.find((fig) => fig.dataset.url === f.url);
  if (keep) return keep;
  return el('figure', { 'data-node': f.node, 'data-url': f.url }, el('img', { src: f.url, alt: f.name }),
    el('figcaption', {}, `${f.node}: ${f.name}`));
}

function drawGallery(g) {
  const gal = $('#gallery'), old = [...gal.querySelectorAll('figure')];
  gal.replaceChildren(...g.gallery.filter((f) => f.version).map((f) => figure(f, old)));
}

function imagesLoaded() {
  const imgs = [...document.querySelectorAll('#gallery img, #panel img, #cue-editor img')];
  return Promise.all(imgs.map((i) => i.decode().catch(() => null)));
}

// ---------------------------------------------------------------- relief view
const relief = { renderer: null, scene: null, camera: null, controls: null, object: null, version: null, framed: false };

function setupRelief() {
  const host = $('#relief');
  host.replaceChildren();
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio);
  host.append(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xe9e6e0);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8378, 1.6));
  const key = new THREE.DirectionalLight(0xffffff, 2.2);
  key.position.set(-1, 1.2, 1.5);
  scene.add(key);
  const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 1000);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.addEventListener('change', renderRelief);
  Object.assign(relief, { renderer, scene, camera, controls, key });
  new ResizeObserver(resizeRelief).observe(host);
  resizeRelief();
}

function resizeRelief() {
  const host = $('#relief');
  const w = host.clientWidth, h = host.clientHeight;
  if (!relief.renderer || !w || !h) return;
  relief.renderer.setSize(w, h, false);
  relief.camera.aspect = w / h;
  relief.camera.updateProjectionMatrix();
  renderRelief();
}

function renderRelief() { if (relief.renderer) relief.renderer.render(relief.scene, relief.camera); }

function loadRelief(glb) {
  if (!glb || !glb.version || glb.version === relief.version) return;
  if (!relief.renderer) setupRelief();
  relief.version = glb.version;
  $('#relief-file').textContent = `${glb.node}: ${glb.name}`;
  new GLTFLoader().load(glb.url, (gltf) => {
    if (relief.object) {
      relief.scene.remove(relief.object);
      relief.object.traverse((o) => { o.geometry?.dispose(); (Array.isArray(o.material) ? o.material : [o.material]).forEach((m) => { m?.map?.dispose(); m?.dispose(); }); });
    }
    relief.object = gltf.scene;
    relief.scene.add(gltf.scene);
    if (!relief.framed) frameRelief(gltf.scene);
    renderRelief();
    studio.reliefLoads += 1;
  }, undefined, (e) => { $('#relief-file').textContent = `cannot load ${glb.name}: ${e.message || e}`; });
}

// Looks at the relief face on: along its thinnest axis, from the side its heights rise to.
function frameRelief(obj) {
  const box = new THREE.Box3().setFromObject(obj);
  const size = box.getSize(new THREE.Vector3()), c = box.getCenter(new THREE.Vector3());
  const axes = ['x', 'y', 'z'].sort((a, b) => size[a] - size[b]);
  const dir = new THREE.Vector3(); dir[axes[0]] = 1;
  const up = new THREE.Vector3(); up[axes[2] === 'y' || axes[1] === 'y' ? 'y' : axes[1]] = 1;
  const dist = Math.max(size[axes[1]], size[axes[2]]) * 1.9;
  const tilt = new THREE.Vector3().copy(up).multiplyScalar(-0.35 * dist);
  relief.camera.up.copy(up);
  relief.camera.position.copy(c).addScaledVector(dir, dist).add(tilt);
  relief.camera.near = dist / 100; relief.camera.far = dist * 10;
  relief.camera.updateProjectionMatrix();
  relief.controls.target.copy(c);
  relief.controls.update();
  relief.framed = true;
}

// ---------------------------------------------------------------- cue editor
const cueEd = { entry: null, cues: { slopes: [], curvatures: [] }, sel: null, drag: null, natW: 0, natH: 0, imgVersion: null };

async function loadCues(entry) {
  cueEd.entry = entry;
  $('#cue-file').textContent = entry ? `${entry.node}: ${entry.path || '(no cue file yet: the first cue creates one)'}` : '';
  if (!entry) return;
  const r = await fetch(`/api/cues?node=${encodeURIComponent(entry.node)}`);
  const d = await r.json();
  if (!cueEd.drag) cueEd.cues = d.cues;
  $('#cue-error').textContent = d.error || inflateError();
  drawCueEditor();
}

function inflateError() {
  const s = cueEd.entry && studio.states[cueEd.entry.node];
  return s && s.state === 'failed' ? `${cueEd.entry.node} failed: ${s.error}` : '';
}

function drawCueEditor() {
  const host = $('#cue-editor'), e = cueEd.entry;
  if (!e || !e.image || !e.image.version) return;
  let img = host.querySelector('img'), svg = host.querySelector('svg');
  if (!img) {
    img = el('img', { alt: 'strokes' });
    svg = el('svg:svg', { preserveAspectRatio: 'none' });
    host.replaceChildren(img, svg);
    svg.addEventListener('pointerdown', cueDown);
    svg.addEventListener('pointermove', cueMove);
    svg.addEventListener('pointerup', cueUp);
    img.addEventListener('load', () => { cueEd.natW = img.naturalWidth; cueEd.natH = img.naturalHeight; drawCueMarks(); });
  }
  if (cueEd.imgVersion !== e.image.version) { cueEd.imgVersion = e.image.version; img.src = e.image.url; }
  drawCueMarks();
}

function drawCueMarks() {
  const svg = $('#cue-editor svg');
  if (!svg || !cueEd.natW) return;
  svg.setAttribute('viewBox', `0 0 ${cueEd.natW} ${cueEd.natH}`);
  const r = Math.max(1.5, cueEd.natW / 90), gain = slopeGain();
  const kids = [el('svg:defs', {}, el('svg:marker', { id: 'arrow', viewBox: '0 0 10 10', refX: 8, refY: 5,
    markerWidth: 5, markerHeight: 5, orient: 'auto-start-reverse' }, el('svg:path', { d: 'M0,0 L10,5 L0,10 z', fill: '#ff3b30' })))];
  cueEd.cues.slopes.forEach((c, i) => {
    const x = c.x + 0.5, y = c.y + 0.5;
    kids.push(el('svg:g', { class: `cue slope${isSel('slopes', i) ? ' selected' : ''}`, 'data-kind': 'slopes', 'data-i': i },
      el('svg:line', { x1: x, y1: y, x2: x + c.slope[0] / gain, y2: y + c.slope[1] / gain }),
      el('svg:circle', { cx: x, cy: y, r }),
      el('svg:title', {}, `slope (${c.slope[0]}, ${c.slope[1]}) at (${c.x}, ${c.y})`)));
  });
  cueEd.cues.curvatures.forEach((c, i) => {
    kids.push(el('svg:g', { class: `cue curv ${c.curvature >= 0 ? 'pos' : 'neg'}${isSel('curvatures', i) ? ' selected' : ''}`, 'data-kind': 'curvatures', 'data-i': i },
      el('svg:circle', { cx: c.x + 0.5, cy: c.y + 0.5, r: r * (1 + Math.min(1.5, Math.abs(c.curvature) * 3)) }),
      el('svg:title', {}, `curvature ${c.curvature} at (${c.x}, ${c.y})`)));
  });
  if (cueEd.drag?.mode === 'new' && cueEd.drag.p1) {
    const { p0, p1 } = cueEd.drag;
    kids.push(el('svg:line', { class: 'draft', x1: p0.x + 0.5, y1: p0.y + 0.5, x2: p1.x + 0.5, y2: p1.y + 0.5 }));
  }
  svg.replaceChildren(...kids);
  drawCueSelection();
}

function isSel(kind, i) { return cueEd.sel && cueEd.sel.kind === kind && cueEd.sel.i === i; }
function slopeGain() { return Math.max(1e-4, parseFloat($('#slope-gain').value) || 0.02); }

function drawCueSelection() {
  const box = $('#cue-selected');
  if (!cueEd.sel) { box.replaceChildren(); return; }
  const c = cueEd.cues[cueEd.sel.kind][cueEd.sel.i];
  if (!c) { cueEd.sel = null; box.replaceChildren(); return; }
  const what = cueEd.sel.kind === 'slopes' ? `slope (${c.slope.map((v) => v.toFixed(3)).join(', ')})` : `curvature ${c.curvature}`;
  box.replaceChildren(`${what} at (${c.x}, ${c.y}) `, el('button', { id: 'cue-delete', onclick: deleteSelectedCue }, 'Delete'));
}

function imagePoint(ev) {
  const rect = $('#cue-editor img').getBoundingClientRect();
  const fx = (ev.clientX - rect.left) / rect.width, fy = (ev.clientY - rect.top) / rect.height;
  const x = Math.min(cueEd.natW - 1, Math.max(0, Math.floor(fx * cueEd.natW)));
  const y = Math.min(cueEd.natH - 1, Math.max(0, Math.floor(fy * cueEd.natH)));
  return { x, y, sx: ev.clientX, sy: ev.clientY, fx: fx * cueEd.natW, fy: fy * cueEd.natH };
}

function cueDown(ev) {
  ev.preventDefault();
  $('#cue-editor svg').setPointerCapture(ev.pointerId);
  const p = imagePoint(ev), mark = ev.target.closest('.cue');
  if (mark) {
    cueEd.sel = { kind: mark.dataset.kind, i: +mark.dataset.i };
    cueEd.drag = { mode: 'move', p0: p, moved: false };
  } else {
    cueEd.drag = { mode: 'new', p0: p, p1: null };
  }
  drawCueMarks();
}

function cueMove(ev) {
  const d = cueEd.drag;
  if (!d) return;
  const p = imagePoint(ev);
  if (d.mode === 'move') {
    const c = cueEd.cues[cueEd.sel.kind][cueEd.sel.i];
    if (p.x !== c.x || p.y !== c.y) { c.x = p.x; c.y = p.y; d.moved = true; }
  } else {
    d.p1 = p;
  }
  drawCueMarks();
}

function cueUp(ev) {
  const d = cueEd.drag;
  cueEd.drag = null;
  if (!d) return;
  const p = imagePoint(ev);
  if (d.mode === 'move') {
    if (d.moved) saveCues();
    drawCueMarks();
    return;
  }
  const screen = Math.hypot(p.sx - d.p0.sx, p.sy - d.p0.sy);
  if (screen < 4) {
    cueEd.cues.curvatures.push({ x: d.p0.x, y: d.p0.y, curvature: parseFloat($('#curv-value').value) || 0.1 });
    cueEd.sel = { kind: 'curvatures', i: cueEd.cues.curvatures.length - 1 };
  } else {
    const g = slopeGain(), r4 = (v) => Math.round(v * 1e4) / 1e4;
    cueEd.cues.slopes.push({ x: d.p0.x, y: d.p0.y, slope: [r4((p.fx - d.p0.x - 0.5) * g), r4((p.fy - d.p0.y - 0.5) * g)] });
    cueEd.sel = { kind: 'slopes', i: cueEd.cues.slopes.length - 1 };
  }
  drawCueMarks();
  saveCues();
}

function deleteSelectedCue() {
  if (!cueEd.sel) return;
  cueEd.cues[cueEd.sel.kind].splice(cueEd.sel.i, 1);
  cueEd.sel = null;
  drawCueMarks();
  saveCues();
}

document.addEventListener('keydown', (ev) => {
  if ((ev.key === 'Delete' || ev.key === 'Backspace') && cueEd.sel && !(ev.target instanceof HTMLInputElement)) {
    ev.preventDefault();
    deleteSelectedCue();
  }
});

async function saveCues() {
  const t0 = performance.now();
  // Pending before the request: the watcher's pass can reach the page before the reply does.
  const pend = { what: `cues of ${cueEd.entry.node}`, t0, pass: null };
  studio.pending = pend;
  const r = await post('/api/cues', { node: cueEd.entry.node, cues: cueEd.cues });
  if (r.ok) {
    studio.cueSaves += 1;
    $('#cue-error').textContent = '';
    setStatus(`saved ${r.data.path}; re-running…`);
  } else {
    if (studio.pending === pend) studio.pending = null;
    $('#cue-error').textContent = r.data.error || `HTTP ${r.status}`;
  }
}

// ---------------------------------------------------------------- live updates
function setStatus(s) { $('#status').textContent = s; }

async function refresh() {
  const g = await (await fetch('/api/graph')).json();
  studio.graph = g;
  Object.assign(studio.states, g.states || {});
  $('#file').textContent = g.file;
  $('#description').textContent = g.description || '';
  $('#graph-errors').replaceChildren(...(g.errors || []).map((e) => el('div', { class: 'error' }, e.text)));
  if (g.errors?.length) $('#graph-errors').prepend('the graph on disk does not check; the last good outputs stay:');
  drawDiagram(g);
  drawGallery(g);
  if (studio.selected) drawPanel();
  loadRelief(g.glb);
  await loadCues(g.cues?.[0] || null);
  studio.ready = true;
}

async function onPass(p) {
  studio.passes += 1;
  studio.lastPass = p;
  const pend = studio.pending;
  const tPass = performance.now();
  await refresh();
  await imagesLoaded();
  const tShown = performance.now();
  if (p.valid) {
    setStatus(`pass ${p.pass}: ${p.ok ? 'ok' : 'failed: ' + (p.failed || []).join(', ')} · ${p.computed.length} computed in ${fmtMs(p.wall_ms)}`);
  } else {
    setStatus(`pass ${p.pass}: the graph does not check`);
  }
  if (pend && pend.t0 < tPass && p.changed.length) {
    studio.pending = null;
    studio.timings.push({ what: pend.what, pass: p.pass, total_ms: tShown - pend.t0, run_ms: p.wall_ms || 0,
      beyond_run_ms: tShown - pend.t0 - (p.wall_ms || 0) });
  }
}

function connect() {
  const es = new EventSource('/api/events');
  es.addEventListener('hello', (ev) => {
    const h = JSON.parse(ev.data);
    Object.assign(studio.states, h.nodes);
    for (const [id, s] of Object.entries(h.nodes)) applyState(id, s);
    if (h.last && h.last.pass) setStatus(`pass ${h.last.pass} done`);
  });
  es.addEventListener('node', (ev) => {
    const { id, state } = JSON.parse(ev.data);
    studio.states[id] = state;
    applyState(id, state);
    if (state.state === 'computing') setStatus(`computing ${id}…`);
  });
  es.addEventListener('progress', (ev) => {
    const p = JSON.parse(ev.data);
    const g = document.querySelector(`#diagram .node[data-id="${CSS.escape(p.id)}"] .prog`);
    if (g && p.total) g.setAttribute('width', p.done ? 0 : (W * p.pos) / p.total);
    if (!p.done) setStatus(`${p.id}: ${p.label} ${p.pos}/${p.total}`);
  });
  es.addEventListener('pass', (ev) => { onPass(JSON.parse(ev.data)); });
  es.onerror = () => setStatus('disconnected from relievo studio (retrying)…');
}

refresh().then(connect);
