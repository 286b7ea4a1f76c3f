// render.js: draws one kitchen state on a canvas. Used by the play page and the replay viewer.
//
// Everything is drawn with canvas primitives (no sprites). The state is the reference's `to_dict`
// form (kitchen-rules.md 3.1); the terrain comes from the layout grid (rows of `X O T P D S`,
// space and digits). Drawing is a pure function of (grid, state, options), so the replay viewer
// and the live client show the same picture for the same state.

/** Colours of the kitchen. The end-to-end test reads pixels and compares against these. */
export const PALETTE = {
  background: '#2b2622',
  floor: '#efe4cc',
  floorLine: '#ddcfb2',
  counter: '#c29064', // the worktop, seen at the centre of an empty counter cell
  counterEdge: '#8a5d3b',
  crate: '#6e4a2e',
  potBody: '#43474d',
  potRim: '#6b7078',
  serve: '#2f6f5e',
  serveStripe: '#4fa88c',
  onion: '#e3b345',
  onionLine: '#9c7420',
  tomato: '#e0452f',
  tomatoLine: '#8f2114',
  tomatoLeaf: '#3f8f3a',
  dish: '#fbfbf8',
  dishLine: '#9aa0a6',
  ringTrack: 'rgba(40,30,20,0.55)',
  cooking: '#f39c32',
  ready: '#35c759',
  you: '#ffd400',
  text: '#1d1b19',
};

/** Chef colours by player index: blue, orange, green, purple, then repeats. */
export const PLAYER_COLORS = ['#2f74d0', '#e8742c', '#3a9b4f', '#8c52c7', '#c63f6b', '#1f9aa5'];

const STATIONS = new Set(['X', 'O', 'T', 'P', 'D', 'S']);

/**
 * Parses grid rows into `{width, height, cells, starts}`. Digits are start cells (floor).
 * Throws an Error naming the row when the grid is not rectangular or has an unknown character.
 */
export function parseGrid(rows) {
  if (!Array.isArray(rows) || rows.length === 0) throw new Error('layout grid: expected a non-empty list of rows');
  const width = rows[0].length;
  const cells = [];
  const starts = [];
  rows.forEach((row, y) => {
    if (row.length !== width) throw new Error(`layout grid row ${y}: length ${row.length}, expected ${width}`);
    const line = [];
    for (let x = 0; x < row.length; x++) {
      const ch = row[x];
      if (/[1-9]/.test(ch)) {
        starts[Number(ch) - 1] = [x, y];
        line.push(' ');
      } else if (ch === ' ' || STATIONS.has(ch)) {
        line.push(ch);
      } else {
        throw new Error(`layout grid row ${y}, column ${x}: unknown cell '${ch}'`);
      }
    }
    cells.push(line);
  });
  return { width, height: rows.length, cells, starts };
}

/** The cell size in CSS pixels that fits a grid into `maxW` x `maxH`, between 24 and 110. */
export function cellSizeFor(grid, maxW, maxH) {
  const c = Math.floor(Math.min(maxW / grid.width, maxH / grid.height));
  return Math.max(24, Math.min(110, c));
}

/** Sizes the canvas for a grid at `cell` CSS pixels per cell, sharp on high-DPI screens. */
export function sizeCanvas(canvas, grid, cell) {
  const dpr = window.devicePixelRatio || 1;
  canvas.style.width = `${grid.width * cell}px`;
  canvas.style.height = `${grid.height * cell}px`;
  canvas.width = Math.round(grid.width * cell * dpr);
  canvas.height = Math.round(grid.height * cell * dpr);
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return ctx;
}

/**
 * Draws the kitchen: terrain, then loose objects (pots with soups, items on counters), then chefs.
 * `opts`: `cell` (CSS px), `you` (player index or null), `labels` (per-player tag text).
 */
