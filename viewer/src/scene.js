// The 3-D scene of one scenario (z up, metres, the simulator's frame):
// terrain, obstacles with their safety radii, goals and waypoints, and for
// each method flown on it a swarm (airframe models, trails, reference slots,
// communication links, crash and arrival markers).
import * as THREE from 'three';

import { FIELD, STATE_FIELDS, frameAt, uavAt } from './data.js';

export const UAV_COLOURS = [0xe6194b, 0x3cb44b, 0x4363d8, 0xf58231, 0x911eb4, 0x42d4f4, 0xf032e6,
  0xbfef45, 0xfabed4, 0x469990, 0xdcbeff, 0x9a6324];
export const METHOD_COLOURS = [0xffd23f, 0x3bceac, 0xee4266, 0x540d6e, 0x0ead69, 0x1b98e0];
const BACKGROUND = new THREE.Color(0xdfe8f0);
const TRAIL_S = 6;  // seconds of trail behind each UAV

function cylinderObstacle(o, margin) {
  const g = new THREE.CylinderGeometry(o.radius_m + margin, o.radius_m + margin, o.height_m, 20, 1, margin > 0);
  g.rotateX(Math.PI / 2);  // three's cylinders stand on y
  g.translate(o.base[0], o.base[1], o.base[2] + o.height_m / 2);
  return g;
}

function boxObstacle(o, margin) {
  const he = o.half_extent;
  const g = new THREE.BoxGeometry(2 * (he[0] + margin), 2 * (he[1] + margin), 2 * (he[2] + margin));
  g.rotateZ(o.yaw_rad || 0);
  g.translate(o.center[0], o.center[1], o.center[2]);
  return g;
}

function sphereObstacle(o, margin) {
  const g = new THREE.SphereGeometry(o.radius_m + margin, 20, 14);
  g.translate(o.center[0], o.center[1], o.center[2]);
  return g;
}

function meshObstacle(o) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(o.vertices.flat(), 3));
  g.setIndex(o.triangles.flat());
  g.computeVertexNormals();
  return g;
}

function obstacleGeometry(o, margin) {
  switch (o.shape) {
    case 'cylinder': return cylinderObstacle(o, margin);
    case 'box': return boxObstacle(o, margin);
    case 'sphere': return sphereObstacle(o, margin);
    case 'mesh': return margin > 0 ? null : meshObstacle(o);
    default: throw new Error(`obstacle shape '${o.shape}' unknown`);
  }
}

// A small airframe model, nose along +x, sized by the body radius.
function airframeModel(type, radius, colour) {
  const g = new THREE.Group();
  const body = new THREE.MeshStandardMaterial({ color: colour, roughness: 0.5 });
  const dark = new THREE.MeshStandardMaterial({ color: 0x222222, roughness: 0.8 });
  if (type === 'fixedwing') {
    const fuselage = new THREE.Mesh(new THREE.CylinderGeometry(0.12 * radius, 0.08 * radius, 1.6 * radius, 8), body);
    fuselage.rotation.z = Math.PI / 2;
    g.add(fuselage);
    const wing = new THREE.Mesh(new THREE.BoxGeometry(0.35 * radius, 2.2 * radius, 0.04 * radius), body);
    wing.position.x = 0.1 * radius;
    g.add(wing);
    const tail = new THREE.Mesh(new THREE.BoxGeometry(0.2 * radius, 0.7 * radius, 0.03 * radius), body);
    tail.position.x = -0.7 * radius;
    g.add(tail);
    const fin = new THREE.Mesh(new THREE.BoxGeometry(0.2 * radius, 0.03 * radius, 0.3 * radius), dark);
    fin.position.set(-0.7 * radius, 0, 0.15 * radius);
    g.add(fin);
  } else {
    const hub = new THREE.Mesh(new THREE.BoxGeometry(0.45 * radius, 0.35 * radius, 0.15 * radius), body);
    g.add(hub);
    for (let k = 0; k < 4; ++k) {
      const a = Math.PI / 4 + (k * Math.PI) / 2;
      const arm = new THREE.Mesh(new THREE.BoxGeometry(0.9 * radius, 0.06 * radius, 0.05 * radius), dark);
      arm.position.set(0.45 * radius * Math.cos(a), 0.45 * radius * Math.sin(a), 0);
      arm.rotation.z = a;
      g.add(arm);
      const rotor = new THREE.Mesh(new THREE.CylinderGeometry(0.32 * radius, 0.32 * radius, 0.02 * radius, 16),
        new THREE.MeshStandardMaterial({ color: colour, transparent: true, opacity: 0.45 }));
      rotor.rotation.x = Math.PI / 2;
      rotor.position.set(0.8 * radius * Math.cos(a), 0.8 * radius * Math.sin(a), 0.06 * radius);
      g.add(rotor);
    }
    const nose = new THREE.Mesh(new THREE.ConeGeometry(0.08 * radius, 0.25 * radius, 8), dark);
    nose.rotation.z = -Math.PI / 2;
    nose.position.x = 0.32 * radius;
    g.add(nose);
  }
  return g;
}

