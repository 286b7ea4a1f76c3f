// admin.js: the study admin page. Logs in with the admin token (exchanged for an HttpOnly session
// cookie), lists participants and condition counts, shows a participant's record and files, and
// watches their running game by polling its latest logged state (read-only).

import { cellSizeFor, drawKitchen, parseGrid, sizeCanvas } from '../render.js';

const $ = (id) => document.getElementById(id);
let watching = null; // participant id whose game is polled
let pollTimer = null;

async function api(path, init = {}) {
  const res = await fetch(path, { credentials: 'same-origin', ...init });
  const data = await res.json().catch(() => ({}));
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
  if (message) {
    $('login-error').textContent = message;
    $('login-error').hidden = false;
  }
}

const cell = (text) => Object.assign(document.createElement('td'), { textContent: text ?? '' });

async function refresh() {
  const o = await api('/admin/api/overview');
  $('login').hidden = true;
  $('overview').hidden = false;
  $('study-name').textContent = `Study ${o.study}`;
  $('counts').textContent = `Assigned: ${o.conditions.map((c) => `${c.name} (${c.teacher}) ${c.count}`).join(' · ')} · games running: ${o.games_active}`;
  const body = $('participants');
  body.replaceChildren();
  for (const p of o.participants) {
    const tr = document.createElement('tr');
    const d = p.detail || {};
    const where = [p.stage, d.game && `g${d.game}`, d.round && `r${d.round}`].filter(Boolean).join(' ');
    const playing = p.playing ? `${p.playing.log} (${p.playing.status.state})` : '';
    const open = document.createElement('td');
    const a = Object.assign(document.createElement('a'), { href: '#', textContent: 'open' });
    a.addEventListener('click', (ev) => { ev.preventDefault(); openParticipant(p.participant); });
    open.append(a);
    tr.append(cell(p.participant), cell(p.condition), cell(where), cell(String(p.games_done)), cell(playing), open);
    body.append(tr);
  }
  const errors = o.errors || [];
  $('errors-box').hidden = errors.length === 0;
  $('errors').replaceChildren(...errors.map((e) => Object.assign(document.createElement('li'), {
    textContent: `${e.participant}: ${e.file}: ${e.reason}`,
  })));
}

async function openParticipant(id) {
  const d = await api(`/admin/api/participants/${encodeURIComponent(id)}`);
  $('release').onclick = async () => {
    if (!window.confirm(`Release ${id}? The browser that holds it now loses access.`)) return;
    await api(`/admin/api/participants/${encodeURIComponent(id)}/release`, { method: 'POST' });
    openParticipant(id);
  };
  $('detail').hidden = false;
  $('detail-id').textContent = id;
  $('resume').textContent = d.resume_link ? new URL(d.resume_link, window.location.href).href : '(none)';
  const files = $('files');
  files.replaceChildren();
  for (const f of d.files) {
    const a = Object.assign(document.createElement('a'), {
      href: `/admin/api/participants/${encodeURIComponent(id)}/files/${encodeURIComponent(f)}`,
      textContent: f,
      download: `${id}-${f}`,
    });
    files.append(a, document.createTextNode(' '));
  }
  $('record').textContent = JSON.stringify(d.record, null, 2);
  watching = id;
  poll();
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
      const labels = (live.state.players || []).map((_, i) => (i === live.player ? 'HUMAN' : 'ROBOT'));
      drawKitchen(ctx, grid, live.state, { cell: size, you: live.player, labels });
      $('live-title').textContent = live.title || live.log;
      $('live-tick').textContent = String(live.tick);
      $('live-horizon').textContent = String(live.horizon);
      $('live-score').textContent = String(live.score);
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
  await fetch('/admin/api/logout', { method: 'POST' });
  watching = null;
  showLogin();
});

refresh().catch(() => {});
setInterval(() => { if (!$('overview').hidden) refresh().catch(() => {}); }, 5000);
