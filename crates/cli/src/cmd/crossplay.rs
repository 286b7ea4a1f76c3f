//! `coach crossplay`: the cross-play table of Carroll et al. (NeurIPS 2019), "On the Utility of
//! Learning about Humans for Human-AI Coordination", with the zoo's models (models/README.md).
//!
//! For each layout it plays, under the old dynamics (the 2019 data's rules), SP+SP (PPO self-play
//! with itself), SP with the human proxy H (the BC model of the held-out test games), PPO_BC with
//! H and BC (the train-split BC model) with H, each in both seat orders (BC models play with
//! `?unstick=true`), and writes the mean sparse score with its 95% Student-t CI per cell
//! (`crossplay.csv`, `.json`, `.md`) and a bar chart (`crossplay.svg`, `.png`, the `plot` crate).
//! Episode `i` of a pairing is exactly `coach play --old-dynamics --agents A,B --seed S --episodes
//! N`'s episode `i` (same seeding, same agents; a test checks the scores agree), so every cell can
//! be replayed with `coach play`.
//!
//! The headline per layout pools both seat orders (2N games per pairing) and compares PPO_BC+H
//! with SP+H by a one-sided Welch t-test each way (`analysis::stats`, checked against scipy).

use anyhow::{bail, Context};
use kitchen::Kitchen;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::play::files;

/// The five layouts of the 2019 study, by the zoo's file-name stems.
const LAYOUTS: &str =
    "cramped_room,asymmetric_advantages,coordination_ring,forced_coordination,counter_circuit";

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The directory holding `ppo_sp_<L>.onnx`, `ppo_bc_<L>.onnx`, `bc_<L>_human2019.onnx` and
    /// `bc_<L>_human2019_test.onnx` for each layout stem L.
    #[arg(long, default_value = "models")]
    models: PathBuf,
    /// Layout stems, comma-separated (`counter_circuit` plays the `counter_circuit_o_1order`
    /// layout; `stem=layout` names another).
    #[arg(long, default_value = LAYOUTS)]
    layouts: String,
    /// Episodes per pairing and seat order.
    #[arg(long, default_value_t = 20)]
    episodes: usize,
    /// Base seed (episode i uses `coach play`'s `seed + i * 0x9E3779B97F4A7C15`).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Steps per episode.
    #[arg(long, default_value_t = 400)]
    horizon: u32,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory (created): crossplay.csv, .json, .md, .svg, .png.
    #[arg(long)]
    out: PathBuf,
}

/// Which models play, in which seats.
#[derive(Clone, Copy)]
struct Pairing {
    /// Short label, seat 0 first (`H` is the human proxy).
    label: &'static str,
    /// The zoo role in seat 0 and seat 1.
    seats: [Role; 2],
}

/// A zoo model's role.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    /// PPO self-play.
    Sp,
    /// PPO trained with the train-split BC model.
    PpoBc,
    /// BC of the train split.
    Bc,
    /// BC of the test split: the human proxy.
    H,
}

impl Role {
    /// The model's file name for layout stem `stem`.
    fn file(self, stem: &str) -> String {
        match self {
            Role::Sp => format!("ppo_sp_{stem}.onnx"),
            Role::PpoBc => format!("ppo_bc_{stem}.onnx"),
            Role::Bc => format!("bc_{stem}_human2019.onnx"),
            Role::H => format!("bc_{stem}_human2019_test.onnx"),
        }
    }

    /// The agent options: the BC models play with the reference BC agent's unstick rule (as
    /// human_aware_rl's BC agents and the model cards' H_proxy do), PPO as sampled.
    fn options(self) -> &'static str {
        match self {
            Role::Sp | Role::PpoBc => "",
            Role::Bc | Role::H => "?unstick=true",
        }
    }
}

/// The table's pairings (SP+SP once: both seats hold the same model).
const PAIRINGS: [Pairing; 7] = [
    Pairing::of("SP+SP", Role::Sp, Role::Sp),
    Pairing::of("SP+H", Role::Sp, Role::H),
    Pairing::of("H+SP", Role::H, Role::Sp),
    Pairing::of("PPO_BC+H", Role::PpoBc, Role::H),
    Pairing::of("H+PPO_BC", Role::H, Role::PpoBc),
    Pairing::of("BC+H", Role::Bc, Role::H),
    Pairing::of("H+BC", Role::H, Role::Bc),
];

