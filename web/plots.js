// Live plots on canvas 2D: the paper's figures (d̂ per obstacle with λ, clearance, joint rates), live.
//
// Samples live in ring buffers (a Float64Array of times and a Float32Array per channel), so a long
// run costs fixed memory and no garbage. Drawing buckets the visible samples per pixel column and
// draws each column's min–max, so the cost is O(width) whatever the rate, and spikes survive.

import { obstacleColor, JOINT_COLORS } from './colors.js';

const CAPACITY = 1 << 15; // 32768 samples ≈ 5.5 min at 100 frames/s

export class RingStore {
  constructor(capacity = CAPACITY) {
    this.cap = capacity;
    this.t = new Float64Array(capacity);
    this.channels = new Map(); // name → Float32Array
    this.head = 0; // index of the next write
    this.len = 0;
    this.version = 0;
  }

  clear() {
    this.head = this.len = 0;
    this.version++;
  }

  channel(name) {
    let c = this.channels.get(name);
    if (!c) {
      c = new Float32Array(this.cap).fill(NaN);
      this.channels.set(name, c);
    }
    return c;
  }

  /** Append one sample; `values` maps channel → number (absent channels get NaN: a gap). */
  push(t, values) {
    if (this.len && t < this.lastT()) this.clear(); // time went back: a reset
    const i = this.head;
    this.t[i] = t;
    for (const c of this.channels.values()) c[i] = NaN;
    for (const [name, v] of values) this.channel(name)[i] = v ?? NaN;
    this.head = (i + 1) % this.cap;
    this.len = Math.min(this.len + 1, this.cap);
    this.version++;
  }

  lastT() {
    return this.len ? this.t[(this.head - 1 + this.cap) % this.cap] : NaN;
  }

  /** Physical index of the k-th oldest sample. */
  at(k) {
    return (this.head - this.len + k + this.cap) % this.cap;
  }

  /** First logical index with t ≥ t0 (times are increasing). */
  lowerBound(t0) {
    let lo = 0, hi = this.len;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (this.t[this.at(mid)] < t0) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  }
}

/**
 * One plot: a canvas and a legend of current values. `series()` returns [{name, label, color,
 * dash?}]; `lines()` horizontal reference lines [{y, label, color}]; `yRange(lo, hi)` may clamp.
 */
export class Plot {
  constructor(root, { title, unit, series, lines = () => [], yRange = (lo, hi) => [lo, hi], format = (v) => v.toFixed(3) }) {
    this.root = root;
    Object.assign(this, { title, unit, series, lines, yRange, format });
    root.classList.add('plot');
    root.innerHTML = `<div class="plot-head"><span class="plot-title"></span><span class="plot-legend"></span></div><canvas></canvas>`;
    root.querySelector('.plot-title').textContent = `${title} [${unit}]`;
    this.legend = root.querySelector('.plot-legend');
    this.canvas = root.querySelector('canvas');
    this.ctx = this.canvas.getContext('2d');
    this.drawnVersion = -1;
    this.legendAt = 0;
    new ResizeObserver(() => (this.drawnVersion = -1)).observe(this.canvas);
  }

