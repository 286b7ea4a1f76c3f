//! RGB pictures of a state for gymnasium's `render_mode="rgb_array"`, drawn like the web client's
//! canvas (`web/render.js`: the same palette, shapes and proportions, without the text labels), so a
//! frame from Python looks like the play page and the replay viewer.

use kitchen::{Direction, Item, Kitchen, Pos, PotStatus, Soup, State, Tile};

type Rgb = [u8; 3];

/// `web/render.js`'s `PALETTE` and `PLAYER_COLORS`.
mod palette {
    use super::Rgb;
    pub const BACKGROUND: Rgb = [0x2b, 0x26, 0x22];
    pub const FLOOR: Rgb = [0xef, 0xe4, 0xcc];
    pub const FLOOR_LINE: Rgb = [0xdd, 0xcf, 0xb2];
    pub const COUNTER: Rgb = [0xc2, 0x90, 0x64];
    pub const COUNTER_EDGE: Rgb = [0x8a, 0x5d, 0x3b];
    pub const CRATE: Rgb = [0x6e, 0x4a, 0x2e];
    pub const POT_BODY: Rgb = [0x43, 0x47, 0x4d];
    pub const POT_RIM: Rgb = [0x6b, 0x70, 0x78];
    pub const SERVE: Rgb = [0x2f, 0x6f, 0x5e];
    pub const SERVE_STRIPE: Rgb = [0x4f, 0xa8, 0x8c];
    pub const ONION: Rgb = [0xe3, 0xb3, 0x45];
    pub const ONION_LINE: Rgb = [0x9c, 0x74, 0x20];
    pub const TOMATO: Rgb = [0xe0, 0x45, 0x2f];
    pub const TOMATO_LINE: Rgb = [0x8f, 0x21, 0x14];
    pub const DISH: Rgb = [0xfb, 0xfb, 0xf8];
    pub const DISH_LINE: Rgb = [0x9a, 0xa0, 0xa6];
    pub const RING_TRACK: Rgb = [0x6a, 0x5e, 0x52];
    pub const COOKING: Rgb = [0xf3, 0x9c, 0x32];
    pub const READY: Rgb = [0x35, 0xc7, 0x59];
    pub const IDLE_BADGE: Rgb = [0x5b, 0x60, 0x68];
    pub const SKIN: Rgb = [0xf2, 0xc9, 0xa0];
    pub const WHITE: Rgb = [0xff, 0xff, 0xff];
    pub const HAT_LINE: Rgb = [0xcf, 0xcf, 0xcf];
    pub const PLAYERS: [Rgb; 6] = [
        [0x2f, 0x74, 0xd0],
        [0xe8, 0x74, 0x2c],
        [0x3a, 0x9b, 0x4f],
        [0x8c, 0x52, 0xc7],
        [0xc6, 0x3f, 0x6b],
        [0x1f, 0x9a, 0xa5],
    ];
}
use palette as p;

