// The replay viewer in a real browser: Debian's Chromium, headless, driven by
// puppeteer-core. Flies a few episodes with `coadm eval` and `coadm sim`,
// serves them with `coadm view --port 0` on 127.0.0.1, and checks that
//   - the page loads from that server with no console error or page error;
//   - the scene holds the file's number of UAVs and obstacles, and the
//     methods flown on the scenario seed;
//   - moving the time line (as a user drags it) moves every UAV model to the
//     file's position at that time (interpolated between its frames);
//   - side by side shows one viewport per method;
//   - the rendered picture is not blank;
//   - the self-contained --out page works from file:// with no request
//     outside it;
//   - a truncated trajectory is named on the page and by the command (exit 2).
//   node tests/view/browser_test.mjs --coadm BUILD/src/cli/coadm --work DIR [--chromium PATH]
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, '../..');
const require = createRequire(join(root, 'viewer/package.json'));
const puppeteer = require('puppeteer-core');

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const coadm = resolve(args.coadm || join(root, 'build/src/cli/coadm'));
const work = resolve(args.work || '/tmp/coadm-viewer-test');
const chromium = args.chromium || process.env.COADM_CHROMIUM || '/usr/bin/chromium';

let failures = 0;
function check(cond, what) {
  if (cond) {
    console.log(`ok    ${what}`);
  } else {
    console.log(`FAIL  ${what}`);
    ++failures;
  }
}

function run(argv) {
  const r = spawnSync(coadm, argv, { encoding: 'utf8' });
  if (r.error) throw r.error;
  return r;
}

// A .ctraj file: its JSON header and frames (float64: time, then n_uav x 18).
function readTrajectory(path) {
  const b = readFileSync(path);
  if (b.toString('latin1', 0, 8) !== 'COADMTRJ') throw new Error(`${path}: not a trajectory`);
  const h = Number(b.readBigUInt64LE(12));
  const header = JSON.parse(b.toString('utf8', 20, 20 + h));
  const n = header.n_uav, stride = 1 + n * 18;
  const frames = new Float64Array(b.buffer.slice(b.byteOffset + 20 + h, b.byteOffset + b.length));
  const pos = (k, i) => [1, 2, 3].map((c) => frames[k * stride + 1 + i * 18 + c - 1]);
  return { header, n, nFrames: header.n_frames, time: (k) => frames[k * stride], pos };
}

// The file's position of UAV i at time t, interpolated as the viewer does.
function filePosition(traj, i, t) {
  let k = 0;
  while (k + 1 < traj.nFrames && traj.time(k + 1) <= t) ++k;
  const k1 = Math.min(k + 1, traj.nFrames - 1);
  const t0 = traj.time(k), t1 = traj.time(k1);
  const a = k1 > k ? Math.min(1, Math.max(0, (t - t0) / (t1 - t0))) : 0;
  const p0 = traj.pos(k, i), p1 = traj.pos(k1, i);
  return p0.map((v, c) => v + a * (p1[c] - v));
}

function startServer(path) {
  return new Promise((resolvePromise, reject) => {
    const child = spawn(coadm, ['view', path, '--port', '0'], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error(`coadm view printed no address: ${out}`)), 30000);
    const onData = (d) => {
      out += d.toString();
      const m = out.match(/serving on (http:\/\/127\.0\.0\.1:\d+\/)/);
      if (m) {
        clearTimeout(timer);
        resolvePromise({ child, url: m[1], output: () => out });
      }
    };
    child.stdout.on('data', onData);
    child.stderr.on('data', onData);
    child.on('exit', (code) => reject(new Error(`coadm view exited with ${code}: ${out}`)));
  });
}

async function stopServer(server) {
  const done = new Promise((r) => server.child.on('exit', (code, signal) => r({ code, signal })));
  server.child.kill('SIGINT');
  return done;
}

async function openPage(browser, url, requests) {
  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 720 });
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  if (requests) {
    await page.setRequestInterception(true);
    page.on('request', (r) => {
      requests.push(r.url());
      if (r.url().startsWith('file:') || r.url().startsWith('data:')) r.continue(); else r.abort();
    });
  }
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForFunction(() => window.coadmViewer && (window.coadmViewer.ready || window.coadmViewer.error !== null),
    { timeout: 30000 });
  return { page, problems };
}

// Standard deviation and distinct colours of the WebGL canvas' pixels.
async function pictureStats(page) {
  return page.evaluate(() => {
    const src = document.getElementById('view');
    const c = document.createElement('canvas');
    c.width = 320; c.height = 180;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0, c.width, c.height);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let sum = 0, sum2 = 0;
    const colours = new Set();
    for (let i = 0; i < d.length; i += 4) {
      const y = 0.3 * d[i] + 0.59 * d[i + 1] + 0.11 * d[i + 2];
      sum += y; sum2 += y * y;
      colours.add((d[i] >> 3) << 10 | (d[i + 1] >> 3) << 5 | (d[i + 2] >> 3));
    }
    const n = d.length / 4;
    return { std: Math.sqrt(Math.max(0, sum2 / n - (sum / n) ** 2)), colours: colours.size };
  });
}

