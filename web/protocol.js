// protocol.js: the client side of docs/protocol.md (version 1), with no drawing and no DOM.
//
// `Connection` owns the session token (kept in sessionStorage so a reload resumes the same game),
// the websocket, reconnection with backoff, and RTT measurement. It reports through DOM events on
// itself: `status` ({state, detail}), `message` (a parsed server message) and `rtt` ({ms}).

/** The protocol version this client speaks. */
export const PROTOCOL_VERSION = 1;

const TOKEN_KEY = 'coach.token';
const SEQ_KEY = 'coach.seq';
const PING_EVERY_MS = 2000;
const BACKOFF_MS = [250, 500, 1000, 2000, 4000, 8000];
/** Close code the server uses when a newer connection with the same token replaced this one. */
const CLOSE_REPLACED = 4002;

/** An `action` message; `action` is `[dx, dy]` or `"interact"`. */
export function actionMessage(seq, action, clientTime = Date.now()) {
  return { type: 'action', v: PROTOCOL_VERSION, seq, action, client_time: clientTime };
}

/** The websocket URL for a token, relative to the page's own origin. */
export function wsUrl(token, loc = window.location) {
  const scheme = loc.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${scheme}//${loc.host}/ws?token=${encodeURIComponent(token)}`;
}

/** One player's link to the server: token, socket, reconnects, pings. */
export class Connection extends EventTarget {
  constructor({ participant = null, storage = window.sessionStorage } = {}) {
    super();
    this.participant = participant;
    this.storage = storage;
    this.ws = null;
    this.attempt = 0;
    this.pingId = 0;
    this.pingTimer = null;
    this.retryTimer = null;
    this.finished = false; // after `end` or a dead token: no more reconnects
    this.seq = Number(storage.getItem(SEQ_KEY) || 0);
  }

  /** Opens the link: fetches a token if none is stored, then connects. */
  async start() {
    try {
      if (!this.storage.getItem(TOKEN_KEY)) await this.newSession();
      this.connect();
    } catch (err) {
      this.emitStatus('reconnecting', `cannot reach the server (${err.message})`);
      this.scheduleRetry(() => this.start());
    }
  }

  async newSession() {
    // The body is optional: send one only when there is a participant id to pass on.
    const init = { method: 'POST' };
    if (this.participant) {
      init.headers = { 'Content-Type': 'application/json' };
      init.body = JSON.stringify({ participant: this.participant });
    }
    const res = await fetch('/api/session', init);
    if (!res.ok) throw new Error(`POST /api/session answered ${res.status}`);
    const { token } = await res.json();
    if (typeof token !== 'string') throw new Error('POST /api/session: no token in the answer');
    this.storage.setItem(TOKEN_KEY, token);
  }

  connect() {
    const token = this.storage.getItem(TOKEN_KEY);
    this.emitStatus(this.attempt === 0 ? 'connecting' : 'reconnecting', `attempt ${this.attempt + 1}`);
    const ws = new WebSocket(wsUrl(token));
    this.ws = ws;
    ws.onopen = () => {
      this.emitStatus('open', '');
      this.sendPing();
      this.pingTimer = setInterval(() => this.sendPing(), PING_EVERY_MS);
    };
    ws.onmessage = (ev) => this.onFrame(ev.data);
    ws.onclose = (ev) => {
      clearInterval(this.pingTimer);
      if (this.ws !== ws) return;
      this.ws = null;
      if (this.finished) return;
      if (ev.code === CLOSE_REPLACED) {
        // Another tab took over this game; coming back would only take it away again.
        this.finish('closed', 'this game is now open in another tab or window');
        return;
      }
      this.emitStatus('reconnecting', 'connection lost');
      this.scheduleRetry(() => this.connect());
    };
  }

  scheduleRetry(fn) {
    const base = BACKOFF_MS[Math.min(this.attempt, BACKOFF_MS.length - 1)];
    this.attempt += 1;
    // Jitter so that many clients dropped at once do not come back in lockstep.
    const delay = base * (0.8 + 0.4 * Math.random());
    clearTimeout(this.retryTimer);
    this.retryTimer = setTimeout(fn, delay);
  }

  onFrame(text) {
    let msg;
    try {
      msg = JSON.parse(text);
    } catch {
      console.warn('server sent a frame that is not JSON', text);
      return;
    }
    switch (msg.type) {
      case 'welcome':
        this.attempt = 0; // a resumed game resets the backoff
        if (msg.token) this.storage.setItem(TOKEN_KEY, msg.token);
        break;
      case 'ping':
        this.send({ type: 'pong', v: PROTOCOL_VERSION, id: msg.id, server_time: msg.server_time });
        break;
      case 'pong':
        if (typeof msg.client_time === 'number') {
          this.dispatchEvent(new CustomEvent('rtt', { detail: { ms: Date.now() - msg.client_time } }));
        }
        break;
      case 'end':
        // The game is over: a reload should begin a new session, not resume this one.
        this.storage.removeItem(TOKEN_KEY);
        this.finish('ended', `game over (${msg.reason})`);
        break;
      case 'error':
        if (msg.code === 'bad_token') {
          // The server no longer knows this token (e.g. the grace period ran out): start afresh on reload.
          this.storage.removeItem(TOKEN_KEY);
          this.finish('closed', 'this session has expired: reload the page to start a new one');
        }
        break;
      default:
        break;
    }
    this.dispatchEvent(new CustomEvent('message', { detail: msg }));
  }

  finish(state, detail) {
    this.finished = true;
    clearTimeout(this.retryTimer);
    this.emitStatus(state, detail);
  }

  /** Sends the player's latest action with the next sequence number; returns the seq, or null if offline. */
  sendAction(action) {
    if (!this.isOpen()) return null;
    this.seq += 1;
    this.storage.setItem(SEQ_KEY, String(this.seq));
    this.send(actionMessage(this.seq, action));
    return this.seq;
  }

  /** Tells the server the participant is ready. */
  sendStart() {
    this.send({ type: 'start', v: PROTOCOL_VERSION });
  }

  sendPing() {
    this.pingId += 1;
    this.send({ type: 'ping', v: PROTOCOL_VERSION, id: this.pingId, client_time: Date.now() });
  }

  send(msg) {
    if (this.isOpen()) this.ws.send(JSON.stringify(msg));
  }

  isOpen() {
    return this.ws !== null && this.ws.readyState === WebSocket.OPEN;
  }

  emitStatus(state, detail) {
    this.dispatchEvent(new CustomEvent('status', { detail: { state, detail } }));
  }
}