// The scenario's extent in x and y: start, goals, waypoints, obstacles near
// them (bounded, so 120 m trees or a far wall do not shrink everything).
function extent(ep) {
  const box = new THREE.Box3();
  const s = ep.header.scenario;
  box.expandByPoint(new THREE.Vector3(...s.start));
  box.expandByPoint(new THREE.Vector3(...s.goal));
  for (const w of s.waypoints || []) box.expandByPoint(new THREE.Vector3(...w));
  for (const g of ep.header.goals) box.expandByPoint(new THREE.Vector3(...g));
  for (let k = 0; k < ep.n_frames; k += Math.max(1, Math.floor(ep.n_frames / 200))) {
    for (let i = 0; i < ep.n_uav; ++i) {
      const o = (k * ep.n_uav + i) * STATE_FIELDS;
      box.expandByPoint(new THREE.Vector3(ep.state[o], ep.state[o + 1], ep.state[o + 2]));
    }
  }
  const fence = s.geofence_m || 0;
  if (fence > 0) {
    box.min.y = Math.min(box.min.y, -fence);
    box.max.y = Math.max(box.max.y, fence);
  }
  box.expandByScalar(8);
  return box;
}

// One method's swarm on the scene.
class Swarm {
  constructor(ep, methodIndex, options) {
    this.ep = ep;
    this.group = new THREE.Group();
    this.group.name = `swarm:${ep.method}`;
    const n = ep.n_uav;
    const radius = ep.header.airframe.body_radius_m || 0.25;
    // Models drawn larger than life (the body is a fraction of the spacing):
    // about a quarter of the formation's spacing unless the page says otherwise.
    const spacing = ep.header.formation.spacing_m || 3;
    this.scale = options.modelScale > 0 ? options.modelScale : Math.min(8, Math.max(1, (0.28 * spacing) / radius));
    this.models = [];
    this.trails = [];
    this.slots = [];
    const tint = METHOD_COLOURS[methodIndex % METHOD_COLOURS.length];
    for (let i = 0; i < n; ++i) {
      const colour = options.colourBy === 'method' ? tint : UAV_COLOURS[i % UAV_COLOURS.length];
      const m = airframeModel(ep.header.airframe.type, radius, colour);
      m.name = `uav:${i}`;
      m.scale.setScalar(this.scale);
      this.models.push(m);
      this.group.add(m);
      const maxPts = Math.ceil(TRAIL_S / Math.max(1e-3, ep.header.episode.record_dt_s || 0.1)) + 2;
      const tg = new THREE.BufferGeometry();
      tg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(maxPts * 3), 3));
      tg.setAttribute('color', new THREE.BufferAttribute(new Float32Array(maxPts * 3), 3));
      const trail = new THREE.Line(tg, new THREE.LineBasicMaterial({ vertexColors: true }));
      trail.frustumCulled = false;
      trail.userData = { colour: new THREE.Color(colour), maxPts };
      this.trails.push(trail);
      this.group.add(trail);
      const slot = new THREE.Mesh(new THREE.TorusGeometry(0.35 * radius * this.scale, 0.04 * radius * this.scale, 6, 24),
        new THREE.MeshBasicMaterial({ color: colour, transparent: true, opacity: 0.7 }));
      slot.name = `slot:${i}`;
      this.slots.push(slot);
      this.group.add(slot);
    }
    this.range = (ep.header.comm && ep.header.comm.range_m) || 15;
    const lg = new THREE.BufferGeometry();
    lg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(n * (n - 1) * 3), 3));
    this.links = new THREE.LineSegments(lg, new THREE.LineBasicMaterial({ color: 0x2266aa, transparent: true, opacity: 0.35 }));
    this.links.frustumCulled = false;
    this.group.add(this.links);
    // Crash (red cross) and arrival (green ring) markers, shown from their event's time.
    this.markers = [];
    for (const e of ep.header.events || []) {
      if (e.status !== 'crashed' && e.status !== 'done') continue;
      const at = uavAt(ep, e.uav, e.t);
      let mk;
      if (e.status === 'crashed') {
        mk = new THREE.Group();
        const mat = new THREE.MeshBasicMaterial({ color: 0xd00000 });
        for (const a of [Math.PI / 4, -Math.PI / 4]) {
          const bar = new THREE.Mesh(new THREE.BoxGeometry(1.6, 0.25, 0.25), mat);
          bar.rotation.z = a;
          mk.add(bar);
        }
      } else {
        mk = new THREE.Mesh(new THREE.TorusGeometry(0.6, 0.08, 6, 24), new THREE.MeshBasicMaterial({ color: 0x109010 }));
      }
      mk.position.set(at.x, at.y, at.z);
      mk.userData = { t: e.t, kind: e.status, uav: e.uav, cause: e.cause };
      mk.name = `${e.status}:${e.uav}`;
      this.markers.push(mk);
      this.group.add(mk);
    }
    this.offsets = ep.header.formation.offsets;
    this.showLinks = true;
    this.showSlots = true;
    this.showTrails = true;
  }

  update(t) {
    const ep = this.ep, n = ep.n_uav;
    const states = [];
    for (let i = 0; i < n; ++i) {
      const s = uavAt(ep, i, t);
      states.push(s);
      const m = this.models[i];
      m.position.set(s.x, s.y, s.z);
      m.rotation.set(s.roll, s.pitch, s.yaw, 'ZYX');
      m.visible = s.status !== 2;
      this.updateTrail(i, t);
    }
    // Reference slots around the swarm's centre estimate (mean of p_j - d_j over flying UAVs).
    const c = new THREE.Vector3();
    let flying = 0;
    for (let i = 0; i < n; ++i) {
      if (states[i].status !== 0) continue;
      const d = this.offsets[i] || [0, 0, 0];
      c.x += states[i].x - d[0]; c.y += states[i].y - d[1]; c.z += states[i].z - d[2];
      ++flying;
    }
    for (let i = 0; i < n; ++i) {
      const d = this.offsets[i] || [0, 0, 0];
      this.slots[i].visible = this.showSlots && flying > 0 && states[i].status === 0;
      if (flying > 0) this.slots[i].position.set(c.x / flying + d[0], c.y / flying + d[1], c.z / flying + d[2]);
    }
    this.centre = flying > 0 ? c.divideScalar(flying) : null;
    // Communication links between flying UAVs within range.
    const pos = this.links.geometry.attributes.position;
    let v = 0;
    if (this.showLinks) {
      for (let i = 0; i < n; ++i) {
        for (let j = i + 1; j < n; ++j) {
          if (states[i].status !== 0 || states[j].status !== 0) continue;
          const dx = states[i].x - states[j].x, dy = states[i].y - states[j].y, dz = states[i].z - states[j].z;
          if (dx * dx + dy * dy + dz * dz > this.range * this.range) continue;
          pos.setXYZ(v++, states[i].x, states[i].y, states[i].z);
          pos.setXYZ(v++, states[j].x, states[j].y, states[j].z);
        }
      }
    }
    this.links.geometry.setDrawRange(0, v);
    pos.needsUpdate = true;
    for (const mk of this.markers) mk.visible = t >= mk.userData.t;
    this.states = states;
  }

  updateTrail(i, t) {
    const ep = this.ep, trail = this.trails[i];
    trail.visible = this.showTrails;
    const { colour, maxPts } = trail.userData;
    const k1 = frameAt(ep.time, t);
    const k0 = Math.max(0, frameAt(ep.time, t - TRAIL_S));
    const pos = trail.geometry.attributes.position, col = trail.geometry.attributes.color;
    let v = 0;
    const count = Math.min(maxPts, k1 - k0 + 1);
    for (let k = k1 - count + 1; k <= k1; ++k) {
      const o = (k * ep.n_uav + i) * STATE_FIELDS;
      pos.setXYZ(v, ep.state[o + FIELD.x], ep.state[o + FIELD.y], ep.state[o + FIELD.z]);
      const a = count > 1 ? v / (count - 1) : 1;  // fades into the background
      const c = BACKGROUND.clone().lerp(colour, a);
      col.setXYZ(v, c.r, c.g, c.b);
      ++v;
    }
    trail.geometry.setDrawRange(0, v);
    pos.needsUpdate = true;
    col.needsUpdate = true;
  }
}

