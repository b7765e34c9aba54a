// Replay: a timeline over a finished run — a session's kept history (GET /sessions/{id}/history,
// then the live frames as they come) or a trace.jsonl file dropped onto the page — with play,
// pause, speed, ±1 frame, and jumps to the closest approach and to the first alarm.
//
// The timeline either follows the newest frame (live: the view shows what the stream sends) or
// views one frame of its own (scrubbed, stepped, playing back); live frames are still recorded
// meanwhile. A trace is always viewed (it has no live end).

import { escapeHtml } from './plots.js';

/** Most frames the timeline keeps; beyond it, every other one is dropped (as the server does). */
export const TIMELINE_CAPACITY = 20000;

/**
 * One `trace.jsonl` row → a Frame as the WebSocket sends it. The rows are Frames written without
 * `key_points` and `link_points` (JsonFields::WithoutArmPoints) unless `simulate --arm-points`
 * wrote them: missing lists become empty ones (the arm is then not drawn), everything else is
 * the same shape. The one converter for traces.
 */
export function frameFromTraceRow(row) {
  if (!row || typeof row !== 'object' || !Number.isFinite(row.t) || !Array.isArray(row.q)) {
    throw new Error('not a Frame (needs t and q)');
  }
  return { ...row, key_points: row.key_points ?? [], link_points: row.link_points ?? [] };
}

/** A trace.jsonl text → Frames in time order (blank lines skipped; a bad line names its number). */
export function parseTrace(text) {
  const frames = [];
  text.split('\n').forEach((line, i) => {
    if (!line.trim()) return;
    let row;
    try {
      row = JSON.parse(line);
    } catch (e) {
      throw new Error(`line ${i + 1}: ${e.message}`);
    }
    try {
      frames.push(frameFromTraceRow(row));
    } catch (e) {
      throw new Error(`line ${i + 1}: ${e.message}`);
    }
  });
  if (!frames.length) throw new Error('no frames in the file');
  frames.sort((a, b) => a.t - b.t);
  return frames;
}

/** The least exact clearance of a frame over its obstacles (m), or d̂_min when it has none. */
function approach(f) {
  const c = Object.values(f.clearance ?? {}).filter(Number.isFinite);
  if (c.length) return Math.min(...c);
  return Number.isFinite(f.d_min) ? f.d_min : Infinity;
}

const $ = (id) => document.getElementById(id);

export class Timeline {
  /** `app` gives: onTraceLoaded(name, frames, scenario), onReplayEnd(), scene, flash(). */
  constructor(app) {
    this.app = app;
    this.frames = [];
    this.index = -1;
    this.viewing = false; // false: follow the newest frame
    this.source = 'session'; // or 'trace'
    this.playing = false;
    this.speed = 1;
    this.dirty = false;
    this.uiAt = 0;
    this.bind();
    this.updateUi(true);
  }

  bind() {
    const slider = $('tl-slider');
    slider.oninput = () => this.seek(parseInt(slider.value, 10));
    $('tl-play').onclick = () => this.togglePlay();
    $('tl-back').onclick = () => this.stepBy(-1);
    $('tl-fwd').onclick = () => this.stepBy(1);
    $('tl-start').onclick = () => this.seek(0);
    $('tl-live').onclick = () => this.seek(this.frames.length - 1);
    $('tl-closest').onclick = () => this.seek(this.closestIndex());
    $('tl-alarm').onclick = () => {
      const i = this.alarmIndex();
      if (i >= 0) this.seek(i);
    };
    $('tl-speed').onchange = (e) => (this.speed = parseFloat(e.target.value) || 1);
    $('trace-file').onchange = (e) => this.openFiles([...(e.target.files ?? [])]);
    // Drop a trace.jsonl (and, optionally, its scenario .json) anywhere on the page.
    window.addEventListener('dragover', (e) => {
      if ([...(e.dataTransfer?.types ?? [])].includes('Files')) {
        e.preventDefault();
        document.body.classList.add('dropping');
      }
    });
    window.addEventListener('dragleave', (e) => {
      if (!e.relatedTarget) document.body.classList.remove('dropping');
    });
    window.addEventListener('drop', (e) => {
      document.body.classList.remove('dropping');
      const files = [...(e.dataTransfer?.files ?? [])];
      if (!files.length) return;
      e.preventDefault();
      this.openFiles(files);
    });
  }

