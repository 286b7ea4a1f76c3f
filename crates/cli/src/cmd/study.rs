//! `coach study`: check a study file, export a study's data directory to CSV tables, write its
//! report (`report`), rehearse it with simulated participants (`simulate`); and the study
//! side of `coach serve` (which serves a study unless `--game-only`).

use anyhow::Context;
use server::ServerConfig;
use std::path::{Path, PathBuf};

/// Command-line options of `coach study`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(clap::Subcommand)]
enum Sub {
    /// Check a study file (docs/study-config.md) and print what it runs.
    Check {
        /// The study file.
        file: PathBuf,
        /// Extra directories searched for `.layout` files (as the server's `layout_dirs`);
        /// `--layout-dir` is the old spelling, still accepted.
        #[arg(long = "layouts-dir", alias = "layout-dir")]
        layout_dirs: Vec<PathBuf>,
        /// Fail on launch placeholders (pilot consent, missing researcher details, the default
        /// completion code, no redirect), which are otherwise printed as warnings.
        #[arg(long)]
        strict: bool,
    },
    /// Print a participant's signed entry query (`participant=ID&sig=v2-...`, `[links] signed`);
    /// with `--study-id` and `--session-id`, Prolific's form (`PROLIFIC_PID=ID&STUDY_ID=..&
    /// SESSION_ID=..&sig=..`). The signature covers the study's name and every parameter printed.
    Link {
        /// The participant id.
        id: String,
        /// Prolific's `STUDY_ID` (with `--session-id`): print a Prolific link.
        #[arg(long, requires = "session_id")]
        study_id: Option<String>,
        /// Prolific's `SESSION_ID` (with `--study-id`).
        #[arg(long, requires = "study_id")]
        session_id: Option<String>,
        /// The study file (the embedded default without it); the secret is its `[links]` one.
        #[arg(long)]
        study: Option<PathBuf>,
    },
    /// Check a completion code against a participant id (`[links] per_participant_codes`).
    VerifyCode {
        /// The participant id.
        id: String,
        /// The code they reported.
        code: String,
        /// The study file (the embedded default without it).
        #[arg(long)]
        study: Option<PathBuf>,
    },
    /// Write a study data directory's tables (participants, games, steps, decisions, surveys) as CSV.
    Export {
        /// The data directory (`coach serve --data`, default ./data).
        data: PathBuf,
        /// Where the CSV files go (created if needed).
        out_dir: PathBuf,
    },
    /// Rehearse the study: N simulated participants through the real server (docs/running-a-study.md).
    Simulate(super::simulate::Args),
    /// Write a study's result: report.html, report.json and measures.csv (docs/running-a-study.md).
    Report {
        /// The data directory (`coach serve --data`, default ./data).
        data: PathBuf,
        /// Where the report goes (created if needed).
        #[arg(long)]
        out: PathBuf,
    },
}

/// Runs `coach study`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Sub::Check {
            file,
            layout_dirs,
            strict,
        } => {
            let study = load(Some(&file), &layout_dirs)?;
            let warnings = study::launch_warnings(&study);
            if strict && !warnings.is_empty() {
                let list: Vec<String> = warnings
                    .iter()
                    .map(|(field, why)| format!("{}: {field}: {why}", file.display()))
                    .collect();
                anyhow::bail!(
                    "{} launch placeholder(s) left (--strict):\n{}",
                    list.len(),
                    list.join("\n")
                );
            }
            println!("{}: ok: study {:?}", file.display(), study.study.name);
            summarize(&study);
            for (field, why) in &warnings {
                eprintln!("warning: {}: {field}: {why}", file.display());
            }
            for (field, why) in dynamics_warnings(&study, &layout_dirs) {
                eprintln!("warning: {}: {field}: {why}", file.display());
            }
            Ok(())
        }
        Sub::Export { data, out_dir } => export_tables(&data, &out_dir),
        Sub::Report { data, out } => write_report(&data, &out),
        Sub::Simulate(a) => super::simulate::run(a),
        Sub::Link {
            id,
            study_id,
            session_id,
            study,
        } => {
            let (config, secret) = with_secret(study.as_deref())?;
            println!(
                "{}",
                link_query(&config, &secret, &id, study_id, session_id)?
            );
            Ok(())
        }
        Sub::VerifyCode { id, code, study } => {
            let (config, secret) = with_secret(study.as_deref())?;
            if study::links::verify_code(&config.completion.code, &secret, &id, &code) {
                println!("ok: {code} is the completion code of {id}");
                Ok(())
            } else {
                anyhow::bail!("{code:?} is not the completion code of {id:?}")
            }
        }
    }
}

