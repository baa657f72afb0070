// The viewer's data (written by `coadm view`, src/view/viewer_data.cpp):
//   { format: "coadm-view", version: 1,
//     episodes: [{ id, file, method, airframe, obstacles, seed, group,
//                  header: the trajectory's JSON header (sim/trajectory.hpp),
//                  metrics: { completion_time_s, vssim, extra_distance_m, ... },
//                  n_uav, n_frames,
//                  time: base64 float32 (n_frames),
//                  state: base64 float32 (n_frames x n_uav x STATE_FIELDS) }],
//     groups: [{ key, title, episodes: [ids] }],
//     errors: [{ file, message }] }
// Decoding checks what the rest of the viewer relies on and throws an Error
// whose message names what is wrong (shown on the page).

export const STATE_FIELDS = 8;  // x y z roll pitch yaw status speed
export const FIELD = { x: 0, y: 1, z: 2, roll: 3, pitch: 4, yaw: 5, status: 6, speed: 7 };

function decodeFloats(b64, expected, what) {
  if (typeof b64 !== 'string') throw new Error(`${what}: missing`);
  const bin = atob(b64);
  if (bin.length !== expected * 4) {
    throw new Error(`${what}: ${bin.length} bytes, expected ${expected * 4} (truncated?)`);
  }
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}

export function decodeData(raw) {
  if (!raw || raw.format !== 'coadm-view') throw new Error('not a coadm view data file (format)');
  if (raw.version !== 1) throw new Error(`data version ${raw.version}, this viewer reads 1`);
  if (!Array.isArray(raw.episodes) || !Array.isArray(raw.groups)) throw new Error('episodes or groups missing');
  const episodes = raw.episodes.map((e, k) => {
    const what = `episode ${k} (${e.file})`;
    if (!(e.n_uav > 0) || !(e.n_frames > 0)) throw new Error(`${what}: no UAVs or no frames`);
    const h = e.header;
    if (!h || !h.scenario || !Array.isArray(h.scenario.obstacles) || !Array.isArray(h.goals)) {
      throw new Error(`${what}: header without scenario, obstacles or goals`);
    }
    return {
      ...e,
      time: decodeFloats(e.time, e.n_frames, `${what} time`),
      state: decodeFloats(e.state, e.n_frames * e.n_uav * STATE_FIELDS, `${what} state`),
    };
  });
  return { episodes, groups: raw.groups, errors: raw.errors || [] };
}

// Index of the last frame at or before t (binary search over the times).
export function frameAt(time, t) {
  let lo = 0, hi = time.length - 1;
  if (t <= time[0]) return 0;
  if (t >= time[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (time[mid] <= t) lo = mid; else hi = mid;
  }
  return lo;
}

// One UAV's state at time t, linearly interpolated between frames (angles
// along the shorter arc; the status of the earlier frame).
export function uavAt(ep, i, t) {
  const k = frameAt(ep.time, t);
  const k1 = Math.min(k + 1, ep.n_frames - 1);
  const t0 = ep.time[k], t1 = ep.time[k1];
  const a = k1 > k && t1 > t0 ? Math.min(1, Math.max(0, (t - t0) / (t1 - t0))) : 0;
  const s0 = (k * ep.n_uav + i) * STATE_FIELDS, s1 = (k1 * ep.n_uav + i) * STATE_FIELDS;
  const st = ep.state;
  const lerp = (f) => st[s0 + f] + a * (st[s1 + f] - st[s0 + f]);
  const angle = (f) => {
    let d = st[s1 + f] - st[s0 + f];
    d = Math.atan2(Math.sin(d), Math.cos(d));
    return st[s0 + f] + a * d;
  };
  return {
    x: lerp(FIELD.x), y: lerp(FIELD.y), z: lerp(FIELD.z),
    roll: angle(FIELD.roll), pitch: angle(FIELD.pitch), yaw: angle(FIELD.yaw),
    status: st[s0 + FIELD.status], speed: lerp(FIELD.speed), frame: k,
  };
}
