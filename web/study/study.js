// study.js: the participant's journey page. The server keeps the journey (crates/server/src/study);
// this page only shows the stage it is told and sends what the participant did.
//
// Entry: the link's query (?participant= or Prolific's PROLIFIC_PID, STUDY_ID, SESSION_ID) is posted
// to /study/api/enter, which sets the participant's secret cookie; the ids are then dropped from the
// address bar. Later visits (and returns from the game page) use the cookie alone.

const $ = (id) => document.getElementById(id);
const SECTIONS = ['loading', 'error', 'landing', 'consent', 'declined', 'instructions', 'game', 'survey', 'complete'];
const ENTRY_KEYS = ['participant', 'PROLIFIC_PID', 'STUDY_ID', 'SESSION_ID', 'sig'];
const TOKEN_KEY = 'coach.token'; // the play page's key (web/protocol.js)

// Exposed for the end-to-end test: the last view the server sent.
window.coachStudy = { view: null };

function show(id) {
  for (const s of SECTIONS) $(s).hidden = s !== id;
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
    throw err;
  }
  return data;
}

function render(view) {
  window.coachStudy.view = view;
  const p = view.progress;
  if (p && p.total > 0 && view.stage !== 'landing' && view.stage !== 'consent') {
    $('progress').textContent = `Games: ${p.done} of ${p.total}`;
    $('progress').hidden = false;
  }
  switch (view.stage) {
    case 'tutorial':
    case 'training':
    case 'evaluation':
      return renderGame(view);
    case 'survey':
      return renderSurvey(view.survey || []);
    case 'complete':
      return renderComplete(view.completion || {});
    default:
      if (SECTIONS.includes(view.stage)) show(view.stage);
      else fail(`unknown stage ${view.stage}`);
  }
}

function renderGame(view) {
  const g = view.game;
  $('game-title').textContent = g.title;
  $('game-instruction').textContent = g.instruction;
  $('game-you').textContent = g.roles[g.you];
  $('game-robot').textContent = g.roles.filter((_, i) => i !== g.you).join(', ');
  $('game-retry').hidden = !(g.attempt > 1);
  show('game');
  $('play').focus();
}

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
    if (item.kind === 'likert') {
      const row = document.createElement('div');
      row.className = 'likert';
      const [lo, hi] = item.anchors || ['', ''];
      row.append(Object.assign(document.createElement('span'), { className: 'anchor', textContent: lo }));
      for (let k = 1; k <= item.scale; k += 1) {
        const label = document.createElement('label');
        const input = Object.assign(document.createElement('input'), { type: 'radio', name: item.id, value: String(k) });
        label.append(input, document.createTextNode(String(k)));
        row.append(label);
      }
      row.append(Object.assign(document.createElement('span'), { className: 'anchor', textContent: hi }));
      field.append(row);
    } else {
      const area = Object.assign(document.createElement('textarea'), { name: item.id, rows: 4, maxLength: item.max_chars || 2000 });
      field.append(area);
    }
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

function renderComplete(c) {
  $('code').textContent = c.code || '';
  $('code-line').hidden = !c.code;
  if (c.redirect_url) {
    $('redirect').href = c.redirect_url;
    $('redirect-line').hidden = false;
    setTimeout(() => window.location.assign(c.redirect_url), 5000);
  }
  show('complete');
}

async function step(event) {
  try {
    render(await api('POST', '/study/api/advance', event));
  } catch (e) {
    if (event.event === 'survey-submitted') {
      $('survey-error').textContent = e.message;
      $('survey-error').hidden = false;
    } else {
      fail(e.message);
    }
  }
}

async function play() {
  $('play').disabled = true;
  try {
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
$('survey-submit').addEventListener('click', () => step({ event: 'survey-submitted', answers: surveyAnswers() }));
$('play').addEventListener('click', play);
window.addEventListener('keydown', (ev) => {
  if (ev.code === 'Enter' && !$('game').hidden && !$('play').disabled) play();
});

async function main() {
  const params = new URLSearchParams(window.location.search);
  const entry = {};
  for (const k of ENTRY_KEYS) if (params.has(k)) entry[k] = params.get(k);
  try {
    if (Object.keys(entry).length > 0) {
      const view = await api('POST', '/study/api/enter', entry);
      window.history.replaceState(null, '', '/study/');
      render(view);
    } else {
      render(await api('GET', '/study/api/state'));
    }
  } catch (e) {
    if (e.code === 'no_session') fail('Please open the study from the link you were given (it carries your participant id).');
    else fail(e.message);
  }
}

main();
