// COADM's replay viewer: the page `coadm view` serves or writes. Reads the
// data inlined in the page (window.COADM_VIEW_DATA) or served beside it
// (data.json), and replays one scenario at a time in 3-D with every method
// flown on it overlaid or side by side.
//
// URL hash options (also what `coadm view --frames` uses):
//   #group=K&t=SECONDS&mode=overlay|side&follow=free|swarm|N&play=0|1&speed=X&ui=0
// window.coadmViewer is the page's API for scripts and tests.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

import { decodeData, uavAt } from './data.js';
import { METHOD_COLOURS, ScenarioScene, UAV_COLOURS } from './scene.js';

const $ = (id) => document.getElementById(id);
const hex = (c) => `#${c.toString(16).padStart(6, '0')}`;

function fmt(x, digits = 1) {
  return typeof x === 'number' && Number.isFinite(x) ? x.toFixed(digits) : '–';
}

function showError(message) {
  const box = $('errors');
  const line = document.createElement('div');
  line.textContent = message;
  box.appendChild(line);
  box.hidden = false;
}

function parseHash() {
  const out = {};
  for (const part of window.location.hash.replace(/^#/, '').split('&')) {
    if (!part) continue;
    const [k, v = ''] = part.split('=');
    out[decodeURIComponent(k)] = decodeURIComponent(v);
  }
  return out;
}

class Viewer {
  constructor(data, opts) {
    this.data = data;
    this.byId = new Map(data.episodes.map((e) => [e.id, e]));
    this.mode = opts.mode === 'side' ? 'side' : 'overlay';
    this.follow = opts.follow || 'free';
    this.speed = Number(opts.speed) > 0 ? Number(opts.speed) : 1;
    this.playing = opts.play === '1';
    this.t = 0;
    this.options = { modelScale: Number(opts.scale) > 0 ? Number(opts.scale) : 0, colourBy: 'uav' };
    const canvas = $('view');
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.1, 5000);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = false;
    this.buildUi();
    const g = Math.min(Math.max(0, Number(opts.group) || 0), data.groups.length - 1);
    this.selectGroup(g);
    if (opts.t !== undefined) this.setTime(Number(opts.t) || 0);
    window.addEventListener('resize', () => this.render());
    this.last = performance.now();
    const loop = (now) => {
      const dt = (now - this.last) / 1000;
      this.last = now;
      if (this.playing && this.view) {
        let t = this.t + dt * this.speed;
        if (t >= this.view.duration) { t = this.view.duration; this.setPlaying(false); }
        this.setTime(t);
      } else if (this.follow !== 'free') {
        this.render();
      }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  buildUi() {
    const sel = $('group');
    this.data.groups.forEach((g, k) => {
      const o = document.createElement('option');
      o.value = String(k);
      o.textContent = g.title;
      sel.appendChild(o);
    });
    sel.addEventListener('change', () => this.selectGroup(Number(sel.value)));
    $('mode').value = this.mode;
    $('mode').addEventListener('change', () => this.setMode($('mode').value));
    $('play').addEventListener('click', () => {
      if (!this.playing && this.t >= this.view.duration) this.setTime(0);
      this.setPlaying(!this.playing);
    });
    $('speed').value = String(this.speed);
    $('speed').addEventListener('change', () => { this.speed = Number($('speed').value); });
    $('time').addEventListener('input', () => this.setTime(Number($('time').value)));
    $('back').addEventListener('click', () => this.step(-1));
    $('fwd').addEventListener('click', () => this.step(1));
    $('follow').addEventListener('change', () => { this.follow = $('follow').value; this.frameCamera(); this.render(); });
    for (const name of ['trails', 'links', 'slots', 'shells']) {
      $(name).addEventListener('change', () => { this.view.setOption(name, $(name).checked); this.render(); });
    }
    window.addEventListener('keydown', (e) => {
      if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
      if (e.code === 'Space') { e.preventDefault(); $('play').click(); }
      if (e.code === 'ArrowRight') this.step(1);
      if (e.code === 'ArrowLeft') this.step(-1);
    });
    this.controls.addEventListener('change', () => this.render());
  }

  // Overlaid methods are told apart by colour (one per method), side by
  // side ones keep a colour per UAV: a change of mode rebuilds the swarms.
  setMode(mode) {
    this.mode = mode === 'side' ? 'side' : 'overlay';
    $('mode').value = this.mode;
    const camera = this.camera.position.clone(), target = this.controls.target.clone();
    this.selectGroup(this.groupIndex, false);
    this.camera.position.copy(camera);
    this.controls.target.copy(target);
    this.controls.update();
    this.render();
  }

  selectGroup(k, reframe = true) {
    if (this.view) {
      this.scene = null;
      this.view.dispose();
    }
    this.groupIndex = k;
    $('group').value = String(k);
    const group = this.data.groups[k];
    this.episodes = group.episodes.map((id) => this.byId.get(id));
    this.options.colourBy = this.mode === 'overlay' && this.episodes.length > 1 ? 'method' : 'uav';
    this.view = new ScenarioScene(this.episodes, this.options);
    for (const name of ['trails', 'links', 'slots', 'shells']) this.view.setOption(name, $(name).checked);
    const follow = $('follow');
    follow.innerHTML = '';
    const add = (value, text) => {
      const o = document.createElement('option');
      o.value = value;
      o.textContent = text;
      follow.appendChild(o);
    };
    add('free', 'free camera');
    add('swarm', 'follow the swarm');
    for (let i = 0; i < this.episodes[0].n_uav; ++i) add(String(i), `follow UAV ${i}`);
    if (![...follow.options].some((o) => o.value === this.follow)) this.follow = 'free';
    follow.value = this.follow;
    $('time').max = String(this.view.duration);
    $('time').step = String(this.episodes[0].header.episode.record_dt_s || 0.1);
    if (reframe) this.frameCamera(true);
    this.setTime(Math.min(this.t, this.view.duration));
  }

  // The camera looks at the swarm (or one UAV) from behind and above; free
  // keeps the user's orbit and frames the whole scenario once.
  frameCamera(reset = false) {
    const box = this.view.box;
    if (reset) {
      const c = box.getCenter(new THREE.Vector3());
      const size = box.getSize(new THREE.Vector3());
      const r = Math.max(size.x, size.y) * 0.75;
      this.controls.target.set(c.x, c.y, 5);
      this.camera.position.set(c.x - r * 0.35, c.y - r * 0.7, r * 1.25);
    }
    if (this.follow !== 'free') {
      // A chase view: behind and above the followed swarm or UAV.
      this.view.update(this.t);
      const target = this.followTarget();
      if (target) {
        // Far enough to see the whole formation (its spacing sets the scale).
        const d = Math.max(6, 2.2 * (this.episodes[0].header.formation.spacing_m || 3));
        this.controls.target.copy(target);
        this.camera.position.set(target.x - 1.1 * d, target.y - 0.8 * d, target.z + 2.0 * d);
      }
    }
    this.controls.update();
  }

  followTarget(k = 0) {
    const sw = this.view.swarms[k];
    if (!sw || !sw.states) return null;
    if (this.follow === 'swarm') return sw.centre;
    const i = Number(this.follow);
    const s = sw.states[i];
    return s ? new THREE.Vector3(s.x, s.y, s.z) : null;
  }

  setPlaying(p) {
    this.playing = p;
    $('play').textContent = p ? '❚❚' : '▶';
  }

  step(direction) {
    this.setPlaying(false);
    const dt = this.episodes[0].header.episode.record_dt_s || 0.1;
    this.setTime(Math.min(this.view.duration, Math.max(0, this.t + direction * dt)));
  }

  setTime(t) {
    this.t = t;
    $('time').value = String(t);
    $('clock').textContent = `${t.toFixed(1)} / ${this.view.duration.toFixed(1)} s`;
    this.view.update(t);
    if (this.follow !== 'free') {
      const target = this.followTarget();
      if (target) {
        const delta = target.clone().sub(this.controls.target);
        this.controls.target.add(delta);
        this.camera.position.add(delta);
      }
    }
    this.updatePanel();
    this.render();
  }

  render() {
    const canvas = this.renderer.domElement;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== Math.floor(w * this.renderer.getPixelRatio()) ||
        canvas.height !== Math.floor(h * this.renderer.getPixelRatio())) {
      this.renderer.setSize(w, h, false);
    }
    const n = this.mode === 'side' ? this.view.swarms.length : 1;
    const vw = Math.floor(w / n);
    this.camera.aspect = vw / Math.max(1, h);
    this.camera.updateProjectionMatrix();
    this.renderer.setScissorTest(n > 1);
    const base = n > 1 && this.follow !== 'free' ? this.followTarget(0) : null;
    for (let k = 0; k < n; ++k) {
      this.view.showOnly(n > 1 ? k : -1);
      this.renderer.setViewport(k * vw, 0, vw, h);
      this.renderer.setScissor(k * vw, 0, vw, h);
      // Side by side with a following camera: each viewport follows its own swarm.
      const own = base && k > 0 ? this.followTarget(k) : null;
      const shift = own ? own.clone().sub(base) : null;
      if (shift) this.camera.position.add(shift);
      this.camera.updateMatrixWorld();
      this.renderer.render(this.view.scene, this.camera);
      if (shift) this.camera.position.sub(shift);
    }
    this.camera.updateMatrixWorld();
    $('stamp').textContent = `t = ${this.t.toFixed(1)} s`;
    this.view.showOnly(-1);
    const labels = $('labels');
    labels.innerHTML = '';
    if (n > 1) {
      this.episodes.forEach((e, k) => {
        const d = document.createElement('div');
        d.className = 'label';
        d.style.left = `${(k * 100) / n}%`;
        d.style.width = `${100 / n}%`;
        d.textContent = e.method;
        labels.appendChild(d);
      });
    }
  }

  updatePanel() {
    const panel = $('panel');
    const rows = this.episodes.map((e, k) => {
      const m = e.metrics || {};
      const r = e.header.result || {};
      const swarm = this.view.swarms[k];
      const uavs = (r.status || []).map((st, i) => {
        const live = swarm.states ? swarm.states[i].status : 0;
        const now = live === 1 ? 'done' : live === 2 ? 'crashed' : 'flying';
        const cause = r.cause && r.cause[i] !== 'none' ? ` (${r.cause[i]})` : '';
        const at = r.done_time_s && Number.isFinite(r.done_time_s[i]) && st === 'done' ? ` at ${fmt(r.done_time_s[i])} s` : '';
        return `<tr><td><span class="dot" style="background:${hex(UAV_COLOURS[i % UAV_COLOURS.length])}"></span>${i}</td>` +
          `<td>${now}</td><td>${st}${cause}${at}</td><td>${fmt(r.path_length_m && r.path_length_m[i])}</td></tr>`;
      }).join('');
      const tint = this.mode === 'side' || this.episodes.length === 1 ? '' :
        `<span class="dot" style="background:${hex(METHOD_COLOURS[k % METHOD_COLOURS.length])}"></span>`;
      return `<section><h3>${tint}${e.method} <small>${e.file}</small></h3>` +
        `<div class="outcome ${r.success ? 'ok' : 'bad'}">${r.end || '?'}: ${r.uavs_done ?? '?'}/${e.n_uav} at goal, ` +
        `${r.uavs_crashed ?? '?'} crashed</div>` +
        `<table class="metrics"><tr><td>CT</td><td>${fmt(m.completion_time_s)} s</td></tr>` +
        `<tr><td>VSSIM</td><td>${fmt(m.vssim, 4)}</td></tr>` +
        `<tr><td>extra distance</td><td>${fmt(m.extra_distance_m)} m (${fmt(m.extra_distance_per_uav_m)} per UAV)</td></tr>` +
        `<tr><td>curvature</td><td>${fmt(m.curvature_mean_inv_m, 4)} 1/m</td></tr>` +
        `<tr><td>min separation</td><td>${fmt(m.min_separation_m, 2)} m</td></tr></table>` +
        `<table class="uavs"><tr><th>UAV</th><th>now</th><th>outcome</th><th>path [m]</th></tr>${uavs}</table></section>`;
    });
    panel.innerHTML = rows.join('');
  }

  // For scripts and tests: what the scene holds now.
  state() {
    const v = this.view;
    let uavModels = 0;
    for (const sw of v.swarms) uavModels += sw.models.length;
    return {
      group: this.groupIndex,
      groups: this.data.groups.length,
      methods: this.episodes.map((e) => e.method),
      t: this.t,
      duration: v.duration,
      uavs: this.episodes[0].n_uav,
      uavModels,
      obstacles: v.obstacleCount,
      errors: this.data.errors.length,
    };
  }

  // Positions of the UAV models of swarm k as drawn now.
  uavPositions(k = 0) {
    return this.view.swarms[k].models.map((m) => [m.position.x, m.position.y, m.position.z]);
  }

  // The file's state of UAV i at time t (interpolated), for comparison.
  fileState(k, i, t) {
    return uavAt(this.episodes[k], i, t);
  }
}

async function loadData() {
  if (window.COADM_VIEW_DATA) return window.COADM_VIEW_DATA;
  const r = await fetch('data.json');
  if (!r.ok) throw new Error(`data.json: HTTP ${r.status}`);
  return r.json();
}

async function start() {
  const opts = parseHash();
  if (opts.ui === '0') document.body.classList.add('bare');
  window.coadmViewer = { ready: false, error: null };
  try {
    const data = decodeData(await loadData());
    for (const e of data.errors) showError(`${e.file}: ${e.message}`);
    if (data.groups.length === 0) throw new Error('no trajectory could be read');
    const viewer = new Viewer(data, opts);
    window.coadmViewer = {
      ready: true, error: null, viewer,
      state: () => viewer.state(),
      setTime: (t) => viewer.setTime(t),
      selectGroup: (k) => viewer.selectGroup(k),
      setMode: (m) => viewer.setMode(m),
      uavPositions: (k) => viewer.uavPositions(k),
      fileState: (k, i, t) => viewer.fileState(k, i, t),
    };
  } catch (e) {
    showError(`cannot show the trajectories: ${e.message}`);
    window.coadmViewer = { ready: false, error: e.message };
  }
}

start();
