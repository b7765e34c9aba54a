// End-to-end test of the viewer in a real headless Chromium, against a running nullspace server.
//
//   NULLSPACE_URL=http://127.0.0.1:8099 CHROMIUM=/usr/bin/chromium SCREENSHOT=target/viewer.png node viewer.mjs
//
// Run by tests/viewer_e2e.rs (which starts the server). Drives the UI the way a user does, reads the
// state the app exposes on `window.__nullspace`, and checks the server's side through REST.
// Exit code 0 = pass; anything else prints what failed.

import fs from 'node:fs';
import { chromium } from 'playwright-core';

const BASE = (process.env.NULLSPACE_URL ?? 'http://127.0.0.1:8099').replace(/\/$/, '');
const EXE = process.env.CHROMIUM ?? '/usr/bin/chromium';
const SHOT = process.env.SCREENSHOT ?? 'viewer.png';
const EXAMPLE = process.env.NULLSPACE_EXAMPLE ?? 'paper-5-3-oscillating';
const origin = new URL(BASE).origin;

const log = (...a) => console.log('[e2e]', ...a);
function check(cond, what) {
  if (!cond) throw new Error(`check failed: ${what}`);
  log('ok:', what);
}

async function rest(method, path, body) {
  const res = await fetch(`${BASE}/api/v1${path}`, {
    method,
    headers: body ? { 'Content-Type': 'application/json' } : {},
    body: body ? JSON.stringify(body) : undefined,
  });
  const text = await res.text();
  return { status: res.status, json: text ? JSON.parse(text) : null };
}

/** Poll `fn` (in Node) until it returns a truthy value or `ms` pass. */
async function until(fn, what, ms = 10000) {
  const end = Date.now() + ms;
  let last;
  while (Date.now() < end) {
    last = await fn();
    if (last) return last;
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`timed out after ${ms} ms waiting for ${what} (last: ${JSON.stringify(last)})`);
}

/**
 * Per primitive, the extents the viewer must draw for the server's implicit surface, on the axes
 * the mesh reaches exactly: a superquadric's [−h, h] on every axis; a cone's z range (its side
 * spans |z| ≤ half_height, its apex cap the ball's), with null for x and y (sampled radii).
 */
function expectedExtents(implicit) {
  return implicit.primitives.map((p) => {
    if (p.kind === 'superquadric') return [p.semi_axes.map((h) => -h), p.semi_axes];
    const c = p.half_height, cap = p.apex_cap;
    const z0 = cap ? Math.min(-c, cap.z - cap.radius) : -c, z1 = cap ? Math.max(c, cap.z + cap.radius) : c;
    return [[null, null, z0], [null, null, z1]];
  });
}

/** How far drawn extents are from the expected ones (largest difference, m; axes with null skipped). */
function extentError(drawn, want) {
  if (!drawn || drawn.length !== want.length) return Infinity;
  let err = 0;
  want.forEach((w, j) => [0, 1].forEach((s) => w[s].forEach((x, k) => {
    if (x !== null) err = Math.max(err, Math.abs(drawn[j][s][k] - x));
  })));
  return err;
}

const browser = await chromium.launch({
  executablePath: EXE,
  headless: true,
  // The flags Debian's Chromium needs here (../shared/DEPENDENCIES.md): no sandbox as root, no GPU,
  // and no background traffic to Google (the network is closed; we also assert no foreign request).
  // WebGL then runs on SwiftShader, which Chromium only allows when asked.
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
});

