// play.js: the play page. Wires the keyboard to the server link and draws every state it is sent.
//
// The server is authoritative: this page never predicts movement, it draws the last state received.
// One key press sends one action at once (the server applies the latest one each tick); a held
// key's auto-repeat sends again at most once per tick, so holding an arrow walks steadily.

import { Connection } from './protocol.js';
import { PLAYER_COLORS, cellSizeFor, drawKitchen, parseGrid, showOrders, sizeCanvas } from './render.js';
// progress.js: game x of y, seconds left, announcements, the kitchen in words, the way back (issue 13).
import * as progress from './progress.js';
import { chefLabels, recipeSize } from './labels.js';

const KEYS = {
  ArrowUp: [0, -1], KeyW: [0, -1],
  ArrowDown: [0, 1], KeyS: [0, 1],
  ArrowLeft: [-1, 0], KeyA: [-1, 0],
  ArrowRight: [1, 0], KeyD: [1, 0],
  Space: 'interact',
};
const COLOR_NAMES = ['blue', 'orange', 'green', 'purple', 'pink', 'teal'];
// Every `EndReason` the server can send (crates/server/tests/it/wire_schema.rs checks the list).
const END_REASONS = {
  horizon: 'time is up',
  disconnect_timeout: 'the connection was lost for too long',
  start_timeout: 'the game was not started in time',
  shutdown: 'the server stopped',
  log_error: 'the server could not record the game',
  aborted: 'the game stopped because of a server error',
  no_game: 'there is no game for this session',
  partner_left: 'your partner left the game',
};

const $ = (id) => document.getElementById(id);
const canvas = $('kitchen');
const params = new URLSearchParams(window.location.search);
const conn = new Connection({ participant: params.get('participant') });
// Inside a study (?study=1, opened by web/study/) the journey page decides what comes next.
const STUDY = params.has('study');

const game = {
  grid: null,
  player: null,
  state: null,
  tick: null,
  started: false,
  over: false,
  cell: 64,
  ctx: null,
  sentThisTick: false,
  sent: [], // the last actions sent, {seq, action}: for the end-to-end test and debugging
  people: [], // [{player, connected}] for every index a person plays (welcome, then `partner`)
  recipe: 3, // the recipe size, from welcome's layout (`max_ingredients`)
};
// Exposed for the end-to-end test and for debugging from the console; never read by the page itself.
window.coach = { game, conn };

conn.addEventListener('status', (ev) => showStatus(ev.detail.state, ev.detail.detail));
conn.addEventListener('rtt', (ev) => {
  $('rtt').textContent = `RTT ${Math.round(ev.detail.ms)} ms`;
});
conn.addEventListener('message', (ev) => onMessage(ev.detail));

function onMessage(msg) {
  switch (msg.type) {
    case 'welcome':
      onWelcome(msg);
      break;
    case 'state':
      onState(msg);
      break;
    case 'resumed':
      if (game.started) hideOverlay();
      break;
    case 'partner':
      onPartner(msg);
      break;
    case 'end':
      // Inside a study, the end of a game this page never showed (it ended while the page was
      // away, e.g. brought back by the Back button): nothing to see here, back to the study.
      if (STUDY && !game.grid) {
        goBackToStudy();
        break;
      }
      game.over = true;
      $('score').textContent = String(msg.score);
      showOverlay(`Game over: ${END_REASONS[msg.reason] || msg.reason}. Final score: ${msg.score}.`, false);
      if (STUDY) progress.backToStudy($('overlay-text').textContent);
      else progress.announce($('overlay-text').textContent);
      break;
    case 'error':
      console.warn(`server error ${msg.code}: ${msg.message}`);
      break;
    default:
      break;
  }
}

function onWelcome(msg) {
  game.grid = parseGrid(msg.layout.grid);
  game.player = msg.player;
  game.tick = msg.tick;
  game.state = msg.state;
  game.people = msg.people || [];
  game.recipe = recipeSize(msg.layout);
  showPartners();
  $('you').textContent = `P${msg.player + 1} (${COLOR_NAMES[msg.player % COLOR_NAMES.length]})`;
  $('you').style.color = PLAYER_COLORS[msg.player % PLAYER_COLORS.length];
  $('steps').textContent = String(msg.horizon - msg.tick);
  showRoles(msg.roles);
  progress.showWelcome(msg);
  showOrders($('orders'), msg.state);
  resize();
  $('score').textContent = String(msg.score);
  // The server says whether the game runs; a `start` lost with a dropped socket is asked for again.
  game.started = false;
  game.ready = false;
  if (msg.started) markStarted();
  // A game already running (continued in a second tab, or after a reconnect) shows no Start box.
  if (msg.started && game.people.some((p) => !p.connected)) showOverlay('Your partner lost their connection. Waiting for them to come back…', false);
  else if (msg.started) hideOverlay();
  else if (msg.roles?.title) showOverlay(`${msg.roles.title}. ${msg.roles.instruction || ''} Ready when you are.`, true);
  else showOverlay(`Kitchen: ${msg.layout.name.replaceAll('_', ' ')}. Ready when you are.`, true);
}

