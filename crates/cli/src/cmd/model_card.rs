//! `coach model-card`: model cards (`models/<name>.json`, the `modelcard` crate) made from
//! measurements, checked by recomputing them, and tabled for `models/README.md`.
//!
//! - `make MODEL.onnx ...` hashes the model (and its data), measures its held-out NLL on human
//!   games (when given) and its scores in play, and writes the card beside the model.
//! - `check CARD...` recomputes a card's hash and figures and fails, naming each figure, when one
//!   differs beyond the card's tolerance (`--data-dir` finds held-out data by its hash).
//! - `table DIR` prints the table of every card in `DIR`; `--check FILE` fails unless FILE holds it.
//!
//! Scores are played here exactly as `coach play` plays them (episode `i` seeded
//! `seed + i·0x9E3779B97F4A7C15`, the same agents, horizon and RNG), so `coach play` with the
//! card's settings gives the same games (the card test does that through the binary).

use anyhow::{bail, Context};
use bots::{Agent, AgentRng};
use encodings::{Featurizer, Kind as EncKind, Lossless};
use kitchen::Kitchen;
use modelcard::{
    Data, DataFile, Dynamics, Encoding, Figures, HeldOut, Kind, MadeBy, ModelCard, Pairing, Play,
    Tolerance,
};
use rand::SeedableRng;
use std::path::{Path, PathBuf};
use trajectories::{
    check_human_layout, episode_from_human_game, human_trials_from_csv, reference_layout_name,
};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(clap::Subcommand)]
enum Cmd {
    /// Measure a model and write its card (`MODEL.json` beside `MODEL.onnx`).
    Make(Box<MakeArgs>),
    /// Recompute cards' hashes and figures; fail on any that differs beyond the card's tolerance.
    Check(CheckArgs),
    /// Print the markdown table of every card in a directory (or check a file holds it).
    Table(TableArgs),
}