const consoleErrors = [];
const foreign = [];
// Answers the test provokes on purpose (Chromium logs every 4xx as a console error): status → count.
const expected = { 409: 0, 422: 0 };
let failed = false;
try {
  const page = await browser.newPage({ viewport: { width: 1366, height: 768 } });
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    // The deliberately invalid scenario (422) and Play on a finished session (409) below.
    const st = /status of (\d{3})/.exec(m.text())?.[1];
    if (st && expected[st] > 0) {
      expected[st] -= 1;
      return;
    }
    consoleErrors.push(m.text());
  });
  page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
  page.on('request', (r) => {
    const u = r.url();
    if (!u.startsWith('data:') && new URL(u).origin !== origin) foreign.push(u);
  });
  page.on('websocket', (ws) => {
    if (new URL(ws.url()).host !== new URL(BASE).host) foreign.push(ws.url());
  });
  const ns = (expr) => page.evaluate(`window.__nullspace && (${expr})`);

  // -- load
  await page.goto(`${BASE}/`, { waitUntil: 'load' });
  await page.waitForFunction(() => window.__nullspace !== undefined, null, { timeout: 10000 });
  await page.waitForFunction(() => document.querySelectorAll('#example option').length > 0, null, { timeout: 10000 });
  const examples = await page.$$eval('#example option', (os) => os.map((o) => o.value));
  check(examples.includes(EXAMPLE), `the example list (${examples.join(', ')}) offers ${EXAMPLE}`);
  // The adversarial examples (api/examples/adversarial/) are offered too, in their own group, and
  // every option is described (short text, the whole description as its tooltip).
  const listed = (await rest('GET', '/examples')).json.examples;
  const adversarial = listed.filter((x) => x.group === 'adversarial').map((x) => x.name);
  check(adversarial.length >= 10, `the server lists the adversarial examples (${adversarial.join(', ')})`);
  const offered = await page.$$eval('#example optgroup[data-group="adversarial"] option', (os) => os.map((o) => o.value));
  check(adversarial.every((n) => offered.includes(n)), `the viewer offers them in an "adversarial" group (${offered.length})`);
  const opts = await page.$$eval('#example option', (os) => os.map((o) => ({ v: o.value, text: o.textContent, title: o.title })));
  const undescribed = opts.filter((o) => !o.title || o.text === `${o.v} — ${o.v}` || !o.text.startsWith(`${o.v} — `));
  check(undescribed.length === 0, `every example has a description and a tooltip (${JSON.stringify(undescribed)})`);
  // The dropped-frames counter explains itself.
  const droppedTip = await page.getAttribute('#stat-dropped', 'title');
  check(/newest/.test(droppedTip ?? '') && /harmless/i.test(droppedTip ?? ''), 'the dropped counter has a tooltip saying why and that it is harmless');
  // The obstacle drop-down's placeholder fits its box (text width + the arrow's room).
  const fits = await page.$eval('#obstacle', (sel) => {
    const ctx = document.createElement('canvas').getContext('2d');
    ctx.font = getComputedStyle(sel).font;
    return { text: ctx.measureText(sel.options[0].text).width, box: sel.clientWidth };
  });
  check(fits.text + 28 <= fits.box, `the obstacle placeholder fits (${fits.text.toFixed(0)} px text, ${fits.box} px box)`);

  // -- a bad pasted scenario: the server's 422 is shown with its field path
  const bad = (await rest('GET', `/examples/${EXAMPLE}`)).json;
  bad.obstacles[0].primitives[0].shape.radius = -1;
  await page.click('#json-box summary');
  await page.fill('#json-text', JSON.stringify(bad));
  expected[422] += 1;
  await page.click('#create-json');
  await page.waitForSelector('#json-error:not([hidden])', { timeout: 5000 });
  const errPath = await page.textContent('#json-error .path');
  check(/obstacles\[0\]\.primitives\[0\]\.shape\.radius/.test(errPath), `422 shown at its field path (${errPath})`);

  // -- a short session that finishes: Play is refused (the message shows), Reset succeeds (the
  // message goes), and t, step and the plots are back at the start at once (a reset session is
  // paused: no frame comes to do it), and the first frame after it refits the camera.
  const short = (await rest('GET', `/examples/${EXAMPLE}`)).json;
  short.duration = 2;
  await page.fill('#json-text', JSON.stringify({ scenario: short, mode: 'realtime', speed: 20 }));
  const before0 = (await rest('GET', '/sessions')).json.sessions.map((s) => s.id);
  await page.click('#create-json');
  const shortId = await until(async () => {
    const id = await ns('__nullspace.sessionId');
    return id && !before0.includes(id) ? id : null;
  }, 'the short session to be joined');
  await until(async () => (await rest('GET', `/sessions/${shortId}`)).json.state === 'finished', 'the short session to finish', 20000);
  await page.waitForFunction(() => window.__nullspace.state === 'finished' && window.__nullspace.t > 1, null, { timeout: 10000 });
  const tEnd = await page.textContent('#stat-t');
  expected[409] += 1;
  await page.click('#play');
  await page.waitForFunction(() => /finished/.test(document.querySelector('#message').textContent), null, { timeout: 5000 });
  check(await page.$eval('#message', (m) => m.classList.contains('bad')), 'Play on a finished session shows the server\'s refusal');
  const fitsBefore = await ns('__nullspace.fits');
  await page.click('#reset');
  await page.waitForFunction(() => document.querySelector('#stat-t').textContent === '0.00', null, { timeout: 5000 });
  const after = await page.evaluate(() => ({
    step: document.querySelector('#stat-step').textContent,
    samples: window.__nullspace.plotSamples,
    message: document.querySelector('#message').textContent,
  }));
  check(after.step === '0' && after.samples === 0, `Reset shows t ${tEnd} → 0.00, step ${after.step}, ${after.samples} plot samples, with no frame yet`);
  check(after.message === '', `the refusal is gone once Reset succeeded (message: ${JSON.stringify(after.message)})`);
  await page.click('#play');
  await page.waitForFunction((n) => window.__nullspace.t > 0 && window.__nullspace.fits > n, fitsBefore, { timeout: 10000 });
  check(true, 'the first frame after Reset refits the camera');
  // (The short session is left to finish again: deleting it now would race the viewer's re-reads.)
  await page.click('#json-box summary');

  // -- a finished session opens at its end with its whole history in the plots
  const fin = (await rest('GET', `/examples/${EXAMPLE}`)).json;
  fin.duration = 2;
  const finId = (await rest('POST', '/sessions', { scenario: fin, mode: 'realtime', speed: 20 })).json.id;
  await until(async () => (await rest('GET', `/sessions/${finId}`)).json.state === 'finished', 'the run to finish', 20000);
  const hist = (await rest('GET', `/sessions/${finId}/history`)).json.frames;
  check(hist.length >= 150, `the server kept the run (${hist.length} frames, ${hist[0].t}–${hist[hist.length - 1].t} s)`);
  const endT = hist[hist.length - 1].t;
  await page.goto(`${BASE}/?session=${finId}`, { waitUntil: 'load' });
  await page.waitForFunction((n) => window.__nullspace?.timeline?.frames >= n && window.__nullspace.plotSamples >= n, hist.length, { timeout: 10000 });
  await page.waitForFunction((t) => document.querySelector('#stat-t').textContent === t, endT.toFixed(2), { timeout: 5000 });
  const opened = await ns('({tl: __nullspace.timeline, samples: __nullspace.plotSamples, shown: __nullspace.shown, win: document.querySelector("#window").value})');
  check(opened.tl.mode === 'live' && opened.tl.index === opened.tl.frames - 1 && opened.shown.t === endT, `it opens at its end (t ${opened.shown.t}, frame ${opened.tl.index + 1} of ${opened.tl.frames})`);
  check(opened.samples >= hist.length && opened.tl.firstT === 0 && opened.win === 'all', `the plots hold the whole run (${opened.samples} samples from t = ${opened.tl.firstT}, window "${opened.win}")`);

  // -- scrub to a time with the slider: the frame shown is that time's (time, step, joints)
  const shownIs = async (f, what) => {
    await page.waitForFunction((want) => {
      const tl = document.querySelector('#timeline').dataset;
      return document.querySelector('#stat-t').textContent === want.label && tl.step === String(want.step) && window.__nullspace.shown?.step === want.step;
    }, { label: f.t.toFixed(2), step: f.step }, { timeout: 5000 });
    const shown = await ns('__nullspace.shown');
    const dq = Math.max(...shown.q.map((x, i) => Math.abs(x - f.q[i])));
    check(shown.t === f.t && dq === 0, `${what}: t ${shown.t} s, step ${shown.step}, joints equal to the source frame's (|Δq| ${dq})`);
  };
  const at = (t) => hist.reduce((best, f, i) => (f.t <= t ? i : best), 0);
  const i1 = at(1.0);
  await page.$eval('#tl-slider', (el, i) => {
    el.value = String(i);
    el.dispatchEvent(new Event('input', { bubbles: true }));
  }, i1);
  await shownIs(hist[i1], 'scrubbed to t = 1 s');
  check((await ns('__nullspace.timeline.mode')) === 'replay', 'the timeline is in replay');
  await page.click('#tl-fwd');
  await shownIs(hist[i1 + 1], '+1 frame');
  await page.keyboard.press(',');
  await shownIs(hist[i1], '−1 frame (the "," key)');
  // Closest approach: the frame of least clearance, as computed here from the server's frames.
  const least = (f) => Math.min(...Object.values(f.clearance ?? {}));
  const closest = hist.reduce((b, f, i) => (least(f) < least(hist[b]) ? i : b), 0);
  await page.click('#tl-closest');
  await shownIs(hist[closest], `closest approach (${least(hist[closest]).toFixed(3)} m)`);
  const firstAlarm = hist.findIndex((f) => f.alarm);
  if (firstAlarm >= 0) {
    await page.click('#tl-alarm');
    await shownIs(hist[firstAlarm], 'the first alarm');
  } else {
    check(await page.$eval('#tl-alarm', (b) => b.disabled), 'no alarm in this run: the alarm jump is disabled');
  }
  // Play from the start at ×0.5 (the whole 2 s run takes 4 s): time advances, then pause holds it.
  await page.click('#tl-start');
  await page.selectOption('#tl-speed', '0.5');
  await page.click('#tl-play');
  await page.waitForFunction(() => Number(document.querySelector('#timeline').dataset.t) > 0.3, null, { timeout: 5000 });
  await page.click('#tl-play');
  const held = await ns('__nullspace.shown.t');
  await page.waitForTimeout(300);
  check((await ns('__nullspace.shown.t')) === held && held > 0.3 && held < endT, `replay plays and pauses (held at t = ${held})`);
  await page.click('#tl-live');
  await page.waitForFunction((t) => window.__nullspace.timeline.mode === 'live' && window.__nullspace.shown.t === t, endT, { timeout: 5000 });
  check(true, '"live" returns to the newest frame');

  // -- a trace.jsonl written by `simulate` (NULLSPACE_TRACE, with its scenario; without them, the
  // history's frames as the rows simulate writes: Frames without key_points and link_points),
  // opened with the file button, replays the same way
  const made = !process.env.NULLSPACE_TRACE;
  const tracePath = process.env.NULLSPACE_TRACE ?? `${SHOT}.trace.jsonl`;
  if (made) fs.writeFileSync(tracePath, hist.map(({ key_points, link_points, ...row }) => JSON.stringify(row)).join('\n') + '\n');
  const traceRows = fs.readFileSync(tracePath, 'utf8').split('\n').filter((l) => l.trim()).map((l) => JSON.parse(l));
  check(traceRows.length > 100 && traceRows.every((r) => r.link_points === undefined), `the trace has ${traceRows.length} rows without arm points`);
  const files = process.env.NULLSPACE_TRACE_SCENARIO ? [tracePath, process.env.NULLSPACE_TRACE_SCENARIO] : [tracePath];
  await page.setInputFiles('#trace-file', files);
  await page.waitForFunction((n) => window.__nullspace.timeline.mode === 'trace' && window.__nullspace.timeline.frames === n, traceRows.length, { timeout: 5000 });
  check((await ns('__nullspace.sessionId')) === null && /replaying/.test(await page.textContent('#message')), `the trace replaces the session (${await page.textContent('#message')})`);
  if (files.length > 1) {
    const drawn = await ns('__nullspace.obstacles');
    check(drawn.length === Object.keys(traceRows[0].d_hat).length, `with its scenario, the obstacles are drawn (${drawn.join(', ')})`);
    // Their envelopes are the server's answer for that scenario (POST /implicits), as drawn.
    const sent = (await rest('POST', '/implicits', JSON.parse(fs.readFileSync(files[1], 'utf8')))).json.implicits;
    for (const id of drawn) {
      const want = expectedExtents(sent[id]);
      await page.waitForFunction(([id, n]) => window.__nullspace.drawnExtents(id)?.length === n, [id, want.length], { timeout: 5000 });
      const err = extentError(await page.evaluate((id) => window.__nullspace.drawnExtents(id), id), want);
      check(err < 1e-5, `trace: ${id}'s drawn envelope is the server's (extents within ${err.toExponential(1)} m)`);
    }
  }
  const i2 = traceRows.reduce((best, f, i) => (f.t <= 1.5 ? i : best), 0);
  await page.$eval('#tl-slider', (el, i) => {
    el.value = String(i);
    el.dispatchEvent(new Event('input', { bubbles: true }));
  }, i2);
  await shownIs(traceRows[i2], 'trace scrubbed to t = 1.5 s');
  if (made) fs.rmSync(tracePath, { force: true });

  // -- create a session from an example, see frames arrive
  await page.selectOption('#example', EXAMPLE);
  const before = (await rest('GET', '/sessions')).json.sessions.map((s) => s.id);
  await page.click('#create-example');
  const sid = await until(async () => {
    const id = await ns('__nullspace.sessionId');
    return id && !before.includes(id) ? id : null;
  }, 'the new session to be joined');
  log('session', sid);
  check((await rest('GET', `/sessions/${sid}`)).status === 200, 'the session exists on the server');
  // Frames are counted as they arrive and drawn on the next animation frame (which a loaded
  // machine delays): wait for one drawn.
  await page.waitForFunction(() => window.__nullspace.frames > 5 && window.__nullspace.linkPoints !== null, null, { timeout: 10000 });
  const a = await ns('({t: __nullspace.t, n: __nullspace.plotSamples, lp: __nullspace.linkPoints})');
  await page.waitForTimeout(700);
  const b = await ns('({t: __nullspace.t, n: __nullspace.plotSamples, lp: __nullspace.linkPoints})');
  check(b.t > a.t && b.n > a.n, `the plots advance (t ${a.t} → ${b.t}, samples ${a.n} → ${b.n})`);
  const moved = Math.max(...b.lp.flat().map((x, i) => Math.abs(x - a.lp.flat()[i])));
  check(moved > 1e-6, `the arm moves (largest anchor displacement ${moved.toExponential(2)} m)`);
  check((await ns('__nullspace.connection')) === 'open', 'the stream is connected');
  // Looking back on a live session: one frame back views it while frames keep coming; live again.
  const n0 = await ns('__nullspace.frames');
  await page.click('#tl-back');
  // Frames reach the timeline and the view on animation frames, which a loaded host delays: wait
  // (bounded) until the timeline has recorded past the frame shown.
  await page.waitForFunction((n) => {
    const ns = window.__nullspace;
    return ns.timeline.mode === 'replay' && ns.frames > n + 5 && ns.timeline.lastT > ns.shown.t;
  }, n0, { timeout: 10000 });
  const look = await ns('({shown: __nullspace.shown.t, newest: __nullspace.timeline.lastT})');
  check(look.shown < look.newest, `a live session can be looked back on (viewing ${look.shown} s, newest recorded ${look.newest} s)`);
  await page.click('#tl-live');
  await page.waitForFunction(() => window.__nullspace.timeline.mode === 'live' && window.__nullspace.shown.t === window.__nullspace.t, null, { timeout: 5000 });
  check(true, 'and follows the stream again');

  // -- pause, then step
  await page.click('#play');
  await until(async () => (await rest('GET', `/sessions/${sid}`)).json.state === 'paused', 'the session to pause');
  await page.waitForTimeout(200);
  const s0 = await ns('__nullspace.step');
  await page.click('#step');
  await page.waitForFunction((s) => window.__nullspace.step === s + 1, s0, { timeout: 5000 });
  check(true, `step advanced the frame ${s0} → ${s0 + 1}`);
  await page.keyboard.press('s'); // the shortcut
  await page.waitForFunction((s) => window.__nullspace.step === s + 2, s0, { timeout: 5000 });
  check(true, 'the "s" shortcut steps too');

  // -- change λ in the UI; the server's planner settings follow
  await page.fill('#lambda', '3.5');
  await page.press('#lambda', 'Tab');
  await until(async () => (await rest('GET', `/sessions/${sid}`)).json.scenario.planner.lambda === 3.5, 'planner.lambda = 3.5 on the server');
  check(true, 'λ changed through the UI is the server\'s planner.lambda');

  // -- the envelope drawn is the one the server sends (Session.implicits), and follows a change of
  // the envelope made in the UI (PATCH planner → settings_changed → the Session re-read → redrawn)
  const drawnMatches = async (what) => {
    const sent = (await rest('GET', `/sessions/${sid}`)).json.implicits;
    const ids = Object.keys(sent);
    check(ids.length > 0, `${what}: the session sends implicit surfaces for ${ids.join(', ')}`);
    const errs = {};
    try {
      await until(async () => {
        for (const id of ids) errs[id] = extentError(await page.evaluate((id) => window.__nullspace.drawnExtents(id), id), expectedExtents(sent[id]));
        return Object.values(errs).every((e) => e < 1e-5);
      }, `${what}: the drawn envelopes to be the server's`);
    } catch (e) {
      throw new Error(`${e.message}; extent errors by obstacle, m: ${JSON.stringify(errs)}`);
    }
    check(true, `${what}: every drawn envelope is the server's (largest extent error ${Math.max(...Object.values(errs)).toExponential(1)} m)`);
    return sent;
  };
  const enclosing = await drawnMatches('enclosing envelope');
  await page.selectOption('#envelope', 'paper');
  await until(async () => (await rest('GET', `/sessions/${sid}`)).json.scenario.planner.envelope === 'paper', 'planner.envelope = paper on the server');
  const paper = await drawnMatches('after the UI set the paper envelope');
  // The change is visible: some primitive's drawn extents moved (the cylinder's rim shrinks ×√(8/9)).
  const shrunk = Object.keys(paper).filter((id) => paper[id].primitives.some((p, j) => p.kind === 'superquadric' && enclosing[id].primitives[j].semi_axes[0] - p.semi_axes[0] > 0.01));
  check(shrunk.length > 0, `the paper envelope is sent and drawn smaller than the enclosing one (${shrunk.join(', ')})`);
  await page.selectOption('#envelope', 'enclosing');
  await until(async () => (await rest('GET', `/sessions/${sid}`)).json.scenario.planner.envelope === 'enclosing', 'planner.envelope = enclosing on the server');
  await drawnMatches('back to the enclosing envelope');

  // -- move an obstacle through the UI (numeric fields: the gizmo's code path)
  const oid = (await ns('__nullspace.obstacles'))[0];
  await page.selectOption('#obstacle', oid);
  check((await ns('__nullspace.selected')) === oid, `obstacle ${oid} selected`);
  const target = [1.25, -2.5, 3.75];
  for (const [f, v] of [['#ob-x', target[0]], ['#ob-y', target[1]], ['#ob-z', target[2]]]) {
    await page.fill(f, String(v));
    await page.press(f, 'Tab');
  }
  const near = (p) => p && p.every((x, i) => Math.abs(x - target[i]) < 0.05);
  const posed = await until(async () => {
    const s = (await rest('GET', `/sessions/${sid}`)).json;
    const spec = s.scenario.obstacles.find((o) => o.id === oid)?.pose?.position;
    const live = s.frame?.obstacles?.[oid]?.position;
    if (near(spec) || near(live)) return spec ?? live;
    // A paused session publishes the new pose with its next frame.
    await rest('POST', `/sessions/${sid}/step`, { steps: 1 });
    return null;
  }, `obstacle ${oid} at ${target} on the server`);
  check(true, `the server has obstacle ${oid} at ${posed.map((x) => x.toFixed(3))}`);

  // -- play again, fit, screenshot
  await page.click('#play');
  await until(async () => (await rest('GET', `/sessions/${sid}`)).json.state === 'playing', 'the session to play');
  // Faster, so that the plots fill a little for the picture; the viewer then asks for every k-th frame.
  await page.selectOption('#speed', '20');
  await until(async () => (await rest('GET', `/sessions/${sid}`)).json.speed === 20, 'speed 20 on the server');
  check(true, 'the speed set in the UI is the server\'s');
  await page.waitForTimeout(2500);
  await page.click('#fit');
  await page.waitForTimeout(300);
  await page.screenshot({ path: SHOT });
  log('screenshot', SHOT, 'fps', await ns('__nullspace.fps'), 'dropped', await ns('__nullspace.missed'));

  // -- first frame after a fresh load of the session (auto-join by ?session=)
  await page.goto(`${BASE}/?session=${sid}`, { waitUntil: 'load' });
  await page.waitForFunction(() => window.__nullspace?.frames > 0, null, { timeout: 5000 });
  // How soon is logged, not asserted: test machines are noisy (the 5 s above is a liveness bound).
  const firstMs = await ns('__nullspace.firstFrameAt');
  check(Number.isFinite(firstMs) && firstMs > 0, 'a fresh load of ?session= joins and draws a frame');
  log('first frame', `${firstMs.toFixed(0)} ms after navigation`);

  // -- arms of other joint counts and from URDF (api/examples/arms/): every link segment drawn
  // (a zero-length one, a sphere capsule, as its end balls), the session's capsule radii, a
  // joint-rate series per joint
  for (const [example, n] of [['eight-joint', 8], ['panda', 7]]) {
    const scenario = (await rest('GET', `/examples/${example}`)).json;
    const made = await rest('POST', '/sessions', { scenario, mode: 'realtime' });
    check(made.status === 201, `a ${example} session is created (${made.status})`);
    const eid = made.json.id;
    const links = made.json.links.length;
    await page.goto(`${BASE}/?session=${eid}`, { waitUntil: 'load' });
    await page.waitForFunction(() => window.__nullspace?.frames > 3 && window.__nullspace.linkPoints !== null, null, { timeout: 10000 });
    const expected = await ns('__nullspace.linkPoints.slice(1).filter((p, i) => Math.hypot(p[0] - __nullspace.linkPoints[i][0], p[1] - __nullspace.linkPoints[i][1], p[2] - __nullspace.linkPoints[i][2]) > 1e-9).length');
    await page.waitForFunction((k) => window.__nullspace.drawnArm.links === k, expected, { timeout: 5000 }).catch(() => {});
    const arm = await ns('({drawn: __nullspace.drawnArm, lp: __nullspace.linkPoints.length, ch: __nullspace.plotChannels, q: __nullspace.shown?.q?.length})');
    check(arm.drawn.links === expected && arm.lp === links + 1 && arm.drawn.joints === links + 1, `the ${example} arm is drawn whole (${arm.drawn.links} of ${expected} links of non-zero length, ${arm.drawn.joints} joints)`);
    check(JSON.stringify(arm.drawn.radii) === JSON.stringify(made.json.link_radii), `the ${example} capsules have the session's radii (${arm.drawn.radii})`);
    check(arm.ch.includes(`qd${n}`) && !arm.ch.includes(`qd${n + 1}`) && arm.q === n, `a joint-rate series per joint (${arm.ch.filter((c) => c.startsWith('qd')).join(' ')})`);
    // Away first, then delete: the viewer never polls a session that is gone.
    await page.goto(`${BASE}/?session=${sid}`, { waitUntil: 'load' });
    await page.waitForFunction(() => window.__nullspace?.frames > 0, null, { timeout: 5000 });
    await rest('DELETE', `/sessions/${eid}`);
  }

  // -- deleting the session is announced clearly
  await rest('DELETE', `/sessions/${sid}`);
  await page.waitForFunction(() => window.__nullspace.connection === 'deleted', null, { timeout: 5000 });
  check(/deleted/i.test(await page.textContent('#message')), 'the viewer says the session was deleted');

  check(consoleErrors.length === 0, `no console errors (${JSON.stringify(consoleErrors)})`);
  check(foreign.length === 0, `no request to any host but the server (${JSON.stringify(foreign)})`);
} catch (e) {
  failed = true;
  console.error('[e2e] FAIL:', e.message);
  if (consoleErrors.length) console.error('[e2e] console errors:', consoleErrors);
} finally {
  await browser.close();
}
process.exit(failed ? 1 : 0);
