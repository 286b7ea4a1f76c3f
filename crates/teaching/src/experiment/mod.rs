//! The offline teaching experiment behind `coach teach-sim`: every teacher meets the same seeded
//! simulated students in every scenario, and each (scenario, teacher) cell is summarised into a
//! table row, a JSON cell, CSV lines and a learning curve.
//!
//! A [`World`] is a family of simulated students: the abstract ones of `teacher::sim`
//! ([`AbstractWorld`]) or kitchen students playing beside bots ([`KitchenWorld`]). A world says what
//! one session is, what a cell summarises, its table columns and its file contents; [`cells`],
//! [`report`], [`files`] and [`figure`] turn any world's runs into what the command prints and
//! writes. This module owns that pure part. The shell (`coach teach-sim`) parses the arguments,
//! runs the sessions on its worker pool with a clock for the decision times, and writes the files.

mod abstract_world;
mod kitchen_world;
mod table;

pub use abstract_world::AbstractWorld;
pub use kitchen_world::{KitchenExtra, KitchenTeacher, KitchenWorld};
pub use table::{opt, Table, TEACHER_WIDTH};

use serde_json::Value;
use teacher::sim::{DecisionTimer, Scenario, Summary};

/// A family of simulated students with its own sessions, columns and files.
pub trait World: Sync {
    /// A teacher this world can run.
    type Teacher: Copy + Send + Sync;
    /// What one student's session returns.
    type Run: Send;
    /// What a cell keeps beyond the common [`Summary`] and decision time.
    type Extra;
    /// Why a session failed.
    type Error: std::error::Error + Send + Sync + 'static;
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
    /// Runs one student's session, timing each decision with `timer`.
    fn session<T: DecisionTimer>(
        &self,
        scenario: Scenario,
        teacher: Self::Teacher,
        seed: u64,
        timer: &mut T,
    ) -> Result<Self::Run, Self::Error>;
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
pub struct Cell<W: World + ?Sized> {
    /// The scenario.
    pub scenario: Scenario,
    /// The teacher.
    pub teacher: W::Teacher,
    /// The common summary of its sessions.
    pub summary: Summary,
    /// The median decision time in microseconds (None when nothing was timed).
    pub median_decide_us: Option<f64>,
    /// What the world keeps beyond the summary.
    pub extra: W::Extra,
}

/// The cells of `runs`, which hold each (scenario, teacher) pair's sessions and median decision
/// time, scenario-major and teacher-minor as [`World::scenarios`] and [`World::teachers`] list them.
pub fn cells<W: World>(world: &W, runs: Vec<(Vec<W::Run>, Option<f64>)>) -> Vec<Cell<W>> {
    let pairs = world.scenarios().iter().flat_map(|&scenario| {
        world
            .teachers()
            .iter()
            .map(move |&teacher| (scenario, teacher))
    });
    pairs
        .zip(runs)
        .map(|((scenario, teacher), (runs, median_decide_us))| {
            let (summary, extra) = world.summarise(&runs);
            Cell {
                scenario,
                teacher,
                summary,
                median_decide_us,
                extra,
            }
        })
        .collect()
}

/// What the command prints: the preamble (`secs` is the wall time of all sessions), then one
/// `## section` and markdown table per scenario.
pub fn report<W: World>(world: &W, cells: &[Cell<W>], secs: f64) -> String {
    let mut out = format!("{}\n", world.preamble(secs));
    for &sc in world.scenarios() {
        out += &format!("\n## {}\n", world.section(sc));
        let mut table = Table::new(world.columns());
        for c in cells.iter().filter(|c| c.scenario == sc) {
            table.row(world.row(c));
        }
        out += &table.render();
    }
    out
}

/// The text files, in the order they are written: the JSON, the world's tables and the curves CSV,
/// as `(name, contents)`.
pub fn files<W: World>(world: &W, cells: &[Cell<W>]) -> serde_json::Result<Vec<(String, String)>> {
    let doc = world.doc(cells.iter().map(|c| world.cell_json(c)).collect());
    let mut files = vec![(W::JSON.to_string(), serde_json::to_string_pretty(&doc)?)];
    files.extend(world.tables(cells));
    let (header, prefix) = world.curves_csv();
    let mut curves = format!("{header}\n");
    for c in cells {
        // Coach's own names, but through the CSV rule all the same (docs/study-config.md, "Export").
        let teacher = world.teacher_name(c.teacher);
        let teacher = report::safe_cell(&teacher);
        let scenario = report::safe_cell(c.scenario.name());
        for (r, y) in c.summary.mean_curve.iter().enumerate() {
            curves += &format!("{prefix}{scenario},{teacher},{r},{y:.6}\n");
        }
    }
    files.push((format!("{}.csv", W::CURVES), curves));
    Ok(files)
}

/// The learning curves: one panel per scenario, one line per teacher.
pub fn figure<W: World>(world: &W, cells: &[Cell<W>]) -> plot::Figure {
    let panels = world
        .scenarios()
        .iter()
        .map(|&sc| {
            let (title, marker) = world.panel(sc);
            plot::Panel {
                title,
                marker: Some(marker),
                series: cells
                    .iter()
                    .filter(|c| c.scenario == sc)
                    .map(|c| plot::Series {
                        name: world.teacher_name(c.teacher),
                        ys: c.summary.mean_curve.clone(),
                    })
                    .collect(),
            }
        })
        .collect();
    let (title, y_label) = world.figure();
    plot::Figure {
        title,
        x_label: "round".into(),
        y_label: y_label.into(),
        marker_label: "adaptive".into(),
        panels,
    }
}
