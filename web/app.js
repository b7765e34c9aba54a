// The viewer: sessions, the live stream, and the glue between scene, plots and controls.
//
// Frames arrive at up to ~100/s; every one goes into the plots' ring buffers, but the scene and
// the plots are redrawn once per animation frame from the latest one.

import { api, SessionStream } from './api.js';
import { Scene3D } from './scene.js';

/** A stand-in for Scene3D when WebGL cannot start: the same methods, doing nothing. */
function noScene() {
  const nothing = () => {};
  return {
    fps: 0,
    renderMs: 0,
    selected: null,
    obstacles: new Map(),
    gizmo: { dragging: false },
    setSession: nothing,
    setFrame: nothing,
    forgetFrame: nothing,
    clearTrail: nothing,
    select: nothing,
    setGizmoMode: nothing,
    setSelectedPosition: nothing,
    selectedPose: () => null,
    fitAll: nothing,
    resize: nothing,
  };
}
import { Plots, escapeHtml } from './plots.js';
import { bindControls, showSettings } from './controls.js';
import { Timeline } from './replay.js';

const $ = (id) => document.getElementById(id);

/**
 * A long description cut to its first sentence (two if the first is short), without worded
 * asides in parentheses ("(r 0.3 m)"; a tuple "(0, 0.45, …)" stays), at most `max` characters (at
 * a word, with "…"); the option's title keeps the whole text.
 */
function shortDescription(text, max = 72) {
  let s = String(text ?? '');
  for (let prev = null; prev !== s; ) {
    prev = s;
    s = s.replace(/\s*\([A-Za-z][^()]*\)/g, ''); // innermost first, until none is left
  }
  s = s.replace(/\s+/g, ' ').trim();
  // "0.6 m" has no space after its dot, so a dot then a space (or the end) ends a sentence.
  let end = s.search(/[.!?](\s|$)/);
  if (end >= 0 && end < 40) {
    const next = s.slice(end + 1).search(/[.!?](\s|$)/);
    end = next >= 0 ? end + 1 + next : -1;
  }
  if (end >= 0) s = s.slice(0, end + 1);
  if (s.length <= max) return s;
  const cut = s.slice(0, max - 1);
  return `${cut.slice(0, Math.max(cut.lastIndexOf(' '), max / 2)).replace(/[\s,;:]+$/, '')}…`;
}

/** The label of an example group in the drop-down (`ExampleInfo.group`; none = the top level). */
const GROUP_LABEL = { adversarial: 'adversarial (beyond the paper)' };

/** After a Reset, frames still in flight from before it are ignored for this long. */
const RESET_GUARD_MS = 3000;

/** The viewer asks the server for at most this many frames per second (`subscribe.every`). */
const MAX_FRAMES_PER_S = 100;

class App {
  constructor() {
    this.sessionId = null;
    this.session = null;
    this.stream = null;
    this.pending = null;
    this.frames = 0;
    this.missed = 0;
    this.rxCount = 0;
    this.rx = 0;
    this.obstaclePatches = 0;
    this.firstFrameMs = null;
    this.joinedAt = 0;
    this.connection = 'idle';
    try {
      this.scene = new Scene3D($('view'), {
        onSelect: (id) => this.onSelect(id),
        onObstaclePose: (id, pose) => this.onObstaclePose?.(id, pose),
      });
    } catch (e) {
      // No WebGL (an old driver, a locked-down browser): keep the plots, controls and stream working.
      this.scene = noScene();
      const note = document.createElement('div');
      note.className = 'no-webgl';
      note.textContent = `3-D view unavailable (${e.message ?? e}); plots and controls still work.`;
      $('view').append(note);
    }
    this.plots = new Plots({ dhat: $('plot-dhat'), clearance: $('plot-clearance'), rates: $('plot-rates') });
    this.replay = new Timeline(this);
    bindControls(this);
    this.bindSessions();
    this.exposeForTests();
    setInterval(() => this.listSessions(true), 5000); // states and times of the others
    this.tick = this.tick.bind(this);
    requestAnimationFrame(this.tick);
    setInterval(() => {
      this.rx = this.rxCount;
      this.rxCount = 0;
      $('stat-fps').textContent = this.scene.fps;
      $('stat-rx').textContent = this.rx;
    }, 1000);
  }

