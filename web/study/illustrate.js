// illustrate.js: the pictures of the instructions, drawn by the game's own renderer (../render.js)
// so they look exactly like the game: the chef, the onion crate, the pot filling and cooking, the
// dish, the serving counter, and the two training jobs side by side. Each picture is a tiny kitchen
// (rows as in a layout file, `1`/`2` where the chefs stand) and a state in the server's form.
//
// The renderer is imported lazily: if it cannot be loaded, the instructions keep their text.

const CELL = 56;
const onion = (x, y) => ({ name: 'onion', position: [x, y] });
const soup = (x, y, n, extra = {}) => ({
  name: 'soup',
  position: [x, y],
  _ingredients: Array.from({ length: n }, () => onion(x, y)),
  cooking_tick: -1,
  cook_time: 20,
  is_cooking: false,
  is_ready: false,
  is_idle: true,
  ...extra,
});
const chef = (x, y, held, orientation = [0, -1]) => ({
  position: [x, y],
  orientation,
  held_object: held ? { ...held, position: [x, y] } : null,
});
const ready = { is_ready: true, is_idle: false, cooking_tick: 20 };

/** The pictures: caption, grid rows, and a state for animation frame `t` (one per 150 ms). */
const PICTURES = [
  {
    caption: 'This is you: walk up to the onion crate and press Space to take an onion.',
    rows: ['XOX', '   '],
    labels: ['YOU'],
    state: (t) => ({ players: [chef(1, 1, t % 12 < 6 ? null : onion())] }),
  },
  {
    caption: 'Face a pot and press Space to drop the onion in. A soup needs 3 onions.',
    rows: ['XPX', '   '],
    labels: ['YOU'],
    state: (t) => {
      const n = Math.floor(t / 5) % 4;
      return { players: [chef(1, 1, n < 3 ? onion() : null)], objects: n ? [soup(1, 0, n)] : [] };
    },
  },
  {
    caption: 'Press Space at a full pot to start it. The ring shows the cooking; green means ready.',
    rows: ['XPX', '   '],
    labels: ['YOU'],
    state: (t) => {
      const tick = t % 28;
      const cooking = tick < 20 ? { is_cooking: true, is_idle: false, cooking_tick: tick } : ready;
      return { players: [chef(1, 1, null)], objects: [soup(1, 0, 3, cooking)] };
    },
  },
  {
    caption: 'Take a dish from the dish rack, face the ready pot and press Space to fill it.',
    rows: ['DPX', '   '],
    labels: ['YOU'],
    state: (t) => {
      const full = t % 12 >= 6;
      return {
        players: [chef(1, 1, full ? soup(0, 0, 3, ready) : { name: 'dish' })],
        objects: full ? [] : [soup(1, 0, 3, ready)],
      };
    },
  },
  {
    caption: 'Bring the soup to the serving counter and press Space: the team scores.',
    rows: ['XSX', '   '],
    labels: ['YOU'],
    state: (t) => ({ players: [chef(1, 1, t % 12 < 8 ? soup(0, 0, 3, ready) : null)] }),
  },
  {
    caption: 'In training, the robot gives you one of two jobs and does the other: bringing onions to the pots (left), or serving the soups (right).',
    rows: ['OXPXXS', '      '],
    labels: ['ONIONS', 'SOUPS'],
    state: (t) => {
      const step = t % 16;
      return {
        players: [
          chef(step < 8 ? 0 : 2, 1, step < 8 ? null : onion()),
          chef(step < 8 ? 4 : 5, 1, soup(0, 0, 3, ready)),
        ],
        objects: [soup(2, 0, 2)],
      };
    },
  },
];

/** Draws the pictures into `box` (and animates them while shown); returns a stop function. */
export async function illustrate(box) {
  let render;
  try {
    render = await import('../render.js');
  } catch (e) {
    console.warn(`instructions pictures: ${e}`);
    return () => {};
  }
  const frames = [];
  box.replaceChildren();
  for (const p of PICTURES) {
    const figure = document.createElement('figure');
    const canvas = document.createElement('canvas');
    canvas.setAttribute('role', 'img');
    canvas.setAttribute('aria-label', p.caption);
    const caption = Object.assign(document.createElement('figcaption'), { textContent: p.caption });
    figure.append(canvas, caption);
    box.append(figure);
    try {
      const grid = render.parseGrid(p.rows);
      const ctx = render.sizeCanvas(canvas, grid, CELL);
      frames.push({ p, grid, ctx });
    } catch (e) {
      console.warn(`instructions picture: ${e}`);
      figure.remove();
    }
  }
  let t = 0;
  const draw = () => {
    for (const { p, grid, ctx } of frames) {
      const state = { objects: [], bonus_orders: [], all_orders: [], ...p.state(t) };
      render.drawKitchen(ctx, grid, state, { cell: CELL, you: 0, labels: p.labels });
    }
    t += 1;
  };
  draw();
  // Still pictures for those who ask the system for less motion.
  if (window.matchMedia('(prefers-reduced-motion: reduce)').matches) return () => {};
  const timer = setInterval(draw, 150);
  return () => clearInterval(timer);
}