  // -- data -----------------------------------------------------------------------------------

  /** Forget every frame (a new session, a reset); the source stays. */
  clear() {
    this.frames = [];
    this.index = -1;
    this.viewing = this.source === 'trace';
    this.playing = false;
    this.updateUi(true);
  }

  /** A live frame (already deduplicated by the app). */
  push(frame) {
    if (this.source !== 'session') return;
    const last = this.frames[this.frames.length - 1];
    if (last && frame.t < last.t) this.clear();
    this.frames.push(frame);
    if (this.frames.length > TIMELINE_CAPACITY) this.thin();
    if (!this.viewing) this.index = this.frames.length - 1;
    this.updateUi();
  }

  /** Drop every other frame, keeping the first, the viewed and the newest. */
  thin() {
    const keepI = this.index;
    const n = this.frames.length;
    const kept = [];
    let newIndex = -1;
    for (let i = 0; i < n; i++) {
      if (i % 2 === 0 || i === keepI || i === n - 1) {
        if (i === keepI) newIndex = kept.length;
        kept.push(this.frames[i]);
      }
    }
    this.frames = kept;
    this.index = newIndex;
  }

  /**
   * A session's history (its kept frames, the last one its current frame), merged with the live
   * frames that came meanwhile. Answers the frames for the plots, in order.
   */
  loadHistory(frames) {
    this.source = 'session';
    const lastStep = frames.length ? frames[frames.length - 1].step : -1;
    const lastT = frames.length ? frames[frames.length - 1].t : -Infinity;
    const tail = this.frames.filter((f) => f.step > lastStep && f.t > lastT);
    const viewedT = this.viewing ? this.frames[this.index]?.t : null;
    this.frames = frames.concat(tail);
    while (this.frames.length > TIMELINE_CAPACITY) this.thin();
    this.index = viewedT == null ? this.frames.length - 1 : this.indexAt(viewedT);
    this.updateUi(true);
    return this.frames;
  }

  /** A trace's frames: viewed, at its end (press play to run it from the start). */
  loadTrace(frames) {
    this.source = 'trace';
    this.frames = frames;
    while (this.frames.length > TIMELINE_CAPACITY) this.thin();
    this.playing = false;
    this.viewing = true;
    this.index = this.frames.length - 1;
    this.dirty = true;
    this.updateUi(true);
  }

  /** Back to following a live session (a new session is joined). */
  follow() {
    this.source = 'session';
    this.clear();
  }

  async openFiles(files) {
    const trace = files.find((f) => /\.jsonl$/i.test(f.name)) ?? (files.length === 1 ? files[0] : null);
    const doc = files.find((f) => f !== trace && /\.json$/i.test(f.name));
    if (!trace) {
      this.app.flash('drop a trace.jsonl (and optionally its scenario .json)', true);
      return;
    }
    try {
      const frames = parseTrace(await trace.text());
      let scenario = null;
      if (doc) {
        const j = JSON.parse(await doc.text());
        scenario = j && typeof j === 'object' && 'scenario' in j ? j.scenario : j;
      }
      this.app.onTraceLoaded(trace.name, frames, scenario);
    } catch (e) {
      this.app.flash(`${trace.name}: ${e.message}`, true);
    }
  }

  // -- navigation -----------------------------------------------------------------------------

  /** The frame to draw if the timeline views one and it changed since; else null. */
  take() {
    if (!this.viewing || !this.dirty) return null;
    this.dirty = false;
    return this.frames[this.index] ?? null;
  }

