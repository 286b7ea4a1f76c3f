//! `coach train-bc`: behaviour cloning from recorded play, written as an ONNX policy file.
//!
//! Reads the examples (docs/bc.md): the reference's human-trials CSV (human players' steps), a
//! study's data directory (the steps of the player the log header names `human`), or `coach play`
//! logs (the players `--players` picks, default all). Every game must be on `--layout` with the same
//! dynamics; games and logs of other layouts in a CSV or a directory are skipped (a CSV or a study
//! holds many layouts), a session log named on the command line of another layout is refused.
//! `--layout` may be repeated: the featurized encoding is the same size on every two-pot layout, so
//! one model learns from the games of all of them (and plays on any layout). Training is the `bc`
//! crate's; this module only reads files, prints progress and writes the result.

use anyhow::{bail, Context};
use encodings::Featurizer;
use indicatif::{ProgressBar, ProgressStyle};
use kitchen::{Action, Kitchen, State};
use sessionlog::Dynamics;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use trajectories::{
    check_human_layout, episode_from_human_game, human_trials_from_csv, reference_layout_name,
};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Where the examples come from: human-trials CSV files, session logs (`.jsonl`), directories of
    /// logs, or a study's data directory (repeatable; read in the order given).
    #[arg(long, required = true, num_args = 1..)]
    data: Vec<PathBuf>,
    /// The layout every game was played on (name or path); repeat it (or give a comma-separated
    /// list) to train one model on the games of several layouts.
    #[arg(long, required = true, value_delimiter = ',', num_args = 1..)]
    layout: Vec<String>,
    /// The games were played under the old dynamics (the 2019 human data was).
    #[arg(long)]
    old_dynamics: bool,
    /// Which player indices give examples, comma-separated. Default: the players marked human (CSV
    /// `player_i_is_human`, or `human` in a log header), or every player when none is.
    #[arg(long, value_delimiter = ',')]
    players: Option<Vec<usize>>,
    /// Seed of the initial weights and the epoch shuffles.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Most epochs (the recipe's 100 by default; early stopping usually ends sooner).
    #[arg(long, default_value_t = 100)]
    max_epochs: usize,
    /// Adam's initial learning rate (the reference's 1e-3).
    #[arg(long, default_value_t = 1e-3)]
    learning_rate: f64,
    /// Decoupled (AdamW) weight decay; 0, plain Adam, is the reference's.
    #[arg(long, default_value_t = 0.0)]
    weight_decay: f64,
    /// Held-out games to report the trained model's NLL and accuracy on (same kinds of path as --data; not
    /// used for training or early stopping).
    #[arg(long, num_args = 1..)]
    test_data: Vec<PathBuf>,
    /// The ONNX file to write.
    #[arg(long)]
    out: PathBuf,
    /// Extra directory to look for layouts in (repeatable; searched first).
    #[arg(long)]
    layouts_dir: Vec<PathBuf>,
}

/// What the examples are drawn from, and how many each file gave.
struct Reader<'a> {
    kitchen: &'a Kitchen,
    featurizer: &'a Featurizer,
    players: Option<&'a [usize]>,
    data: bc::Dataset,
    /// Training on several layouts: a log named on the command line of another layout is left to
    /// that layout's reader instead of refused.
    several: bool,
}