  /**
   * `windowS` may be Infinity (the whole run kept); `cursorT` (s, or null) is the replayed time:
   * a vertical line there, and the legend's values are that time's.
   */
  draw(store, windowS, force = false, cursorT = null) {
    const now = performance.now();
    if (now - this.legendAt > 200 || cursorT !== this.drawnCursor) {
      this.legendAt = now;
      this.updateLegend(store, cursorT);
    }
    if (!force && store.version === this.drawnVersion && cursorT === this.drawnCursor) return;
    this.drawnVersion = store.version;
    this.drawnCursor = cursorT;
    const c = this.canvas, ctx = this.ctx;
    const dpr = Math.min(window.devicePixelRatio || 1, 2);
    const W = Math.max(1, Math.round(c.clientWidth * dpr)), H = Math.max(1, Math.round(c.clientHeight * dpr));
    if (c.width !== W || c.height !== H) [c.width, c.height] = [W, H];
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const w = W / dpr, h = H / dpr;
    const L = 46, R = 6, T = 6, B = 16; // margins, CSS px
    const pw = Math.max(1, w - L - R), ph = Math.max(1, h - T - B);
    ctx.clearRect(0, 0, w, h);
    ctx.font = '10px system-ui, sans-serif';

    // The window fills left to right from the first sample, then scrolls.
    const tEnd = store.len ? store.lastT() : 0;
    const tFirst = store.len ? store.t[store.at(0)] : 0;
    if (!Number.isFinite(windowS)) windowS = Math.max(tEnd - tFirst, 1e-3);
    const t0 = Math.max(tFirst, tEnd - windowS);
    const first = store.lowerBound(t0);
    const series = this.series().filter((s) => store.channels.has(s.name));
    const refs = this.lines();

    // y-range over the visible samples (and the reference lines), then the plot's clamp.
    let lo = Infinity, hi = -Infinity;
    for (const s of series) {
      const v = store.channels.get(s.name);
      for (let k = first; k < store.len; k++) {
        const x = v[store.at(k)];
        if (x < lo) lo = x;
        if (x > hi) hi = x;
      }
    }
    for (const r of refs) [lo, hi] = [Math.min(lo, r.y), Math.max(hi, r.y)];
    if (!(lo <= hi)) [lo, hi] = [0, 1];
    [lo, hi] = this.yRange(lo, hi);
    if (hi - lo < 1e-9) [lo, hi] = [lo - 0.5, hi + 0.5];
    const pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
    const X = (t) => L + ((t - t0) / windowS) * pw;
    const Y = (v) => T + (1 - (v - lo) / (hi - lo)) * ph;

    // Axes and grid.
    ctx.strokeStyle = '#2c3442';
    ctx.fillStyle = '#8793a6';
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (const v of niceTicks(lo, hi, Math.max(2, Math.floor(ph / 28)))) {
      const y = Math.round(Y(v)) + 0.5;
      ctx.moveTo(L, y);
      ctx.lineTo(L + pw, y);
      ctx.fillText(fmtTick(v), 2, y + 3);
    }
    for (const t of niceTicks(t0, t0 + windowS, Math.max(2, Math.floor(pw / 70)))) {
      const x = Math.round(X(t)) + 0.5;
      ctx.moveTo(x, T);
      ctx.lineTo(x, T + ph);
      ctx.fillText(`${fmtTick(t)} s`, x - 10, h - 3);
    }
    ctx.stroke();

    ctx.save();
    ctx.beginPath();
    ctx.rect(L, T, pw, ph);
    ctx.clip();
    for (const r of refs) {
      ctx.strokeStyle = r.color;
      ctx.setLineDash([5, 4]);
      ctx.beginPath();
      ctx.moveTo(L, Y(r.y));
      ctx.lineTo(L + pw, Y(r.y));
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = r.color;
      // Labels at alternate ends so that close lines (0 and a small λ) stay legible.
      const tw = ctx.measureText(r.label).width;
      ctx.fillText(r.label, r.right ? L + pw - tw - 4 : L + 4, Y(r.y) - 3);
    }
    // Per pixel column: min and max of the samples in it, joined to the previous column.
    ctx.lineWidth = 1.5;
    for (const s of series) {
      const v = store.channels.get(s.name);
      ctx.strokeStyle = s.color;
      ctx.setLineDash(s.dash ?? []);
      ctx.beginPath();
      let col = -1, mn = 0, mx = 0, pen = false;
      const flush = () => {
        if (col < 0) return;
        const y1 = Y(Math.min(Math.max(mn, lo), hi)), y2 = Y(Math.min(Math.max(mx, lo), hi));
        if (pen) ctx.lineTo(col, y1);
        else ctx.moveTo(col, y1);
        ctx.lineTo(col, y2);
        pen = true;
      };
      for (let k = first; k < store.len; k++) {
        const i = store.at(k);
        const x = v[i];
        if (Number.isNaN(x)) {
          flush();
          col = -1;
          pen = false;
          continue;
        }
        const cx = Math.round(X(store.t[i]));
        if (cx !== col) {
          flush();
          col = cx;
          mn = mx = x;
        } else {
          if (x < mn) mn = x;
          if (x > mx) mx = x;
        }
      }
      flush();
      ctx.stroke();
    }
    ctx.setLineDash([]);
    if (Number.isFinite(cursorT) && cursorT >= t0 && cursorT <= t0 + windowS) {
      ctx.strokeStyle = '#ffffff';
      ctx.lineWidth = 1;
      ctx.beginPath();
      ctx.moveTo(Math.round(X(cursorT)) + 0.5, T);
      ctx.lineTo(Math.round(X(cursorT)) + 0.5, T + ph);
      ctx.stroke();
    }
    ctx.restore();
  }

