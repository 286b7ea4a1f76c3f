//! Learning-curve figures: panels of lines (for `coach teach-sim`, one panel per scenario and one
//! line per teacher), and grouped bar charts with error bars ([`bars`], for `coach crossplay`),
//! written as SVG and PNG.
//!
//! It is a crate of its own so that drawing (layout, SVG, the PNG rasteriser) is not the
//! subcommand's business: the cli hands it a [`Figure`] of plain numbers and writes the bytes.
//! A figure is laid out once into a [`Scene`] of pixel-space primitives, then written twice: as SVG
//! text ([`to_svg`]) and as a PNG ([`to_png`]) rasterised here with the MIT-licensed font8x8 bitmap
//! glyphs. That keeps the PNG route pure Rust with no font files, system libraries or plotting
//! framework. Pure: no I/O, same figure, same bytes.

use font8x8::legacy::BASIC_LEGACY;

pub mod bars;
pub use bars::{layout_bars, Bar, BarChart, Group};

/// One line of a panel: a teacher's mean curve, y per round starting at round 0.
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Values at rounds 0, 1, 2, ….
    pub ys: Vec<f64>,
}

/// One scenario's axes.
pub struct Panel {
    /// Panel heading.
    pub title: String,
    /// Round at which a dashed vertical marker is drawn (end of the initial phase).
    pub marker: Option<f64>,
    /// The lines.
    pub series: Vec<Series>,
}

/// A whole figure.
pub struct Figure {
    /// Heading above all panels.
    pub title: String,
    /// Label under every x axis.
    pub x_label: String,
    /// Label of every y axis.
    pub y_label: String,
    /// Text next to the marker line.
    pub marker_label: String,
    /// Panels, laid out in rows of up to three.
    pub panels: Vec<Panel>,
}

type Rgb = [u8; 3];

/// Horizontal text alignment.
#[derive(Clone, Copy)]
enum Anchor {
    Start,
    Middle,
    End,
}

/// A pixel-space drawing primitive (y grows downwards).
enum Item {
    Line {
        a: (f64, f64),
        b: (f64, f64),
        color: Rgb,
        width: f64,
        dashed: bool,
    },
    Polyline {
        pts: Vec<(f64, f64)>,
        color: Rgb,
        width: f64,
    },
    /// Text centred vertically on y; `size` is the glyph height in pixels (a multiple of 8).
    Text {
        x: f64,
        y: f64,
        text: String,
        size: u32,
        anchor: Anchor,
        color: Rgb,
    },
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Rgb,
    },
}

/// A scene's first item: its white background, `width` × `height`.
fn page(width: f64, height: f64) -> Vec<Item> {
    vec![Item::Rect {
        x: 0.0,
        y: 0.0,
        w: width,
        h: height,
        fill: [255, 255, 255],
    }]
}

/// A solid line one pixel wide.
fn solid(a: (f64, f64), b: (f64, f64), color: Rgb) -> Item {
    Item::Line {
        a,
        b,
        color,
        width: 1.0,
        dashed: false,
    }
}

/// A text item (see [`Item::Text`]).
fn label(x: f64, y: f64, text: String, size: u32, anchor: Anchor, color: Rgb) -> Item {
    Item::Text {
        x,
        y,
        text,
        size,
        anchor,
        color,
    }
}

/// A laid-out figure.
pub struct Scene {
    width: u32,
    height: u32,
    items: Vec<Item>,
}

const PALETTE: [Rgb; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];
const BLACK: Rgb = [0, 0, 0];
const GREY: Rgb = [90, 90, 90];
const GRID: Rgb = [225, 225, 225];
const PANEL_W: f64 = 460.0;
const PANEL_H: f64 = 320.0;

/// Width in pixels of `text` at glyph height `size` in the raster font.
fn text_width(text: &str, size: u32) -> f64 {
    (text.chars().count() as u32 * size) as f64
}

/// Lays the figure out in pixel space.
pub fn layout(fig: &Figure) -> Scene {
    let cols = fig.panels.len().clamp(1, 3);
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let names: Vec<&str> = fig
        .panels
        .first()
        .map(|p| p.series.iter().map(|s| s.name.as_str()).collect())
        .unwrap_or_default();
    let width = cols as f64 * PANEL_W + 20.0;
    let entry_w = names
        .iter()
        .map(|n| text_width(n, 8) + 40.0)
        .fold(120.0, f64::max);
    let per_row = ((width - 40.0) / entry_w).floor().max(1.0) as usize;
    let legend_rows = names.len().div_ceil(per_row);
    let top = 50.0;
    let height = top + rows as f64 * PANEL_H + 30.0 + legend_rows as f64 * 22.0 + 20.0;
    let mut items = page(width, height);
    items.push(label(
        width / 2.0,
        24.0,
        fig.title.clone(),
        16,
        Anchor::Middle,
        BLACK,
    ));
    for (i, panel) in fig.panels.iter().enumerate() {
        let ox = 10.0 + (i % cols) as f64 * PANEL_W;
        let oy = top + (i / cols) as f64 * PANEL_H;
        layout_panel(&mut items, panel, fig, ox, oy);
    }
    let ly = top + rows as f64 * PANEL_H + 30.0;
    items.push(label(
        20.0,
        ly - 12.0,
        "teachers:".into(),
        8,
        Anchor::Start,
        BLACK,
    ));
    for (j, name) in names.iter().enumerate() {
        let x = 20.0 + (j % per_row) as f64 * entry_w;
        let y = ly + 8.0 + (j / per_row) as f64 * 22.0;
        let color = PALETTE[j % PALETTE.len()];
        items.push(Item::Line {
            a: (x, y),
            b: (x + 28.0, y),
            color,
            width: 3.0,
            dashed: false,
        });
        items.push(Item::Text {
            x: x + 34.0,
            y,
            text: (*name).to_string(),
            size: 8,
            anchor: Anchor::Start,
            color: BLACK,
        });
    }
    Scene {
        width: width as u32,
        height: height as u32,
        items,
    }
}