async function main() {
  rmSync(work, { recursive: true, force: true });
  mkdirSync(work, { recursive: true });
  check(existsSync(chromium), `Chromium at ${chromium} (scripts/setup.sh installs Debian's chromium)`);
  const ev = run(['eval', '--method', 'apfcp,pico', '--uav', 'multirotor', '--obstacles', '10', '--episodes', '1',
    '--seed', '4242', '--save-trajectories', '--threads', '1', '--out', join(work, 'eval')]);
  check(ev.status === 0, `coadm eval wrote trajectories (${ev.stderr.slice(-300)})`);
  const trajDir = join(work, 'eval', 'trajectories');
  const files = readdirSync(trajDir).filter((f) => f.endsWith('.ctraj')).sort();
  check(files.length === 2, `two trajectory files (${files.join(', ')})`);
  const trajs = files.map((f) => readTrajectory(join(trajDir, f)));
  const obstacles = trajs[0].header.scenario.obstacles.filter((o) => !o.geofence).length;

  const browser = await puppeteer.launch({
    executablePath: chromium,
    headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', '--disable-extensions',
      `--user-data-dir=${join(work, 'profile')}`],
  });
  try {
    // --- served page
    const server = await startServer(trajDir);
    const { page, problems } = await openPage(browser, server.url);
    const st = await page.evaluate(() => window.coadmViewer.state());
    check(st.uavs === trajs[0].n, `the scene has ${trajs[0].n} UAVs per swarm (${st.uavs})`);
    check(st.uavModels === trajs[0].n * files.length, `one model per UAV per method (${st.uavModels})`);
    check(st.obstacles === obstacles, `the scene has the file's ${obstacles} obstacles (${st.obstacles})`);
    check(JSON.stringify(st.methods) === JSON.stringify(['apfcp', 'pico']), `both methods on one seed (${st.methods})`);
    const sceneObstacles = await page.evaluate(() => {
      let n = 0;
      window.coadmViewer.viewer.view.obstacles.traverse((o) => { if (o.name === 'obstacle') ++n; });
      return n;
    });
    check(sceneObstacles === obstacles, `obstacle meshes in the scene graph: ${sceneObstacles}`);

    // Drag the time line: the range input's value and its input event.
    for (const t of [0, 7.37, 15.05]) {
      await page.evaluate((tt) => {
        const r = document.getElementById('time');
        r.value = String(tt);
        r.dispatchEvent(new Event('input', { bubbles: true }));
      }, t);
      const shown = await page.evaluate(() => window.coadmViewer.state().t);
      let worst = 0;
      for (let k = 0; k < files.length; ++k) {
        const drawn = await page.evaluate((kk) => window.coadmViewer.uavPositions(kk), k);
        for (let i = 0; i < trajs[k].n; ++i) {
          const want = filePosition(trajs[k], i, shown);
          worst = Math.max(worst, ...want.map((v, c) => Math.abs(v - drawn[i][c])));
        }
      }
      check(worst < 2e-3, `time line at ${shown.toFixed(2)} s: every UAV model at the file's position (worst ${worst.toExponential(2)} m)`);
    }
    const moved = await page.evaluate(() => {
      window.coadmViewer.setTime(0);
      const a = window.coadmViewer.uavPositions(0)[0];
      window.coadmViewer.setTime(10);
      const b = window.coadmViewer.uavPositions(0)[0];
      return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    });
    check(moved > 5, `UAV 0 moved ${moved.toFixed(1)} m between 0 and 10 s`);
    const pic = await pictureStats(page);
    check(pic.std > 10 && pic.colours > 50, `the picture is not blank (luma std ${pic.std.toFixed(1)}, ${pic.colours} colours)`);
    await page.screenshot({ path: join(work, 'served.png') });
    await page.select('#mode', 'side');
    const labels = await page.$$eval('#labels .label', (ls) => ls.map((l) => l.textContent));
    check(JSON.stringify(labels) === JSON.stringify(['apfcp', 'pico']), `side by side: a viewport per method (${labels})`);
    await page.screenshot({ path: join(work, 'side.png') });
    const panel = await page.$eval('#panel', (p) => p.textContent);
    check(panel.includes('VSSIM') && panel.includes('CT') && panel.includes('extra distance'), 'the metrics panel shows CT, VSSIM, extra distance');
    check(problems.length === 0, `no console or page error (${problems.join(' | ')})`);
    await page.close();
    const stopped = await stopServer(server);
    check(stopped.code === 0, `coadm view stops on Ctrl-C with exit 0 (${stopped.code}, ${stopped.signal})`);
    check(server.output().includes('stopped after'), 'and says so');

    // --- the self-contained file, offline
    const html = join(work, 'replay.html');
    const out = run(['view', trajDir, '--out', html]);
    check(out.status === 0 && existsSync(html), `coadm view --out writes ${html}`);
    const requests = [];
    const offline = await openPage(browser, `${pathToFileURL(html).href}#t=5&mode=side`, requests);
    const st2 = await offline.page.evaluate(() => window.coadmViewer.ready && window.coadmViewer.state());
    check(st2 && st2.uavModels === trajs[0].n * 2 && Math.abs(st2.t - 5) < 1e-9, 'the file replays at the hash\'s time');
    const outside = requests.filter((u) => !u.startsWith('file:') && !u.startsWith('data:'));
    check(outside.length === 0, `no request outside the file (${outside.join(', ')})`);
    check(offline.problems.length === 0, `no console or page error offline (${offline.problems.join(' | ')})`);
    await offline.page.close();

    // --- a truncated file: named on the page and by the command
    const bad = join(work, 'bad');
    mkdirSync(bad);
    const whole = readFileSync(join(trajDir, files[0]));
    writeFileSync(join(bad, 'good.ctraj'), readFileSync(join(trajDir, files[1])));
    writeFileSync(join(bad, 'cut.ctraj'), whole.subarray(0, Math.floor(whole.length / 2)));
    const alone = run(['view', join(bad, 'cut.ctraj'), '--out', join(work, 'cut.html')]);
    check(alone.status === 2 && alone.stderr.includes('cut.ctraj'), `a truncated file alone: exit 2 naming it (${alone.status}: ${alone.stderr.trim()})`);
    check(!existsSync(join(work, 'cut.html')), 'and no page written');
    const server2 = await startServer(bad);
    const withBad = await openPage(browser, server2.url);
    const errText = await withBad.page.$eval('#errors', (e) => (e.hidden ? '' : e.textContent));
    check(errText.includes('cut.ctraj'), `the page names the truncated file (${errText.trim()})`);
    const st3 = await withBad.page.evaluate(() => window.coadmViewer.ready && window.coadmViewer.state());
    check(st3 && st3.uavModels === trajs[1].n, 'and replays the good one');
    check(server2.output().includes('cut.ctraj'), 'the command names it too');
    await withBad.page.close();
    await stopServer(server2);

    // --- frames rendered headlessly (one browser over the DevTools pipe)
    const framesDir = join(work, 'frames');
    const fr = run(['view', trajDir, '--frames', framesDir, '--fps', '0.25', '--size', '640x360', '--mode', 'side',
      '--follow', 'swarm']);
    const duration = Math.max(...trajs.map((t) => t.time(t.nFrames - 1)));
    const want = Math.floor(duration * 0.25 + 1e-9) + 1;
    const pngs = existsSync(framesDir) ? readdirSync(framesDir).filter((f) => /^frame_\d{4}\.png$/.test(f)).sort() : [];
    check(fr.status === 0 && pngs.length === want, `--frames wrote ${pngs.length} PNG frames for ${duration.toFixed(1)} s at 0.25 fps (want ${want}; ${fr.stderr.slice(-200)})`);
    if (pngs.length >= 2) {
      const first = readFileSync(join(framesDir, pngs[0])), last = readFileSync(join(framesDir, pngs[pngs.length - 1]));
      check(first.subarray(1, 4).toString() === 'PNG' && first.readUInt32BE(16) === 640 && first.readUInt32BE(20) === 360,
        'a frame is a 640x360 PNG');
      check(first.length > 10000 && !first.equals(last), `frames show the flight (first ${first.length} bytes, last ${last.length}, they differ)`);
    }
    check(existsSync(framesDir) && readdirSync(framesDir).every((f) => !f.startsWith('.')), 'no browser profile or page left in the frames folder');

    // --- data that cannot be decoded: a clear message on the page, no exception escaping
    const page4 = await browser.newPage();
    const errors4 = [];
    page4.on('pageerror', (e) => errors4.push(e.message));
    const broken = readFileSync(html, 'utf8').replace(/"state":"[A-Za-z0-9+/=]{20}/, '"state":"AAAA');
    writeFileSync(join(work, 'broken.html'), broken);
    await page4.goto(pathToFileURL(join(work, 'broken.html')).href, { waitUntil: 'load' });
    await page4.waitForFunction(() => window.coadmViewer && window.coadmViewer.error !== null, { timeout: 30000 });
    const msg = await page4.$eval('#errors', (e) => e.textContent);
    check(/state: \d+ bytes, expected \d+/.test(msg), `corrupt data: the page says what is wrong (${msg.trim()})`);
    check(errors4.length === 0, 'without an uncaught error');
    await page4.close();
  } finally {
    await browser.close();
  }
  console.log(failures === 0 ? 'viewer test: all checks passed' : `viewer test: ${failures} checks failed`);
  process.exit(failures === 0 ? 0 : 1);
}

main().catch((e) => {
  console.log(`FAIL  ${e.stack || e}`);
  process.exit(1);
});
