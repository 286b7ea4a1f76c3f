//! `coach teach-sim`: the offline teaching experiment. Every teacher meets the same seeded simulated
//! students in every scenario; sessions run in parallel on the cli's worker pool, and the command
//! prints one table per scenario and optionally writes the numbers (JSON, CSV) and learning-curve
//! plots (SVG, PNG).
//!
//! A [`World`] is a family of simulated students: the abstract ones of `teacher::sim`
//! (`abstract_world.rs`) or kitchen students playing beside bots (`kitchen_world.rs`, `--world
//! kitchen`). A world says what one session is, what a cell of the experiment summarises, its
//! table columns and its file contents; [`run_world`] is the one runner that parses nothing,
//! runs every (scenario, teacher, student) session, prints the tables and writes the files for
//! any world. `shared.rs` holds the pieces it uses (decision timer, `Table`, output files); the
//! `plot` crate draws.

mod abstract_world;
mod kitchen_world;
mod shared;

use anyhow::Context;
use serde_json::Value;
use shared::{CellRuns, OutDir, Table, Timer};
use std::time::Instant;
use teacher::sim::{Scenario, Summary};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Students per scenario (the same students for every teacher).
    #[arg(long, default_value_t = 300)]
    pub students: u64,
    /// First student seed; students use seeds seed..seed+students.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Adaptive rounds H after the initial phase.
    #[arg(long, default_value_t = 24)]
    pub rounds: usize,
    /// Initial interleaved practices per skill N.
    #[arg(long, default_value_t = 2)]
    pub init: usize,
    /// Comma-separated teachers; a strategy may carry `:map` to use estimator A; `oracle` is the
    /// greedy reference that knows the student. [default:
    /// thompson,thompson:map,drift,paper,paper-drift,round-robin,random,fully-assistive,oracle;
    /// kitchen world: thompson,drift,paper,round-robin,random,fully-assistive,random-actions]
    #[arg(long, value_delimiter = ',')]
    pub teachers: Option<Vec<String>>,
    /// Comma-separated scenarios (abstract world: sym, asym, hetero, unlearnable, lazy).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "sym,asym,hetero,unlearnable,lazy"
    )]
    pub scenarios: Vec<String>,
    /// Override the prior mean of the learning rate μ_γ (for calibration runs).
    #[arg(long)]
    pub mu_gamma: Option<f64>,
    /// Override the prior standard deviation of the learning rate σ_γ.
    #[arg(long)]
    pub sigma_gamma: Option<f64>,
    /// Worker threads (default: available parallelism).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write teach-sim.json, teach-sim.csv, curves.csv, curves.svg and curves.png here.
    #[arg(long)]
    pub out_dir: Option<std::path::PathBuf>,
    /// `--world kitchen` and its options (kitchen students; see teach_sim/kitchen_world.rs).
    #[command(flatten)]
    pub kitchen: kitchen_world::KitchenArgs,
}

/// A family of simulated students with its own sessions, columns and files.
trait World: Sync {
    /// A teacher this world can run.
    type Teacher: Copy + Send + Sync;
    /// What one student's session returns.
    type Run: Send;
    /// What a cell keeps beyond the common [`Summary`] and decision time.
    type Extra;
    /// The JSON file's name.
    const JSON: &'static str;
    /// The stem of the curves' CSV, SVG and PNG files.
    const CURVES: &'static str;
    /// Whether the runner draws a progress bar (on a terminal).
    const PROGRESS: bool;

    /// The scenarios, in table order.
    fn scenarios(&self) -> &[Scenario];
    /// The teachers, in row order.
    fn teachers(&self) -> &[Self::Teacher];
    /// A teacher's name, as the tables and files spell it.
    fn teacher_name(&self, teacher: Self::Teacher) -> String;
    /// A scenario's heading (`## ...`) and the start of an error's context.
    fn section(&self, scenario: Scenario) -> String;
    /// Runs one student's session.
    fn session(
        &self,
        scenario: Scenario,
        teacher: Self::Teacher,
        seed: u64,
        timer: &mut Timer,
    ) -> anyhow::Result<Self::Run>;
    /// Summarises one cell's sessions (in student order).
    fn summarise(&self, runs: &[Self::Run]) -> (Summary, Self::Extra);
    /// The lines printed above the tables; `secs` is the wall time of all sessions.
    fn preamble(&self, secs: f64) -> String;
    /// The table's `(header, minimum width)` columns.
    fn columns(&self) -> &'static [(&'static str, usize)];
    /// One table row.
    fn row(&self, cell: &Cell<Self>) -> Vec<String>;
    /// One cell as JSON.
    fn cell_json(&self, cell: &Cell<Self>) -> Value;
    /// The JSON document around the cells.
    fn doc(&self, cells: Vec<Value>) -> Value;
    /// Files written between the JSON and the curves: `(name, contents)`.
    fn tables(&self, cells: &[Cell<Self>]) -> Vec<(String, String)>;
    /// The curves CSV's header line (without newline) and the columns before `scenario`.
    fn curves_csv(&self) -> (&'static str, &'static str);
    /// A panel's title and the round of its initial-phase marker.
    fn panel(&self, scenario: Scenario) -> (String, f64);
    /// The figure's title and y label.
    fn figure(&self) -> (String, &'static str);
}