  // -- sessions -------------------------------------------------------------------------------

  bindSessions() {
    $('sessions-refresh').onclick = () => this.listSessions();
    $('create-example').onclick = async () => {
      const name = $('example').value;
      if (!name) return;
      try {
        const scenario = await api.example(name);
        await this.create({ scenario, mode: $('mode').value, paused: $('start-paused').checked });
      } catch (e) {
        this.flash(e.message, true);
      }
    };
    $('example').onchange = () => this.showExample();
    $('json-file').onchange = async (e) => {
      const f = e.target.files?.[0];
      if (f) $('json-text').value = await f.text();
    };
    $('create-json').onclick = () => this.createFromJson();
  }

  async init() {
    try {
      const { examples } = await api.examples();
      this.fillExamples(examples);
    } catch (e) {
      this.flash(`examples: ${e.message}`, true);
    }
    const sessions = await this.listSessions();
    const wanted = new URLSearchParams(location.search).get('session');
    const id = wanted ?? sessions?.[0]?.id;
    if (id) await this.join(id);
    else $('empty').hidden = false;
  }

  /** The examples as options, grouped (`<optgroup>`), each named and briefly described. */
  fillExamples(examples) {
    const option = (x) => {
      const about = x.description ? shortDescription(x.description) : x.title && x.title !== x.name ? x.title : '';
      const text = about ? `${x.name} — ${about}` : x.name;
      return `<option value="${escapeHtml(x.name)}" title="${escapeHtml(x.description ?? x.title ?? '')}" data-about="${escapeHtml(about)}">${escapeHtml(text)}</option>`;
    };
    const groups = new Map();
    for (const x of examples) {
      const g = x.group ?? '';
      if (!groups.has(g)) groups.set(g, []);
      groups.get(g).push(x);
    }
    $('example').innerHTML = [...groups]
      .map(([g, xs]) => `<optgroup label="${escapeHtml(g ? GROUP_LABEL[g] ?? g : 'examples')}" data-group="${escapeHtml(g)}">${xs.map(option).join('')}</optgroup>`)
      .join('');
    this.showExample();
  }

  /** The chosen example's short description under the drop-down, the whole one as its tooltip. */
  showExample() {
    const o = $('example').selectedOptions[0];
    const about = $('example-about');
    about.textContent = o?.dataset.about ?? '';
    about.title = $('example').title = o?.title ?? '';
  }

  async listSessions(quiet = false) {
    let sessions;
    try {
      sessions = (await api.sessions()).sessions ?? [];
    } catch (e) {
      if (!quiet) this.flash(`sessions: ${e.message}`, true);
      return null;
    }
    const ul = $('sessions');
    ul.innerHTML = sessions.length ? '' : '<li class="none">none yet</li>';
    for (const s of sessions) {
      const li = document.createElement('li');
      li.className = s.id === this.sessionId ? 'current' : '';
      li.dataset.id = s.id;
      li.innerHTML = `<span class="who"><span class="name" title="${escapeHtml(s.id)}">${escapeHtml(s.name)}</span><span class="meta">${escapeHtml(s.state)} · ${(+s.t).toFixed(1)} s · ${s.subscribers} viewer${s.subscribers === 1 ? '' : 's'}</span></span>`;
      const join = document.createElement('button');
      join.className = 'small';
      join.textContent = 'join';
      join.onclick = () => this.join(s.id);
      const del = document.createElement('button');
      del.className = 'small danger';
      del.textContent = '✕';
      del.title = 'delete this session';
      del.onclick = async () => {
        if (!confirm(`Delete session “${s.name}”?`)) return;
        try {
          await api.deleteSession(s.id);
          this.actionOk();
        } catch (e) {
          this.flash(e.message, true);
        }
        this.listSessions();
      };
      li.append(join, del);
      ul.append(li);
    }
    return sessions;
  }

