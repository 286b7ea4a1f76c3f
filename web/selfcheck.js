// selfcheck.js: checks of the pure parts of the client (grid and log parsing, nearest recorded
// state, labels). Open /selfcheck.html in a browser; the end-to-end test does and reads
// `window.selfcheck`.

import { orderLabels, parseGrid } from './render.js';
import { chefLabels, chefName, peopleOfAgents, recipeSize, recipeSizeOfSource } from './labels.js';
import { describeKitchen } from './progress.js';
import { describeActions, describeEvents, describeNotes, parseSessionLog, rewardValue } from './sessionlog.js';

const results = [];
function check(name, fn) {
  try {
    fn();
    results.push({ name, ok: true });
  } catch (err) {
    results.push({ name, ok: false, why: err.message });
  }
}
function eq(got, want, what) {
  const g = JSON.stringify(got);
  const w = JSON.stringify(want);
  if (g !== w) throw new Error(`${what}: got ${g}, want ${w}`);
}
function throwsWith(fn, text) {
  try {
    fn();
  } catch (err) {
    if (!err.message.includes(text)) throw new Error(`error "${err.message}" does not mention "${text}"`);
    return;
  }
  throw new Error(`no error (expected one mentioning "${text}")`);
}

const LAYOUT = `{
    "grid":  """XXPXX
                O  2O
                X1  X
                XDXSX""",
    "start_all_orders" : [{ "ingredients" : ["onion", "onion", "onion"]}],
    "rew_shaping_params": None
}`;
const state = (t) => ({
  players: [{ position: [1, 2], orientation: [0, -1], held_object: null }],
  objects: [], bonus_orders: [], all_orders: [{ ingredients: ['onion', 'onion', 'onion'] }], timestep: t,
});
// A log of 7 steps keeping a state every 3 steps: after steps 2 and 5, and the last (6).
function makeLog(cutOff) {
  const lines = [{ type: 'header', format: 'coach-session-log', version: 1, layout: { name: 'cramped_room', source: LAYOUT, grid: ['XXPXX', 'O  2O', 'X1  X', 'XDXSX'] },
    agents: ['human', 'stay'], horizon: 7, state_every: 3, start_state: state(0), meta: {} }];
  for (let t = 0; t < 7; t++) {
    const rec = { type: 'step', t, joint_action: [t === 1 ? 'interact' : [0, -1], [0, 0]],
      sparse_r_by_agent: [t === 4 ? 20 : 0, 0], shaped_r_by_agent: [0, 0], events_by_agent: [t === 1 ? ['onion_pickup'] : [], []] };
    if ((t + 1) % 3 === 0 || t === 6) rec.state = state(t + 1);
    lines.push(rec);
  }
  lines.splice(3, 0, { type: 'note', t: 2, kind: 'disconnect', message: 'client closed' });
  lines.push({ type: 'end', steps: 7, reason: 'horizon', sparse_total: 20 });
  const text = lines.map((l) => JSON.stringify(l)).join('\n');
  return cutOff ? text + '\n{"type":"no' : text + '\n';
}