function onState(msg) {
  if (game.tick !== null && msg.tick > game.tick && !game.started) markStarted();
  game.tick = msg.tick;
  game.state = msg.state;
  game.sentThisTick = false;
  showOrders($('orders'), msg.state);
  $('score').textContent = String(msg.score);
  $('steps').textContent = String(msg.steps_left);
  progress.showTimeLeft(msg.steps_left);
  if (msg.roles) showRoles(msg.roles);
  // Rewards are numbers, or "inf"/"-inf"/"nan" (docs/protocol.md): Number() reads all of them.
  const gained = msg.sparse.reduce((a, b) => a + Number(b), 0);
  if (gained > 0) toast(`Soup served! +${gained === Infinity ? '∞' : gained}`);
  draw();
}

function markStarted() {
  game.started = true;
  if (!game.over) hideOverlay();
}

// `roles` is null or {labels: [role by player], title?, instruction?} (docs/protocol.md).
function showRoles(roles) {
  if (roles === undefined || roles === null || game.player === null) return;
  const el = $('role');
  const others = roles.labels.map((r, i) => [r, i]).filter(([, i]) => i !== game.player);
  const partners = others.map(([r, i]) => `${isPerson(i) ? 'Partner' : 'Robot'}: ${progress.roleName(r)}`).join(' · ');
  // A study names jobs ([texts.roles]); a plain game names roles.
  const text = `${STUDY ? 'Your job' : 'Your role'}: ${progress.roleName(roles.labels[game.player])} · ${partners}`;
  const changed = el.textContent !== text || el.hidden;
  el.textContent = text;
  if (roles.title) el.title = `${roles.title}. ${roles.instruction || ''}`;
  el.hidden = false;
  progress.announce(el.textContent);
  if (changed) resize(); // a banner that now wraps takes room from the kitchen
}

function draw() {
  if (!game.grid || !game.ctx) return;
  // Every other index is a robot, or a person partner (welcome's `people`).
  const players = game.state?.players || [];
  const labels = chefLabels(players.length, game.player, people());
  drawKitchen(game.ctx, game.grid, game.state, { cell: game.cell, you: game.player, labels, recipeSize: game.recipe });
}

function isPerson(i) {
  return game.people.some((p) => p.player === i);
}

/** The indices people play (welcome's `people`, this page's own included). */
function people() {
  return game.people.map((p) => p.player);
}

// `partner`: {player, connected, grace_ms}: another person of this game dropped or came back.
function onPartner(msg) {
  const p = game.people.find((x) => x.player === msg.player);
  if (p) p.connected = msg.connected;
  else game.people.push({ player: msg.player, connected: msg.connected });
  showPartners();
  if (game.over) return;
  if (!msg.connected) {
    const s = Math.round(msg.grace_ms / 1000);
    showOverlay(`Your partner (P${msg.player + 1}) lost their connection. Waiting up to ${s} s for them to come back…`, false);
  } else if (game.started && game.people.every((x) => x.connected)) hideOverlay();
  else if (!game.started && !game.ready) showOverlay('Your partner is here. Ready when you are.', true);
}

// One line naming the chef of each other person and whether they are connected.
function showPartners() {
  let el = $('partner');
  const others = game.people.filter((p) => p.player !== game.player);
  if (!el) {
    if (others.length === 0) return;
    el = document.createElement('p');
    el.id = 'partner';
    el.setAttribute('aria-live', 'polite');
    $('role').after(el);
  }
  el.textContent = others
    .map((p) => `Partner: P${p.player + 1} (${COLOR_NAMES[p.player % COLOR_NAMES.length]}), ${p.connected ? 'connected' : 'disconnected'}`)
    .join(' · ');
  el.hidden = others.length === 0;
}