export function drawKitchen(ctx, grid, state, opts = {}) {
  const c = opts.cell || 64;
  ctx.save();
  ctx.fillStyle = PALETTE.background;
  ctx.fillRect(0, 0, grid.width * c, grid.height * c);
  for (let y = 0; y < grid.height; y++) {
    for (let x = 0; x < grid.width; x++) drawTerrain(ctx, grid.cells[y][x], x * c, y * c, c);
  }
  const objects = (state && state.objects) || [];
  for (const obj of objects) {
    const [x, y] = obj.position;
    const kind = grid.cells[y] && grid.cells[y][x];
    if (obj.name === 'soup' && kind === 'P') drawPotSoup(ctx, obj, x * c, y * c, c, opts.recipeSize || 3);
    else drawItem(ctx, obj, (x + 0.5) * c, (y + 0.5) * c, c * 0.62);
  }
  const players = (state && state.players) || [];
  players.forEach((p, i) => drawChef(ctx, p, i, c, opts));
  ctx.restore();
}

// ---- terrain ------------------------------------------------------------------------------

function drawTerrain(ctx, kind, px, py, c) {
  if (kind === ' ') {
    ctx.fillStyle = PALETTE.floor;
    ctx.fillRect(px, py, c, c);
    ctx.strokeStyle = PALETTE.floorLine;
    ctx.lineWidth = 1;
    ctx.strokeRect(px + 0.5, py + 0.5, c - 1, c - 1);
    return;
  }
  if (kind === 'S') return drawServe(ctx, px, py, c);
  drawCounter(ctx, px, py, c);
  if (kind === 'O') drawCrate(ctx, px, py, c, 'onion');
  else if (kind === 'T') drawCrate(ctx, px, py, c, 'tomato');
  else if (kind === 'D') drawDishStack(ctx, px, py, c);
  else if (kind === 'P') drawPot(ctx, px, py, c);
}

function drawCounter(ctx, px, py, c) {
  ctx.fillStyle = PALETTE.counterEdge;
  ctx.fillRect(px, py, c, c);
  const m = Math.max(2, c * 0.06);
  ctx.fillStyle = PALETTE.counter;
  roundRect(ctx, px + m, py + m, c - 2 * m, c - 2 * m, c * 0.08);
  ctx.fill();
}

function drawCrate(ctx, px, py, c, item) {
  const m = c * 0.14;
  ctx.fillStyle = PALETTE.crate;
  roundRect(ctx, px + m, py + m, c - 2 * m, c - 2 * m, c * 0.06);
  ctx.fill();
  const r = c * 0.13;
  const spots = [[0.36, 0.38], [0.64, 0.38], [0.36, 0.64], [0.64, 0.64], [0.5, 0.51]];
  for (const [fx, fy] of spots) drawIngredient(ctx, item, px + fx * c, py + fy * c, r);
}

function drawDishStack(ctx, px, py, c) {
  for (let k = 2; k >= 0; k--) drawDish(ctx, px + c * 0.5, py + c * (0.5 + k * 0.06), c * 0.3);
}

function drawPot(ctx, px, py, c) {
  const cx = px + c / 2;
  const cy = py + c / 2;
  ctx.fillStyle = PALETTE.potBody;
  ctx.fillRect(cx - c * 0.44, cy - c * 0.06, c * 0.88, c * 0.12); // handles
  circle(ctx, cx, cy, c * 0.36, PALETTE.potRim);
  circle(ctx, cx, cy, c * 0.3, PALETTE.potBody);
}

function drawServe(ctx, px, py, c) {
  ctx.fillStyle = PALETTE.serve;
  ctx.fillRect(px, py, c, c);
  ctx.strokeStyle = PALETTE.serveStripe;
  ctx.lineWidth = Math.max(2, c * 0.05);
  ctx.strokeRect(px + c * 0.1, py + c * 0.1, c * 0.8, c * 0.8);
  ctx.fillStyle = '#ffffff';
  ctx.font = `bold ${Math.round(c * 0.17)}px system-ui, sans-serif`;
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.fillText('SERVE', px + c / 2, py + c * 0.32);
  // A plate with an arrow into it: "bring the soup here".
  ctx.beginPath();
  ctx.moveTo(px + c * 0.36, py + c * 0.56);
  ctx.lineTo(px + c * 0.64, py + c * 0.56);
  ctx.lineTo(px + c * 0.5, py + c * 0.76);
  ctx.closePath();
  ctx.fillStyle = PALETTE.serveStripe;
  ctx.fill();
}