/// A row-major RGB canvas; shapes are filled where a pixel's centre falls inside them.
struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: usize, y: usize, c: Rgb) {
        let i = 3 * (y * self.w + x);
        self.px[i..i + 3].copy_from_slice(&c);
    }

    /// Fills every pixel whose centre `inside` accepts, within the box `[x0, x1) x [y0, y1)`.
    fn fill(&mut self, bx: (f64, f64, f64, f64), c: Rgb, inside: impl Fn(f64, f64) -> bool) {
        let (x0, y0, x1, y1) = bx;
        let xa = x0.floor().max(0.0) as usize;
        let ya = y0.floor().max(0.0) as usize;
        let xb = (x1.ceil().max(0.0) as usize).min(self.w);
        let yb = (y1.ceil().max(0.0) as usize).min(self.h);
        for y in ya..yb {
            for x in xa..xb {
                if inside(x as f64 + 0.5, y as f64 + 0.5) {
                    self.put(x, y, c);
                }
            }
        }
    }

    fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, c: Rgb) {
        self.fill((x, y, x + w, y + h), c, |px, py| {
            px >= x && px < x + w && py >= y && py < y + h
        });
    }

    fn stroke_rect(&mut self, x: f64, y: f64, w: f64, h: f64, lw: f64, c: Rgb) {
        let o = lw / 2.0;
        self.rect(x - o, y - o, w + lw, lw, c);
        self.rect(x - o, y + h - o, w + lw, lw, c);
        self.rect(x - o, y - o, lw, h + lw, c);
        self.rect(x + w - o, y - o, lw, h + lw, c);
    }

    fn circle(&mut self, cx: f64, cy: f64, r: f64, c: Rgb, stroke: Option<Rgb>) {
        self.fill((cx - r, cy - r, cx + r, cy + r), c, |x, y| {
            (x - cx).powi(2) + (y - cy).powi(2) <= r * r
        });
        if let Some(s) = stroke {
            self.ring(cx, cy, r, (r * 0.1).max(1.0), 1.0, s);
        }
    }

    /// An arc of radius `r` and width `lw` from 12 o'clock, clockwise, over `frac` of a turn.
    fn ring(&mut self, cx: f64, cy: f64, r: f64, lw: f64, frac: f64, c: Rgb) {
        if frac <= 0.0 {
            return;
        }
        let (ri, ro) = (r - lw / 2.0, r + lw / 2.0);
        self.fill((cx - ro, cy - ro, cx + ro, cy + ro), c, |x, y| {
            let d2 = (x - cx).powi(2) + (y - cy).powi(2);
            if d2 < ri * ri || d2 > ro * ro {
                return false;
            }
            // Angle clockwise from north, in turns.
            let a = (x - cx).atan2(-(y - cy)) / std::f64::consts::TAU;
            let a = if a < 0.0 { a + 1.0 } else { a };
            a <= frac
        });
    }

    fn triangle(&mut self, a: (f64, f64), b: (f64, f64), c: (f64, f64), col: Rgb) {
        let x0 = a.0.min(b.0).min(c.0);
        let x1 = a.0.max(b.0).max(c.0);
        let y0 = a.1.min(b.1).min(c.1);
        let y1 = a.1.max(b.1).max(c.1);
        let edge = |p: (f64, f64), q: (f64, f64), x: f64, y: f64| {
            (q.0 - p.0) * (y - p.1) - (q.1 - p.1) * (x - p.0)
        };
        self.fill((x0, y0, x1, y1), col, |x, y| {
            let (e1, e2, e3) = (edge(a, b, x, y), edge(b, c, x, y), edge(c, a, x, y));
            (e1 >= 0.0 && e2 >= 0.0 && e3 >= 0.0) || (e1 <= 0.0 && e2 <= 0.0 && e3 <= 0.0)
        });
    }
}

/// A darker version of a colour, for outlines (`shade` in render.js).
fn shade(c: Rgb) -> Rgb {
    c.map(|v| (v as f64 * 0.6).round() as u8)
}

fn ingredient(cv: &mut Canvas, tomato: bool, cx: f64, cy: f64, r: f64) {
    if tomato {
        cv.circle(cx, cy, r, p::TOMATO, Some(p::TOMATO_LINE));
    } else {
        cv.circle(cx, cy, r, p::ONION, Some(p::ONION_LINE));
    }
}

fn dish(cv: &mut Canvas, cx: f64, cy: f64, r: f64) {
    cv.circle(cx, cy, r, p::DISH, Some(p::DISH_LINE));
    cv.ring(cx, cy, r * 0.7, (r * 0.06).max(1.0), 1.0, p::DISH_LINE);
}

/// Onion soup gold blended towards tomato red by the tomato share (`soupColor`).
fn soup_color(s: &Soup) -> Rgb {
    let ing = s.ingredients();
    let t = if ing.is_empty() {
        0.0
    } else {
        ing.iter().filter(|i| i.name() == "tomato").count() as f64 / ing.len() as f64
    };
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    [lerp(232.0, 214.0), lerp(176.0, 64.0), lerp(74.0, 43.0)]
}