  async create(body) {
    const s = await api.createSession(body);
    await this.listSessions();
    await this.join(s.id, s);
    return s;
  }

  /** A pasted or uploaded document: a Scenario, or a whole request body `{"scenario": …}`. */
  async createFromJson() {
    const box = $('json-error');
    box.hidden = true;
    let doc;
    try {
      doc = JSON.parse($('json-text').value);
    } catch (e) {
      this.fieldError('(JSON syntax)', e.message);
      return;
    }
    const body = doc && typeof doc === 'object' && 'scenario' in doc ? doc : { scenario: doc, mode: $('mode').value, paused: $('start-paused').checked };
    try {
      await this.create(body);
    } catch (e) {
      this.fieldError(e.field ?? (e.status ? `HTTP ${e.status}` : ''), e.message.replace(`${e.field}: `, ''));
    }
  }

  fieldError(path, message) {
    const box = $('json-error');
    box.querySelector('.path').textContent = path || '(document)';
    box.querySelector('.msg').textContent = message;
    box.hidden = false;
  }

  async join(id, known) {
    this.stream?.stop('closed');
    this.sessionId = id;
    this.session = null;
    this.frames = this.missed = 0;
    this.firstFrameMs = null;
    this.joinedAt = performance.now();
    this.resetGuard = null;
    this.replay.follow();
    this.resetViews();
    this.scene.forgetFrame();
    history.replaceState(null, '', `?session=${encodeURIComponent(id)}`);
    $('empty').hidden = true;
    this.flash('');
    for (const li of $('sessions').children) li.classList.toggle('current', li.dataset.id === id);
    // The stream's hello carries the Session (with its frame), so the first frame needs one round trip.
    this.stream = new SessionStream(id, {
      onState: (st, d) => this.onConnection(st, d),
      onHello: (s) => this.applySession(s),
      onFrame: (f, missed) => this.onFrame(f, missed),
      onEvent: (m) => this.onEvent(m),
      onError: (e) => this.flash(`server: ${e.field ? e.field + ': ' : ''}${e.message}`, true),
    });
    if (known) this.applySession(known);
    this.loadHistory(id);
  }

  /**
   * The session's kept history into the timeline and the plots (live frames that came meanwhile
   * are kept after it). A finished session then shows its whole run in the plots, at its end.
   */
  async loadHistory(id) {
    let h, s;
    try {
      [h, s] = await Promise.all([api.history(id), api.session(id)]);
    } catch (e) {
      if (e.status !== 404) this.flash(`history: ${e.message}`, true);
      return;
    }
    if (id !== this.sessionId || !h?.frames?.length) return;
    const frames = this.replay.loadHistory(h.frames);
    this.plots.reset();
    for (const f of frames) this.plots.push(f);
    if (s?.state === 'finished') this.setPlotWindow('all');
    this.plots.draw(true);
  }

  /** The plots' time window: seconds, or 'all' (the whole run kept). */
  setPlotWindow(w) {
    $('window').value = String(w);
    this.plots.windowS = w === 'all' ? Infinity : parseFloat(w);
  }