// ---- objects ------------------------------------------------------------------------------

/** Draws an onion, tomato, dish or soup-on-a-dish centred at (cx, cy), about `size` wide. */
export function drawItem(ctx, obj, cx, cy, size) {
  if (obj.name === 'onion' || obj.name === 'tomato') drawIngredient(ctx, obj.name, cx, cy, size * 0.32);
  else if (obj.name === 'dish') drawDish(ctx, cx, cy, size * 0.46);
  else if (obj.name === 'soup') {
    drawDish(ctx, cx, cy, size * 0.46);
    circle(ctx, cx, cy, size * 0.32, soupColor(obj));
    drawIngredientDots(ctx, obj, cx, cy, size * 0.1);
  } else {
    circle(ctx, cx, cy, size * 0.3, '#999');
  }
}

function drawIngredient(ctx, name, cx, cy, r) {
  if (name === 'tomato') {
    circle(ctx, cx, cy, r, PALETTE.tomato, PALETTE.tomatoLine);
    ctx.fillStyle = PALETTE.tomatoLeaf;
    for (let k = 0; k < 5; k++) {
      const a = (k / 5) * Math.PI * 2 - Math.PI / 2;
      ctx.beginPath();
      ctx.ellipse(cx + Math.cos(a) * r * 0.3, cy + Math.sin(a) * r * 0.3, r * 0.32, r * 0.12, a, 0, Math.PI * 2);
      ctx.fill();
    }
  } else {
    circle(ctx, cx, cy, r, PALETTE.onion, PALETTE.onionLine);
    ctx.strokeStyle = PALETTE.onionLine;
    ctx.lineWidth = Math.max(1, r * 0.12);
    ctx.beginPath();
    ctx.ellipse(cx, cy, r * 0.45, r * 0.92, 0, 0, Math.PI * 2);
    ctx.stroke();
  }
}

function drawDish(ctx, cx, cy, r) {
  circle(ctx, cx, cy, r, PALETTE.dish, PALETTE.dishLine);
  ctx.strokeStyle = PALETTE.dishLine;
  ctx.lineWidth = Math.max(1, r * 0.06);
  ctx.beginPath();
  ctx.arc(cx, cy, r * 0.7, 0, Math.PI * 2);
  ctx.stroke();
}

function ingredientsOf(soup) {
  return (soup._ingredients || soup.ingredients || []).map((i) => (typeof i === 'string' ? i : i.name));
}

function soupColor(soup) {
  const ing = ingredientsOf(soup);
  const t = ing.length ? ing.filter((n) => n === 'tomato').length / ing.length : 0;
  // Blend onion-soup gold towards tomato-soup red by the tomato share.
  const lerp = (a, b) => Math.round(a + (b - a) * t);
  return `rgb(${lerp(232, 214)},${lerp(176, 64)},${lerp(74, 43)})`;
}

function drawIngredientDots(ctx, soup, cx, cy, r) {
  const ing = ingredientsOf(soup);
  ing.forEach((name, k) => {
    const a = (k / Math.max(ing.length, 1)) * Math.PI * 2 - Math.PI / 2;
    const d = ing.length === 1 ? 0 : r * 1.5;
    drawIngredient(ctx, name, cx + Math.cos(a) * d, cy + Math.sin(a) * d, r);
  });
}