fn ingredient_dots(cv: &mut Canvas, s: &Soup, cx: f64, cy: f64, r: f64) {
    let ing = s.ingredients();
    let n = ing.len().max(1) as f64;
    for (k, i) in ing.iter().enumerate() {
        let a = k as f64 / n * std::f64::consts::TAU - std::f64::consts::FRAC_PI_2;
        let d = if ing.len() == 1 { 0.0 } else { r * 1.5 };
        ingredient(
            cv,
            i.name() == "tomato",
            cx + a.cos() * d,
            cy + a.sin() * d,
            r,
        );
    }
}

fn item(cv: &mut Canvas, it: &Item, cx: f64, cy: f64, size: f64) {
    match it {
        Item::Onion => ingredient(cv, false, cx, cy, size * 0.32),
        Item::Tomato => ingredient(cv, true, cx, cy, size * 0.32),
        Item::Dish => dish(cv, cx, cy, size * 0.46),
        Item::Soup(s) => {
            dish(cv, cx, cy, size * 0.46);
            cv.circle(cx, cy, size * 0.32, soup_color(s), None);
            ingredient_dots(cv, s, cx, cy, size * 0.1);
        }
    }
}

fn terrain(cv: &mut Canvas, t: Tile, px: f64, py: f64, c: f64) {
    match t {
        Tile::Floor => {
            cv.rect(px, py, c, c, p::FLOOR);
            cv.stroke_rect(px + 0.5, py + 0.5, c - 1.0, c - 1.0, 1.0, p::FLOOR_LINE);
        }
        Tile::Serving => {
            cv.rect(px, py, c, c, p::SERVE);
            let lw = (c * 0.05).max(2.0);
            cv.stroke_rect(
                px + c * 0.1,
                py + c * 0.1,
                c * 0.8,
                c * 0.8,
                lw,
                p::SERVE_STRIPE,
            );
            cv.triangle(
                (px + c * 0.36, py + c * 0.56),
                (px + c * 0.64, py + c * 0.56),
                (px + c * 0.5, py + c * 0.76),
                p::SERVE_STRIPE,
            );
        }
        other => {
            cv.rect(px, py, c, c, p::COUNTER_EDGE);
            let m = (c * 0.06).max(2.0);
            cv.rect(px + m, py + m, c - 2.0 * m, c - 2.0 * m, p::COUNTER);
            match other {
                Tile::OnionDispenser | Tile::TomatoDispenser => {
                    let m = c * 0.14;
                    cv.rect(px + m, py + m, c - 2.0 * m, c - 2.0 * m, p::CRATE);
                    let spots = [
                        (0.36, 0.38),
                        (0.64, 0.38),
                        (0.36, 0.64),
                        (0.64, 0.64),
                        (0.5, 0.51),
                    ];
                    for (fx, fy) in spots {
                        let tomato = other == Tile::TomatoDispenser;
                        ingredient(cv, tomato, px + fx * c, py + fy * c, c * 0.13);
                    }
                }
                Tile::DishDispenser => {
                    for k in (0..3).rev() {
                        dish(cv, px + c * 0.5, py + c * (0.5 + k as f64 * 0.06), c * 0.3);
                    }
                }
                Tile::Pot => {
                    let (cx, cy) = (px + c / 2.0, py + c / 2.0);
                    cv.rect(
                        cx - c * 0.44,
                        cy - c * 0.06,
                        c * 0.88,
                        c * 0.12,
                        p::POT_BODY,
                    );
                    cv.circle(cx, cy, c * 0.36, p::POT_RIM, None);
                    cv.circle(cx, cy, c * 0.3, p::POT_BODY, None);
                }
                _ => {}
            }
        }
    }
}

