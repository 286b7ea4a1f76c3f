// progress.js: what the play page says around the kitchen: which game and round this is, the
// seconds left, the announcements a screen reader hears (role, game over, nothing per tick), the
// kitchen described in words on demand, and (inside a study) the way back to the study page.
//
// Kept apart from play.js (which wires keys and states) so the words can change without touching
// the game loop; play.js calls these functions at its welcome, state, end and close points.

import { DEFAULT_RECIPE_SIZE, chefName } from './labels.js';

const $ = (id) => document.getElementById(id);
const BACK_SECONDS = 5;

const page = {
  tickMs: 150,
  roles: {}, // role id → participant-facing name (the study's [texts.roles])
  lastAnnounced: '',
  backTimer: null,
};

/** Loads the study's role names and tick (inside a study only; the plain page keeps role ids). */
export async function loadStudyTexts() {
  try {
    const res = await fetch('/study/api/texts', { credentials: 'same-origin' });
    if (!res.ok) return;
    const t = await res.json();
    page.roles = t.roles || {};
    if (t.tick_ms) page.tickMs = t.tick_ms;
  } catch (e) {
    console.warn(`study texts: ${e}`);
  }
}

/** The participant-facing name of role id `id`. */
export const roleName = (id) => page.roles[id] || id;

/** Says `text` once to screen readers (the live region ignores repeats). */
export function announce(text) {
  if (!text || text === page.lastAnnounced) return;
  page.lastAnnounced = text;
  $('announce').textContent = text;
}

/** At a welcome: which game this is (the study's title, e.g. "Training game 2 of 5, round 1 of 2"). */
export function showWelcome(msg) {
  if (msg.tick_ms) page.tickMs = msg.tick_ms;
  const title = msg.roles?.title;
  $('where').textContent = title || msg.layout?.name?.replaceAll('_', ' ') || '–';
  showTimeLeft(msg.horizon - msg.tick);
}

/** Every tick: the time left in seconds (the steps stay beside it, smaller). */
export function showTimeLeft(stepsLeft) {
  if (typeof stepsLeft !== 'number') return;
  const seconds = Math.ceil((stepsLeft * page.tickMs) / 1000);
  const m = Math.floor(seconds / 60);
  const s = String(seconds % 60).padStart(2, '0');
  $('time').textContent = `${m}:${s}`;
}

/** The end of a study game: says so, then goes back to the study page after a visible countdown. */
export function backToStudy(text) {
  announce(text);
  const card = $('overlay-text');
  let left = BACK_SECONDS;
  const say = () => { card.textContent = `${text} Back to the study page in ${left} s.`; };
  say();
  const go = $('back');
  go.hidden = false;
  go.focus();
  const leave = () => {
    clearInterval(page.backTimer);
    window.location.assign('/study/');
  };
  go.onclick = leave;
  clearInterval(page.backTimer);
  page.backTimer = setInterval(() => {
    left -= 1;
    if (left <= 0) leave();
    else say();
  }, 1000);
}

/** A closed connection's notice as a sentence; inside a study, with the way back. */
export function closedNotice(detail, study) {
  const text = detail ? `${detail.charAt(0).toUpperCase()}${detail.slice(1)}.` : 'Disconnected.';
  $('overlay-text').textContent = study ? `${text} You can close this tab, or go back to the study page.` : text;
  if (study) {
    const go = $('back');
    go.hidden = false;
    go.onclick = () => window.location.assign('/study/');
  }
}

const DIRS = { '0,-1': 'up', '0,1': 'down', '-1,0': 'left', '1,0': 'right' };

function heldName(h) {
  if (!h) return 'nothing';
  if (h.name === 'soup') return 'a dish of soup';
  return `${/^[aeiou]/.test(h.name) ? 'an' : 'a'} ${h.name}`;
}

/**
 * The kitchen in words: where everyone is, what they hold, what is in the pots and on counters.
 * `people` are the indices people play (the others are robots), `recipe` the recipe size.
 */
export function describeKitchen(state, you, score, timeText, people = [you], recipe = DEFAULT_RECIPE_SIZE) {
  if (!state) return 'The game has not started yet.';
  const lines = [];
  (state.players || []).forEach((p, i) => {
    const who = i === you ? 'You are' : `${chefName(i, you, people)} is`;
    const [x, y] = p.position;
    lines.push(`${who} at column ${x + 1}, row ${y + 1}, facing ${DIRS[String(p.orientation)] || p.orientation}, holding ${heldName(p.held_object)}.`);
  });
  for (const o of state.objects || []) {
    const [x, y] = o.position;
    if (o.name === 'soup') {
      const n = (o._ingredients || o.ingredients || []).length;
      const status = o.is_ready ? 'ready to serve' : o.is_cooking ? 'cooking' : `${n} of ${recipe} ingredients, not started`;
      lines.push(`Soup at column ${x + 1}, row ${y + 1}: ${status}.`);
    } else {
      lines.push(`A ${o.name} lies at column ${x + 1}, row ${y + 1}.`);
    }
  }
  lines.push(`Score ${score}; time left ${timeText}.`);
  return lines.join('\n');
}