  /** A trace.jsonl opened or dropped: leave the session and replay the file (see replay.js). */
  onTraceLoaded(name, frames, scenario) {
    this.stream?.stop('closed');
    this.stream = null;
    this.sessionId = null;
    history.replaceState(null, '', location.pathname);
    for (const li of $('sessions').children) li.classList.remove('current');
    const ids = Object.keys(frames[0].d_hat ?? {});
    const sc = scenario ?? { obstacles: [], planner: {} };
    const s = { id: null, name, mode: 'trace', state: 'finished', speed: 1, t: frames[frames.length - 1].t, scenario: sc, key_points: [], links: [] };
    this.session = s;
    $('session-name').textContent = `${name} (trace)`;
    $('session-name').title = name;
    $('sim-state').textContent = 'trace';
    this.onConnection('closed', {});
    $('conn').textContent = 'file';
    $('empty').hidden = true;
    this.resetViews();
    this.scene.forgetFrame();
    this.scene.setSession(s);
    this.plots.setSession(s);
    if (!this.plots.obstacleIds.length) this.plots.obstacleIds = ids;
    showSettings(s);
    this.fillObstacleList(s);
    this.replay.loadTrace(frames);
    for (const f of this.replay.frames) this.plots.push(f);
    this.frames = frames.length;
    this.setPlotWindow('all');
    this.plots.draw(true);
    const missing = [];
    if (!frames[0].link_points.length) missing.push('no arm (write the trace with simulate --arm-points)');
    if (!scenario) missing.push('no obstacle shapes (open the scenario .json with it)');
    this.flash(`replaying ${name}: ${frames.length} frames${missing.length ? ` — ${missing.join('; ')}` : ''}`);
    if (scenario) this.traceImplicits(s);
  }

  /**
   * A trace's scenario has the shapes but not the planner's envelopes: ask the server for them
   * (the viewer has no copy of that math); until it answers, or if it cannot, only the true
   * solids are drawn.
   */
  async traceImplicits(s) {
    try {
      const { implicits } = await api.implicits(s.scenario);
      if (this.session !== s) return; // another trace or session was opened meanwhile
      s.implicits = implicits;
      this.scene.setSession(s);
    } catch (e) {
      if (this.session === s) this.flash(`envelopes not drawn: the server could not read the scenario (${e.message})`, true);
    }
  }

  /** The timeline follows the newest frame again: draw it. */
  onReplayEnd() {
    this.pending ??= this.lastFrame;
  }

  /** A Session from the server: configuration (shapes, settings) and maybe a frame. */
  applySession(s) {
    if (!s || s.id !== this.sessionId) return;
    this.session = s;
    $('session-name').textContent = s.name;
    $('session-name').title = s.id;
    $('sim-state').textContent = `${s.state} · ${s.mode}${s.speed !== 1 ? ` · ×${s.speed}` : ''}`;
    this.scene.setSession(s);
    this.plots.setSession(s);
    showSettings(s);
    this.fillObstacleList(s);
    const dt = s.scenario?.planner?.dt ?? 0.01;
    this.stream?.subscribe(Math.max(1, Math.ceil((s.speed ?? 1) / (dt * MAX_FRAMES_PER_S))));
    // A re-read Session's frame is usually older than the streamed ones: use it only if newer.
    const last = this.pending ?? this.lastFrame;
    if (s.frame && (!last || s.frame.step > last.step)) this.onFrame(s.frame, 0);
  }

  fillObstacleList(s) {
    const sel = $('obstacle');
    const ids = (s.scenario?.obstacles ?? []).map((o) => o.id);
    const have = [...sel.options].slice(1).map((o) => o.value);
    if (ids.join('\n') !== have.join('\n')) {
      sel.innerHTML = '<option value="">none: click one</option>' + ids.map((id) => `<option>${escapeHtml(id)}</option>`).join('');
    }
    sel.value = this.scene.selected ?? '';
  }

  /** Re-read the Session soon (after events that change its configuration); coalesced. */
  refreshSoon() {
    clearTimeout(this.refreshTimer);
    this.refreshTimer = setTimeout(async () => {
      if (!this.sessionId) return;
      try {
        this.applySession(await api.session(this.sessionId));
      } catch (e) {
        if (e.status !== 404) this.flash(e.message, true);
      }
    }, 80);
  }

  // -- stream ---------------------------------------------------------------------------------

  onConnection(state, d) {
    this.connection = state;
    const el = $('conn');
    el.dataset.state = state;
    const text = {
      connecting: d.attempt ? `connecting (try ${d.attempt + 1})` : 'connecting',
      open: 'live',
      reconnecting: `server gone — retry in ${Math.round(d.inMs / 100) / 10} s`,
      deleted: 'session deleted',
      closed: 'closed',
    }[state];
    el.textContent = text ?? state;
    if (state === 'deleted') {
      this.flash('This session no longer exists on the server (deleted, or gone with a restart). Pick or create another one on the left.', true, 'connection');
      this.listSessions();
    } else if (state === 'reconnecting') {
      this.flash('The server is unreachable; reconnecting with backoff…', true, 'connection');
    } else if (state === 'open') {
      this.clearMessage('connection');
    }
  }