check('parseGrid reads cells and start cells', () => {
  const g = parseGrid(['XXPXX', 'O  2O', 'X1  X', 'XDXSX']);
  eq([g.width, g.height], [5, 4], 'size');
  eq(g.starts, [[1, 2], [3, 1]], 'starts');
  eq([g.cells[2][1], g.cells[0][2], g.cells[3][3]], [' ', 'P', 'S'], 'cells');
});
check('parseGrid names the bad row', () => {
  throwsWith(() => parseGrid(['XXX', 'X X', 'XX']), 'row 2');
  throwsWith(() => parseGrid(['XXX', 'XqX', 'XXX']), "'q'");
});
check('parseSessionLog names a header without the terrain', () => {
  const [head, ...rest] = makeLog(false).split('\n');
  const h = JSON.parse(head);
  delete h.layout.grid;
  throwsWith(() => parseSessionLog([JSON.stringify(h), ...rest].join('\n')), 'layout.grid');
});
check('parseSessionLog: frames, scores and the nearest recorded state', () => {
  const log = parseSessionLog(makeLog(false));
  eq(log.frames.length, 8, 'frames = start + 7 steps');
  eq(log.frames.map((f) => f.shown), [0, 0, 3, 3, 3, 6, 6, 7], 'nearest recorded frame');
  eq(log.frames.map((f) => f.score), [0, 0, 0, 0, 0, 20, 20, 20], 'running score');
  eq([log.stateEvery, log.end.reason, log.warnings.length], [3, 'horizon', 0], 'header and end');
});
check('parseSessionLog skips a cut-off last line and rejects a bad middle one', () => {
  const log = parseSessionLog(makeLog(true));
  eq(log.warnings.length, 1, 'one warning');
  const lines = makeLog(false).split('\n');
  lines[3] = '{oops';
  throwsWith(() => parseSessionLog(lines.join('\n')), 'line 4');
  throwsWith(() => parseSessionLog(makeLog(false).split('\n').slice(1).join('\n')), 'no header');
});
check('rewardValue reads the log\'s non-finite strings', () => {
  // JSON.stringify turns infinities into null, so compare these by String().
  eq([20, 'inf', '-inf', 'nan', 2.5].map((x) => String(rewardValue(x))), ['20', 'Infinity', '-Infinity', 'NaN', '2.5'], 'values');
});
check('describeActions and describeEvents', () => {
  const log = parseSessionLog(makeLog(false));
  eq(describeActions(log.frames[2].step), 'P1 interact   P2 stay', 'actions');
  eq(describeEvents(log.frames[2].step), 'P1 onion_pickup', 'events');
  eq(describeEvents(log.frames[1].step), '–', 'no events');
  eq(describeNotes(log.frames[2].notes), 'disconnect (client closed)', 'notes at their frame');
  eq(describeNotes(log.frames[3].notes), '–', 'no notes');
});
check('orderLabels counts ingredients and marks bonus orders', () => {
  const s = { all_orders: [{ ingredients: ['onion', 'onion', 'tomato'] }, { ingredients: ['onion'] }],
    bonus_orders: [{ ingredients: ['onion'] }] };
  eq(orderLabels(s), [{ text: '2 onion + 1 tomato', bonus: false }, { text: '1 onion', bonus: true }], 'labels');
  eq(orderLabels({ all_orders: [], bonus_orders: [] }), [{ text: 'any soup', bonus: false }], 'empty = any');
});

check('chefLabels names people and robots by seat, for any number of chefs', () => {
  eq(chefLabels(2, 0, [0]), ['YOU', 'ROBOT'], 'one person, one robot');
  eq(chefLabels(2, 1, [0, 1]), ['PARTNER', 'YOU'], 'two people');
  eq(chefLabels(3, 0, [0, 2]), ['YOU', 'ROBOT 2', 'PARTNER 3'], 'three chefs are numbered');
  eq(chefLabels(2, 0, [0, 1], { youText: 'WATCHED', partner: 'HUMAN' }), ['WATCHED', 'HUMAN'], 'the admin view');
  eq(chefLabels(2, null, []), ['ROBOT', 'ROBOT'], 'no one watched');
  eq(peopleOfAgents(['human', 'greedy', 'human']), [0, 2], 'people of a log header');
});
check('the spoken kitchen names a partner as a partner and counts to the recipe size', () => {
  const state = { players: [{ position: [1, 1], orientation: [0, -1], held_object: null },
    { position: [2, 1], orientation: [1, 0], held_object: { name: 'onion' } }],
  objects: [{ name: 'soup', position: [2, 0], _ingredients: [{ name: 'onion' }], is_ready: false, is_cooking: false }] };
  const withPartner = describeKitchen(state, 0, 0, '1:00', [0, 1], 5);
  if (!withPartner.includes('Your partner (P2) is at column 3')) throw new Error(withPartner);
  if (!withPartner.includes('1 of 5 ingredients')) throw new Error(withPartner);
  if (withPartner.includes('robot')) throw new Error(withPartner);
  const withRobot = describeKitchen(state, 0, 0, '1:00', [0], 3);
  if (!withRobot.includes('The robot (P2) is at')) throw new Error(withRobot);
  eq(chefName(1, null, [1]), 'The person playing P2', 'an observer');
});
check('recipeSize comes from the layout, else 3', () => {
  eq(recipeSize({ max_ingredients: 4 }), 4, 'welcome layout');
  eq(recipeSize({}), 3, 'absent');
  eq(recipeSize(undefined), 3, 'no layout');
  eq(recipeSizeOfSource('{"grid": """X""", "max_num_ingredients": 2}'), 2, 'layout file text');
  eq(recipeSizeOfSource('{"grid": """X"""}'), 3, 'layout file without it');
});

const failed = results.filter((r) => !r.ok);
window.selfcheck = { passed: results.length - failed.length, failed: failed.length, failures: failed };
document.getElementById('out').textContent = results
  .map((r) => `${r.ok ? 'ok  ' : 'FAIL'} ${r.name}${r.ok ? '' : `: ${r.why}`}`)
  .join('\n') + `\n\n${results.length - failed.length} passed, ${failed.length} failed`;