function resize() {
  if (!game.grid) return;
  const maxW = Math.min(window.innerWidth - 32, 1100);
  // Everything on the page but the kitchen (a job banner on two lines included) stays in view.
  const around = document.body.getBoundingClientRect().height - canvas.getBoundingClientRect().height;
  const maxH = Math.max(96, window.innerHeight - around - 8);
  game.cell = cellSizeFor(game.grid, maxW, maxH);
  game.ctx = sizeCanvas(canvas, game.grid, game.cell);
  draw();
}

function showStatus(state, detail) {
  const el = $('status');
  el.dataset.state = state;
  const words = { connecting: 'connecting…', open: 'connected', reconnecting: 'reconnecting…', ended: 'game over', closed: 'disconnected' };
  $('status-text').textContent = words[state] || state;
  el.title = detail || '';
  if (state !== 'open') $('rtt').textContent = ''; // a stale RTT would look like a live one
  if (state === 'reconnecting' && game.started && !game.over) showOverlay(`Connection lost, reconnecting… (${detail})`, false);
  if (state === 'closed') {
    showOverlay(detail, false);
    // Inside a study a session the server no longer knows (the game ended or is gone, e.g. the
    // Back button brought this page back) has nothing to continue: back to the study page.
    if (STUDY && !game.over && /expired/.test(detail || '')) {
      goBackToStudy();
      return;
    }
    progress.closedNotice(detail, STUDY);
  }
  if (state === 'open' && game.started && !game.over) hideOverlay();
}

function showOverlay(text, withStart) {
  $('overlay-text').textContent = text;
  $('start').hidden = !withStart;
  $('overlay').hidden = false;
  if (withStart) $('start').focus();
}

function hideOverlay() {
  $('overlay').hidden = true;
  canvas.focus();
}

function start() {
  if (game.started || !conn.isOpen()) return;
  conn.sendStart();
  // A game of several people ticks once everyone is ready; the first state marks it started.
  if (game.people.length > 1) {
    game.ready = true;
    showOverlay('Waiting for your partner to be ready…', false);
  } else markStarted();
}

let toastTimer = null;
function toast(text) {
  const el = $('toast');
  el.textContent = text;
  el.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { el.hidden = true; }, 1500);
}

window.addEventListener('keydown', (ev) => {
  if (ev.target instanceof HTMLInputElement) return;
  if (ev.code === 'KeyT' || (ev.code === 'Enter' && ev.target === $('describe'))) {
    if (ev.code === 'KeyT') describe();
    return;
  }
  if (ev.code === 'Enter' && !game.started) {
    ev.preventDefault();
    start();
    return;
  }
  const action = KEYS[ev.code];
  if (action === undefined) return;
  ev.preventDefault(); // arrows and space must not scroll the page
  if (!game.started || game.over) return;
  if (ev.repeat && (action === 'interact' || game.sentThisTick)) return;
  const seq = conn.sendAction(action);
  if (seq === null) return;
  game.sentThisTick = true;
  game.sent.push({ seq, action });
  if (game.sent.length > 200) game.sent.shift();
});
$('start').addEventListener('click', start);
window.addEventListener('resize', resize);

function describe() {
  const el = $('description');
  el.textContent = progress.describeKitchen(game.state, game.player, $('score').textContent, $('time').textContent, people(), game.recipe);
  el.hidden = false;
}
$('describe').addEventListener('click', describe);

// Leaving for another page may keep this one, frozen, in the back/forward cache with its socket
// open: the server would still count the participant as here (a partner's game would not pause).
// So the socket is closed on the way out, and a page shown again from the cache starts afresh.
window.addEventListener('pagehide', (ev) => {
  if (!ev.persisted) return; // an unloaded page's socket closes with it
  conn.finished = true; // no reconnect from the cache
  conn.ws?.close(1000, 'page hidden');
});
window.addEventListener('pageshow', (ev) => {
  if (ev.persisted) window.location.reload();
});

/** Inside a study, replaces this page by the study page (it decides what comes next). */
function goBackToStudy() {
  conn.finished = true;
  window.location.replace('/study/');
}

// Inside a study a game's token comes only from the study page (POST /study/api/play), and is
// dropped when the game ends: without one (the Back button after a game, a stale tab) there is no
// game to join here, and asking the plain game server for one would only fail again and again.
if (STUDY && !window.sessionStorage.getItem('coach.token')) goBackToStudy();
else if (STUDY) progress.loadStudyTexts().finally(() => conn.start());
else conn.start();