fn pot_soup(cv: &mut Canvas, k: &Kitchen, s: &Soup, px: f64, py: f64, c: f64) {
    let (cx, cy) = (px + c / 2.0, py + c / 2.0);
    let status = k.soup_status(s);
    if !s.is_idle() {
        cv.circle(cx, cy, c * 0.27, soup_color(s), None);
    }
    ingredient_dots(cv, s, cx, cy, c * 0.11);
    let (ring_r, lw) = (c * 0.42, (c * 0.08).max(3.0));
    let (bx, by, br) = (px + c * 0.8, py + c * 0.8, c * 0.16);
    match status {
        PotStatus::Ready => {
            cv.ring(cx, cy, ring_r, lw, 1.0, p::READY);
            cv.circle(bx, by, br, p::READY, Some(p::WHITE));
        }
        PotStatus::Cooking => {
            let t = k.cook_time(s) as f64;
            let frac = if t > 0.0 {
                (s.cooking_tick as f64 / t).min(1.0)
            } else {
                0.0
            };
            cv.ring(cx, cy, ring_r, lw, 1.0, p::RING_TRACK);
            cv.ring(cx, cy, ring_r, lw, frac, p::COOKING);
            cv.circle(bx, by, br, p::COOKING, Some(p::WHITE));
        }
        _ => cv.circle(bx, by, br, p::IDLE_BADGE, Some(p::WHITE)),
    }
}

fn chef(cv: &mut Canvas, pos: Pos, facing: Direction, held: Option<&Item>, index: usize, c: f64) {
    let (dx, dy) = match facing {
        Direction::North => (0.0, -1.0),
        Direction::South => (0.0, 1.0),
        Direction::East => (1.0, 0.0),
        Direction::West => (-1.0, 0.0),
    };
    let cx = (pos.x as f64 + 0.5) * c;
    let cy = (pos.y as f64 + 0.5) * c;
    let color = p::PLAYERS[index % p::PLAYERS.len()];
    let side = (-dy, dx);
    for s in [-1.0, 1.0] {
        let hx = cx + dx * c * 0.24 + side.0 * s * c * 0.18;
        let hy = cy + dy * c * 0.24 + side.1 * s * c * 0.18;
        cv.circle(hx, hy, c * 0.075, p::SKIN, Some(shade(color)));
    }
    cv.circle(cx, cy, c * 0.28, color, Some(shade(color)));
    cv.triangle(
        (cx + dx * c * 0.36, cy + dy * c * 0.36),
        (
            cx + dx * c * 0.2 + side.0 * c * 0.1,
            cy + dy * c * 0.2 + side.1 * c * 0.1,
        ),
        (
            cx + dx * c * 0.2 - side.0 * c * 0.1,
            cy + dy * c * 0.2 - side.1 * c * 0.1,
        ),
        shade(color),
    );
    let (hx, hy) = (cx - dx * c * 0.04, cy - dy * c * 0.04);
    for k in 0..5 {
        let a = k as f64 / 5.0 * std::f64::consts::TAU;
        let (x, y) = (hx + a.cos() * c * 0.09, hy + a.sin() * c * 0.09);
        cv.circle(x, y, c * 0.085, p::WHITE, Some(p::HAT_LINE));
    }
    cv.circle(hx, hy, c * 0.1, p::WHITE, None);
    if let Some(it) = held {
        item(cv, it, cx + dx * c * 0.3, cy + dy * c * 0.3, c * 0.48);
    }
}

/// Draws `state` at `cell` pixels per cell; returns `(height, width, rgb bytes)`.
pub fn draw(k: &Kitchen, state: &State, cell: usize) -> (usize, usize, Vec<u8>) {
    let (w, h) = (k.width() * cell, k.height() * cell);
    let mut cv = Canvas {
        w,
        h,
        px: vec![0; w * h * 3],
    };
    let c = cell as f64;
    cv.rect(0.0, 0.0, w as f64, h as f64, p::BACKGROUND);
    for y in 0..k.height() {
        for x in 0..k.width() {
            let t = k.tile(Pos::new(x as u8, y as u8));
            terrain(&mut cv, t, x as f64 * c, y as f64 * c, c);
        }
    }
    for o in &state.objects {
        let (x, y) = (o.pos.x as f64, o.pos.y as f64);
        match (&o.item, k.tile(o.pos)) {
            (Item::Soup(s), Tile::Pot) => pot_soup(&mut cv, k, s, x * c, y * c, c),
            (it, _) => item(&mut cv, it, (x + 0.5) * c, (y + 0.5) * c, c * 0.62),
        }
    }
    for (i, pl) in state.players.iter().enumerate() {
        chef(&mut cv, pl.pos, pl.facing, pl.held.as_ref(), i, c);
    }
    (h, w, cv.px)
}
