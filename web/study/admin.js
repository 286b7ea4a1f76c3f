// admin.js: the study admin page. Logs in with the admin token (exchanged for an HttpOnly session
// cookie), lists participants and condition counts with a per-condition progress chart, shows a
// participant's record (readable, and whole), their files with a replay link for each game log,
// previews the exported CSV tables, and watches a running game by polling its latest logged state.
// Two buttons change data, each after a confirmation: release an id (a participant's page) and purge
// the participants who never played (the overview; the server allows a few purges a minute).
//
// Ids and seeds are shown exactly: the server may send a u64 seed as a JSON number beyond 2^53,
// which JSON.parse would round, so responses are parsed with long integers kept as strings.
// Times (`*_ms`, `at`) are shown in the browser's local time zone.

import { cellSizeFor, drawKitchen, parseGrid, sizeCanvas } from '../render.js';
import { chefLabels, recipeSize } from '../labels.js';

const $ = (id) => document.getElementById(id);
let watching = null; // participant id whose game is polled
let pollTimer = null;

/** JSON text parsed with every integer of 16 or more digits kept as its exact string. */
export function parseExact(text) {
  // A string token is matched first and kept as it is, so digits inside strings are never
  // touched; a long digit run counts only as a whole integer (not a fraction's or exponent's digits).
  const safe = text.replace(/"(?:[^"\\]|\\.)*"|(?<![\d.eE+-])(-?\d{16,})(?![.\deE])/g, (m, big) => (big ? `"${big}"` : m));
  return JSON.parse(safe);
}