  /**
   * The session went back to its start (our Reset's answer, or another client's reset seen as an
   * event): restart t, step and the plots at once, since a reset session is paused and sends no
   * frame until it plays or steps. The stale arm is hidden, and the first frame after the reset
   * refits the camera (Scene3D fits on a first frame), as it does on joining.
   */
  onReset(s) {
    this.resetGuard = { at: performance.now(), t: s?.t ?? 0, speed: s?.speed ?? 1 };
    this.resetViews();
    this.scene.forgetFrame();
    $('stat-t').textContent = (s?.t ?? 0).toFixed(2);
    $('stat-step').textContent = s?.steps ?? 0;
    $('alarm').hidden = true;
    $('ee-error').textContent = '';
    this.plots.draw(true);
  }

  /**
   * A frame from before the last Reset, still in flight on the stream (it was sent before the
   * server reset): its t is far above what the session can have reached since.
   */
  staleAfterReset(frame) {
    const g = this.resetGuard;
    if (!g) return false;
    const sinceS = (performance.now() - g.at) / 1000;
    if (sinceS * 1000 > RESET_GUARD_MS) {
      this.resetGuard = null;
      return false;
    }
    return frame.t > g.t + 2 * (sinceS + 0.5) * Math.max(1, g.speed);
  }

  onFrame(frame, missed, fromRest = false) {
    if (!fromRest && this.staleAfterReset(frame)) return;
    if (this.firstFrameMs === null) this.firstFrameMs = performance.now() - this.joinedAt;
    this.firstFrameAt ??= performance.now(); // since navigation start: the page's time to first frame
    const last = this.pending ?? this.lastFrame;
    if (last && frame.t < last.t) this.resetViews(); // a reset: start the plots and the trail over
    this.frames += 1;
    this.rxCount += 1;
    this.missed += missed;
    // A step's REST answer and its streamed copy are the same frame: plot it once.
    if (!(last && frame.step === last.step && frame.t === last.t)) {
      this.plots.push(frame);
      this.replay.push(frame);
    }
    this.pending = frame;
  }

  onEvent(m) {
    switch (m.event) {
      case 'state_changed':
        // Another client's reset (ours was handled with its answer, just before this event).
        if (m.detail?.reset && !(this.resetGuard && performance.now() - this.resetGuard.at < RESET_GUARD_MS)) {
          this.onReset({ t: m.t, steps: 0, speed: m.detail.speed });
        }
        this.refreshSoon();
        break;
      case 'settings_changed':
      case 'obstacles_changed':
      case 'target_changed':
        this.refreshSoon();
        break;
      case 'alarm_raised':
        this.flash(`alarm at t = ${m.t.toFixed(2)} s`, true, 'alarm');
        break;
      case 'alarm_cleared':
        this.clearMessage('alarm');
        break;
    }
  }

  onSelect(id) {
    $('obstacle').value = id ?? '';
    this.showSelectedPose?.(this.scene.selectedPose()?.position ?? null);
  }

  resetViews() {
    this.plots.reset();
    this.replay.clear();
    this.scene.clearTrail();
    this.lastFrame = null;
    this.shown = null;
    this.pending = null;
  }

  /**
   * Show a message in the header. `kind` says what clears it: `action` (a failed request) by the
   * next action that succeeds, `connection` by the stream coming back, `alarm` by alarm_cleared.
   */
  flash(text, bad = false, kind = 'action') {
    const el = $('message');
    el.textContent = text;
    el.title = text;
    el.classList.toggle('bad', bad);
    el.dataset.kind = text ? kind : '';
  }

  /** Clear the header's message if it is of this kind. */
  clearMessage(kind) {
    if ($('message').dataset.kind === kind) this.flash('');
  }