/// One (scenario, teacher) cell of the experiment.
struct Cell<W: World + ?Sized> {
    scenario: Scenario,
    teacher: W::Teacher,
    summary: Summary,
    median_decide_us: Option<f64>,
    extra: W::Extra,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.students == 0 {
        anyhow::bail!("--students must be at least 1");
    }
    if args.kitchen.is_kitchen() {
        run_world(&kitchen_world::KitchenWorld::new(&args)?, &args)
    } else {
        run_world(&abstract_world::AbstractWorld::new(&args)?, &args)
    }
}

/// The one runner: every (scenario, teacher, student) session on the cli's worker pool, then the
/// tables on stdout and, with `--out-dir`, the files.
fn run_world<W: World>(world: &W, args: &Args) -> anyhow::Result<()> {
    let (scenarios, teachers) = (world.scenarios(), world.teachers());
    let started = Instant::now();
    let runs = shared::run_sessions(
        scenarios.len(),
        teachers.len(),
        args.students,
        args.threads,
        W::PROGRESS,
        |(s, t, i), timer| {
            let seed = args.seed + i;
            world
                .session(scenarios[s], teachers[t], seed, timer)
                .with_context(|| {
                    format!(
                        "{} with {} on student seed {seed}",
                        world.section(scenarios[s]),
                        world.teacher_name(teachers[t])
                    )
                })
        },
    )?;
    let secs = started.elapsed().as_secs_f64();
    let pairs = scenarios
        .iter()
        .flat_map(|&scenario| teachers.iter().map(move |&teacher| (scenario, teacher)));
    let cells: Vec<Cell<W>> = pairs
        .zip(runs)
        .map(|((scenario, teacher), r): (_, CellRuns<W::Run>)| {
            let (summary, extra) = world.summarise(&r.runs);
            Cell {
                scenario,
                teacher,
                summary,
                median_decide_us: r.median_decide_us(),
                extra,
            }
        })
        .collect();
    println!("{}", world.preamble(secs));
    for &sc in scenarios {
        println!("\n## {}", world.section(sc));
        let mut table = Table::new(world.columns());
        for c in cells.iter().filter(|c| c.scenario == sc) {
            table.row(world.row(c));
        }
        print!("{}", table.render());
    }
    if let Some(dir) = &args.out_dir {
        write_outputs(world, &OutDir::create(dir)?, &cells)?;
    }
    Ok(())
}

/// Writes the JSON, the world's tables, the curves CSV and the figure, then says which.
fn write_outputs<W: World>(world: &W, out: &OutDir, cells: &[Cell<W>]) -> anyhow::Result<()> {
    let doc = world.doc(cells.iter().map(|c| world.cell_json(c)).collect());
    let mut files = vec![(W::JSON.to_string(), serde_json::to_string_pretty(&doc)?)];
    files.extend(world.tables(cells));
    let (header, prefix) = world.curves_csv();
    let mut curves = format!("{header}\n");
    for c in cells {
        // Coach's own names, but through the CSV rule all the same (docs/study-config.md, "Export").
        let teacher = world.teacher_name(c.teacher);
        let teacher = study::export::safe_cell(&teacher);
        let scenario = study::export::safe_cell(c.scenario.name());
        for (r, y) in c.summary.mean_curve.iter().enumerate() {
            curves += &format!("{prefix}{scenario},{teacher},{r},{y:.6}\n");
        }
    }
    files.push((format!("{}.csv", W::CURVES), curves));
    for (name, text) in &files {
        out.write(name, text.as_bytes())?;
    }
    let panels = world
        .scenarios()
        .iter()
        .map(|&sc| {
            let (title, marker) = world.panel(sc);
            ::plot::Panel {
                title,
                marker: Some(marker),
                series: cells
                    .iter()
                    .filter(|c| c.scenario == sc)
                    .map(|c| ::plot::Series {
                        name: world.teacher_name(c.teacher),
                        ys: c.summary.mean_curve.clone(),
                    })
                    .collect(),
            }
        })
        .collect();
    let (title, y_label) = world.figure();
    let figure = ::plot::Figure {
        title,
        x_label: "round".into(),
        y_label: y_label.into(),
        marker_label: "adaptive".into(),
        panels,
    };
    out.write_figure(W::CURVES, &figure)?;
    let mut names: Vec<String> = files.into_iter().map(|(name, _)| name).collect();
    names.extend(["svg", "png"].map(|ext| format!("{}.{ext}", W::CURVES)));
    eprintln!("wrote {} to {}", names.join(", "), out.path().display());
    Ok(())
}