impl Reader<'_> {
    fn players_for(&self, marked_human: &[bool]) -> Vec<usize> {
        match self.players {
            Some(p) => p.to_vec(),
            None if marked_human.iter().any(|h| *h) => (0..marked_human.len())
                .filter(|&i| marked_human[i])
                .collect(),
            None => (0..marked_human.len()).collect(),
        }
    }

    fn check_players(&self, players: &[usize], n: usize) -> anyhow::Result<()> {
        if let Some(p) = players.iter().find(|&&p| p >= n) {
            bail!("--players {p}: the layout has {n} players");
        }
        Ok(())
    }

    fn add(
        &mut self,
        states: &[State],
        actions: &[Vec<Action>],
        players: &[usize],
    ) -> anyhow::Result<usize> {
        Ok(bc::add_episode(
            &mut self.data,
            self.featurizer,
            states,
            actions,
            players,
        )?)
    }

    /// A human-trials CSV: its games on our layout, the human players' steps.
    fn csv(&mut self, path: &Path) -> anyhow::Result<String> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {name}"))?;
        let games = human_trials_from_csv(&text).with_context(|| name.clone())?;
        let ours = &self.kitchen.layout().name;
        let (mut used, mut skipped, mut examples) = (0, 0, 0);
        for game in &games {
            if reference_layout_name(&game.layout_name) != ours.as_str() {
                skipped += 1;
                continue;
            }
            check_human_layout(self.kitchen, game).with_context(|| name.clone())?;
            let ep = episode_from_human_game(self.kitchen, game).with_context(|| name.clone())?;
            let human = game.steps.first().map_or([false; 2], |s| s.player_is_human);
            let players = self.players_for(&human);
            self.check_players(&players, self.kitchen.num_players())?;
            examples += self
                .add(&ep.states, &ep.actions, &players)
                .with_context(|| format!("{name}: trial {}", game.trial_id))?;
            used += 1;
        }
        Ok(format!(
            "{name}: {used} games on {ours}, {examples} examples ({skipped} games on other layouts skipped)"
        ))
    }

    /// A session log: replayed from its header, the chosen players' steps. A log whose layout has
    /// another name is refused, or with `skip_other_layouts` skipped (`Ok(None)`).
    fn log(&mut self, path: &Path, skip_other_layouts: bool) -> anyhow::Result<Option<usize>> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {name}"))?;
        let log = sessionlog::read(&text).with_context(|| name.clone())?;
        let h = &log.header;
        let ours = self.kitchen.layout();
        if skip_other_layouts && h.layout.name != ours.name {
            return Ok(None);
        }
        let (theirs, _) = sessionlog::setup(h).map_err(|d| anyhow::anyhow!("{name}: {d}"))?;
        if h.layout.name != ours.name || theirs.layout().grid_string() != ours.grid_string() {
            bail!(
                "{name}: the game was played on layout {:?}, not on --layout {:?}",
                h.layout.name,
                ours.name
            );
        }
        let old = h.dynamics == Dynamics::Old;
        if old != ours.old_dynamics {
            bail!(
                "{name}: the game was played under the {} dynamics, but training is for the {} \
                 (--old-dynamics)",
                if old { "old" } else { "new" },
                if ours.old_dynamics { "old" } else { "new" }
            );
        }
        let mut states = Vec::with_capacity(log.steps.len() + 1);
        sessionlog::verify_with(&log, |_, s| states.push(s.clone()))
            .map_err(|d| anyhow::anyhow!("{name}: {d}"))?;
        states.truncate(log.steps.len());
        let actions: Vec<Vec<Action>> = log.steps.iter().map(|r| r.joint_action.clone()).collect();
        let human: Vec<bool> = h.agents.iter().map(|a| a == "human").collect();
        let players = self.players_for(&human);
        self.check_players(&players, h.agents.len())?;
        let n = self
            .add(&states, &actions, &players)
            .with_context(|| name.clone())?;
        Ok(Some(n))
    }

    /// Every path in turn (file or directory), with one summary line each on stderr.
    fn read_all(&mut self, paths: &[PathBuf]) -> anyhow::Result<()> {
        for path in paths {
            let line = if path.is_dir() {
                self.dir(path)?
            } else if has_ext(path, "csv") {
                self.csv(path)?
            } else if path.is_file() {
                let n = self.log(path, self.several)?.unwrap_or(0);
                format!("{}: {n} examples", path.display())
            } else {
                bail!("{}: no such file or directory", path.display());
            };
            eprintln!("{line}");
        }
        Ok(())
    }

    /// A directory: a study's `participants/*/*.jsonl`, or the `.jsonl` and `.csv` files in it.
    fn dir(&mut self, path: &Path) -> anyhow::Result<String> {
        let files = data_files(path, &["jsonl", "csv"])?;
        if files.is_empty() {
            bail!(
                "{}: no session logs (.jsonl) or CSV files found",
                path.display()
            );
        }
        let (mut logs, mut skipped, mut examples) = (0, 0, 0);
        for (f, _) in &files {
            if has_ext(f, "csv") {
                eprintln!("{}", self.csv(f)?);
            } else {
                match self.log(f, true)? {
                    Some(n) => {
                        examples += n;
                        logs += 1;
                    }
                    None => skipped += 1,
                }
            }
        }
        Ok(format!(
            "{}: {logs} session logs, {examples} examples ({skipped} logs of other layouts skipped)",
            path.display()
        ))
    }
}