fn layout_panel(items: &mut Vec<Item>, panel: &Panel, fig: &Figure, ox: f64, oy: f64) {
    let (left, right, ptop, bottom) = (
        ox + 62.0,
        ox + PANEL_W - 16.0,
        oy + 46.0,
        oy + PANEL_H - 50.0,
    );
    let all = panel
        .series
        .iter()
        .flat_map(|s| s.ys.iter().copied())
        .filter(|y| y.is_finite());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let (lo, hi) = if lo.is_finite() {
        ((lo * 10.0).floor() / 10.0, (hi * 10.0).ceil() / 10.0)
    } else {
        (0.0, 1.0)
    };
    let hi = if hi - lo < 0.1 { lo + 0.1 } else { hi };
    let n = panel
        .series
        .iter()
        .map(|s| s.ys.len())
        .max()
        .unwrap_or(1)
        .max(2)
        - 1;
    let sx = |x: f64| left + (right - left) * x / n as f64;
    let sy = |y: f64| bottom - (bottom - ptop) * (y - lo) / (hi - lo);
    items.push(label(
        (left + right) / 2.0,
        oy + 14.0,
        panel.title.clone(),
        16,
        Anchor::Middle,
        BLACK,
    ));
    let ystep = if hi - lo > 0.6 { 0.2 } else { 0.1 };
    let mut y = lo;
    while y <= hi + 1e-9 {
        items.push(solid((left, sy(y)), (right, sy(y)), GRID));
        items.push(label(
            left - 6.0,
            sy(y),
            format!("{y:.1}"),
            8,
            Anchor::End,
            GREY,
        ));
        y += ystep;
    }
    let xstep = if n > 40 { 8 } else { 4 };
    for x in (0..=n).step_by(xstep) {
        let px = sx(x as f64);
        items.push(solid((px, bottom), (px, bottom + 4.0), GREY));
        items.push(label(
            px,
            bottom + 12.0,
            x.to_string(),
            8,
            Anchor::Middle,
            GREY,
        ));
    }
    // The axes: the y axis, then the x axis.
    for (a, b) in [
        ((left, ptop), (left, bottom)),
        ((left, bottom), (right, bottom)),
    ] {
        items.push(solid(a, b, BLACK));
    }
    items.push(label(
        (left + right) / 2.0,
        bottom + 30.0,
        fig.x_label.clone(),
        8,
        Anchor::Middle,
        BLACK,
    ));
    items.push(label(
        left + 4.0,
        ptop - 8.0,
        fig.y_label.clone(),
        8,
        Anchor::Start,
        BLACK,
    ));
    if let Some(m) = panel.marker {
        let px = sx(m);
        items.push(Item::Line {
            a: (px, ptop),
            b: (px, bottom),
            color: GREY,
            width: 1.0,
            dashed: true,
        });
        items.push(label(
            px + 4.0,
            bottom - 10.0,
            fig.marker_label.clone(),
            8,
            Anchor::Start,
            GREY,
        ));
    }
    for (j, s) in panel.series.iter().enumerate() {
        let pts =
            s.ys.iter()
                .enumerate()
                .filter(|(_, y)| y.is_finite())
                .map(|(x, &y)| (sx(x as f64), sy(y)))
                .collect();
        items.push(Item::Polyline {
            pts,
            color: PALETTE[j % PALETTE.len()],
            width: 2.5,
        });
    }
}

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The scene as a standalone SVG document.
pub fn to_svg(scene: &Scene) -> String {
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans Mono, Menlo, Consolas, monospace\">\n",
        w = scene.width,
        h = scene.height
    );
    for item in &scene.items {
        match item {
            Item::Rect { x, y, w, h, fill } => {
                out += &format!("<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" fill=\"{}\"/>\n", hex(*fill));
            }
            Item::Line {
                a,
                b,
                color,
                width,
                dashed,
            } => {
                let dash = if *dashed {
                    " stroke-dasharray=\"6,4\""
                } else {
                    ""
                };
                out += &format!(
                    "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"{width}\"{dash}/>\n",
                    a.0, a.1, b.0, b.1, hex(*color)
                );
            }
            Item::Polyline { pts, color, width } => {
                let p: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
                out += &format!(
                    "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\" stroke-linejoin=\"round\"/>\n",
                    p.join(" "),
                    hex(*color)
                );
            }
            Item::Text {
                x,
                y,
                text,
                size,
                anchor,
                color,
            } => {
                let a = match anchor {
                    Anchor::Start => "start",
                    Anchor::Middle => "middle",
                    Anchor::End => "end",
                };
                // SVG text is proportionally narrower than the raster glyphs; 1.5× the glyph height
                // keeps both renderings about the same size on screen.
                out += &format!(
                    "<text x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"{}\" text-anchor=\"{a}\" dominant-baseline=\"middle\" fill=\"{}\">{}</text>\n",
                    (*size as f64 * 1.5).round(),
                    hex(*color),
                    escape(text)
                );
            }
        }
    }
    out += "</svg>\n";
    out
}