/// `coach model-card make`.
#[derive(clap::Args)]
struct MakeArgs {
    /// The model file (`.onnx`); the card is written beside it as `.json`.
    model: PathBuf,
    /// bc, ppo_sp or ppo_bc.
    #[arg(long)]
    kind: String,
    /// One sentence: what the model is and what it is for.
    #[arg(long)]
    summary: String,
    /// The layout (default: the model's `coach.layout` metadata).
    #[arg(long)]
    layout: Option<String>,
    /// Old dynamics (default: the model's `coach.dynamics` metadata, else new).
    #[arg(long)]
    old_dynamics: bool,
    /// Measure under the new dynamics even when the model's `coach.dynamics` says old (a model
    /// played off the dynamics it learnt under; say so in --summary).
    #[arg(long, conflicts_with = "old_dynamics")]
    new_dynamics: bool,
    /// The exact command that made the model.
    #[arg(long)]
    made_by: String,
    /// The training seed.
    #[arg(long)]
    seed: u64,
    /// Training budget: epochs or steps, and wall time on which machine.
    #[arg(long)]
    budget: String,
    /// The human-trials CSV the model learnt from (hashed; its games on the layout are counted).
    #[arg(long)]
    train_data: Option<PathBuf>,
    /// The layouts the model learnt on, when not the card's (a model trained on several layouts
    /// and measured on another): --train-data's games are counted on these, under the dynamics of
    /// the model's `coach.dynamics` metadata.
    #[arg(long, value_delimiter = ',', requires = "train_data")]
    data_layouts: Vec<String>,
    /// Where the data came from, in words.
    #[arg(long, requires = "train_data")]
    data_source: Option<String>,
    /// The data's split (`train`, `test`).
    #[arg(long, requires = "train_data")]
    split: Option<String>,
    /// The source file the CSV was converted from (hashed too).
    #[arg(long, requires = "train_data")]
    source_file: Option<PathBuf>,
    /// The command that converted the source to the CSV.
    #[arg(long, requires = "train_data")]
    conversion: Option<String>,
    /// Held-out human-trials CSV to measure the NLL on (never trained on).
    #[arg(long)]
    held_out: Option<PathBuf>,
    /// The data the frequency prior is fitted on (default: --train-data).
    #[arg(long, requires = "held_out")]
    prior_data: Option<PathBuf>,
    /// The partner model a ppo_bc trained with.
    #[arg(long)]
    partner: Option<PathBuf>,
    /// The held-out human proxy to score with (omit for the proxy itself).
    #[arg(long)]
    h_proxy: Option<PathBuf>,
    /// Options for the model's agent name, e.g. `?unstick=true`.
    #[arg(long, default_value = "")]
    agent_options: String,
    /// Options for the human proxy's agent name.
    #[arg(long, default_value = "?unstick=true")]
    h_proxy_options: String,
    /// Games per seat order of each pairing.
    #[arg(long, default_value_t = 10)]
    episodes: usize,
    /// Steps per game.
    #[arg(long, default_value_t = 400)]
    horizon: u32,
    /// `coach play --seed` of every pairing.
    #[arg(long, default_value_t = 1)]
    play_seed: u64,
    /// Allowed difference on a recomputed mean score (points).
    #[arg(long, default_value_t = 0.5)]
    score_tolerance: f64,
    /// Allowed difference on a recomputed NLL, ratio or accuracy.
    #[arg(long, default_value_t = 1e-4)]
    nll_tolerance: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

/// `coach model-card check`.
#[derive(clap::Args)]
struct CheckArgs {
    /// Cards to check.
    #[arg(required = true)]
    cards: Vec<PathBuf>,
    /// A directory holding the held-out and prior data (found by sha256); without it, or when the
    /// files are not there, the held-out figures are not recomputed (and that is said).
    #[arg(long)]
    data_dir: Option<PathBuf>,
    /// Recompute only the held-out figures (not the scores, which `coach play` can recompute).
    #[arg(long)]
    held_out_only: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

/// `coach model-card table`.
#[derive(clap::Args)]
struct TableArgs {
    /// The directory of cards (`*.json`).
    dir: PathBuf,
    /// Fail unless this file contains the table exactly.
    #[arg(long)]
    check: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.cmd {
        Cmd::Make(a) => make(*a),
        Cmd::Check(a) => check(a),
        Cmd::Table(a) => table(a),
    }
}

fn sha_of(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(modelcard::sha256_hex(&bytes))
}

/// A data file by its name (not its scratch directory) and hash.
fn data_file(role: &str, path: &Path) -> anyhow::Result<DataFile> {
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    Ok(DataFile {
        role: role.into(),
        name,
        sha256: sha_of(path)?,
    })
}

/// The file name relative to `dir` when inside it, else as given.
fn relative(path: &Path, dir: &Path) -> String {
    path.strip_prefix(dir).unwrap_or(path).display().to_string()
}

/// The value of an ONNX model's metadata key, if it has it.
pub(crate) fn meta<'a>(policy: &'a bots::OnnxPolicy, key: &str) -> Option<&'a str> {
    policy
        .metadata()
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

fn parse_kind(s: &str) -> anyhow::Result<Kind> {
    Ok(match s {
        "bc" => Kind::Bc,
        "ppo_sp" => Kind::PpoSp,
        "ppo_bc" => Kind::PpoBc,
        other => bail!("--kind {other:?}: expected bc, ppo_sp or ppo_bc"),
    })
}

fn kitchen_for(layout: &str, old: bool) -> anyhow::Result<Kitchen> {
    let layout = layouts::find(layout, &[])?;
    let old = layout.old_dynamics || old;
    Ok(Kitchen::new(layout.with_old_dynamics(old)?)?)
}

/// The games of `csv` on the kitchen's layout, as (states, actions, human players).
type Game = (Vec<kitchen::State>, Vec<Vec<kitchen::Action>>, Vec<usize>);

fn human_games(kitchen: &Kitchen, csv: &Path) -> anyhow::Result<Vec<Game>> {
    let name = csv.display().to_string();
    let text = std::fs::read_to_string(csv).with_context(|| format!("reading {name}"))?;
    let games = human_trials_from_csv(&text).with_context(|| name.clone())?;
    let ours = &kitchen.layout().name;
    let mut out = Vec::new();
    for g in games
        .iter()
        .filter(|g| reference_layout_name(&g.layout_name) == ours.as_str())
    {
        check_human_layout(kitchen, g).with_context(|| name.clone())?;
        let ep = episode_from_human_game(kitchen, g).with_context(|| name.clone())?;
        let human = g.steps.first().map_or([false; 2], |s| s.player_is_human);
        let players: Vec<usize> = (0..2).filter(|&p| human[p]).collect();
        out.push((ep.states, ep.actions, players));
    }
    if out.is_empty() {
        bail!("{name}: no games on layout {ours}");
    }
    Ok(out)
}

/// Action counts of every human step.
fn counts(games: &[Game]) -> [usize; 6] {
    let mut c = [0; 6];
    for (_, actions, players) in games {
        for joint in actions {
            for &p in players {
                c[joint[p].index()] += 1;
            }
        }
    }
    c
}

/// Encodes one player's view of a state into a buffer.
type Encode = dyn Fn(&kitchen::State, usize, &mut [f32]) -> anyhow::Result<()>;

/// The held-out figures of `policy` on `held` with the prior fitted on `prior`.
fn held_out(
    kitchen: &Kitchen,
    policy: &bots::OnnxPolicy,
    kind: Kind,
    held: &Path,
    prior: &Path,
) -> anyhow::Result<HeldOut> {
    let test = human_games(kitchen, held)?;
    let train = human_games(kitchen, prior)?;
    let pc = counts(&train);
    let n_prior: usize = pc.iter().sum();
    let probs: Vec<f64> = pc.iter().map(|&c| c as f64 / n_prior as f64).collect();
    let tc = counts(&test);
    let examples: usize = tc.iter().sum();
    let prior_nll = tc
        .iter()
        .zip(&probs)
        .filter(|(&c, _)| c > 0)
        .map(|(&c, p)| -(c as f64) * p.ln())
        .sum::<f64>()
        / examples as f64;
    let mut obs = vec![0f32; policy.obs_len()];
    let (mut nll_sum, mut correct) = (0.0f64, 0usize);
    for (states, actions, players) in &test {
        let encode: Box<Encode> = match policy.encoding() {
            EncKind::Featurized => {
                let pots = bots::onnx::model::pots_of_width(policy.obs_shape()[0])
                    .context("not a featurized width")?;
                let f = Featurizer::new(kitchen, pots)?;
                Box::new(move |s, p, o| Ok(f.encode_player(s, p, o)?))
            }
            EncKind::Lossless => {
                // The urgency channel counts down to the end of the recorded game.
                let l = Lossless::new(kitchen, states.len() as u32)?;
                Box::new(move |s, p, o| Ok(l.encode_player(s, p, o)?))
            }
        };
        for (s, joint) in states.iter().zip(actions) {
            for &p in players {
                encode(s, p, &mut obs)?;
                let logits = policy
                    .logits(&obs)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", policy.file()))?;
                let a = joint[p].index();
                nll_sum += bc::metrics::nll_of_logits(&logits, a);
                correct += usize::from(bc::argmax(&logits) == a);
            }
        }
    }
    let nll = nll_sum / examples as f64;
    Ok(HeldOut {
        data: data_file("converted_csv", held)?,
        prior_data: data_file("converted_csv", prior)?,
        games: test.len(),
        examples,
        nll,
        prior_nll,
        ratio: nll / prior_nll,
        accuracy: (kind == Kind::Bc).then(|| correct as f64 / examples as f64),
        always_stay_accuracy: tc[kitchen::Action::Stay.index()] as f64 / examples as f64,
    })
}

/// Sparse scores of `episodes` games of `agents` (player 0, player 1), as `coach play` plays them.
pub fn scores(
    kitchen: &Kitchen,
    agents: [&str; 2],
    play: (usize, u32, u64),
    files: &super::play::Files,
    threads: Option<usize>,
) -> anyhow::Result<Vec<f64>> {
    let (episodes, horizon, seed) = play;
    super::pool::run(episodes, threads, |i| {
        let mut a: Vec<Box<dyn Agent>> = agents
            .iter()
            .map(|n| {
                bots::build_with(n, kitchen, horizon, files).with_context(|| format!("agent {n:?}"))
            })
            .collect::<anyhow::Result<_>>()?;
        let seed = super::play::episode_seed(seed, i);
        let mut rng = AgentRng::seed_from_u64(seed);
        let t = bots::play_episode(
            kitchen,
            &mut a,
            kitchen.start_state(),
            horizon as usize,
            &mut rng,
        );
        for (n, x) in agents.iter().zip(a.iter_mut()) {
            if let Some(why) = x.take_failure() {
                bail!("episode {i}: agent {n:?} fell back to STAY: {why}");
            }
        }
        Ok(t.sparse)
    })
}

/// The agent name of a file given relative to the card's directory.
fn onnx_name(dir: &Path, rel: &str, options: &str) -> String {
    format!("onnx:{}{options}", dir.join(rel).display())
}

/// Plays a card's pairings: the model with itself, with greedy, and with the H_proxy.
fn play_figures(
    kitchen: &Kitchen,
    dir: &Path,
    agent: &str,
    h_proxy: Option<&str>,
    play: (usize, u32, u64),
    threads: Option<usize>,
) -> anyhow::Result<Play> {
    let files = super::play::files();
    let model = resolve(dir, agent);
    let both = |partner: &str, resolved: &str| -> anyhow::Result<Pairing> {
        let first = scores(kitchen, [&model, resolved], play, &files, threads)?;
        let second = scores(kitchen, [resolved, &model], play, &files, threads)?;
        Ok(Pairing::from_scores(partner, &first, &second))
    };
    let sp = scores(kitchen, [&model, &model], play, &files, threads)?;
    let with_h_proxy = match h_proxy {
        Some(h) => Some(both(h, &resolve(dir, h))?),
        None => None,
    };
    Ok(Play {
        episodes: play.0,
        horizon: play.1,
        seed: play.2,
        agent: agent.into(),
        self_play: Pairing::self_play(agent, &sp),
        with_greedy: both("greedy", "greedy")?,
        with_h_proxy,
    })
}

/// An agent name of a card (`onnx:FILE?opts`, FILE relative to the card) made playable from here.
pub fn resolve(dir: &Path, agent: &str) -> String {
    match agent.strip_prefix("onnx:") {
        Some(rest) => {
            let (file, opts) = rest.split_at(rest.find('?').unwrap_or(rest.len()));
            onnx_name(dir, file, opts)
        }
        None => agent.into(),
    }
}

fn make(a: MakeArgs) -> anyhow::Result<()> {
    let kind = parse_kind(&a.kind)?;
    let dir = a.model.parent().map(Path::to_path_buf).unwrap_or_default();
    let file = a
        .model
        .file_name()
        .context("the model path has no file name")?
        .to_string_lossy()
        .into_owned();
    let bytes =
        std::fs::read(&a.model).with_context(|| format!("reading {}", a.model.display()))?;
    let policy = bots::OnnxPolicy::from_bytes(&a.model.display().to_string(), &bytes)?;
    let layout = match (&a.layout, meta(&policy, "coach.layout")) {
        (Some(l), _) => l.clone(),
        (None, Some(l)) => l.to_string(),
        (None, None) => bail!(
            "{}: no coach.layout metadata; pass --layout",
            a.model.display()
        ),
    };
    let old = a.old_dynamics || !a.new_dynamics && meta(&policy, "coach.dynamics") == Some("old");
    let kitchen = kitchen_for(&layout, old)?;
    let data = match &a.train_data {
        Some(csv) => {
            let games = if a.data_layouts.is_empty() {
                human_games(&kitchen, csv)?
            } else {
                let trained_old = meta(&policy, "coach.dynamics") == Some("old");
                let mut all = Vec::new();
                for l in &a.data_layouts {
                    all.extend(human_games(&kitchen_for(l, trained_old)?, csv)?);
                }
                all
            };
            let mut files = vec![data_file("converted_csv", csv)?];
            if let Some(src) = &a.source_file {
                files.push(data_file("source_pickle", src)?);
            }
            Some(Data {
                source: a
                    .data_source
                    .clone()
                    .unwrap_or_else(|| csv.display().to_string()),
                split: a.split.clone().unwrap_or_else(|| "train".into()),
                conversion: a.conversion.clone(),
                files,
                games: games.len(),
                examples: counts(&games).iter().sum(),
            })
        }
        None => None,
    };
    let held = match &a.held_out {
        Some(h) => {
            let prior = a.prior_data.as_ref().or(a.train_data.as_ref()).context(
                "--held-out needs --prior-data or --train-data (the prior is fitted on it)",
            )?;
            Some(held_out(&kitchen, &policy, kind, h, prior)?)
        }
        None => None,
    };
    let agent = format!("onnx:{file}{}", a.agent_options);
    let h_proxy = a
        .h_proxy
        .as_ref()
        .map(|h| format!("onnx:{}{}", relative(h, &dir), a.h_proxy_options));
    let play = play_figures(
        &kitchen,
        &dir,
        &agent,
        h_proxy.as_deref(),
        (a.episodes, a.horizon, a.play_seed),
        a.threads,
    )?;
    let card = ModelCard {
        schema: modelcard::SCHEMA,
        file: file.clone(),
        sha256: modelcard::sha256_hex(&bytes),
        kind,
        summary: a.summary,
        layout: kitchen.layout().name.clone(),
        dynamics: if kitchen.layout().old_dynamics {
            Dynamics::Old
        } else {
            Dynamics::New
        },
        encoding: match policy.encoding() {
            EncKind::Featurized => Encoding::Featurized,
            EncKind::Lossless => Encoding::Lossless,
        },
        data,
        partner: a.partner.as_ref().map(|p| relative(p, &dir)),
        made_by: MadeBy {
            command: a.made_by,
            seed: a.seed,
            budget: a.budget,
        },
        figures: Figures {
            held_out: held,
            play,
            tolerance: Tolerance {
                nll: a.nll_tolerance,
                score: a.score_tolerance,
                why: "coach's games and inference are deterministic for a seed, so an honest \
                      recomputation on the same build is exact; the tolerance absorbs float \
                      differences between CPUs' inference kernels"
                    .into(),
            },
        },
    };
    let out = a.model.with_extension("json");
    std::fs::write(&out, card.to_json()).with_context(|| format!("writing {}", out.display()))?;
    println!("{}: {}", out.display(), summary_line(&card));
    Ok(())
}

/// One line of a card's headline figures (what `coach study check` and `make` print).
pub fn summary_line(c: &ModelCard) -> String {
    let p = &c.figures.play;
    let mut s = format!(
        "{} ({}, {}, {} dynamics): self-play {:.1}, with greedy {:.1}",
        c.name(),
        c.kind.name(),
        c.layout,
        match c.dynamics {
            Dynamics::Old => "old",
            Dynamics::New => "new",
        },
        p.self_play.mean,
        p.with_greedy.mean
    );
    if let Some(h) = &p.with_h_proxy {
        s.push_str(&format!(", with H_proxy {:.1}", h.mean));
    }
    s.push_str(&format!(
        " ({} games per seat order, horizon {})",
        p.episodes, p.horizon
    ));
    if let Some(h) = &c.figures.held_out {
        s.push_str(&format!(
            "; held-out NLL {:.3} (prior {:.3}, ratio {:.3})",
            h.nll, h.prior_nll, h.ratio
        ));
    }
    s
}

/// Reads and parses a card, naming the file.
pub fn read_card(path: &Path) -> anyhow::Result<ModelCard> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    ModelCard::from_json(&text).with_context(|| path.display().to_string())
}

