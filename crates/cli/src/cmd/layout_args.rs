//! The layout arguments the subcommands share, and loading the kitchen they name.

use std::path::PathBuf;

use kitchen::Kitchen;

/// The layout arguments the benchmarks and the demo share (`--layout`, default `cramped_room`, and
/// `--layouts-dir`); [`KitchenArgs`] is the same with `--layout` required and `--old-dynamics`.
#[derive(clap::Args)]
pub struct LayoutArgs {
    /// Layout name or .layout path.
    #[arg(long, default_value = "cramped_room")]
    pub layout: String,
    /// Extra directory to look for NAME.layout in (repeatable).
    #[arg(long = "layouts-dir")]
    pub layouts_dir: Vec<PathBuf>,
}

impl LayoutArgs {
    /// Loads the named layout as a kitchen (see [`load_kitchen`]).
    pub fn load(&self, old_dynamics: bool) -> anyhow::Result<Kitchen> {
        load_kitchen(&self.layout, &self.layouts_dir, old_dynamics)
    }
}

/// Loads the layout named on the command line, with `--old-dynamics` applied, as a kitchen.
pub fn load_kitchen(layout: &str, dirs: &[PathBuf], old_dynamics: bool) -> anyhow::Result<Kitchen> {
    let mut layout = layouts::find(layout, dirs)?;
    if old_dynamics {
        layout = layout.with_old_dynamics(true)?;
    }
    Ok(Kitchen::new(layout)?)
}

/// The kitchen arguments of the commands that need a layout named (`coach rollout`, `coach encode`).
#[derive(clap::Args)]
pub struct KitchenArgs {
    /// Layout name (looked up in --layouts-dir, ./layouts, then the built-in set) or a .layout path.
    #[arg(long)]
    pub layout: String,
    /// Extra directory to look for NAME.layout in (repeatable; searched first).
    #[arg(long = "layouts-dir")]
    pub layouts_dir: Vec<PathBuf>,
    /// Use the old dynamics (cooking starts by itself at three ingredients).
    #[arg(long)]
    pub old_dynamics: bool,
}

impl KitchenArgs {
    /// Loads the named layout as a kitchen, with `--old-dynamics` applied.
    pub fn load(&self) -> anyhow::Result<Kitchen> {
        load_kitchen(&self.layout, &self.layouts_dir, self.old_dynamics)
    }
}