impl Pairing {
    /// The pairing `label` with `seat0` and `seat1`.
    const fn of(label: &'static str, seat0: Role, seat1: Role) -> Pairing {
        Pairing {
            label,
            seats: [seat0, seat1],
        }
    }
}

/// One cell: a pairing on a layout.
#[derive(Serialize)]
pub struct Cell {
    /// Layout stem.
    pub layout: String,
    /// Pairing label, seat 0 first.
    pub pairing: String,
    /// The `--agents` of the equivalent `coach play`.
    pub agents: [String; 2],
    /// Each episode's sparse team score, in episode order.
    pub scores: Vec<f64>,
    /// Mean, sd and 95% CI of `scores`.
    pub stats: analysis::stats::Describe,
}

/// PPO_BC+H against SP+H on one layout, both seat orders pooled.
#[derive(Serialize)]
pub struct Headline {
    /// Layout stem.
    pub layout: String,
    /// Mean of SP+H and H+SP.
    pub sp_with_h: f64,
    /// Mean of PPO_BC+H and H+PPO_BC.
    pub ppo_bc_with_h: f64,
    /// One-sided Welch p of "PPO_BC with H scores more than SP with H".
    pub p_ppo_bc_better: Option<f64>,
    /// One-sided Welch p of the opposite.
    pub p_sp_better: Option<f64>,
    /// "PPO_BC > SP", "SP > PPO_BC" (p < 0.05) or "no clear difference".
    pub verdict: String,
}

/// Everything one run computed.
#[derive(Serialize)]
pub struct Table {
    /// How to make it again.
    pub command: String,
    /// Episodes per cell.
    pub episodes: usize,
    /// Steps per episode.
    pub horizon: u32,
    /// Base seed.
    pub seed: u64,
    /// Always "old".
    pub dynamics: String,
    /// Every cell, layout by layout in pairing order.
    pub cells: Vec<Cell>,
    /// One per layout.
    pub headlines: Vec<Headline>,
}

/// A layout stem and the layout it plays.
fn parse_layouts(arg: &str) -> anyhow::Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    for piece in arg.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (stem, layout) = match piece.split_once('=') {
            Some((s, l)) => (s.to_string(), l.to_string()),
            None if piece == "counter_circuit" => (piece.into(), "counter_circuit_o_1order".into()),
            None => (piece.into(), piece.into()),
        };
        if stem.is_empty()
            || !stem
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        {
            bail!("--layouts: stem {stem:?} must be lowercase letters, digits and '_' (it names model files)");
        }
        out.push((stem, layout));
    }
    if out.is_empty() {
        bail!("--layouts: no layout given");
    }
    Ok(out)
}

fn mean_of(cells: &[&Cell], labels: [&str; 2]) -> Vec<f64> {
    cells
        .iter()
        .filter(|c| labels.contains(&c.pairing.as_str()))
        .flat_map(|c| c.scores.iter().copied())
        .collect()
}

fn headline(layout: &str, cells: &[&Cell]) -> Headline {
    use analysis::stats::{mean, welch_greater};
    let sp = mean_of(cells, ["SP+H", "H+SP"]);
    let bc = mean_of(cells, ["PPO_BC+H", "H+PPO_BC"]);
    let better = welch_greater(&bc, &sp).map(|w| w.p);
    let worse = welch_greater(&sp, &bc).map(|w| w.p);
    let verdict = match (better, worse) {
        (Some(p), _) if p < 0.05 => "PPO_BC > SP",
        (_, Some(p)) if p < 0.05 => "SP > PPO_BC",
        _ => "no clear difference",
    };
    Headline {
        layout: layout.to_string(),
        sp_with_h: mean(&sp),
        ppo_bc_with_h: mean(&bc),
        p_ppo_bc_better: better,
        p_sp_better: worse,
        verdict: verdict.to_string(),
    }
}

/// `mean [lo, hi]` with one decimal.
fn show(d: &analysis::stats::Describe) -> String {
    match d.ci95 {
        Some([lo, hi]) => format!("{:.1} [{:.1}, {:.1}]", d.mean, lo, hi),
        None => format!("{:.1}", d.mean),
    }
}