// The scene of one group: the scenario of its first episode, a swarm per episode.
export class ScenarioScene {
  constructor(episodes, options) {
    this.scene = new THREE.Scene();
    this.scene.background = BACKGROUND.clone();
    const ep = episodes[0];
    this.box = extent(ep);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a7a60, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(-40, -60, 120);
    this.scene.add(sun);
    // Terrain: the ground plane with a 10 m grid.
    const size = this.box.getSize(new THREE.Vector3());
    const centre = this.box.getCenter(new THREE.Vector3());
    const groundSize = Math.max(size.x, size.y) * 1.6;
    const ground = new THREE.Mesh(new THREE.PlaneGeometry(groundSize, groundSize),
      new THREE.MeshStandardMaterial({ color: 0xb9c7a3, roughness: 1 }));
    ground.position.set(centre.x, centre.y, 0);
    ground.name = 'ground';
    this.scene.add(ground);
    const grid = new THREE.GridHelper(groundSize, Math.round(groundSize / 10), 0x7f8f70, 0x9fae8c);
    grid.rotation.x = Math.PI / 2;
    grid.position.set(centre.x, centre.y, 0.02);
    this.scene.add(grid);
    // Obstacles (solid) and their safety radii (translucent shells); geofence walls as glass.
    this.obstacles = new THREE.Group();
    this.obstacles.name = 'obstacles';
    const solid = new THREE.MeshStandardMaterial({ color: 0x6b5137, roughness: 0.9 });
    const wall = new THREE.MeshStandardMaterial({ color: 0x8899aa, transparent: true, opacity: 0.12, depthWrite: false });
    const shell = new THREE.MeshBasicMaterial({ color: 0xff8800, transparent: true, opacity: 0.12, depthWrite: false });
    this.obstacleCount = 0;
    this.shells = new THREE.Group();
    // Walls and roofs that enclose the flight (a mine's tunnel: boxes longer
    // than 30 m) are drawn see-through, so the swarm inside stays visible.
    const rock = new THREE.MeshStandardMaterial({ color: 0x6b5137, transparent: true, opacity: 0.22, depthWrite: false });
    for (const o of ep.header.scenario.obstacles) {
      const enclosing = o.shape === 'box' && Math.max(...o.half_extent) > 15;
      const mesh = new THREE.Mesh(obstacleGeometry(o, 0), o.geofence ? wall : enclosing ? rock : solid);
      mesh.userData = { geofence: !!o.geofence };
      mesh.name = o.geofence ? 'geofence' : 'obstacle';
      this.obstacles.add(mesh);
      if (!o.geofence) {
        ++this.obstacleCount;
        const sg = o.threat_margin_m > 0 && !enclosing ? obstacleGeometry(o, o.threat_margin_m) : null;
        if (sg) this.shells.add(new THREE.Mesh(sg, shell));
      }
    }
    this.scene.add(this.obstacles);
    this.scene.add(this.shells);
    // Goals (the final slot of each UAV) and the route through the waypoints.
    const goalMat = new THREE.MeshBasicMaterial({ color: 0x10a010, transparent: true, opacity: 0.35 });
    ep.header.goals.forEach((g, i) => {
      const m = new THREE.Mesh(new THREE.SphereGeometry(0.5, 12, 8), goalMat);
      m.position.set(...g);
      m.name = `goal:${i}`;
      this.scene.add(m);
    });
    const s = ep.header.scenario;
    const route = [s.start, ...(s.waypoints || [])].map((p) => new THREE.Vector3(...p));
    const rl = new THREE.Line(new THREE.BufferGeometry().setFromPoints(route),
      new THREE.LineDashedMaterial({ color: 0x444444, dashSize: 1.5, gapSize: 1 }));
    rl.computeLineDistances();
    this.scene.add(rl);
    this.swarms = episodes.map((e, k) => new Swarm(e, k, options));
    for (const sw of this.swarms) this.scene.add(sw.group);
    this.duration = Math.max(...episodes.map((e) => e.time[e.n_frames - 1]));
  }

  update(t) {
    for (const sw of this.swarms) sw.update(t);
  }

  // Only swarm k visible (-1: all), for side-by-side viewports.
  showOnly(k) {
    this.swarms.forEach((sw, i) => { sw.group.visible = k < 0 || i === k; });
  }

  setOption(name, value) {
    if (name === 'shells') this.shells.visible = value;
    for (const sw of this.swarms) {
      if (name === 'links') sw.showLinks = value;
      if (name === 'slots') sw.showSlots = value;
      if (name === 'trails') sw.showTrails = value;
    }
  }

  dispose() {
    this.scene.traverse((o) => {
      if (o.geometry) o.geometry.dispose();
      if (o.material) (Array.isArray(o.material) ? o.material : [o.material]).forEach((m) => m.dispose());
    });
  }
}