/** A state-changing admin request: JSON, as the server requires of them (with the page's Origin). */
const POST_JSON = { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{}' };

async function api(path, init = {}) {
  const res = await fetch(path, { credentials: 'same-origin', ...init });
  const text = await res.text();
  let data = {};
  try {
    data = parseExact(text);
  } catch (e) {
    console.warn(`${path}: exact parse failed (${e}); numbers may be rounded`);
    try { data = JSON.parse(text); } catch { data = {}; }
  }
  if (res.status === 401) {
    showLogin();
    throw new Error('login needed');
  }
  if (!res.ok) throw new Error(data.message || `${path}: ${res.status}`);
  return data;
}

function showLogin(message) {
  $('login').hidden = false;
  $('overview').hidden = true;
  $('detail').hidden = true;
  $('admin-links').hidden = true;
  $('login').querySelector('h2').focus();
  if (message) {
    $('login-error').textContent = message;
    $('login-error').hidden = false;
  }
}

/** A time in ms since the epoch (number or string) as local date and time. */
export function localTime(ms) {
  if (ms === null || ms === undefined || ms === '') return '';
  const d = new Date(Number(ms));
  if (Number.isNaN(d.getTime())) return String(ms);
  return d.toLocaleString(undefined, { dateStyle: 'medium', timeStyle: 'medium' });
}

/** An id or seed exactly as sent (strings stay strings; numbers as their digits). */
const exact = (v) => (v === null || v === undefined ? '' : String(v));

const cell = (text) => Object.assign(document.createElement('td'), { textContent: text ?? '' });

function link(text, onClick, href = '#') {
  const a = Object.assign(document.createElement('a'), { href, textContent: text });
  if (onClick) a.addEventListener('click', (ev) => { ev.preventDefault(); onClick(); });
  return a;
}

function chart(o) {
  const box = $('chart');
  box.replaceChildren();
  const rows = o.conditions.map((c) => {
    const mine = o.participants.filter((p) => p.condition === c.name);
    const complete = mine.filter((p) => p.stage === 'complete').length;
    const target = c.target == null ? null : Number(c.target);
    return { name: `${c.name} (${c.teacher})`, total: Number(c.count), complete, active: Math.max(0, Number(c.count) - complete), target };
  });
  // With `study.target_per_condition` a bar is full at the target; without one, at the largest count.
  const most = Math.max(1, ...rows.map((r) => r.total), ...rows.map((r) => r.target || 0));
  const of = (r) => (r.target == null ? '' : ` of ${r.target}`);
  for (const r of rows) {
    const track = Object.assign(document.createElement('div'), { className: 'bar-track' });
    for (const kind of ['complete', 'active']) {
      const span = Object.assign(document.createElement('span'), { className: kind });
      span.style.width = `${(100 * r[kind]) / most}%`;
      track.append(span);
    }
    box.append(
      Object.assign(document.createElement('span'), { textContent: r.name }),
      track,
      Object.assign(document.createElement('span'), { textContent: `${r.complete} complete · ${r.active} in progress${of(r)}` }),
    );
  }
  box.setAttribute('aria-label', rows.map((r) => `${r.name}: ${r.complete} complete, ${r.active} in progress${of(r)}`).join('; '));
}

async function refresh() {
  const o = await api('/admin/api/overview');
  const first = $('overview').hidden;
  $('login').hidden = true;
  $('overview').hidden = false;
  $('admin-links').hidden = false;
  $('study-name').textContent = `Study ${o.study}`;
  $('counts').textContent = `Assigned: ${o.conditions.map((c) => `${c.name} (${c.teacher}) ${exact(c.count)}`).join(' · ')} · games running: ${exact(o.games_active)} · turned away by the device check: ${exact(o.device_refusals ?? 0)} (device_refusals.csv)`;
  chart(o);
  const body = $('participants');
  body.replaceChildren();
  for (const p of o.participants) {
    const tr = document.createElement('tr');
    const d = p.detail || {};
    const where = [p.stage, d.game && `g${d.game}`, d.round && `r${d.round}`].filter(Boolean).join(' ')
      + (p.device_refused ? ' (device refused)' : '');
    const playing = p.playing ? `${p.playing.log} (${p.playing.status.state})` : '';
    const open = document.createElement('td');
    open.append(link('open', () => openParticipant(p.participant)));
    tr.append(cell(exact(p.participant)), cell(p.condition), cell(where), cell(exact(p.games_done)),
      cell(localTime(p.created_ms)), cell(localTime(p.last_ms)), cell(playing), open);
    body.append(tr);
  }
  const errors = o.errors || [];
  $('errors-box').hidden = errors.length === 0;
  $('errors').replaceChildren(...errors.map((e) => Object.assign(document.createElement('li'), {
    textContent: `${e.participant}: ${e.file}: ${e.reason}`,
  })));
  if (first) $('study-name').focus();
}

const fileUrl = (id, f) => `/admin/api/participants/${encodeURIComponent(id)}/files/${encodeURIComponent(f)}`;

function slotName(s) {
  if (!s || typeof s !== 'object') return exact(s);
  if (s.kind === 'training') return `training g${s.game} r${s.round}`;
  if (s.kind === 'evaluation') return `final g${s.game}`;
  return s.kind;
}

function outcomeText(o) {
  if (!o) return 'not finished';
  if (o.status === 'finished') {
    const r = o.result || o;
    const parts = [`finished`];
    if (r.soups !== undefined) parts.push(`${exact(r.soups)} soups`);
    if (r.sparse_total !== undefined) parts.push(`score ${exact(r.sparse_total)}`);
    if (r.tasks_done && r.tasks_done.length) parts.push(`checklist: ${r.tasks_done.join(', ')}`);
    return parts.join(', ');
  }
  return [o.status, o.reason].filter(Boolean).join(': ');
}

function renderRecord(id, r, files) {
  const dl = $('summary');
  dl.replaceChildren();
  const stage = r.stage?.stage || r.stage;
  const rows = [
    ['participant', exact(r.participant)],
    ['condition', r.condition ? `${r.condition.condition}` : '(not assigned)'],
    ['stage', [stage, r.stage?.game && `game ${r.stage.game}`, r.stage?.round && `round ${r.stage.round}`].filter(Boolean).join(', ')],
    ['participant seed', exact(r.seed)],
    ['entered', localTime(r.created_ms)],
    ['stages', (r.stage_times || []).map((s) => `${s.stage?.stage || s.stage} ${localTime(s.at)}`).join(' → ')],
  ];
  if (r.prolific) rows.push(['Prolific', Object.entries(r.prolific).map(([k, v]) => `${k} ${exact(v)}`).join(', ')]);
  if (r.survey?.answers) rows.push(['survey', Object.entries(r.survey.answers).map(([k, v]) => `${k}: ${v}`).join(' · ')]);
  for (const [k, v] of rows) {
    dl.append(Object.assign(document.createElement('dt'), { textContent: k }), Object.assign(document.createElement('dd'), { textContent: v }));
  }
  const body = $('games');
  body.replaceChildren();
  for (const g of r.games || []) {
    const tr = document.createElement('tr');
    const replay = document.createElement('td');
    if (g.log && files.includes(g.log)) {
      replay.append(link('replay', null, `/replay.html?log=${encodeURIComponent(fileUrl(id, g.log))}`));
    }
    const roles = (g.roles || []).map((x, i) => (i === g.human ? `you: ${x}` : `robot: ${x}`)).join(', ');
    tr.append(cell(slotName(g.slot)), cell(exact(g.attempt)), cell(roles), cell(g.robot), cell(exact(g.seed)),
      cell(localTime(g.started_ms)), cell(localTime(g.ended_ms)), cell(outcomeText(g.outcome)), replay);
    body.append(tr);
  }
}

async function openParticipant(id) {
  const d = await api(`/admin/api/participants/${encodeURIComponent(id)}`);
  $('release').onclick = async () => {
    if (!window.confirm(`Release ${id}? The browser that holds it now loses access.`)) return;
    await api(`/admin/api/participants/${encodeURIComponent(id)}/release`, POST_JSON);
    openParticipant(id);
  };
  $('make-resume').onclick = async () => {
    const r = await api(`/admin/api/participants/${encodeURIComponent(id)}/resume-link`, POST_JSON);
    $('resume').textContent = new URL(r.resume_link, window.location.href).href;
  };
  $('detail').hidden = false;
  $('detail-id').textContent = id;
  $('resume').textContent = '';
  const files = $('files');
  files.replaceChildren();
  for (const f of d.files) {
    const a = Object.assign(document.createElement('a'), { href: fileUrl(id, f), textContent: f, download: `${id}-${f}` });
    files.append(a, document.createTextNode(' '));
  }
  renderRecord(id, d.record || {}, d.files || []);
  $('record').textContent = JSON.stringify(d.record, null, 2);
  $('detail').querySelector('h2').focus();
  watching = id;
  poll();
}

// ---- CSV preview: the first rows of each exported table, already split into cells by the server ----

const CSV_ROWS = 8;

async function previewCsv() {
  const box = $('csv');
  box.textContent = 'Loading the tables…';
  // Typed rows from `study::export` (GET /admin/api/tables): the page never parses CSV, so a
  // survey answer with a newline stays one cell; the cells are the download's (formulas escaped).
  const res = await fetch(`/admin/api/tables?rows=${CSV_ROWS}`, { credentials: 'same-origin' });
  if (!res.ok) {
    box.textContent = `The tables answered ${res.status}.`;
    return;
  }
  const { tables } = await res.json();
  box.replaceChildren();
  for (const t of tables) {
    const h = Object.assign(document.createElement('h4'), { textContent: `${t.name} (${exact(t.total_rows)} rows)` });
    const table = document.createElement('table');
    [t.header, ...t.rows].forEach((cells, i) => {
      const tr = document.createElement('tr');
      for (const f of cells) tr.append(Object.assign(document.createElement(i === 0 ? 'th' : 'td'), { textContent: f }));
      table.append(tr);
    });
    box.append(h, table);
  }
  if (tables.length === 0) box.textContent = 'There are no tables yet.';
}

async function poll() {
  clearTimeout(pollTimer);
  if (!watching) return;
  try {
    const live = await api(`/admin/api/participants/${encodeURIComponent(watching)}/live`);
    $('live').hidden = !live.playing;
    if (live.playing && live.layout) {
      const grid = parseGrid(live.layout.grid);
      const canvas = $('live-kitchen');
      const size = cellSizeFor(grid, 800, 500);
      const ctx = sizeCanvas(canvas, grid, size);
      // The watched participant, the other people at the game (a pair's partner), and robots.
      const people = (live.people || []).map((p) => p.player);
      const labels = chefLabels((live.state.players || []).length, live.player, people, { youText: 'WATCHED', partner: 'HUMAN' });
      drawKitchen(ctx, grid, live.state, { cell: size, you: live.player, labels, recipeSize: recipeSize(live.layout) });
      $('live-title').textContent = live.title || live.log;
      $('live-tick').textContent = exact(live.tick);
      $('live-horizon').textContent = exact(live.horizon);
      $('live-score').textContent = exact(live.score);
      $('live-status').textContent = live.status?.state || '';
    }
  } catch (e) {
    console.warn(e);
  }
  pollTimer = setTimeout(poll, 1000);
}

$('login-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  const res = await fetch('/admin/api/login', {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ token: $('token').value }),
  });
  if (!res.ok) return showLogin('wrong token');
  $('token').value = '';
  $('login-error').hidden = true;
  refresh();
});
$('logout').addEventListener('click', async (ev) => {
  ev.preventDefault();
  await fetch('/admin/api/logout', POST_JSON);
  watching = null;
  showLogin();
});
/** Who a purge with `minutes` of idleness would delete now, from the overview's list. */
export function purgeCandidates(participants, minutes, nowMs) {
  return participants.filter((p) => !p.condition && Number(p.games_done) === 0 && !p.playing && !p.device_refused
    && nowMs - Number(p.last_ms ?? p.created_ms) >= minutes * 60000);
}

