// replay.js: the replay viewer page. Loads a session log (file input, drag and drop, or ?log=URL)
// and plays it back: play, pause, seek, step, speed. It draws only states the log recorded.

import { cellSizeFor, drawKitchen, showOrders, sizeCanvas } from './render.js';
import { peopleOfAgents, recipeSizeOfSource } from './labels.js';
import { describeActions, describeEvents, describeNotes, parseSessionLog } from './sessionlog.js';

const $ = (id) => document.getElementById(id);
const canvas = $('kitchen');
const DEFAULT_TICK_MS = 150;

const view = { log: null, frame: 0, playing: false, timer: null, ctx: null, cell: 64 };
// Exposed for the end-to-end test and for debugging from the console.
window.coach = { view };

function load(text, source) {
  stop();
  try {
    view.log = parseSessionLog(text);
  } catch (err) {
    showError(`${source}: ${err.message}`);
    return;
  }
  $('error').hidden = true;
  const { header, frames, end, warnings } = view.log;
  const who = header.meta && header.meta.participant ? ` · participant ${header.meta.participant}` : '';
  $('title').textContent = `${header.layout.name} · ${header.agents.join(' + ')}${who} · ${frames.length - 1} steps${end ? ` · ended: ${end.reason}` : ' · no end record'}`;
  $('seek').max = String(frames.length - 1);
  $('overlay').hidden = true;
  if (warnings.length) console.warn(warnings.join('\n'));
  resize();
  show(0);
}

function show(i) {
  const { frames, header, stateEvery } = view.log;
  view.frame = Math.max(0, Math.min(frames.length - 1, i));
  const f = frames[view.frame];
  const shown = frames[f.shown];
  const labels = (shown.state.players || []).map((_, k) => `P${k + 1}`);
  // The first person's chef gets the same dashed ring as "you" on the play page.
  const people = peopleOfAgents(header.agents);
  const recipeSize = recipeSizeOfSource(header.layout?.source);
  drawKitchen(view.ctx, view.log.grid, shown.state, { cell: view.cell, you: people.length ? people[0] : null, labels, recipeSize });
  $('seek').value = String(view.frame);
  $('steplabel').textContent = `${view.frame} / ${frames.length - 1}`;
  $('step').textContent = String(view.frame);
  $('steps').textContent = String(Math.max(0, header.horizon - view.frame));
  $('score').textContent = String(f.score);
  $('actions').textContent = describeActions(f.step);
  $('events').textContent = describeEvents(f.step);
  $('notes').textContent = describeNotes(f.notes);
  showOrders($('orders'), shown.state);
  $('note').textContent = f.shown === view.frame
    ? ''
    : `Showing the recorded state after step ${f.shown} (this log keeps a state every ${stateEvery} steps).`;
}

function play() {
  if (!view.log) return;
  if (view.frame >= view.log.frames.length - 1) show(0);
  view.playing = true;
  $('play').textContent = '‖ pause'; // U+2016: in every common font (⏸ is not)
  tickLater();
}

function tickLater() {
  const tickMs = (view.log.header.meta && view.log.header.meta.tick_ms) || DEFAULT_TICK_MS;
  const speed = Number($('speed').value);
  view.timer = setTimeout(() => {
    if (!view.playing) return;
    if (view.frame >= view.log.frames.length - 1) return stop();
    show(view.frame + 1);
    tickLater();
  }, tickMs / speed);
}

function stop() {
  view.playing = false;
  clearTimeout(view.timer);
  $('play').textContent = '▶ play';
}

function resize() {
  if (!view.log) return;
  view.cell = cellSizeFor(view.log.grid, Math.min(window.innerWidth - 32, 1100), window.innerHeight - 340);
  view.ctx = sizeCanvas(canvas, view.log.grid, view.cell);
  show(view.frame);
}

function showError(text) {
  $('error').textContent = text;
  $('error').hidden = false;
}

async function fetchLog(url, frame = 0) {
  try {
    const res = await fetch(url);
    if (!res.ok) throw new Error(`HTTP ${res.status}`);
    load(await res.text(), url);
    if (view.log) show(frame);
  } catch (err) {
    showError(`${url}: cannot fetch the log (${err.message})`);
  }
}

$('file').addEventListener('change', async () => {
  const file = $('file').files[0];
  if (file) load(await file.text(), file.name);
});
document.addEventListener('dragover', (ev) => ev.preventDefault());
document.addEventListener('drop', async (ev) => {
  ev.preventDefault();
  const file = ev.dataTransfer.files[0];
  if (file) load(await file.text(), file.name);
});
$('play').addEventListener('click', () => (view.playing ? stop() : play()));
$('back').addEventListener('click', () => { stop(); if (view.log) show(view.frame - 1); });
$('fwd').addEventListener('click', () => { stop(); if (view.log) show(view.frame + 1); });
$('seek').addEventListener('input', () => { if (view.log) show(Number($('seek').value)); });
$('speed').addEventListener('change', () => { if (view.playing) { clearTimeout(view.timer); tickLater(); } });
window.addEventListener('keydown', (ev) => {
  if (!view.log || ev.target instanceof HTMLSelectElement || ev.target instanceof HTMLInputElement) return;
  // A focused button already answers Space and Enter itself.
  if (ev.target instanceof HTMLButtonElement && (ev.code === 'Space' || ev.code === 'Enter')) return;
  if (ev.code === 'Space') { ev.preventDefault(); view.playing ? stop() : play(); }
  else if (ev.code === 'ArrowLeft') { ev.preventDefault(); stop(); show(view.frame - 1); }
  else if (ev.code === 'ArrowRight') { ev.preventDefault(); stop(); show(view.frame + 1); }
});
window.addEventListener('resize', resize);

// `?log=URL` fetches a log at once; `&t=N` opens it at frame N.
const query = new URLSearchParams(window.location.search);
if (query.get('log')) fetchLog(query.get('log'), Number(query.get('t') || 0));
