// study.js: the participant's journey page. The server keeps the journey (crates/server/src/study);
// this page only shows the stage it is told and sends what the participant did. What the page says
// comes from the study file's [texts] (GET /study/api/texts, crates/study/src/texts.rs).
//
// Entry: the link's query (?participant= or Prolific's PROLIFIC_PID, STUDY_ID, SESSION_ID) is posted
// to /study/api/enter, which sets the participant's secret cookie; the ids are then dropped from the
// address bar. Later visits (and returns from the game page) use the cookie alone. Before consent the
// page checks the device (window size, a keyboard, a modern browser); a refusal is recorded.

import { markdown } from './markdown.js';
import { illustrate } from './illustrate.js';
import { waitForPartner } from './waiting.js';

const $ = (id) => document.getElementById(id);
const SECTIONS = ['loading', 'error', 'device', 'switch', 'landing', 'consent', 'declined', 'instructions', 'game', 'survey', 'complete'];
const ENTRY_KEYS = ['participant', 'PROLIFIC_PID', 'STUDY_ID', 'SESSION_ID', 'sig'];
const TOKEN_KEY = 'coach.token'; // the play page's key (web/protocol.js)
const REFUSED_KEY = 'coach.device-refused'; // one recorded refusal per tab
const REDIRECT_SECONDS = 10;

// Exposed for the end-to-end test: the last view the server sent and the texts in use.
window.coachStudy = { view: null, texts: null, refusal: null };

// Used only when /study/api/texts cannot be read (an old server): the page still works.
const FALLBACK_TEXTS = {
  title: 'A cooking study',
  landing: 'In this study you cook onion soups in a small virtual kitchen together with a robot partner.',
  consent: 'This is a research study. Taking part is voluntary; you may stop at any time by closing this page.',
  instructions: 'Move with the arrow keys; press Space to pick up, put down, and serve.',
  debrief: '',
  device: 'This study needs a computer with a keyboard.',
  roles: {},
  tasks: {},
  device_check: { enabled: true, min_width: 900, min_height: 600 },
  duration: null,
  tick_ms: 150,
  schedule: null,
};
let texts = FALLBACK_TEXTS;

/** The participant-facing name of role id `id`. */
const roleName = (id) => texts.roles?.[id] || id;

/** Shows section `id` alone and moves the focus to its heading (screen readers announce it). */
function show(id) {
  for (const s of SECTIONS) $(s).hidden = s !== id;
  const heading = $(id).querySelector('h2');
  if (heading) heading.focus({ preventScroll: false });
  document.title = `${heading ? heading.textContent : ''} · ${texts.title}`;
}

function fail(text) {
  $('error-text').textContent = text;
  show('error');
}

async function api(method, path, body) {
  const init = { method, headers: {}, credentials: 'same-origin' };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const res = await fetch(path, init);
  const data = await res.json().catch(() => ({}));
  if (!res.ok) {
    const err = new Error(data.message || `${path} answered ${res.status}`);
    err.code = data.error;
    err.data = data;
    throw err;
  }
  return data;
}

function fillTexts() {
  $('study-title').textContent = texts.title;
  $('landing-text').innerHTML = markdown(texts.landing);
  $('consent-text').innerHTML = markdown(texts.consent);
  $('instructions-text').innerHTML = markdown(texts.instructions);
  $('debrief-text').innerHTML = markdown(texts.debrief);
  $('device-text').innerHTML = markdown(texts.device);
  const facts = $('consent-facts');
  facts.replaceChildren();
  for (const [k, v] of texts.facts || []) {
    facts.append(Object.assign(document.createElement('dt'), { textContent: k }));
    facts.append(Object.assign(document.createElement('dd'), { textContent: v }));
  }
  facts.hidden = facts.childElementCount === 0;
}

// ---- device check (before consent) ----

/** Why this browser cannot do the study (check ids), or [] when it can. */
function deviceProblems() {
  const c = texts.device_check || {};
  if (c.enabled === false) return [];
  const problems = [];
  if (window.innerWidth < c.min_width || window.innerHeight < c.min_height) problems.push('small-window');
  // A phone or tablet: touch, and no fine pointer (mouse, trackpad) that comes with a keyboard.
  const fine = window.matchMedia('(any-pointer: fine)').matches;
  const touch = navigator.maxTouchPoints > 0 || window.matchMedia('(any-pointer: coarse)').matches;
  if (touch && !fine) problems.push('touch-only');
  if (!('WebSocket' in window) || !window.CSS?.supports?.('display', 'grid')) problems.push('old-browser');
  return problems;
}