/// The signed entry query of participant `id` (Prolific's form when the study and session ids are
/// given); every value must pass the id syntax, as the server's entry checks it.
fn link_query(
    config: &study::StudyConfig,
    secret: &str,
    id: &str,
    study_id: Option<String>,
    session_id: Option<String>,
) -> anyhow::Result<String> {
    let mut params: Vec<(&str, String)> = match (study_id, session_id) {
        (Some(st), Some(se)) => vec![
            ("PROLIFIC_PID", id.into()),
            ("STUDY_ID", st),
            ("SESSION_ID", se),
        ],
        _ => vec![("participant", id.into())],
    };
    for (k, v) in &params {
        study::ParticipantId::new(v).map_err(|why| anyhow::anyhow!("{k} {why}"))?;
    }
    let sig = study::links::sign_entry(
        secret,
        &config.study.name,
        params.iter().map(|(k, v)| (*k, v.as_str())),
    );
    params.push(("sig", sig));
    Ok(params
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join("&"))
}

/// Writes a study data directory's tidy tables as CSV files in `out_dir` and lists them.
///
/// Shared by `coach study export` and `coach export --to csv`.
pub fn export_tables(data: &Path, out_dir: &Path) -> anyhow::Result<()> {
    let tables = study::export::tables(data)
        .with_context(|| format!("reading the study in {}", data.display()))?;
    for path in tables.write_csv(out_dir)? {
        println!("{}", path.display());
    }
    // Bad files are skipped, not fatal: say so, and which (they are also in errors.csv).
    for e in &tables.errors {
        eprintln!("warning: skipped {}: {}", e.file, e.reason);
    }
    if !tables.errors.is_empty() {
        eprintln!(
            "warning: {} file(s) could not be exported; see errors.csv",
            tables.errors.len()
        );
    }
    Ok(())
}

/// Writes `report.html`, `report.json` and `measures.csv` of the study in `data` into `out` and
/// prints the evaluation's table.
pub fn write_report(data: &Path, out: &Path) -> anyhow::Result<()> {
    if !data.join("participants").is_dir() {
        anyhow::bail!(
            "{}: not a study data directory (no participants/)",
            data.display()
        );
    }
    let results = study::results::read(data)
        .with_context(|| format!("reading the study in {}", data.display()))?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let files = results.files();
    for (name, text) in [
        ("report.json", &files.json),
        ("measures.csv", &files.csv),
        ("report.html", &files.html),
    ] {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        println!("{}", path.display());
    }
    let r = &results.report;
    println!(
        "{} completed participants, {} excluded",
        r.participants, r.excluded
    );
    for c in &r.conditions {
        let ci = c
            .evaluation
            .ci95
            .map_or("-".to_string(), |[a, b]| format!("[{a:.1}, {b:.1}]"));
        println!(
            "  {:<20} n {:>3}  evaluation {:>6.1} {ci:<16} strategy: training {:>4.0}%, evaluation {:>4.0}%",
            c.name,
            c.n,
            c.evaluation.mean,
            100.0 * c.strategy.found_in_training,
            100.0 * c.strategy.used_in_evaluation
        );
    }
    for p in &results.problems {
        eprintln!("warning: not used: {p}");
    }
    Ok(())
}

/// The study file and its secret (`[links] secret` or the variable `secret_env` names).
fn with_secret(path: Option<&Path>) -> anyhow::Result<(study::StudyConfig, String)> {
    let config = load(path, &[])?;
    let secret = config
        .links
        .resolve_secret(|k| std::env::var(k).ok())
        .with_context(|| {
            format!(
                "no study secret: set [links] secret or the variable {}",
                config.links.secret_env
            )
        })?;
    if secret.len() < study::links::MIN_SECRET {
        anyhow::bail!(
            "the study secret has {} characters; use at least {}",
            secret.len(),
            study::links::MIN_SECRET
        );
    }
    Ok((config, secret))
}

