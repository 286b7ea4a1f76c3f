//! Grouped bar charts with error bars (for `coach crossplay`: one group per layout, one bar per
//! pairing, whiskers at the 95% CI), laid out into the same [`Scene`] as the line figures, so
//! [`to_svg`](crate::to_svg) and [`to_png`](crate::to_png) write them.

use crate::{page, solid, text_width, Anchor, Item, Scene, BLACK, GREY, GRID, PALETTE};

/// One bar: a value and an optional interval drawn as a whisker.
pub struct Bar {
    /// Bar height.
    pub value: f64,
    /// Whisker from `lo` to `hi` (e.g. a 95% confidence interval), if any.
    pub interval: Option<[f64; 2]>,
}

/// One group of bars on the x axis (a bar per series, in series order).
pub struct Group {
    /// Label under the group.
    pub name: String,
    /// The bars; a missing one is `None` and leaves a gap.
    pub bars: Vec<Option<Bar>>,
}

/// A whole bar chart.
pub struct BarChart {
    /// Heading.
    pub title: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Legend entries, one per bar of a group.
    pub series: Vec<String>,
    /// The groups, left to right.
    pub groups: Vec<Group>,
}

const BAR_W: f64 = 14.0;
const GROUP_GAP: f64 = 26.0;
const PLOT_H: f64 = 340.0;

/// A "nice" tick step (1, 2 or 5 times a power of ten) giving about five ticks up to `hi`.
fn tick_step(hi: f64) -> f64 {
    let raw = (hi / 5.0).max(1e-9);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p)
}