fn show_p(p: Option<f64>) -> String {
    p.map_or("-".into(), |p| {
        if p < 0.001 {
            "<0.001".into()
        } else {
            format!("{p:.3}")
        }
    })
}

/// The Markdown tables: cells (mean [95% CI]) and the headline.
pub fn markdown(t: &Table) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "`{}`", t.command);
    let _ = writeln!(
        s,
        "\nMean sparse score [95% CI] over {} games of {} steps, old dynamics; H = the human proxy \
         (BC of the test split), seat 0 first.\n",
        t.episodes, t.horizon
    );
    let _ = write!(s, "| layout |");
    for p in PAIRINGS {
        let _ = write!(s, " {} |", p.label);
    }
    let _ = write!(s, "\n|---|");
    for _ in PAIRINGS {
        let _ = write!(s, "---|");
    }
    s.push('\n');
    for h in &t.headlines {
        let _ = write!(s, "| {} |", h.layout);
        for c in t.cells.iter().filter(|c| c.layout == h.layout) {
            let _ = write!(s, " {} |", show(&c.stats));
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "\n| layout | SP with H (both seats) | PPO_BC with H (both seats) | p (PPO_BC > SP) | p (SP > PPO_BC) | verdict |\n|---|---|---|---|---|---|"
    );
    for h in &t.headlines {
        let _ = writeln!(
            s,
            "| {} | {:.1} | {:.1} | {} | {} | {} |",
            h.layout,
            h.sp_with_h,
            h.ppo_bc_with_h,
            show_p(h.p_ppo_bc_better),
            show_p(h.p_sp_better),
            h.verdict
        );
    }
    s
}

/// The CSV: one row per cell, the scores space-separated in the last column.
pub fn csv(t: &Table) -> String {
    let mut s =
        String::from("layout,pairing,agent0,agent1,episodes,mean,sd,ci95_lo,ci95_hi,scores\n");
    for c in &t.cells {
        let num = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x}"));
        let scores: Vec<String> = c.scores.iter().map(|x| format!("{x}")).collect();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            c.layout,
            c.pairing,
            c.agents[0],
            c.agents[1],
            c.stats.n,
            c.stats.mean,
            num(c.stats.sd),
            num(c.stats.ci95.map(|i| i[0])),
            num(c.stats.ci95.map(|i| i[1])),
            scores.join(" ")
        );
    }
    s
}