/// The study file at `path` (its `[texts]` files read), or the embedded default.
pub(crate) fn load_study(path: Option<&Path>) -> anyhow::Result<study::StudyConfig> {
    load(path, &[])
}

/// The study file at `path`, or the embedded default; a bad file is an error naming field and reason.
fn load(path: Option<&Path>, layout_dirs: &[PathBuf]) -> anyhow::Result<study::StudyConfig> {
    let config = match path {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            let mut config = study::StudyConfig::parse_with(
                &p.display().to_string(),
                &text,
                layout_dirs,
                &file_robots,
            )?;
            // `[texts]` may name Markdown files, next to the study file.
            let dir = p.parent().unwrap_or(Path::new("."));
            config
                .texts
                .load_files(dir, &|f: &Path| std::fs::read_to_string(f))?;
            config
        }
        None => study::StudyConfig::embedded()?,
    };
    Ok(config)
}

/// The study file's robot check in the shell: any name `bots` builds, `plan:`/`onnx:` files read
/// now (paths relative to the working directory), so a bad policy file is refused before the study
/// starts.
fn file_robots(name: &str, kitchen: &kitchen::Kitchen) -> Result<(), String> {
    let read = |path: &str| std::fs::read(path).map_err(|e| e.to_string());
    bots::build_with(name, kitchen, study::config::CHECK_HORIZON, &read)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn summarize(s: &study::StudyConfig) {
    let t = &s.training;
    println!(
        "  tick {} ms; tutorial: {}; training: {} game(s) x {} round(s) x {} steps on {}; evaluation: {} x {} steps",
        s.study.tick_ms,
        if s.tutorial.enabled { format!("{} steps on {}", s.tutorial.steps, s.tutorial.layout) } else { "none".into() },
        t.games,
        t.rounds_per_game,
        t.round_steps,
        t.layout,
        s.evaluation.games,
        s.evaluation.steps,
    );
    for c in &s.conditions {
        println!(
            "  condition {:?}: teacher {}; final game with {}",
            c.name,
            String::from(c.teacher),
            final_partner(s, c)
        );
    }
    println!(
        "  when attempts run out: {}",
        String::from(s.study.when_attempts_run_out.clone())
    );
    println!("  survey: {} item(s)", s.survey.len());
    card_summary(&s.evaluation.partner);
}

/// The model card's summary of an `onnx:` evaluation partner, when `<model>.json` sits beside it
/// (a card whose sha256 is not the file's is a warning).
fn card_summary(partner: &str) {
    let Some(rest) = partner.strip_prefix("onnx:") else {
        return;
    };
    let model = Path::new(rest.split('?').next().unwrap_or(rest));
    let card_path = model.with_extension("json");
    if !card_path.is_file() {
        return;
    }
    match super::model_card::read_card(&card_path) {
        Ok(card) => {
            println!(
                "  evaluation partner's model card {}: {}",
                card_path.display(),
                super::model_card::summary_line(&card)
            );
            if let Ok(bytes) = std::fs::read(model) {
                if modelcard::sha256_hex(&bytes) != card.sha256 {
                    eprintln!(
                        "warning: {}: the card's sha256 is not that of {}",
                        card_path.display(),
                        model.display()
                    );
                }
            }
        }
        Err(e) => eprintln!("warning: {e:#}"),
    }
}

/// Every `onnx:` robot of the study whose model learnt or was measured under the other dynamics
/// than the layout it plays on in the study: `(field, why)`, from its model card (`<model>.json`
/// beside it, the dynamics of its figures) and its `coach.dynamics` metadata (the dynamics it was
/// trained under). A robot that is not an `onnx:` file, or a layout that does not load, gives none
/// (the study check itself reports a bad layout).
pub(crate) fn dynamics_warnings(
    s: &study::StudyConfig,
    layout_dirs: &[PathBuf],
) -> Vec<(String, String)> {
    let mut robots: Vec<(String, &str, &str)> = vec![(
        "evaluation.partner".into(),
        s.evaluation.partner.as_str(),
        s.evaluation.layout.as_str(),
    )];
    if s.tutorial.enabled {
        robots.push((
            "tutorial.robot".into(),
            s.tutorial.robot.as_str(),
            s.tutorial.layout.as_str(),
        ));
    }
    let condition_robots: Vec<(usize, Vec<String>)> = s
        .conditions
        .iter()
        .enumerate()
        .map(|(i, c)| (i, c.robots()))
        .collect();
    for (i, names) in &condition_robots {
        for name in names {
            robots.push((
                format!("conditions[{i}] ({:?}) robot", s.conditions[*i].name),
                name.as_str(),
                s.training.layout.as_str(),
            ));
        }
    }
    let mut out = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for (field, robot, layout) in robots {
        let Some(rest) = robot.strip_prefix("onnx:") else {
            continue;
        };
        if !seen.insert((field.clone(), robot, layout)) {
            continue;
        }
        let Ok(l) = layouts::find(layout, layout_dirs) else {
            continue;
        };
        let study_dyn = if l.old_dynamics { "old" } else { "new" };
        let model = Path::new(rest.split('?').next().unwrap_or(rest));
        let card_path = model.with_extension("json");
        if let Ok(card) = super::model_card::read_card(&card_path) {
            let card_dyn = match card.dynamics {
                modelcard::Dynamics::Old => "old",
                modelcard::Dynamics::New => "new",
            };
            if card_dyn != study_dyn {
                out.push((
                    field.clone(),
                    format!(
                        "{}: its model card {} says {card_dyn} dynamics, but the study plays it \
                         on {layout} under the {study_dyn} dynamics (its figures do not apply)",
                        model.display(),
                        card_path.display()
                    ),
                ));
            }
        }
        let trained = std::fs::read(model).ok().and_then(|bytes| {
            let p = bots::OnnxPolicy::from_bytes(&model.display().to_string(), &bytes).ok()?;
            super::model_card::meta(&p, "coach.dynamics").map(str::to_string)
        });
        if let Some(t) = trained.filter(|t| t != study_dyn) {
            out.push((
                field,
                format!(
                    "{}: trained under the {t} dynamics (its coach.dynamics metadata), but the \
                     study plays it on {layout} under the {study_dyn} dynamics",
                    model.display()
                ),
            ));
        }
    }
    out
}

/// Who a condition's final game is really played with: its pairing's seats, else the partner.
fn final_partner(s: &study::StudyConfig, c: &study::Condition) -> String {
    let Some(p) = c.pairing.as_ref() else {
        return format!("{:?}", s.evaluation.partner);
    };
    let seats: Vec<String> = p
        .seats
        .iter()
        .map(|seat| match seat {
            study::pairing::Occupant::Human => "human".to_string(),
            study::pairing::Occupant::Robot(name) => name.clone(),
        })
        .collect();
    let mut line = format!("seats [{}]", seats.join(", "));
    if p.group_size() >= 2 {
        line.push_str(&format!(
            " (pairing: {} people, wait {} s, fallback {}, training {})",
            p.group_size(),
            p.wait_s,
            p.fallback,
            p.training.name()
        ));
    }
    line
}

/// `coach serve` with a study: the study file (or the embedded default) on the server `config`.
pub fn serve(config: ServerConfig, study_file: Option<&Path>) -> anyhow::Result<()> {
    let study = load(study_file, &config.server.layout_dirs)?;
    let name = study_file.map_or("the embedded default study".to_string(), |p| {
        p.display().to_string()
    });
    super::serve::runtime()?.block_on(async move {
        let data = config.server.data.clone();
        let web = super::serve::web_label(&config)?;
        let plain = if config.server.plain_games_in_study {
            "plain game at /index.html"
        } else {
            "plain games off: server.plain_games_in_study"
        };
        let server = server::study_web::start_study(config, study).await?;
        let admin = if server.study.admin_enabled() {
            "/admin"
        } else {
            "disabled: set COACH_ADMIN_TOKEN (or [admin] in the study file)"
        };
        eprintln!(
            "coach serve: {name} at http://{}/ (admin {admin}; {plain}; data in {}, client from {web}); Ctrl-C to stop",
            server.server.addr,
            data.display()
        );
        super::serve::shutdown_on_signal(std::sync::Arc::clone(&server.server.app));
        server.wait().await.context("serving")?;
        eprintln!("coach serve: stopped");
        anyhow::Ok(())
    })
}