/// The files of `dir` by sha256.
fn by_hash(dir: &Path) -> anyhow::Result<Vec<(String, PathBuf)>> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let p = e?.path();
        if p.is_file() && p.extension().is_some_and(|x| x == "csv") {
            out.push((sha_of(&p)?, p));
        }
    }
    Ok(out)
}

fn check(a: CheckArgs) -> anyhow::Result<()> {
    let hashed = match &a.data_dir {
        Some(d) => by_hash(d)?,
        None => Vec::new(),
    };
    let find = |sha: &str| {
        hashed
            .iter()
            .find(|(h, _)| h == sha)
            .map(|(_, p)| p.clone())
    };
    let mut failures = 0;
    for path in &a.cards {
        let card = read_card(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let model = dir.join(&card.file);
        let bytes =
            std::fs::read(&model).with_context(|| format!("reading {}", model.display()))?;
        let mut problems = Vec::new();
        let sha = modelcard::sha256_hex(&bytes);
        if sha != card.sha256 {
            problems.push(format!(
                "sha256: the card says {}, the file is {sha}",
                card.sha256
            ));
        }
        let policy = bots::OnnxPolicy::from_bytes(&model.display().to_string(), &bytes)?;
        let kitchen = kitchen_for(&card.layout, card.dynamics == Dynamics::Old)?;
        let play = &card.figures.play;
        let got_play = if a.held_out_only {
            play.clone()
        } else {
            let h = play.with_h_proxy.as_ref().map(|p| p.partner.as_str());
            play_figures(
                &kitchen,
                &dir,
                &play.agent,
                h,
                (play.episodes, play.horizon, play.seed),
                a.threads,
            )?
        };
        let got_held = match &card.figures.held_out {
            Some(h) => match (find(&h.data.sha256), find(&h.prior_data.sha256)) {
                (Some(t), Some(p)) => Some(held_out(&kitchen, &policy, card.kind, &t, &p)?),
                _ => {
                    println!(
                        "{}: held-out figures not recomputed: no file with the data's sha256 in \
                         --data-dir",
                        path.display()
                    );
                    None
                }
            },
            None => None,
        };
        problems.extend(
            modelcard::compare(
                &card.figures.tolerance,
                (play, card.figures.held_out.as_ref()),
                (&got_play, got_held.as_ref()),
            )
            .iter()
            .map(|m| m.to_string()),
        );
        if problems.is_empty() {
            println!("{}: ok ({})", path.display(), summary_line(&card));
        } else {
            failures += 1;
            for p in &problems {
                println!("{}: {p}", path.display());
            }
        }
    }
    if failures > 0 {
        bail!(
            "{failures} of {} cards do not match their models",
            a.cards.len()
        );
    }
    Ok(())
}

/// Every card in `dir`, sorted by file name.
pub fn cards_in(dir: &Path) -> anyhow::Result<Vec<ModelCard>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    paths.retain(|p| p.extension().is_some_and(|x| x == "json"));
    paths.sort();
    paths.iter().map(|p| read_card(p)).collect()
}

fn table(a: TableArgs) -> anyhow::Result<()> {
    let t = modelcard::table(&cards_in(&a.dir)?);
    match &a.check {
        Some(f) => {
            let text =
                std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
            if !text.contains(&t) {
                bail!(
                    "{}: does not contain the cards' table (regenerate it with `coach model-card \
                     table {}`)",
                    f.display(),
                    a.dir.display()
                );
            }
            println!("{}: the table matches the cards", f.display());
        }
        None => print!("{t}"),
    }
    Ok(())
}
