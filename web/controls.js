// Playback, planner and obstacle controls, and the keyboard shortcuts.
//
// Each control sends one request as soon as it changes (no "apply" button): the server's answer
// (a Session) is then the truth the form shows, so a rejected value snaps back with its error.

import { api } from './api.js';

const $ = (id) => document.getElementById(id);

/** Call `fn` at most every `ms`, always with the latest arguments, and once more at the end. */
export function throttle(fn, ms) {
  let last = 0, timer = null, args = null;
  return (...a) => {
    args = a;
    const wait = last + ms - performance.now();
    if (wait <= 0 && !timer) {
      last = performance.now();
      fn(...args);
    } else if (!timer) {
      timer = setTimeout(() => {
        timer = null;
        last = performance.now();
        fn(...args);
      }, Math.max(wait, 0));
    }
  };
}

export function bindControls(app) {
  const guard = (el, f) => async (...a) => {
    el.hidden = true;
    try {
      await f(...a);
      app.actionOk();
    } catch (e) {
      el.hidden = false;
      el.textContent = e.field ? `${e.field}: ${e.message.replace(`${e.field}: `, '')}` : e.message;
    }
  };
  const msg = (e) => app.flash(e.message, true);
  const sid = () => app.sessionId;

  // -- playback
  const playPause = async () => {
    if (!sid()) return;
    const playing = app.session?.state === 'playing';
    app.replay.toLive(); // the session's own playback shows the session, not a replayed frame
    try {
      app.applySession(await api.control(sid(), playing ? 'pause' : 'play'));
      app.actionOk();
    } catch (e) {
      msg(e);
    }
  };
  const step = async () => {
    if (!sid()) return;
    const n = Math.max(1, Math.min(100000, parseInt($('step-n').value, 10) || 1));
    app.replay.toLive();
    try {
      if (app.session?.state === 'playing' && app.session?.mode === 'realtime') {
        app.applySession(await api.control(sid(), 'pause')); // stepping means: stop, then step
      }
      const r = await api.step(sid(), n);
      if (r?.frame) app.onFrame(r.frame, 0, true);
      app.refreshSoon();
      app.actionOk();
    } catch (e) {
      msg(e);
    }
  };
  $('play').onclick = playPause;
  $('step').onclick = step;
  $('reset').onclick = async () => {
    if (!sid()) return;
    try {
      const session = await api.control(sid(), 'reset');
      app.onReset(session); // first: t, step and plots restart now, not at the next frame
      app.applySession(session);
      app.actionOk();
    } catch (e) {
      msg(e);
    }
  };
  $('speed').onchange = async () => {
    if (!sid()) return;
    const speed = parseFloat($('speed').value);
    const action = app.session?.state === 'playing' ? 'play' : 'pause';
    try {
      app.applySession(await api.control(sid(), action, speed));
      app.actionOk();
    } catch (e) {
      msg(e);
    }
  };

  // -- planner (PATCH /sessions/{id}/planner with only the changed field)
  const perr = $('planner-error');
  const patch = guard(perr, async (p) => {
    if (!sid()) return;
    app.applySession(await api.patchPlanner(sid(), p));
  });
  $('avoidance').onchange = (e) => patch({ avoidance: e.target.checked });
  $('k-max').onchange = (e) => patch({ k_max: parseFloat(e.target.value) });
  $('lambda').onchange = (e) => patch({ lambda: parseFloat(e.target.value) });
  $('envelope').onchange = (e) => patch({ envelope: e.target.value });
  const sampling = () => ($('sampling').value === 'paper' ? 'paper' : { per_segment: parseInt($('per-segment').value, 10) || 0 });
  $('sampling').onchange = () => patch({ sampling: sampling() });
  $('per-segment').onchange = () => {
    $('sampling').value = 'per_segment';
    patch({ sampling: sampling() });
  };

  // -- obstacle: select, gizmo mode, numeric position (the same path as a drag)
  const oerr = $('obstacle-error');
  const sendPose = throttle(
    guard(oerr, async (id, pose) => {
      if (!sid()) return;
      await api.patchObstacle(sid(), id, { pose });
      app.obstaclePatches += 1;
    }),
    100,
  );
  app.onObstaclePose = (id, pose) => {
    showPose(pose.position);
    sendPose(id, pose);
  };
  const showPose = (p) => {
    ['ob-x', 'ob-y', 'ob-z'].forEach((f, i) => {
      if (document.activeElement !== $(f)) $(f).value = p ? (+p[i].toFixed(3)).toString() : '';
    });
  };
  app.showSelectedPose = showPose;
  $('obstacle').onchange = (e) => app.scene.select(e.target.value || null);
  for (const f of ['ob-x', 'ob-y', 'ob-z']) {
    $(f).onchange = () => {
      const xyz = ['ob-x', 'ob-y', 'ob-z'].map((g) => parseFloat($(g).value));
      if (xyz.every(Number.isFinite)) app.scene.setSelectedPosition(xyz);
    };
  }
  const mode = (m) => {
    app.scene.setGizmoMode(m);
    $('gizmo-translate').classList.toggle('on', m === 'translate');
    $('gizmo-rotate').classList.toggle('on', m === 'rotate');
  };
  $('gizmo-translate').onclick = () => mode('translate');
  $('gizmo-rotate').onclick = () => mode('rotate');

  $('fit').onclick = () => app.scene.fitAll();
  $('clear-trail').onclick = () => app.scene.clearTrail();
  $('window').onchange = (e) => {
    app.plots.windowS = e.target.value === 'all' ? Infinity : parseFloat(e.target.value);
    app.plots.draw(true);
  };

  // -- keyboard (not while typing in a field)
  window.addEventListener('keydown', (e) => {
    const t = e.target;
    if (t instanceof HTMLInputElement || t instanceof HTMLTextAreaElement || t instanceof HTMLSelectElement || e.ctrlKey || e.metaKey || e.altKey) return;
    if (e.key === ' ') {
      e.preventDefault();
      // A focused button would also "click" on the key's release: take the focus away first.
      if (t instanceof HTMLButtonElement) t.blur();
      playPause();
    } else if (e.key === 's' || e.key === 'ArrowRight') {
      e.preventDefault();
      step();
    } else if (e.key === 'f') {
      app.scene.fitAll();
    } else if (e.key === 'Escape') {
      app.scene.select(null);
    } else if (e.key === ',' || e.key === '.') {
      app.replay.stepBy(e.key === ',' ? -1 : 1);
    } else if (e.key === 'p') {
      app.replay.togglePlay();
    }
  });
}

/** Show a Session's settings in the forms (except the field being edited). */
export function showSettings(session) {
  const sc = session.scenario ?? {};
  const pl = sc.planner ?? {};
  const set = (id, v) => {
    const el = $(id);
    if (document.activeElement === el || v === undefined) return;
    if (el.type === 'checkbox') el.checked = !!v;
    else el.value = v;
  };
  set('avoidance', pl.avoidance ?? true);
  set('k-max', pl.k_max ?? 0.1);
  set('lambda', pl.lambda ?? 5);
  set('envelope', pl.envelope ?? 'enclosing');
  const kp = sc.arm?.key_points ?? { per_segment: 3 };
  set('sampling', kp === 'paper' ? 'paper' : 'per_segment');
  if (kp !== 'paper') set('per-segment', kp.per_segment ?? 3);
  set('speed', String(session.speed ?? 1));
  $('play').textContent = session.state === 'playing' ? '❚❚ Pause' : '▶ Play';
  $('legend-lambda').textContent = `λ = ${pl.lambda ?? 5}`;
}