  updateLegend(store, cursorT = null) {
    let k = store.len - 1;
    if (Number.isFinite(cursorT) && store.len) k = Math.min(store.len - 1, Math.max(0, store.lowerBound(cursorT + 1e-9) - 1));
    const last = store.len ? store.at(k) : -1;
    const parts = [];
    for (const s of this.series()) {
      const v = last >= 0 ? store.channels.get(s.name)?.[last] : NaN;
      const txt = Number.isFinite(v) ? this.format(v) : '–';
      parts.push(`<span class="lg"><i style="background:${s.color}"></i>${escapeHtml(s.label)} <b>${txt}</b></span>`);
    }
    const html = parts.join('');
    if (html !== this.legendHtml) {
      this.legendHtml = html;
      this.legend.innerHTML = html;
    }
  }
}

function niceTicks(lo, hi, n) {
  const span = hi - lo;
  if (!(span > 0)) return [lo];
  const raw = span / n, mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) ?? raw;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

function fmtTick(v) {
  const a = Math.abs(v);
  if (a >= 1000 || (a < 0.01 && a > 0)) return v.toExponential(0);
  return String(+v.toFixed(2));
}

export function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}

/** The three plots of the viewer over one RingStore. */
export class Plots {
  constructor(elements) {
    this.store = new RingStore();
    this.windowS = 30;
    this.obstacleIds = [];
    this.lambda = 5;
    this.samples = 0;
    const obs = (prefix, withMin) => () => {
      const s = this.obstacleIds.map((id, i) => ({ name: prefix + id, label: id, color: obstacleColor(i) }));
      if (withMin) s.push({ name: 'd_min', label: 'd̂_min', color: '#ffffff', dash: [2, 2] });
      return s;
    };
    this.dhat = new Plot(elements.dhat, {
      title: 'pseudo-distance d̂',
      unit: '–',
      series: obs('d_hat:', true),
      lines: () => [{ y: this.lambda, label: `λ = ${this.lambda}`, color: '#f4e06d' }, { y: 0, label: 'd̂ = 0', color: '#ff5050', right: true }],
      // Far obstacles have huge d̂ (S grows with distance^e); clip at 20λ so the λ band stays readable.
      yRange: (lo, hi) => [Math.min(lo, 0), Math.min(hi, 20 * this.lambda)],
      format: (v) => (Math.abs(v) >= 1000 ? v.toExponential(2) : v.toFixed(3)),
    });
    this.clearance = new Plot(elements.clearance, {
      title: 'exact clearance',
      unit: 'm',
      series: obs('clear:', false),
      lines: () => [{ y: 0, label: 'contact', color: '#ff5050', right: true }],
      yRange: (lo, hi) => [Math.min(lo, 0), hi],
    });
    this.rates = new Plot(elements.rates, {
      title: 'joint rates θ̇',
      unit: 'deg/s',
      series: () => JOINT_COLORS.map((color, i) => ({ name: `qd${i + 1}`, label: `θ̇${i + 1}`, color })),
      yRange: (lo, hi) => {
        const m = Math.max(Math.abs(lo), Math.abs(hi), 1e-3);
        return [-m, m];
      },
      format: (v) => v.toFixed(2),
    });
    this.all = [this.dhat, this.clearance, this.rates];
  }

  setSession(session) {
    this.obstacleIds = (session.scenario?.obstacles ?? []).map((o) => o.id);
    this.lambda = session.scenario?.planner?.lambda ?? this.lambda;
  }

  push(frame) {
    const vals = [];
    for (const [id, v] of Object.entries(frame.d_hat ?? {})) vals.push(['d_hat:' + id, v]);
    for (const [id, v] of Object.entries(frame.clearance ?? {})) vals.push(['clear:' + id, v]);
    vals.push(['d_min', frame.d_min ?? NaN]);
    (frame.qdot ?? []).forEach((v, i) => vals.push([`qd${i + 1}`, (v * 180) / Math.PI]));
    this.store.push(frame.t, vals);
    this.samples++;
  }

  reset() {
    this.store.clear();
    this.samples = 0;
  }

  /** `cursorT`: the replayed time (s), or null while live. */
  draw(force = false, cursorT = null) {
    for (const p of this.all) p.draw(this.store, this.windowS, force, cursorT);
  }
}