const PROBLEM_WORDS = {
  'small-window': () => `this window is ${window.innerWidth} × ${window.innerHeight} pixels`,
  'touch-only': () => 'this device has a touch screen and no mouse or keyboard',
  'old-browser': () => 'this browser is too old for the game',
};

function refuseDevice(problems, participant) {
  $('device-why').textContent = `(${problems.map((p) => PROBLEM_WORDS[p]()).join('; ')}.)`;
  show('device');
  const refusal = {
    participant: participant || null,
    reasons: problems,
    width: window.innerWidth,
    height: window.innerHeight,
    user_agent: navigator.userAgent.slice(0, 300),
  };
  window.coachStudy.refusal = refusal;
  if (window.sessionStorage.getItem(REFUSED_KEY)) return;
  window.sessionStorage.setItem(REFUSED_KEY, '1');
  api('POST', '/study/api/device-refusal', refusal).catch((e) => console.warn(e));
}

// ---- progress across the study ----

const PARTS = [
  ['consent', 'Consent'],
  ['instructions', 'Instructions'],
  ['tutorial', 'Practice'],
  ['training', 'Training'],
  ['evaluation', 'Final game'],
  ['survey', 'Questions'],
  ['complete', 'Done'],
];

function renderProgress(view) {
  const nav = $('progress');
  if (['landing', 'declined'].includes(view.stage)) {
    nav.hidden = true;
    return;
  }
  const schedule = texts.schedule;
  const parts = PARTS.filter(([id]) => id !== 'tutorial' || !schedule || schedule.tutorial);
  const at = parts.findIndex(([id]) => id === view.stage);
  const list = $('parts');
  // Ended for want of a partner (`end:<code>`): the final game and the questions were not done.
  const noPartner = Boolean(view.completion?.no_partner);
  const skipped = (id) => noPartner && (id === 'evaluation' || id === 'survey');
  // A part with a game moved past without a counted attempt is marked skipped, not done.
  const unplayed = new Set(view.progress?.skipped_kinds || []);
  list.replaceChildren(...parts.map(([id, name], i) => {
    const li = Object.assign(document.createElement('li'), { textContent: name });
    const past = i < at && !skipped(id);
    li.className = past && unplayed.has(id) ? 'skipped' : past ? 'done' : i === at ? 'current' : '';
    if (i === at) li.setAttribute('aria-current', 'step');
    return li;
  }));
  const p = view.progress;
  const d = view.detail || {};
  let where = '';
  if (view.stage === 'training' && schedule) {
    const n = (d.game - 1) * schedule.rounds_per_game + d.round;
    where = `Training round ${n} of ${schedule.training_games * schedule.rounds_per_game}. `;
  }
  if (noPartner) where = 'The final game could not be played: no partner came in time. ';
  const played = p && p.total > 0 && !noPartner;
  const notPlayed = p && p.skipped > 0 ? ` ${p.skipped} not played.` : '';
  $('progress-text').textContent = played ? `${where}Games played: ${p.done} of ${p.total} (every training round is one game).${notPlayed}` : where;
  nav.hidden = false;
}

/** The last game played, in words: the team's score and the participant's own part. */
function lastGame(view, id) {
  const g = (view.played || []).at(-1);
  const el = $(id);
  el.textContent = g ? `Your last game: ${g.soups} ${g.soups === 1 ? 'soup' : 'soups'} served, score ${g.score}. ${g.line || ''}`.trim() : '';
  el.hidden = !g;
}

function render(view) {
  window.coachStudy.view = view;
  lastGame(view, 'last-game');
  lastGame(view, 'last-game-done');
  renderProgress(view);
  switch (view.stage) {
    case 'landing':
    case 'consent': {
      const problems = deviceProblems();
      if (problems.length) return refuseDevice(problems, view.participant);
      return show(view.stage);
    }
    case 'tutorial':
    case 'training':
    case 'evaluation':
      return renderGame(view);
    case 'survey':
      return renderSurvey(view.survey || []);
    case 'complete':
      return renderComplete(view.completion || {});
    case 'instructions':
      // The condition's own wording of the training and the final game, when the server sends it.
      if (view.instructions) $('instructions-text').innerHTML = markdown(view.instructions);
      if (!$('pictures').childElementCount) illustrate($('pictures'));
      return show('instructions');
    default:
      if (SECTIONS.includes(view.stage)) show(view.stage);
      else fail(`unknown stage ${view.stage}`);
  }
}