  /** The index of the last frame at or before `t` (the first if none). */
  indexAt(t) {
    let lo = 0, hi = this.frames.length - 1;
    if (hi < 0) return -1;
    if (t <= this.frames[0].t) return 0;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (this.frames[mid].t <= t) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  /** Show frame `i`. The newest frame of a live session means: follow it again. */
  seek(i, keepPlaying = false) {
    const n = this.frames.length;
    if (!n || !Number.isFinite(i)) return;
    i = Math.max(0, Math.min(n - 1, Math.round(i)));
    if (!keepPlaying) this.playing = false;
    if (Math.abs(i - this.index) > 1) this.app.scene.clearTrail();
    this.index = i;
    const wasViewing = this.viewing;
    this.viewing = this.source === 'trace' || i < n - 1 || this.playing;
    if (this.viewing) this.dirty = true;
    else if (wasViewing) this.app.onReplayEnd();
    this.updateUi(true);
  }

  /** A live session: follow the newest frame again (before a server-side play or step). */
  toLive() {
    if (this.source === 'session' && this.viewing) this.seek(this.frames.length - 1);
  }

  /** Show the frame at time `t` (s): the last one at or before it. */
  seekTime(t) {
    this.seek(this.indexAt(t));
  }

  stepBy(d) {
    this.seek((this.index < 0 ? this.frames.length - 1 : this.index) + d);
  }

  togglePlay() {
    if (this.playing) {
      this.playing = false;
      this.updateUi(true);
      return;
    }
    if (this.frames.length < 2) return;
    // At the end: play from the start.
    const from = this.index >= this.frames.length - 1 ? 0 : this.index;
    this.playing = true;
    this.clockT = this.frames[from].t;
    this.clockAt = performance.now();
    this.seek(from, true);
  }

  /** Once per animation frame: advance playback by the wall time × speed. */
  tick(now) {
    if (!this.playing) return;
    const t = this.clockT + ((now - this.clockAt) / 1000) * this.speed;
    const last = this.frames.length - 1;
    const i = this.indexAt(t);
    if (i >= last) {
      this.playing = false;
      this.seek(last);
      return;
    }
    if (i !== this.index) this.seek(i, true);
  }

  /** The frame of least clearance (d̂_min without clearances); the first of equals. */
  closestIndex() {
    let best = -1, bestV = Infinity;
    this.frames.forEach((f, i) => {
      const v = approach(f);
      if (v < bestV) [best, bestV] = [i, v];
    });
    return best;
  }

  /** The first frame in alarm, or −1. */
  alarmIndex() {
    return this.frames.findIndex((f) => f.alarm);
  }

  // -- view -----------------------------------------------------------------------------------

  /** The time the timeline points at (the viewed frame's, or the newest's while following). */
  cursorT() {
    return this.viewing ? this.frames[this.index]?.t ?? null : null;
  }

  updateUi(force = false) {
    const now = performance.now();
    if (!force && now - this.uiAt < 150) return;
    this.uiAt = now;
    const n = this.frames.length;
    const f = this.frames[this.index];
    const el = $('timeline');
    const slider = $('tl-slider');
    slider.max = String(Math.max(0, n - 1));
    slider.value = String(Math.max(0, this.index));
    slider.disabled = n < 2;
    const span = n ? `${this.frames[0].t.toFixed(2)}–${this.frames[n - 1].t.toFixed(2)} s` : 'no frames';
    $('tl-time').textContent = f ? `${f.t.toFixed(2)} s` : '–';
    $('tl-info').innerHTML = `${escapeHtml(this.source === 'trace' ? 'trace' : this.viewing ? 'replay' : 'live')} · ${n} frames · ${escapeHtml(span)}`;
    $('tl-play').textContent = this.playing ? '❚❚' : '▶';
    $('tl-live').textContent = this.source === 'trace' ? '▶|' : '▶| live';
    $('tl-live').classList.toggle('on', !this.viewing);
    const alarm = this.alarmIndex();
    $('tl-alarm').disabled = alarm < 0;
    $('tl-alarm').title = alarm < 0 ? 'no frame in alarm' : `first alarm at t = ${this.frames[alarm].t.toFixed(2)} s`;
    $('tl-closest').disabled = n === 0;
    el.dataset.mode = this.source === 'trace' ? 'trace' : this.viewing ? 'replay' : 'live';
    el.dataset.frames = String(n);
    el.dataset.index = String(this.index);
    el.dataset.t = f ? String(f.t) : '';
    el.dataset.step = f?.step != null ? String(f.step) : '';
  }
}