  /** A request succeeded: a failed action's message is now stale. */
  actionOk() {
    this.clearMessage('action');
  }

  /** Once per animation frame: apply the newest frame to the scene, redraw the plots if changed. */
  tick() {
    requestAnimationFrame(this.tick);
    const started = performance.now();
    this.replay.tick(started);
    // While the timeline views a frame of its own, live frames wait in `pending` (the newest).
    let f;
    if (this.replay.viewing) {
      f = this.replay.take();
    } else {
      f = this.pending;
      this.pending = null;
      if (f) this.lastFrame = f;
    }
    if (f) {
      this.shown = f;
      this.scene.setFrame(f);
      $('stat-t').textContent = f.t.toFixed(2);
      $('stat-step').textContent = f.step ?? '–';
      $('stat-missed').textContent = this.missed;
      $('alarm').hidden = !f.alarm;
      $('ee-error').textContent = f.ee_error ? `ee error ${(f.ee_error.position * 1000).toFixed(2)} mm, ${((f.ee_error.rotation * 180) / Math.PI).toFixed(3)}°` : '';
      if (this.scene.selected && !this.scene.gizmo.dragging) this.showSelectedPose?.(this.scene.selectedPose()?.position);
    }
    this.plots.draw(false, this.replay.cursorT());
    // JS time per animation frame (scene update + plots), averaged: the 60 fps budget is 16.7 ms.
    this.tickMs = 0.95 * (this.tickMs ?? 0) + 0.05 * (performance.now() - started);
  }

  /** State for the end-to-end test (tests/e2e/viewer.mjs); read-only by convention. */
  exposeForTests() {
    const app = this;
    window.__nullspace = {
      get sessionId() { return app.sessionId; },
      get connection() { return app.connection; },
      get state() { return app.session?.state ?? null; },
      get frames() { return app.frames; },
      get missed() { return app.missed; },
      get t() { return app.lastFrame?.t ?? null; },
      get step() { return app.lastFrame?.step ?? null; },
      get linkPoints() { return app.lastFrame?.link_points ?? null; },
      // What the scene draws of the arm, and the joint-rate channels the plots hold.
      get drawnArm() { return { links: app.scene.links.filter((m) => m.visible).length, joints: app.scene.joints.filter((m) => m.visible).length, radii: [...app.scene.linkRadii] }; },
      get plotChannels() { return [...app.plots.store.channels.keys()]; },
      // The frame on screen (the replayed one while the timeline views one) and the timeline.
      get shown() { return app.shown ? { t: app.shown.t, step: app.shown.step, q: app.shown.q, alarm: app.shown.alarm } : null; },
      get timeline() { const r = app.replay; return { mode: r.viewing ? (r.source === 'trace' ? 'trace' : 'replay') : 'live', frames: r.frames.length, index: r.index, playing: r.playing, firstT: r.frames[0]?.t ?? null, lastT: r.frames[r.frames.length - 1]?.t ?? null, closest: r.closestIndex(), alarm: r.alarmIndex() }; },
      seekTime: (t) => app.replay.seekTime(t),
      get plotSamples() { return app.plots.samples; },
      get plotLastT() { return app.plots.store.lastT(); },
      get firstFrameMs() { return app.firstFrameMs; },
      get firstFrameAt() { return app.firstFrameAt ?? null; },
      get fps() { return app.scene.fps; },
      get tickMs() { return app.tickMs; },
      get renderMs() { return app.scene.renderMs; },
      get obstaclePatches() { return app.obstaclePatches; },
      get selected() { return app.scene.selected; },
      get obstacles() { return [...app.scene.obstacles.keys()]; },
      // Session.implicits as last read, and per primitive the extents of what is drawn of it.
      get implicits() { return app.session?.implicits ?? null; },
      drawnExtents: (id) => app.scene.drawnExtents(id),
      get fits() { return app.scene.fits ?? 0; },
      select: (id) => app.scene.select(id),
      app,
    };
  }
}

const app = new App();
app.init();
