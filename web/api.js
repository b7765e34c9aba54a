// REST and WebSocket client of the nullspace server (docs/api.md).
//
// Same origin only: the viewer is served by the server it talks to, so every URL is relative and
// no request ever leaves for another host (the e2e test checks this).

const BASE = '/api/v1';

/** An error answer of the server: `{"error": {code, message, field}}` plus the HTTP status. */
export class ApiError extends Error {
  constructor(status, code, message, field) {
    super(field ? `${field}: ${message}` : message);
    this.status = status;
    this.code = code;
    this.field = field ?? null;
  }
}

/** One REST call; resolves to the parsed JSON body (null for 202/204), throws ApiError. */
export async function request(method, path, body) {
  const init = { method, headers: {} };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const token = sessionStorage.getItem('nullspace.token');
  if (token) init.headers.Authorization = `Bearer ${token}`;
  let res;
  try {
    res = await fetch(BASE + path, init);
  } catch (e) {
    // fetch rejects only when no answer came at all: the server is gone or unreachable.
    throw new ApiError(0, 'unreachable', 'server unreachable', null);
  }
  if (res.status === 204) return null;
  const text = await res.text();
  let json = null;
  try {
    json = text ? JSON.parse(text) : null;
  } catch {
    /* a non-JSON answer (proxy page, …) is reported below */
  }
  if (!res.ok) {
    const e = json?.error;
    throw new ApiError(res.status, e?.code ?? 'http_' + res.status, e?.message ?? (text || res.statusText), e?.field);
  }
  return json;
}

export const api = {
  examples: () => request('GET', '/examples'),
  example: (name) => request('GET', `/examples/${encodeURIComponent(name)}`),
  sessions: () => request('GET', '/sessions'),
  session: (id) => request('GET', `/sessions/${id}`),
  history: (id) => request('GET', `/sessions/${id}/history`),
  createSession: (body) => request('POST', '/sessions', body),
  /** The implicit surfaces of a scenario's obstacles (as Session.implicits), for a trace's scenario. */
  implicits: (scenario) => request('POST', '/implicits', scenario),
  deleteSession: (id) => request('DELETE', `/sessions/${id}`),
  control: (id, action, speed) => request('POST', `/sessions/${id}/control`, speed === undefined ? { action } : { action, speed }),
  step: (id, steps = 1) => request('POST', `/sessions/${id}/step`, { steps }),
  patchPlanner: (id, patch) => request('PATCH', `/sessions/${id}/planner`, patch),
  patchObstacle: (id, oid, patch) => request('PATCH', `/sessions/${id}/obstacles/${encodeURIComponent(oid)}`, patch),
};

/**
 * The stream of one session, reconnecting with exponential backoff (0.5 s doubling to 10 s, with
 * jitter so that many viewers do not reconnect in lockstep after a server restart).
 *
 * Callbacks: onHello(session), onFrame(frame, missed), onEvent(msg), onError(error),
 * onState(state, detail) with state in connecting | open | reconnecting | deleted | closed.
 */
export class SessionStream {
  constructor(sessionId, handlers) {
    this.id = sessionId;
    this.h = handlers;
    this.ws = null;
    this.attempt = 0;
    this.timer = null;
    this.stopped = false;
    this.every = 1;
    this.connect();
  }

  connect() {
    if (this.stopped) return;
    this.h.onState?.('connecting', { attempt: this.attempt });
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const token = sessionStorage.getItem('nullspace.token');
    const q = token ? `?token=${encodeURIComponent(token)}` : '';
    const ws = new WebSocket(`${proto}//${location.host}${BASE}/sessions/${this.id}/stream${q}`);
    this.ws = ws;
    ws.onopen = () => {
      this.attempt = 0;
      this.h.onState?.('open', {});
      this.send({ type: 'subscribe', every: this.every });
    };
    ws.onmessage = (ev) => {
      let msg;
      try {
        msg = JSON.parse(ev.data);
      } catch {
        return;
      }
      switch (msg.type) {
        case 'hello': this.h.onHello?.(msg.session); break;
        case 'frame': this.h.onFrame?.(msg.frame, msg.missed ?? 0); break;
        case 'event':
          if (msg.event === 'session_deleted') this.stop('deleted');
          this.h.onEvent?.(msg);
          break;
        case 'error': this.h.onError?.(msg.error); break;
      }
    };
    ws.onclose = () => {
      if (this.ws !== ws) return;
      this.ws = null;
      if (this.stopped) return;
      this.retry();
    };
    // onerror is always followed by onclose; nothing to do twice.
    ws.onerror = () => {};
  }

  async retry() {
    // A closed socket is either a deleted session (404: stop for good) or a server that went away.
    try {
      await api.session(this.id);
    } catch (e) {
      if (e.status === 404) {
        this.stop('deleted');
        return;
      }
    }
    const delay = Math.min(10000, 500 * 2 ** this.attempt) * (0.8 + 0.4 * Math.random());
    this.attempt += 1;
    this.h.onState?.('reconnecting', { inMs: delay, attempt: this.attempt });
    this.timer = setTimeout(() => this.connect(), delay);
  }

  /** Send a client message if the socket is open; returns whether it was sent. */
  send(msg) {
    if (this.ws?.readyState !== WebSocket.OPEN) return false;
    this.ws.send(JSON.stringify(msg));
    return true;
  }

  /** Receive every k-th frame (the viewer asks for about 100 frames/s at most). */
  subscribe(every) {
    this.every = Math.max(1, Math.round(every));
    this.send({ type: 'subscribe', every: this.every });
  }

  stop(reason = 'closed') {
    if (this.stopped) return;
    this.stopped = true;
    clearTimeout(this.timer);
    const ws = this.ws;
    this.ws = null;
    ws?.close();
    this.h.onState?.(reason, {});
  }
}