function renderGame(view) {
  const g = view.game;
  $('game-title').textContent = g.title;
  $('game-you').textContent = roleName(g.roles[g.you]);
  $('game-robot').textContent = g.roles.filter((_, i) => i !== g.you).map(roleName).join(', ');
  // Played with a person, the other chef is "your partner", not a robot.
  const people = new Set(g.people || []);
  const withPeople = g.roles.every((_, i) => i === g.you || people.has(i));
  $('game-others').textContent = withPeople ? 'Your partner' : 'The robot';
  // The server's instruction repeats the job for teaching rounds ("Your job: ..."), which the
  // list above already says; other instructions (practice, final game, special rounds) add to it.
  const instruction = /^your job/i.test(g.instruction || '') ? '' : g.instruction;
  $('game-instruction').textContent = instruction || '';
  $('game-instruction').hidden = !instruction;
  const seconds = Math.round((g.steps * (texts.tick_ms || 150)) / 1000);
  const limit = texts.start_timeout_ms ? Math.round(texts.start_timeout_ms / 1000) : null;
  const startBy = limit ? ` Once the game page is open, press Start within ${limit} seconds, or the game is called off and uses up one of its tries.` : '';
  $('game-length').textContent = `This game lasts ${seconds} seconds. The game page shows the time left.${startBy}`;
  const checklist = renderTasks(g);
  $('game-retry').hidden = !(g.attempt > 1) || checklist;
  $('game-running').hidden = !g.running;
  $('play').textContent = g.running ? 'Continue the game here' : 'Start the game';
  show('game');
}

// ---- the practice game's checklist (the server checks it from the game's kitchen events) ----

/** Lists the practice game's tasks, ticking those the server found done; true when one is shown. */
function renderTasks(g) {
  const tasks = g.tasks || [];
  const done = new Set(g.tasks_done || []);
  $('game-tasks').hidden = tasks.length === 0;
  $('task-list').replaceChildren(...tasks.map((t) => {
    const li = Object.assign(document.createElement('li'), { textContent: (texts.tasks || {})[t] || t });
    if (done.has(t)) {
      li.className = 'done';
      li.append(Object.assign(document.createElement('span'), { className: 'sr-only', textContent: ' (done)' }));
    }
    return li;
  }));
  $('tasks-again').hidden = !(tasks.length > 0 && g.attempt > 1 && done.size < tasks.length);
  renderSkip(g);
  return tasks.length > 0 && g.attempt > 1;
}

let skipTimer = null;
/** Milliseconds the skip button stays disabled after the card appears, so a click meant for the
 * play page's "back" button (at the same place) cannot land on it. */
const SKIP_GUARD_MS = 1500;
/** The skip button, shown from the study's `tutorial.skip_after_s` on (the server has the last word). */
function renderSkip(g, shownAt = Date.now()) {
  clearTimeout(skipTimer);
  const at = g.skip_at_ms === undefined ? null : Number(g.skip_at_ms);
  $('skip-box').hidden = at === null || g.running;
  if (at === null) return;
  const now = Date.now();
  const wait = Math.ceil((at - now) / 1000);
  const guarded = now - shownAt < SKIP_GUARD_MS;
  $('skip').disabled = wait > 0 || guarded;
  $('skip-wait').textContent = wait > 0 ? `(possible in ${wait} s)` : '';
  if (wait > 0 || guarded) skipTimer = setTimeout(() => renderSkip(g, shownAt), guarded && wait <= 0 ? SKIP_GUARD_MS : 1000);
}

$('skip').addEventListener('click', async () => {
  if (!window.confirm('Skip the practice game and go on to the training games?')) return;
  try {
    render(await api('POST', '/study/api/advance', { event: 'tutorial-skipped' }));
  } catch (e) {
    $('skip-wait').textContent = e.message;
  }
});

function renderSurvey(items) {
  const form = $('survey-form');
  form.replaceChildren();
  for (const item of items) {
    const field = document.createElement('fieldset');
    field.className = 'item';
    field.dataset.id = item.id;
    const legend = document.createElement('legend');
    legend.textContent = item.text + (item.required === false ? ' (optional)' : '');
    field.append(legend);
    const problem = Object.assign(document.createElement('p'), { className: 'error item-error', hidden: true, id: `err-${item.id}` });
    if (item.kind === 'likert') {
      const row = document.createElement('div');
      row.className = 'likert';
      const [lo, hi] = item.anchors || ['', ''];
      row.append(Object.assign(document.createElement('span'), { className: 'anchor', textContent: lo }));
      for (let k = 1; k <= item.scale; k += 1) {
        const label = document.createElement('label');
        const input = Object.assign(document.createElement('input'), { type: 'radio', name: item.id, value: String(k) });
        input.setAttribute('aria-describedby', problem.id);
        label.append(input, document.createTextNode(String(k)));
        row.append(label);
      }
      row.append(Object.assign(document.createElement('span'), { className: 'anchor', textContent: hi }));
      field.append(row);
    } else {
      const area = Object.assign(document.createElement('textarea'), { name: item.id, rows: 4, maxLength: item.max_chars || 2000 });
      area.setAttribute('aria-label', item.text);
      area.setAttribute('aria-describedby', problem.id);
      field.append(area);
    }
    field.append(problem);
    form.append(field);
  }
  show('survey');
}

