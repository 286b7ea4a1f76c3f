// sessionlog.js: reads a session log (docs/session-log.md: JSON lines of header, step, note, end)
// into frames for the replay viewer. Pure: no DOM, no drawing, no simulation.
//
// Frame 0 is the header's start state; frame i (1..N) is the moment after step record t = i-1.
// A step record carries its state only every `state_every` steps, so each frame also names the
// nearest frame that has a recorded state; the viewer shows that one and says so.

import { parseGrid } from './render.js';

/**
 * Parses the text of a `.jsonl` log. Throws an Error naming the line when a line is not JSON or the
 * header is missing. A cut-off last line (a game still being written) is skipped, and reported in
 * `warnings`.
 */
export function parseSessionLog(text) {
  const lines = text.split('\n');
  const warnings = [];
  let header = null;
  let end = null;
  const steps = [];
  const notes = [];
  lines.forEach((line, i) => {
    if (line.trim() === '') return;
    let rec;
    try {
      rec = JSON.parse(line);
    } catch (err) {
      const last = lines.slice(i + 1).every((l) => l.trim() === '');
      if (last) {
        warnings.push(`line ${i + 1} is cut off (the game may still be running); ignored`);
        return;
      }
      throw new Error(`line ${i + 1}: not JSON (${err.message})`);
    }
    if (rec.type === 'header') header = rec;
    else if (rec.type === 'step') steps.push(rec);
    else if (rec.type === 'note') notes.push(rec);
    else if (rec.type === 'end') end = rec;
    else warnings.push(`line ${i + 1}: unknown record type ${JSON.stringify(rec.type)}; ignored`);
  });
  if (!header) throw new Error('line 1: no header record (is this a coach session log?)');
  // The writer puts the parsed terrain in the header (docs/session-log.md), so no layout parser lives here.
  if (!Array.isArray(header.layout?.grid)) {
    throw new Error('header: no layout.grid (a log written before coach recorded the terrain; `coach replay` still verifies it)');
  }
  const grid = parseGrid(header.layout.grid);

  const frames = [{ t: null, state: header.start_state ?? null, step: null }];
  for (const s of steps) frames.push({ t: s.t, state: s.state ?? null, step: s });
  // A note's `t` is the number of steps completed when it was written: the frame it belongs to.
  for (const f of frames) f.notes = [];
  for (const n of notes) if (frames[n.t]) frames[n.t].notes.push(n);
  const recorded = [];
  frames.forEach((f, i) => { if (f.state) recorded.push(i); });
  if (recorded.length === 0) throw new Error('the log holds no state at all (no start_state, no step states)');

  // Running score: the sum of sparse rewards up to and including each frame's step.
  let score = 0;
  for (const f of frames) {
    if (f.step) score += (f.step.sparse_r_by_agent || []).reduce((a, b) => a + rewardValue(b), 0);
    f.score = score;
  }
  // Nearest recorded frame per frame (ties go to the earlier one), in one sweep over `recorded`.
  let k = 0;
  frames.forEach((f, i) => {
    while (k + 1 < recorded.length && Math.abs(recorded[k + 1] - i) < Math.abs(recorded[k] - i)) k += 1;
    f.shown = recorded[k];
  });
  return { header, grid, frames, notes, end, warnings, stateEvery: header.state_every || 1 };
}

/** A reward as a number: the log writes non-finite ones as the strings "inf", "-inf", "nan". */
export function rewardValue(x) {
  if (typeof x === 'number') return x;
  return { inf: Infinity, '-inf': -Infinity }[x] ?? NaN;
}

/** The joint action of a step record as short text, e.g. `P1 ↑  P2 interact`. */
export function describeActions(step) {
  if (!step) return '–';
  const arrow = (a) => {
    if (a === 'interact') return 'interact';
    const [dx, dy] = a;
    return { '0,-1': '↑', '0,1': '↓', '1,0': '→', '-1,0': '←', '0,0': 'stay' }[`${dx},${dy}`] || JSON.stringify(a);
  };
  return step.joint_action.map((a, i) => `P${i + 1} ${arrow(a)}`).join('   ');
}

/** The events of a step record as short text, e.g. `P1 onion_pickup`. */
export function describeEvents(step) {
  if (!step) return '–';
  const parts = [];
  (step.events_by_agent || []).forEach((names, i) => names.forEach((n) => parts.push(`P${i + 1} ${n}`)));
  return parts.length ? parts.join(', ') : '–';
}

/** The notes of a frame as short text, e.g. `disconnect (client closed), pause`. */
export function describeNotes(notes) {
  if (!notes || notes.length === 0) return '–';
  return notes.map((n) => (n.message ? `${n.kind} (${n.message})` : n.kind)).join(', ');
}