$('purge-form').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  const out = $('purge-result');
  const minutes = Number($('purge-minutes').value);
  if (!Number.isInteger(minutes) || minutes < 0) {
    out.textContent = 'Give the idle time as a whole number of minutes.';
    return;
  }
  const o = await api('/admin/api/overview');
  const n = purgeCandidates(o.participants, minutes, Date.now()).length;
  const ask = `Delete every participant who never played and was idle for ${minutes} minutes or more `
    + `(about ${n} now)? Their directories are removed; this cannot be undone.`;
  if (!window.confirm(ask)) return;
  try {
    const r = await api('/admin/api/purge', {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ idle_minutes: minutes }),
    });
    out.textContent = `Purged ${exact(r.purged)} participant(s)${r.participants.length ? `: ${r.participants.join(', ')}` : ''}.`;
  } catch (e) {
    out.textContent = `Not purged: ${e.message}`;
  }
  refresh().catch(() => {});
});
$('csv-box').addEventListener('toggle', () => {
  if ($('csv-box').open) previewCsv().catch((e) => { $('csv').textContent = String(e); });
});

refresh().catch(() => {});
setInterval(() => { if (!$('overview').hidden) refresh().catch(() => {}); }, 5000);

// ---- Results: the report of `coach study report` from the live data (GET, on demand) ----
$('results-refresh').addEventListener('click', async () => {
  const button = $('results-refresh');
  button.disabled = true;
  button.textContent = 'Making the report…';
  try {
    // Asked first, so a lapsed login or a failed report is said here rather than inside the frame.
    const res = await fetch('/admin/api/report.html?check=1', { credentials: 'same-origin' });
    if (res.status === 401) { showLogin(); return; }
    if (!res.ok) throw new Error(`report: ${res.status}`);
    // The report in a sandboxed frame with no script and no same-origin rights, loaded from the
    // server so that it carries its own policy (its inline styles), not this page's.
    $('results').src = `/admin/api/report.html?t=${Date.now()}`;
    $('results').hidden = false;
  } catch (e) {
    $('results').hidden = true;
    console.warn(e);
    alert(`The report could not be made: ${e.message}`);
  } finally {
    button.disabled = false;
    button.textContent = 'Make the report again';
  }
});