/// The files of a data directory, each with the participant whose directory holds it
/// (`study::store::participant_of`): a study's game logs as its store lists them
/// (`study::store::game_logs`), or else the files in `dir` whose extension is one of `exts`, sorted.
pub(super) fn data_files(
    dir: &Path,
    exts: &[&str],
) -> anyhow::Result<Vec<(PathBuf, Option<study::ParticipantId>)>> {
    if let Some(logs) = study::store::game_logs(dir)? {
        return Ok(logs
            .into_iter()
            .map(|l| (l.path, Some(l.participant)))
            .collect());
    }
    Ok(sorted_entries(dir)?
        .into_iter()
        .filter(|f| exts.iter().any(|e| has_ext(f, e)))
        .map(|f| {
            let participant = study::store::participant_of(&f);
            (f, participant)
        })
        .collect())
}

fn has_ext(p: &Path, ext: &str) -> bool {
    p.is_file() && p.extension().is_some_and(|e| e == ext)
}

fn sorted_entries(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut v = std::fs::read_dir(dir)
        .with_context(|| format!("reading directory {}", dir.display()))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<Vec<_>, _>>()
        .with_context(|| format!("reading directory {}", dir.display()))?;
    v.sort();
    Ok(v)
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut kitchens = Vec::with_capacity(args.layout.len());
    for name in &args.layout {
        let layout = layouts::find(name, &args.layouts_dir)?;
        let old = layout.old_dynamics || args.old_dynamics;
        kitchens.push(Kitchen::new(layout.with_old_dynamics(old)?)?);
    }
    let kitchen = &kitchens[0];
    let old = kitchen.layout().old_dynamics;
    if let Some(k) = kitchens.iter().find(|k| k.layout().old_dynamics != old) {
        bail!(
            "--layout {}: under the {} dynamics, but {} is under the {} (one model, one dynamics)",
            k.layout().name,
            if old { "new" } else { "old" },
            kitchen.layout().name,
            if old { "old" } else { "new" }
        );
    }
    let mut per_layout = Vec::with_capacity(kitchens.len());
    let mut test = bc::Dataset::new(0);
    for k in &kitchens {
        let featurizer = Featurizer::new(k, 2)?;
        if test.dim() == 0 {
            test = bc::Dataset::new(featurizer.len());
        } else if featurizer.len() != test.dim() {
            bail!(
                "--layout {}: {} features, but {} has {} (the layouts cannot share one model)",
                k.layout().name,
                featurizer.len(),
                kitchen.layout().name,
                test.dim()
            );
        }
        let mut reader = Reader {
            kitchen: k,
            featurizer: &featurizer,
            players: args.players.as_deref(),
            data: bc::Dataset::new(featurizer.len()),
            several: kitchens.len() > 1,
        };
        reader.read_all(&args.data)?;
        if kitchens.len() > 1 && reader.data.is_empty() {
            bail!(
                "no examples: none of the data was played on layout {}",
                k.layout().name
            );
        }
        per_layout.push(std::mem::replace(&mut reader.data, test));
        // The test examples of every layout go on into the same dataset.
        reader.read_all(&args.test_data)?;
        test = reader.data;
    }
    let data = validation_from_every_layout(per_layout, bc::Recipe::default().validation_split)?;
    if data.is_empty() {
        bail!(
            "no examples: none of the data was played on layout {}",
            args.layout.join(", ")
        );
    }
    let counts = data.action_counts();
    println!(
        "{} examples of {} features; actions N S E W stay interact: {:?}",
        data.len(),
        data.dim(),
        counts
    );

    let recipe = bc::Recipe {
        max_epochs: args.max_epochs,
        learning_rate: args.learning_rate,
        weight_decay: args.weight_decay,
        ..bc::Recipe::default()
    };
    let lr_ok = recipe.learning_rate > 0.0 && recipe.learning_rate.is_finite();
    let wd_ok = recipe.weight_decay >= 0.0 && recipe.weight_decay.is_finite();
    if !lr_ok || !wd_ok {
        bail!(
            "--learning-rate must be positive and --weight-decay non-negative (got {} and {})",
            recipe.learning_rate,
            recipe.weight_decay
        );
    }
    // The baseline every NLL is set beside: the action frequencies of all the training data.
    let prior = bc::FrequencyPrior::fit(&data);
    let bar = if std::io::stderr().is_terminal() {
        let style = ProgressStyle::with_template("{bar:40} epoch {pos}/{len} {msg}")
            .expect("static template");
        ProgressBar::new(recipe.max_epochs as u64).with_style(style)
    } else {
        ProgressBar::hidden()
    };
    let trained = bc::train(&data, &recipe, args.seed, |r| {
        let line = format!(
            "epoch {:3}: train loss {:.4} acc {:.4} | val loss {:.4} acc {:.4} | lr {:.1e}",
            r.epoch, r.train_loss, r.train_accuracy, r.val_loss, r.val_accuracy, r.learning_rate
        );
        // On a terminal the bar prints the line above itself; otherwise plain stdout.
        if bar.is_hidden() {
            println!("{line}");
        } else {
            bar.println(line);
        }
        bar.set_message(format!("val acc {:.3}", r.val_accuracy));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let best = trained.best();
    let stop = match trained.stop {
        bc::Stop::MaxEpochs => "max epochs",
        bc::Stop::EarlyStopping => "early stopping",
    };
    let data_list = args
        .data
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(",");
    let mut meta: Vec<(String, String)> = vec![
        ("coach.layout".into(), kitchen.layout().name.clone()),
        (
            "coach.dynamics".into(),
            if old { "old" } else { "new" }.into(),
        ),
        ("coach.bc.seed".into(), args.seed.to_string()),
        ("coach.bc.data".into(), data_list),
        ("coach.bc.examples".into(), data.len().to_string()),
        ("coach.bc.epochs".into(), trained.history.len().to_string()),
        ("coach.bc.best_epoch".into(), trained.best_epoch.to_string()),
        (
            "coach.bc.validation_accuracy".into(),
            format!("{:.6}", best.val_accuracy),
        ),
        (
            "coach.bc.validation_loss".into(),
            format!("{:.6}", best.val_loss),
        ),
    ];
    let (_, val_set) = data.split_validation(recipe.validation_split);
    let val = bc::HeldOut::evaluate(&trained.model, &prior, &val_set)?;
    meta.push(("coach.bc.validation_nll".into(), format!("{:.6}", val.nll)));
    meta.push((
        "coach.bc.learning_rate".into(),
        recipe.learning_rate.to_string(),
    ));
    meta.push((
        "coach.bc.weight_decay".into(),
        recipe.weight_decay.to_string(),
    ));
    meta.push((
        "coach.bc.prior".into(),
        prior
            .probs
            .iter()
            .map(|p| format!("{p:.6}"))
            .collect::<Vec<_>>()
            .join(","),
    ));
    let held_out = if test.is_empty() {
        None
    } else {
        Some(bc::HeldOut::evaluate(&trained.model, &prior, &test)?)
    };
    if let Some(t) = &held_out {
        meta.push((
            "coach.bc.test_accuracy".into(),
            format!("{:.6}", t.accuracy),
        ));
        meta.push(("coach.bc.test_examples".into(), test.len().to_string()));
        meta.push(("coach.bc.test_nll".into(), format!("{:.6}", t.nll)));
        meta.push((
            "coach.bc.test_prior_nll".into(),
            format!("{:.6}", t.prior_nll),
        ));
        meta.push((
            "coach.bc.test_always_stay_accuracy".into(),
            format!("{:.6}", t.always_stay_accuracy),
        ));
    }
    let meta_ref: Vec<(&str, &str)> = meta.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    let bytes = bc::onnx(&trained.model, &meta_ref)?;
    std::fs::write(&args.out, &bytes).with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "{}: {} epochs ({stop}), kept epoch {} (lowest validation NLL): validation accuracy {:.4}, NLL {:.4} \
         ({} training, {} validation examples)",
        args.out.display(),
        trained.history.len(),
        trained.best_epoch,
        best.val_accuracy,
        best.val_loss,
        trained.train_examples,
        trained.val_examples
    );
    println!("{}", held_out_line("validation", &val));
    if let Some(t) = &held_out {
        println!("{}", held_out_line("test", t));
        println!(
            "test accuracy {:.4} on {} held-out examples",
            t.accuracy, t.examples
        );
    }
    Ok(())
}

/// The examples of every layout as one dataset whose last `fraction` (the validation split the
/// `bc` crate takes off the end) is the last part of each layout's examples: training parts in
/// layout order, then validation parts in layout order, so early stopping sees every layout. One
/// layout's dataset is returned as it is.
fn validation_from_every_layout(
    mut parts: Vec<bc::Dataset>,
    fraction: f64,
) -> anyhow::Result<bc::Dataset> {
    if parts.len() == 1 {
        return Ok(parts.remove(0));
    }
    let total: usize = parts.iter().map(bc::Dataset::len).sum();
    let want = ((total as f64) * fraction.clamp(0.0, 1.0)).floor() as usize;
    let mut val: Vec<usize> = parts
        .iter()
        .map(|d| ((d.len() as f64) * fraction.clamp(0.0, 1.0)).floor() as usize)
        .collect();
    // Floors per layout fall short of the whole's floor by less than one per layout.
    let short = want.saturating_sub(val.iter().sum());
    for (v, d) in val.iter_mut().zip(&parts).take(short) {
        *v = (*v + 1).min(d.len());
    }
    let mut out = bc::Dataset::new(parts[0].dim());
    for (d, v) in parts.iter().zip(&val) {
        out.extend(&d.slice(0..d.len() - v))?;
    }
    for (d, v) in parts.iter().zip(&val) {
        out.extend(&d.slice(d.len() - v..d.len()))?;
    }
    Ok(out)
}

/// One line of held-out figures: the model's NLL beside the frequency prior's, then accuracy
/// beside always-stay's.
fn held_out_line(what: &str, h: &bc::HeldOut) -> String {
    format!(
        "{what}: NLL {:.4} per action (frequency prior {:.4}, ratio {:.3}); accuracy {:.4} \
         (always stay {:.4}); {} examples",
        h.nll,
        h.prior_nll,
        h.ratio(),
        h.accuracy,
        h.always_stay_accuracy,
        h.examples
    )
}

#[cfg(test)]
mod tests {
    use super::validation_from_every_layout;
    use kitchen::Action;

    fn labelled(n: usize, action: Action) -> bc::Dataset {
        let mut d = bc::Dataset::new(1);
        for i in 0..n {
            d.push(&[i as f32], action).unwrap();
        }
        d
    }

    #[test]
    fn the_validation_tail_holds_the_end_of_every_layout() {
        let parts = vec![labelled(10, Action::Stay), labelled(7, Action::Interact)];
        // 17 examples, a quarter held out: floor(4.25) = 4, from floors 2 + 1 plus one more.
        let all = validation_from_every_layout(parts, 0.25).unwrap();
        assert_eq!(all.len(), 17);
        let (_, val) = all.split_validation(0.25);
        let got: Vec<(u32, f32)> = (0..val.len())
            .map(|i| (val.label(i), val.input(i)[0]))
            .collect();
        let (stay, interact) = (Action::Stay.index() as u32, Action::Interact.index() as u32);
        assert_eq!(
            got,
            vec![(stay, 7.0), (stay, 8.0), (stay, 9.0), (interact, 6.0)]
        );
        // One layout is left as it is.
        let one = validation_from_every_layout(vec![labelled(5, Action::Stay)], 0.25).unwrap();
        assert_eq!(one.inputs(), &[0.0, 1.0, 2.0, 3.0, 4.0]);
    }
}