function surveyAnswers() {
  const view = window.coachStudy.view;
  const answers = {};
  for (const item of view.survey || []) {
    if (item.kind === 'likert') {
      const checked = document.querySelector(`input[name="${item.id}"]:checked`);
      if (checked) answers[item.id] = Number(checked.value);
    } else {
      const text = document.querySelector(`textarea[name="${item.id}"]`).value.trim();
      if (text) answers[item.id] = text;
    }
  }
  return answers;
}

/** Marks item `id` as needing `message` (or clears it with null). */
function markItem(id, message) {
  const field = document.querySelector(`fieldset.item[data-id="${id}"]`);
  if (!field) return null;
  const p = field.querySelector('.item-error');
  p.textContent = message || '';
  p.hidden = !message;
  field.classList.toggle('invalid', Boolean(message));
  return field;
}

/** Checks the required items here, so the message sits by the question; true when all answered. */
function checkSurvey(answers) {
  let first = null;
  for (const item of window.coachStudy.view.survey || []) {
    const missing = item.required !== false && answers[item.id] === undefined;
    const field = markItem(item.id, missing ? 'Please answer this question.' : null);
    if (missing && !first) first = field;
  }
  $('survey-error').hidden = !first;
  $('survey-error').textContent = first ? 'Please answer the questions marked above.' : '';
  if (first) first.querySelector('input, textarea')?.focus();
  return !first;
}

/** The server's survey error with the item's question instead of its internal id. */
function surveyMessage(message) {
  const m = /survey item "([^"]+)": (.*)/.exec(message || '');
  if (!m) return message;
  const item = (window.coachStudy.view.survey || []).find((i) => i.id === m[1]);
  markItem(m[1], `Please check this answer (${m[2]}).`);
  return item ? `“${item.text}”: ${m[2]}` : message;
}

let redirectTimer = null;
function renderComplete(c) {
  let sorry = document.getElementById('no-partner-line');
  if (!sorry) {
    sorry = document.createElement('p');
    sorry.id = 'no-partner-line';
    sorry.textContent = 'No partner could be found in time, so the study ends here. Thank you for taking part.';
    $('code-line').before(sorry);
  }
  sorry.hidden = !c.no_partner;
  $('ended-line').hidden = !c.attempts_ran_out;
  $('finished-line').hidden = Boolean(c.no_partner || c.attempts_ran_out);
  // A link from a recruiting platform: say where the code goes.
  $('platform-line').textContent = c.platform ? `Enter this code on ${c.platform} to finish and be paid.` : '';
  $('platform-line').hidden = !(c.platform && c.code);
  $('code').textContent = c.code || '';
  $('code-line').hidden = !c.code;
  $('copied').textContent = '';
  if (c.redirect_url) {
    $('redirect').href = c.redirect_url;
    $('redirect-line').hidden = false;
    let left = REDIRECT_SECONDS;
    $('redirect-seconds').textContent = String(left);
    clearInterval(redirectTimer);
    redirectTimer = setInterval(() => {
      left -= 1;
      $('redirect-seconds').textContent = String(left);
      if (left <= 0) {
        clearInterval(redirectTimer);
        window.location.assign(c.redirect_url);
      }
    }, 1000);
  }
  show('complete');
}

async function copyCode() {
  const code = $('code').textContent;
  try {
    await navigator.clipboard.writeText(code);
  } catch {
    // No clipboard permission (an http page, an old browser): select it for Ctrl+C instead.
    const range = document.createRange();
    range.selectNodeContents($('code'));
    window.getSelection().removeAllRanges();
    window.getSelection().addRange(range);
    $('copied').textContent = 'Selected: press Ctrl+C (⌘C) to copy.';
    return;
  }
  $('copied').textContent = 'Copied.';
}