/// Lays the chart out in pixel space: y from 0 to the largest bar or whisker, a legend below.
pub fn layout_bars(chart: &BarChart) -> Scene {
    let per = chart.series.len().max(1);
    // Wide enough for its bars and for its label.
    let group_w = chart
        .groups
        .iter()
        .map(|g| text_width(&g.name, 8) + 16.0)
        .fold(per as f64 * BAR_W + GROUP_GAP, f64::max);
    let (left, top) = (70.0, 60.0);
    let plot_w = (chart.groups.len().max(1) as f64 * group_w).max(300.0);
    let width = (left + plot_w + 30.0).max(text_width(&chart.title, 16) + 40.0);
    let bottom = top + PLOT_H;
    let entry_w = chart
        .series
        .iter()
        .map(|n| text_width(n, 8) + 40.0)
        .fold(120.0, f64::max);
    let per_row = ((width - 40.0) / entry_w).floor().max(1.0) as usize;
    let legend_rows = chart.series.len().div_ceil(per_row);
    let height = bottom + 50.0 + legend_rows as f64 * 22.0 + 10.0;
    let hi = chart
        .groups
        .iter()
        .flat_map(|g| g.bars.iter().flatten())
        .flat_map(|b| [b.value, b.interval.map_or(b.value, |i| i[1])])
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let step = tick_step(if hi > 0.0 { hi } else { 1.0 });
    let hi = ((hi / step).ceil() * step).max(step);
    let sy = |v: f64| bottom - PLOT_H * (v.clamp(0.0, hi) / hi);
    let mut items = page(width, height);
    items.push(Item::Text {
        x: width / 2.0,
        y: 24.0,
        text: chart.title.clone(),
        size: 16,
        anchor: Anchor::Middle,
        color: BLACK,
    });
    items.push(Item::Text {
        x: left,
        y: top - 14.0,
        text: chart.y_label.clone(),
        size: 8,
        anchor: Anchor::Start,
        color: BLACK,
    });
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let ticks = (hi / step).round() as usize;
    for k in 0..=ticks {
        let t = k as f64 * step;
        items.push(solid((left, sy(t)), (left + plot_w, sy(t)), GRID));
        items.push(Item::Text {
            x: left - 6.0,
            y: sy(t),
            text: format!("{t:.decimals$}"),
            size: 8,
            anchor: Anchor::End,
            color: GREY,
        });
    }
    for (g, group) in chart.groups.iter().enumerate() {
        let gx = left + (group_w - per as f64 * BAR_W) / 2.0 + g as f64 * group_w;
        for (j, bar) in group.bars.iter().enumerate() {
            let Some(bar) = bar else { continue };
            let x = gx + j as f64 * BAR_W;
            let color = PALETTE[j % PALETTE.len()];
            let y = sy(bar.value);
            items.push(Item::Rect {
                x: x + 1.0,
                y,
                w: BAR_W - 2.0,
                h: bottom - y,
                fill: color,
            });
            if let Some([lo, up]) = bar.interval {
                let cx = x + BAR_W / 2.0;
                items.push(solid((cx, sy(lo)), (cx, sy(up)), BLACK));
                for v in [lo, up] {
                    items.push(solid((cx - 3.0, sy(v)), (cx + 3.0, sy(v)), BLACK));
                }
            }
        }
        items.push(Item::Text {
            x: gx + per as f64 * BAR_W / 2.0,
            y: bottom + 14.0,
            text: group.name.clone(),
            size: 8,
            anchor: Anchor::Middle,
            color: BLACK,
        });
    }
    items.push(solid((left, top), (left, bottom), BLACK));
    items.push(solid((left, bottom), (left + plot_w, bottom), BLACK));
    let ly = bottom + 44.0;
    for (j, name) in chart.series.iter().enumerate() {
        let x = 20.0 + (j % per_row) as f64 * entry_w;
        let y = ly + (j / per_row) as f64 * 22.0;
        items.push(Item::Rect {
            x,
            y: y - 6.0,
            w: 28.0,
            h: 12.0,
            fill: PALETTE[j % PALETTE.len()],
        });
        items.push(Item::Text {
            x: x + 34.0,
            y,
            text: name.clone(),
            size: 8,
            anchor: Anchor::Start,
            color: BLACK,
        });
    }
    Scene {
        width: width.ceil() as u32,
        height: height.ceil() as u32,
        items,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart() -> BarChart {
        BarChart {
            title: "cross-play".into(),
            y_label: "mean score".into(),
            series: vec!["SP+SP".into(), "SP+H".into(), "BC+H".into()],
            groups: (0..5)
                .map(|g| Group {
                    name: format!("layout {g}"),
                    bars: (0..3)
                        .map(|j| {
                            (g != 2 || j != 1).then(|| Bar {
                                value: 10.0 * f64::from(g + j),
                                interval: Some([
                                    10.0 * f64::from(g + j) - 5.0,
                                    10.0 * f64::from(g + j) + 5.0,
                                ]),
                            })
                        })
                        .collect(),
                })
                .collect(),
        }
    }

    #[test]
    fn every_bar_and_label_is_drawn_and_the_png_decodes() {
        let scene = layout_bars(&chart());
        let svg = crate::to_svg(&scene);
        // 14 bars (one missing) + 3 legend swatches + the background.
        assert_eq!(svg.matches("<rect").count(), 14 + 3 + 1);
        assert!(svg.contains(">layout 4</text>") && svg.contains(">BC+H</text>"));
        let png = crate::to_png(&scene).expect("encodes");
        let reader = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .expect("valid PNG");
        assert_eq!(
            (reader.info().width, reader.info().height),
            (scene.width, scene.height)
        );
    }

    #[test]
    fn labels_and_title_fit() {
        let mut c = chart();
        c.title = "a title much wider than five small groups of three bars".into();
        c.groups[0].name = "asymmetric_advantages".into();
        let scene = layout_bars(&c);
        assert!(f64::from(scene.width) >= text_width(&c.title, 16) + 40.0);
        // Neighbouring labels' centres are at least half of both widths apart.
        let groups = c.groups.len() as f64;
        assert!(
            (f64::from(scene.width) - 100.0) / groups >= text_width("asymmetric_advantages", 8)
        );
    }

    #[test]
    fn the_axis_reaches_the_highest_whisker() {
        assert_eq!(tick_step(65.0), 20.0);
        assert_eq!(tick_step(240.0), 50.0);
        assert_eq!(tick_step(0.4), 0.1);
        let scene = layout_bars(&chart());
        let svg = crate::to_svg(&scene);
        // The largest whisker top is 65: the axis runs to 80 in steps of 20.
        assert!(svg.contains(">80</text>") && !svg.contains(">100</text>"));
    }
}