/** A soup in a pot: its ingredients, a progress ring while cooking, a green ring and tick when ready. */
function drawPotSoup(ctx, soup, px, py, c, recipe) {
  const cx = px + c / 2;
  const cy = py + c / 2;
  const ing = ingredientsOf(soup);
  const tick = soup._cooking_tick ?? soup.cooking_tick ?? -1;
  const cookTime = soup.cook_time ?? -1;
  const idle = soup.is_idle ?? tick < 0;
  const ready = soup.is_ready ?? (!idle && tick >= cookTime);
  if (!idle) circle(ctx, cx, cy, c * 0.27, soupColor(soup));
  drawIngredientDots(ctx, soup, cx, cy, c * 0.11);
  // The ring sits on the worktop around the pot, on a dark track so the orange arc reads at a glance.
  const ringR = c * 0.42;
  const lw = Math.max(3, c * 0.08);
  const bx = px + c * 0.8;
  const by = py + c * 0.8;
  const br = c * 0.16;
  if (ready) {
    ring(ctx, cx, cy, ringR, lw, 1, PALETTE.ready);
    badge(ctx, bx, by, br, PALETTE.ready, '✓', c);
  } else if (!idle) {
    const frac = cookTime > 0 ? Math.min(1, tick / cookTime) : 0;
    ring(ctx, cx, cy, ringR, lw, 1, PALETTE.ringTrack);
    ring(ctx, cx, cy, ringR, lw, frac, PALETTE.cooking);
    badge(ctx, bx, by, br, PALETTE.cooking, String(Math.max(0, cookTime - tick)), c);
  } else {
    badge(ctx, bx, by, br, '#5b6068', `${ing.length}/${recipe}`, c);
  }
}

// ---- chefs --------------------------------------------------------------------------------

function drawChef(ctx, p, index, c, opts) {
  const [x, y] = p.position;
  const [dx, dy] = p.orientation || [0, 1];
  const cx = (x + 0.5) * c;
  const cy = (y + 0.5) * c;
  const color = PLAYER_COLORS[index % PLAYER_COLORS.length];
  const isYou = opts.you === index;
  if (isYou) {
    ctx.save();
    ctx.setLineDash([c * 0.08, c * 0.06]);
    ring(ctx, cx, cy, c * 0.44, Math.max(2, c * 0.045), 1, PALETTE.you);
    ctx.restore();
  }
  // Hands reach towards the facing side; the held item sits between them.
  const side = [-dy, dx];
  for (const s of [-1, 1]) {
    circle(ctx, cx + dx * c * 0.24 + side[0] * s * c * 0.18, cy + dy * c * 0.24 + side[1] * s * c * 0.18, c * 0.075, '#f2c9a0', shade(color));
  }
  circle(ctx, cx, cy, c * 0.28, color, shade(color));
  // Nose wedge on the body rim: which way the chef faces, readable even without a held item.
  ctx.beginPath();
  ctx.moveTo(cx + dx * c * 0.36, cy + dy * c * 0.36);
  ctx.lineTo(cx + dx * c * 0.2 + side[0] * c * 0.1, cy + dy * c * 0.2 + side[1] * c * 0.1);
  ctx.lineTo(cx + dx * c * 0.2 - side[0] * c * 0.1, cy + dy * c * 0.2 - side[1] * c * 0.1);
  ctx.closePath();
  ctx.fillStyle = shade(color);
  ctx.fill();
  // Chef's hat seen from above, set back from the facing side.
  const hx = cx - dx * c * 0.04;
  const hy = cy - dy * c * 0.04;
  for (let k = 0; k < 5; k++) {
    const a = (k / 5) * Math.PI * 2;
    circle(ctx, hx + Math.cos(a) * c * 0.09, hy + Math.sin(a) * c * 0.09, c * 0.085, '#ffffff', '#cfcfcf');
  }
  circle(ctx, hx, hy, c * 0.1, '#ffffff');
  if (p.held_object) drawItem(ctx, p.held_object, cx + dx * c * 0.3, cy + dy * c * 0.3, c * 0.48);
  const label = (opts.labels && opts.labels[index]) || `P${index + 1}`;
  // The name tag goes on the side away from the facing, so it never hides the held item.
  const top = dy < 0 ? (y + 1) * c - c * 0.22 : y * c + c * 0.02;
  tag(ctx, cx, top, label, isYou ? PALETTE.you : color, isYou ? PALETTE.text : '#fff', c);
}