/// The bar chart: a group per layout, a bar per pairing, whiskers at the 95% CI.
pub fn chart(t: &Table) -> plot::BarChart {
    plot::BarChart {
        title: format!(
            "Cross-play, old dynamics ({} games x {} steps a bar, 95% CI)",
            t.episodes, t.horizon
        ),
        y_label: "mean sparse score".into(),
        series: PAIRINGS.iter().map(|p| p.label.to_string()).collect(),
        groups: t
            .headlines
            .iter()
            .map(|h| plot::Group {
                name: h.layout.clone(),
                bars: t
                    .cells
                    .iter()
                    .filter(|c| c.layout == h.layout)
                    .map(|c| {
                        Some(plot::Bar {
                            value: c.stats.mean,
                            interval: c.stats.ci95,
                        })
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> anyhow::Result<()> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.episodes < 2 {
        bail!("--episodes must be at least 2 (a confidence interval needs two games)");
    }
    let layouts = parse_layouts(&args.layouts)?;
    // Every model must exist before anything plays.
    for (stem, _) in &layouts {
        for role in [Role::Sp, Role::PpoBc, Role::Bc, Role::H] {
            let p = args.models.join(role.file(stem));
            if !p.is_file() {
                bail!(
                    "layout {stem}: model {} does not exist (--models {})",
                    p.display(),
                    args.models.display()
                );
            }
        }
    }
    let files = files();
    let mut cells = Vec::new();
    for (stem, name) in &layouts {
        let layout = layouts::find(name, &[])
            .with_context(|| format!("layout {stem}"))?
            .with_old_dynamics(true)?;
        let kitchen = Kitchen::new(layout)?;
        if kitchen.num_players() != 2 {
            bail!(
                "layout {name}: {} players, cross-play needs 2",
                kitchen.num_players()
            );
        }
        for p in PAIRINGS {
            let agents = p.seats.map(|r| {
                format!(
                    "onnx:{}{}",
                    args.models.join(r.file(stem)).display(),
                    r.options()
                )
            });
            let names = [agents[0].as_str(), agents[1].as_str()];
            let play = (args.episodes, args.horizon, args.seed);
            let s = super::model_card::scores(&kitchen, names, play, &files, args.threads)
                .with_context(|| format!("layout {stem}, {}", p.label))?;
            let stats = analysis::stats::describe(&s);
            eprintln!("{stem} {}: {}", p.label, show(&stats));
            cells.push(Cell {
                layout: stem.clone(),
                pairing: p.label.to_string(),
                agents,
                scores: s,
                stats,
            });
        }
    }
    let headlines = layouts
        .iter()
        .map(|(stem, _)| {
            let mine: Vec<&Cell> = cells.iter().filter(|c| &c.layout == stem).collect();
            headline(stem, &mine)
        })
        .collect();
    let table = Table {
        command: format!(
            "coach crossplay --models {} --layouts {} --episodes {} --seed {} --horizon {} --out {}",
            args.models.display(),
            args.layouts,
            args.episodes,
            args.seed,
            args.horizon,
            args.out.display()
        ),
        episodes: args.episodes,
        horizon: args.horizon,
        seed: args.seed,
        dynamics: "old".into(),
        cells,
        headlines,
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating directory {}", args.out.display()))?;
    let md = markdown(&table);
    write(&args.out, "crossplay.csv", csv(&table).as_bytes())?;
    write(&args.out, "crossplay.md", md.as_bytes())?;
    let json = serde_json::to_string_pretty(&table)?;
    write(&args.out, "crossplay.json", json.as_bytes())?;
    let scene = plot::layout_bars(&chart(&table));
    write(&args.out, "crossplay.svg", plot::to_svg(&scene).as_bytes())?;
    write(&args.out, "crossplay.png", &plot::to_png(&scene)?)?;
    print!("{md}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_name_files_and_counter_circuit_plays_the_classic_grid() {
        let l = parse_layouts("cramped_room, counter_circuit,ring=coordination_ring").unwrap();
        assert_eq!(l[0], ("cramped_room".into(), "cramped_room".into()));
        assert_eq!(
            l[1],
            ("counter_circuit".into(), "counter_circuit_o_1order".into())
        );
        assert_eq!(l[2], ("ring".into(), "coordination_ring".into()));
        let e = parse_layouts("../x").unwrap_err().to_string();
        assert!(e.contains("\"../x\""), "{e}");
        assert!(parse_layouts(" , ").is_err());
    }

    #[test]
    fn the_headline_pools_both_seat_orders() {
        let cell = |pairing: &str, scores: Vec<f64>| Cell {
            layout: "l".into(),
            pairing: pairing.into(),
            agents: [String::new(), String::new()],
            stats: analysis::stats::describe(&scores),
            scores,
        };
        let cells = [
            cell("SP+H", vec![0.0, 20.0, 0.0]),
            cell("H+SP", vec![20.0, 0.0, 20.0]),
            cell("PPO_BC+H", vec![100.0, 120.0, 100.0]),
            cell("H+PPO_BC", vec![80.0, 100.0, 120.0]),
        ];
        let refs: Vec<&Cell> = cells.iter().collect();
        let h = headline("l", &refs);
        assert_eq!(h.sp_with_h, 10.0);
        assert!((h.ppo_bc_with_h - 620.0 / 6.0).abs() < 1e-9);
        assert_eq!(h.verdict, "PPO_BC > SP");
        assert!(h.p_ppo_bc_better.unwrap() < 0.001 && h.p_sp_better.unwrap() > 0.999);
        let same = [
            cell("PPO_BC+H", vec![0.0, 20.0, 0.0]),
            cell("H+PPO_BC", vec![20.0, 0.0, 20.0]),
        ];
        let h = headline("l", &[refs[0], refs[1], &same[0], &same[1]]);
        assert_eq!(h.verdict, "no clear difference");
        assert_eq!(h.p_ppo_bc_better, Some(0.5));
    }
}