/// An RGB raster.
struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = 3 * (y as usize * self.w + x as usize);
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }

    fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        let ri = r.ceil() as i64;
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                let (x, y) = (cx.round() as i64 + dx, cy.round() as i64 + dy);
                if ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt() <= r.max(0.5) {
                    self.set(x, y, c);
                }
            }
        }
    }

    fn line(&mut self, a: (f64, f64), b: (f64, f64), c: Rgb, width: f64, dashed: bool) {
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let steps = (len * 2.0).ceil().max(1.0) as usize;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            if dashed && ((t * len) as usize / 5) % 2 == 1 {
                continue;
            }
            self.disc(
                a.0 + t * (b.0 - a.0),
                a.1 + t * (b.1 - a.1),
                (width - 1.0) / 2.0,
                c,
            );
        }
    }

    fn text(&mut self, x: f64, y: f64, text: &str, size: u32, anchor: Anchor, c: Rgb) {
        let scale = (size / 8).max(1) as i64;
        let w = text_width(text, size);
        let x0 = match anchor {
            Anchor::Start => x,
            Anchor::Middle => x - w / 2.0,
            Anchor::End => x - w,
        }
        .round() as i64;
        let y0 = (y - f64::from(size) / 2.0).round() as i64;
        for (i, ch) in text.chars().enumerate() {
            let glyph = BASIC_LEGACY
                .get(ch as usize)
                .copied()
                .unwrap_or(BASIC_LEGACY[b'?' as usize]);
            let gx = x0 + i as i64 * 8 * scale;
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        for dy in 0..scale {
                            for dx in 0..scale {
                                self.set(gx + col * scale + dx, y0 + row as i64 * scale + dy, c);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The scene rasterised and encoded as PNG.
pub fn to_png(scene: &Scene) -> Result<Vec<u8>, png::EncodingError> {
    let (w, h) = (scene.width as usize, scene.height as usize);
    let mut cv = Canvas {
        w,
        h,
        px: vec![255; 3 * w * h],
    };
    for item in &scene.items {
        match item {
            Item::Rect { x, y, w, h, fill } => {
                for yy in (*y as i64)..((y + h) as i64) {
                    for xx in (*x as i64)..((x + w) as i64) {
                        cv.set(xx, yy, *fill);
                    }
                }
            }
            Item::Line {
                a,
                b,
                color,
                width,
                dashed,
            } => cv.line(*a, *b, *color, *width, *dashed),
            Item::Polyline { pts, color, width } => {
                for seg in pts.windows(2) {
                    cv.line(seg[0], seg[1], *color, *width, false);
                }
            }
            Item::Text {
                x,
                y,
                text,
                size,
                anchor,
                color,
            } => cv.text(*x, *y, text, *size, *anchor, *color),
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, scene.width, scene.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&cv.px)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure() -> Figure {
        Figure {
            title: "t".into(),
            x_label: "round".into(),
            y_label: "reward".into(),
            marker_label: "adaptive".into(),
            panels: (0..4)
                .map(|p| Panel {
                    title: format!("panel {p}"),
                    marker: Some(4.0),
                    series: (0..3)
                        .map(|s| Series {
                            name: format!("teacher {s}"),
                            ys: (0..29).map(|r| 0.2 + 0.02 * f64::from(r + s)).collect(),
                        })
                        .collect(),
                })
                .collect(),
        }
    }

    #[test]
    fn svg_and_png_show_every_series_and_decode() {
        let scene = layout(&figure());
        let svg = to_svg(&scene);
        assert_eq!(svg.matches("<polyline").count(), 12, "4 panels x 3 series");
        assert!(svg.contains(">teacher 2</text>") && svg.contains(">panel 3</text>"));
        let png = to_png(&scene).expect("encodes");
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let reader = decoder.read_info().expect("valid PNG");
        let info = reader.info();
        assert_eq!((info.width, info.height), (scene.width, scene.height));
        // Two rows of panels (3 + 1) and a legend fit in the image.
        assert!(scene.height as f64 > 2.0 * PANEL_H);
    }
}