function tag(ctx, cx, top, text, bg, fg, c) {
  const fs = Math.max(9, Math.round(c * 0.15));
  ctx.font = `bold ${fs}px system-ui, sans-serif`;
  const w = ctx.measureText(text).width + fs * 0.8;
  const h = fs * 1.3;
  ctx.fillStyle = bg;
  roundRect(ctx, cx - w / 2, top, w, h, h / 2);
  ctx.fill();
  ctx.fillStyle = fg;
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.fillText(text, cx, top + h / 2 + 0.5);
}

// ---- primitives ---------------------------------------------------------------------------

function circle(ctx, x, y, r, fill, stroke) {
  ctx.beginPath();
  ctx.arc(x, y, r, 0, Math.PI * 2);
  ctx.fillStyle = fill;
  ctx.fill();
  if (stroke) {
    ctx.strokeStyle = stroke;
    ctx.lineWidth = Math.max(1, r * 0.1);
    ctx.stroke();
  }
}

function ring(ctx, x, y, r, width, frac, color) {
  if (frac <= 0) return;
  ctx.beginPath();
  ctx.arc(x, y, r, -Math.PI / 2, -Math.PI / 2 + frac * Math.PI * 2);
  ctx.strokeStyle = color;
  ctx.lineWidth = width;
  ctx.lineCap = 'round';
  ctx.stroke();
  ctx.lineCap = 'butt';
}

function badge(ctx, x, y, r, color, text, c) {
  circle(ctx, x, y, r, color, '#ffffff');
  ctx.fillStyle = '#ffffff';
  ctx.font = `bold ${Math.round(c * (text.length > 2 ? 0.12 : 0.16))}px system-ui, sans-serif`;
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.fillText(text, x, y + 0.5);
}

function roundRect(ctx, x, y, w, h, r) {
  ctx.beginPath();
  ctx.moveTo(x + r, y);
  ctx.arcTo(x + w, y, x + w, y + h, r);
  ctx.arcTo(x + w, y + h, x, y + h, r);
  ctx.arcTo(x, y + h, x, y, r);
  ctx.arcTo(x, y, x + w, y, r);
  ctx.closePath();
}

/** A darker version of a `#rrggbb` colour, for outlines. */
function shade(hex) {
  const n = parseInt(hex.slice(1), 16);
  const f = (v) => Math.round(v * 0.6);
  return `rgb(${f(n >> 16)},${f((n >> 8) & 255)},${f(n & 255)})`;
}

/** The state's orders as short labels, e.g. `{text: "3 onion", bonus: false}`; all_orders=[] means any soup. */
export function orderLabels(state) {
  const bonus = new Set(((state && state.bonus_orders) || []).map((o) => o.ingredients.join(',')));
  const all = (state && state.all_orders) || [];
  if (all.length === 0) return [{ text: 'any soup', bonus: false }];
  return all.map((o) => {
    const counts = {};
    for (const i of o.ingredients) counts[i] = (counts[i] || 0) + 1;
    const text = Object.entries(counts).map(([name, n]) => `${n} ${name}`).join(' + ');
    return { text, bonus: bonus.has(o.ingredients.join(',')) };
  });
}

/** Fills an element with one `.order` chip per order (bonus orders outlined). */
export function showOrders(el, state) {
  el.replaceChildren(...orderLabels(state).map(({ text, bonus }) => {
    const chip = document.createElement('span');
    chip.className = bonus ? 'order bonus' : 'order';
    chip.textContent = text;
    chip.title = bonus ? 'bonus order' : 'order';
    return chip;
  }));
}