async function step(event) {
  try {
    render(await api('POST', '/study/api/advance', event));
  } catch (e) {
    if (event.event === 'survey-submitted') {
      $('survey-error').textContent = surveyMessage(e.message);
      $('survey-error').hidden = false;
    } else if (e.code === 'study_full') {
      studyFull(e.data.full);
    } else {
      fail(e.message);
    }
  }
}

async function play() {
  $('play').disabled = true;
  try {
    // A game with a partner: the waiting room first (waiting.js).
    if (!(await waitForPartner(api, $('game')))) {
      // An `end:<code>` fallback ended the journey: show the completion page.
      const now = await api('GET', '/study/api/state');
      if (now.stage === 'complete') render(now);
      $('play').disabled = false;
      return;
    }
    const { token } = await api('POST', '/study/api/play');
    window.sessionStorage.setItem(TOKEN_KEY, token);
    window.location.assign('/index.html?study=1');
  } catch (e) {
    $('play').disabled = false;
    fail(e.message);
  }
}

$('begin').addEventListener('click', () => step({ event: 'begin' }));
$('agree').addEventListener('click', () => step({ event: 'consent', agreed: true }));
$('decline').addEventListener('click', () => step({ event: 'consent', agreed: false }));
$('instructions-done').addEventListener('click', () => step({ event: 'instructions-done' }));
$('survey-submit').addEventListener('click', () => {
  const answers = surveyAnswers();
  if (checkSurvey(answers)) step({ event: 'survey-submitted', answers });
});
$('play').addEventListener('click', play);
$('copy').addEventListener('click', copyCode);
window.addEventListener('keydown', (ev) => {
  if (ev.code === 'Enter' && !$('game').hidden && !$('play').disabled && ev.target.tagName !== 'BUTTON') play();
});
// A window made large enough after the device check passes it without a reload.
window.addEventListener('resize', () => {
  const v = window.coachStudy.view;
  if (!$('device').hidden && v && deviceProblems().length === 0) render(v);
});

/** The id an entry query names (what the server will call the participant). */
const entryId = (entry) => entry.participant || entry.PROLIFIC_PID || '';

async function enter(entry) {
  const view = await api('POST', '/study/api/enter', entry);
  // The platform's ids (and a link's signature) leave the address bar once entered, so they do not
  // stay in the history, a screenshot or a shared screen.
  window.history.replaceState(null, '', '/study/');
  render(view);
}

async function main() {
  try {
    texts = { ...FALLBACK_TEXTS, ...(await api('GET', '/study/api/texts')) };
  } catch (e) {
    console.warn(`texts: ${e.message}`);
  }
  window.coachStudy.texts = texts;
  fillTexts();
  const params = new URLSearchParams(window.location.search);
  const entry = {};
  for (const k of ENTRY_KEYS) if (params.has(k)) entry[k] = params.get(k);
  try {
    if (Object.keys(entry).length > 0) {
      // Another participant already in this browser: entering would replace their cookie.
      const current = await api('GET', '/study/api/state').catch(() => null);
      if (current && entryId(entry) && current.participant !== entryId(entry)) {
        for (const id of ['switch-old', 'switch-keep-id']) $(id).textContent = current.participant;
        for (const id of ['switch-new', 'switch-go-id']) $(id).textContent = entryId(entry);
        $('switch-keep').onclick = () => {
          window.history.replaceState(null, '', '/study/');
          render(current);
        };
        $('switch-go').onclick = () => enter(entry).catch(entryFailed);
        show('switch');
        return;
      }
      await enter(entry);
    } else {
      render(await api('GET', '/study/api/state'));
    }
  } catch (e) {
    entryFailed(e);
  }
}

/** The "this study is full" page (`study.target_per_condition`): `[full]`'s code and redirect. */
function studyFull(full) {
  const code = (full && full.code) || '';
  const url = (full && full.redirect_url) || '';
  let text = 'Thank you for your interest. This study already has all the participants it needs, '
    + 'so you cannot take part in it any more. Please return it on the platform you came from.';
  if (code) text += ` Your code: ${code}`;
  if (url) text += ' You will be sent back in 10 seconds.';
  fail(text);
  if (url && /^https?:\/\//.test(url)) setTimeout(() => window.location.assign(url), 10000);
}

function entryFailed(e) {
  if (e.code === 'study_full') studyFull(e.data && e.data.full);
  else if (e.code === 'no_session') fail('Please open the study from the link you were given (it carries your participant id).');
  else if (e.code === 'id_in_use') {
    fail('This study link is already in use in another browser or on another device. Please continue '
      + 'there. If you cannot, contact the researchers; they can move your session to this browser. '
      + '(Once you have finished, your link shows your completion code in any browser.)');
  } else fail(e.message);
}

main();
