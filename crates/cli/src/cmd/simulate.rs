//! `coach study simulate`: a dry run of a study through the real server. It starts the study
//! server in this process on a loopback port (or uses a running one at `--addr`) and drives N
//! simulated participants through the real HTTP and websocket journey: entry link, consent,
//! instructions, practice, every training round with the condition's teacher, the evaluation, the
//! survey (answers drawn from each item's options) and completion.
//!
//! Participants are `teaching`'s kitchen students drawn from a scenario (`--students`): they press
//! keys over the websocket from the states they receive (the student's bots, as in `coach
//! teach-sim --world kitchen`: `KitchenStudent::plays`), and learn after each training round played
//! to its end (`KitchenStudent::learn`). Arrivals are spread over time, a few participants reload
//! mid-game (they drop the socket and come back with the same session), and in pairing conditions
//! they meet in the waiting room. `--speed X` divides the study's tick by X (the logs' `tick_ms`
//! records the tick used). The ground truth (each student's hidden rates, start levels, insight,
//! and what they ended with) goes to `--truth FILE`, never into the data directory.
//!
//! Every random choice draws from a generator seeded by `--seed` and the participant's number.

use anyhow::{bail, Context};
use loadkit::client::{self, Socket};
use rand::{Rng as _, SeedableRng};
use serde::{Deserialize, Serialize};
use server::protocol::ServerMsg;
use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use teacher::sim::Scenario;
use teaching::{KitchenStudent, Practice, RobotPlan, Role};

/// Longest wait for any one answer or message from the server.
const LIMIT: Duration = Duration::from_secs(120);
/// Most games one participant may be offered before the run calls it stuck.
const MAX_GAMES: usize = 200;
/// Share of participants who reload the page once during a game.
const RELOAD_SHARE: f64 = 0.1;

/// Options of `coach study simulate`.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Simulated participants.
    #[arg(long)]
    pub participants: usize,
    /// The data directory (must hold no participants yet; created if missing). With `--addr`, the
    /// running server's own data directory is used and this one is only checked.
    #[arg(long)]
    pub data: PathBuf,
    /// The study file (the embedded default without it).
    #[arg(long)]
    pub study: Option<PathBuf>,
    /// The students' scenario: sym, asym, hetero, unlearnable, lazy.
    #[arg(long, default_value = "sym")]
    pub students: String,
    /// Seed of the students, arrivals, reloads and survey answers.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A running `coach serve --study` to use instead of starting one in this process.
    #[arg(long)]
    pub addr: Option<SocketAddr>,
    /// Run ticks this many times faster than the study's `tick_ms` (in-process server only).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Where the ground truth goes (JSON); never inside the data directory.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Arrivals are spread uniformly over this many seconds (default: 2 s per participant / speed).
    #[arg(long)]
    pub arrive_within_s: Option<f64>,
}

/// A student's hidden parameters at one moment.
#[derive(Clone, Debug, Serialize)]
struct Hidden {
    theta: [f64; 2],
    eta: [f64; 2],
    epsilon: f64,
    insight_rate: [f64; 2],
    insight: [bool; 2],
    practices: [u32; 2],
}

impl Hidden {
    fn of(s: &KitchenStudent) -> Hidden {
        Hidden {
            theta: s.theta,
            eta: s.eta,
            epsilon: s.epsilon,
            insight_rate: s.insight_rate,
            insight: s.insight,
            practices: s.practices,
        }
    }
}

/// One participant's ground truth.
#[derive(Clone, Debug, Serialize)]
struct Truth {
    participant: String,
    /// When they arrived, ms after the run's start.
    arrival_ms: u64,
    /// The condition the server assigned (in-process runs; empty otherwise).
    condition: String,
    start: Hidden,
    end: Hidden,
    /// Games played to their end (attempts included).
    games: usize,
    /// Page reloads mid-game.
    reloads: u32,
    /// Times they waited in the waiting room.
    waits: u32,
    /// Whether they reached the completion page.
    completed: bool,
    /// Whether the study was full when they arrived.
    refused_full: bool,
    /// What went wrong, if the run could not finish their journey.
    error: Option<String>,
}

/// `--truth`'s file.
#[derive(Debug, Serialize)]
struct TruthFile {
    scenario: String,
    seed: u64,
    speed: f64,
    tick_ms: u64,
    participants: Vec<Truth>,
}

/// The participant page's view, as far as a simulated participant reads it.
#[derive(Debug, Deserialize)]
struct View {
    stage: String,
    #[serde(default)]
    game: Option<GameView>,
    #[serde(default)]
    survey: Option<Vec<study::SurveyItem>>,
}

#[derive(Debug, Deserialize)]
struct GameView {
    #[serde(default)]
    people: Vec<usize>,
}

#[derive(Debug, Deserialize)]
struct Ticket {
    token: String,
}

#[derive(Debug, Deserialize)]
struct WaitView {
    state: String,
}

#[derive(Debug, Deserialize)]
struct ErrorBody {
    #[serde(default)]
    error: String,
}

/// Runs `coach study simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.participants == 0 {
        bail!("--participants must be at least 1");
    }
    if !(args.speed.is_finite() && args.speed > 0.0) {
        bail!("--speed must be a positive number, got {}", args.speed);
    }
    let scenario: Scenario = args
        .students
        .parse()
        .map_err(anyhow::Error::msg)
        .context("--students")?;
    if let Some(t) = &args.truth {
        let data = std::fs::canonicalize(&args.data).unwrap_or(args.data.clone());
        let parent = t
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(|p| std::fs::canonicalize(p).unwrap_or(p.to_path_buf()))
            .unwrap_or_else(|| std::env::current_dir().unwrap_or_default());
        if parent.starts_with(&data) {
            bail!(
                "--truth {}: the ground truth must not go into the data directory {}",
                t.display(),
                args.data.display()
            );
        }
    }
    let participants = args.data.join("participants");
    if participants.is_dir()
        && std::fs::read_dir(&participants)
            .with_context(|| format!("reading {}", participants.display()))?
            .next()
            .is_some()
    {
        bail!(
            "{}: the data directory already has participants; a rehearsal needs an empty one",
            args.data.display()
        );
    }
    let mut study = super::study::load_study(args.study.as_deref())?;
    let tick_ms = ((study.study.tick_ms as f64 / args.speed).round() as u64).max(1);
    super::serve::runtime()?.block_on(rehearse(args, scenario, &mut study, tick_ms))
}

async fn rehearse(
    args: Args,
    scenario: Scenario,
    study: &mut study::StudyConfig,
    tick_ms: u64,
) -> anyhow::Result<()> {
    let started = Instant::now();
    let (addr, server) = match args.addr {
        Some(a) => (a, None),
        None => {
            study.study.tick_ms = tick_ms;
            // Every simulated participant comes from 127.0.0.1: the per-address entry limit would
            // turn them away as one flood.
            study.study.new_ids_per_ip_per_minute = 10_000;
            let mut c = server::ServerConfig::default();
            c.server.addr = "127.0.0.1:0".parse().context("loopback address")?;
            c.server.data = args.data.clone();
            c.server.max_games = (2 * args.participants + 16).max(64);
            c.net.max_connections_per_ip = (4 * args.participants + 64).max(256);
            c.net.request_burst = 1_000_000;
            c.net.requests_per_ip_per_s = 100_000;
            // A student sends a key per state, so ticks X times faster mean X times the messages:
            // the socket's budget (`net.ws_messages_per_s`) grows with the speed, with room for
            // pings and reloads.
            let scale = 2.0 * args.speed.max(1.0);
            c.net.ws_messages_per_s = (f64::from(c.net.ws_messages_per_s) * scale).ceil() as u32;
            c.net.ws_message_burst = (f64::from(c.net.ws_message_burst) * scale).ceil() as u32;
            let s = server::study_web::start_study(c, study.clone())
                .await
                .context("starting the study server")?;
            (s.server.addr, Some(s))
        }
    };
    eprintln!(
        "coach study simulate: {} participant(s) ({} students) at http://{addr}/, tick {} ms",
        args.participants,
        scenario.name(),
        if args.addr.is_some() {
            "as the server runs".to_string()
        } else {
            tick_ms.to_string()
        }
    );
    let spread = args
        .arrive_within_s
        .unwrap_or(2.0 * args.participants as f64 / args.speed)
        .max(0.0);
    let kitchens = Arc::new(Kitchens::default());
    let mut tasks = Vec::new();
    for i in 0..args.participants {
        let mut rng = bots::AgentRng::seed_from_u64(mix(args.seed, i as u64));
        let arrival = Duration::from_secs_f64(rng.gen::<f64>() * spread);
        let student = KitchenStudent::sample(scenario, &mut rng);
        let reload = rng.gen::<f64>() < RELOAD_SHARE;
        let id = format!("sim-{}-{i:04}", args.seed);
        let kitchens = Arc::clone(&kitchens);
        tasks.push(tokio::spawn(async move {
            tokio::time::sleep(arrival).await;
            let mut p = Participant {
                addr,
                cookie: None,
                student,
                rng,
                reload,
                kitchens,
            };
            let start = Hidden::of(&p.student);
            let mut truth = Truth {
                participant: id.clone(),
                arrival_ms: arrival.as_millis() as u64,
                condition: String::new(),
                start,
                end: Hidden::of(&p.student),
                games: 0,
                reloads: 0,
                waits: 0,
                completed: false,
                refused_full: false,
                error: None,
            };
            if let Err(e) = p.journey(&id, &mut truth).await {
                truth.error = Some(format!("{e:#}"));
            }
            truth.end = Hidden::of(&p.student);
            truth
        }));
    }
    let mut truths = Vec::new();
    for t in tasks {
        truths.push(t.await.context("a participant's task failed")?);
    }
    let wall = started.elapsed();
    let lateness = match &server {
        Some(s) => s.server.app.metrics.tick_lateness.to_json(),
        None => client::get_json(addr, "/metrics")
            .await
            .map(|m| m["tick_lateness"].clone())
            .unwrap_or_default(),
    };
    if let Some(s) = server {
        let assigned: HashMap<String, String> = s
            .study
            .service
            .store()
            .assignments()
            .into_iter()
            .map(|a| (a.participant.to_string(), a.condition))
            .collect();
        for t in &mut truths {
            if let Some(c) = assigned.get(&t.participant) {
                t.condition.clone_from(c);
            }
        }
        s.stop().await.context("stopping the study server")?;
    }
    let completed = truths.iter().filter(|t| t.completed).count();
    let full = truths.iter().filter(|t| t.refused_full).count();
    let failed: Vec<&Truth> = truths.iter().filter(|t| t.error.is_some()).collect();
    if let Some(path) = &args.truth {
        let file = TruthFile {
            scenario: scenario.name().to_string(),
            seed: args.seed,
            speed: args.speed,
            tick_ms,
            participants: truths.clone(),
        };
        let text = serde_json::to_string_pretty(&file)?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    let summary = serde_json::json!({
        "participants": args.participants,
        "completed": completed,
        "refused_full": full,
        "failed": failed.len(),
        "reloads": truths.iter().map(|t| t.reloads).sum::<u32>(),
        "waits": truths.iter().map(|t| t.waits).sum::<u32>(),
        "games": truths.iter().map(|t| t.games).sum::<usize>(),
        "tick_ms": tick_ms,
        "wall_s": (wall.as_secs_f64() * 10.0).round() / 10.0,
        "tick_lateness_ms": {"p50": lateness["p50_ms"], "p99": lateness["p99_ms"], "max_us": lateness["max_us"], "ticks": lateness["count"]},
    });
    println!("{summary}");
    for t in &failed {
        eprintln!(
            "error: {}: {}",
            t.participant,
            t.error.as_deref().unwrap_or_default()
        );
    }
    if !failed.is_empty() {
        bail!(
            "{} of {} simulated participant(s) could not finish (listed above)",
            failed.len(),
            args.participants
        );
    }
    Ok(())
}

/// A seed for participant `i` of the run seeded `seed` (splitmix64 of both).
fn mix(seed: u64, i: u64) -> u64 {
    let mut z = seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Compiled layouts by name, shared by the participants.
#[derive(Default)]
struct Kitchens(Mutex<HashMap<String, Arc<kitchen::Kitchen>>>);

impl Kitchens {
    fn get(&self, name: &str) -> anyhow::Result<Arc<kitchen::Kitchen>> {
        let mut map = self.0.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(k) = map.get(name) {
            return Ok(Arc::clone(k));
        }
        let layout = layouts::find(name, &[]).with_context(|| format!("layout {name:?}"))?;
        let k =
            Arc::new(kitchen::Kitchen::new(layout).with_context(|| format!("layout {name:?}"))?);
        map.insert(name.to_string(), Arc::clone(&k));
        Ok(k)
    }
}

/// One simulated participant: their browser (the cookie) and the student at the keyboard.
struct Participant {
    addr: SocketAddr,
    cookie: Option<String>,
    student: KitchenStudent,
    rng: bots::AgentRng,
    /// Whether they reload the page once, in their first training game.
    reload: bool,
    kitchens: Arc<Kitchens>,
}

/// How a training round's labels name the robot's plan (study::journey's labels): the student's
/// role label, or `free` (the robot does everything), or `whole task` beside a `random` robot.
fn plan_of(labels: &[String], me: usize) -> Option<(RobotPlan, Role)> {
    let mine = labels.get(me).map(String::as_str).unwrap_or("");
    match mine {
        "ingredients" => Some((RobotPlan::Practice, Role::Ingredients)),
        "delivery" => Some((RobotPlan::Practice, Role::Delivery)),
        "free" => Some((RobotPlan::FullyAssistive, Role::Ingredients)),
        "whole task" if labels.iter().any(|l| l == "random") => {
            Some((RobotPlan::RandomActions, Role::Ingredients))
        }
        _ => None,
    }
}

impl Participant {
    /// One HTTP call with the cookie; keeps any cookie the server sets. Returns status and body.
    async fn call(
        &mut self,
        method: &str,
        path: &str,
        body: &str,
    ) -> anyhow::Result<(u16, String)> {
        let cookie = self.cookie.clone();
        let mut headers: Vec<(&str, &str)> = vec![("Content-Type", "application/json")];
        if let Some(c) = &cookie {
            headers.push(("Cookie", c));
        }
        let (status, head, text) = tokio::time::timeout(
            LIMIT,
            client::http_with_from(None, self.addr, method, path, &headers, body),
        )
        .await
        .with_context(|| format!("{method} {path}: no answer in {} s", LIMIT.as_secs()))?
        .with_context(|| format!("{method} {path}"))?;
        for line in head.lines() {
            if let Some((k, v)) = line.split_once(':') {
                if k.trim().eq_ignore_ascii_case("set-cookie") {
                    self.cookie = v.trim().split(';').next().map(str::to_string);
                }
            }
        }
        Ok((status, text))
    }

    /// A call that must answer 200 with JSON of type `T`.
    async fn ok<T: for<'de> Deserialize<'de>>(
        &mut self,
        method: &str,
        path: &str,
        body: &str,
    ) -> anyhow::Result<T> {
        let (status, text) = self.call(method, path, body).await?;
        if status != 200 {
            bail!("{method} {path}: status {status}: {text}");
        }
        serde_json::from_str(&text).with_context(|| format!("{method} {path}: {text}"))
    }

    async fn advance(&mut self, event: serde_json::Value) -> anyhow::Result<View> {
        self.ok("POST", "/study/api/advance", &event.to_string())
            .await
    }

    /// The whole journey of participant `id`.
    async fn journey(&mut self, id: &str, truth: &mut Truth) -> anyhow::Result<()> {
        // The page loads its texts, checks the device (a computer passes), then enters.
        self.call("GET", "/study/api/texts", "").await?;
        let entry = serde_json::json!({ "participant": id }).to_string();
        let (status, text) = self.call("POST", "/study/api/enter", &entry).await?;
        if status == 403
            && serde_json::from_str::<ErrorBody>(&text).is_ok_and(|e| e.error == "study_full")
        {
            truth.refused_full = true;
            return Ok(());
        }
        if status != 200 {
            bail!("POST /study/api/enter: status {status}: {text}");
        }
        let mut view: View = serde_json::from_str(&text).context("enter's answer")?;
        let mut offered = 0usize;
        loop {
            view = match view.stage.as_str() {
                "landing" => self.advance(serde_json::json!({"event": "begin"})).await?,
                "consent" => {
                    let agree = serde_json::json!({"event": "consent", "agreed": true});
                    let (status, text) = self
                        .call("POST", "/study/api/advance", &agree.to_string())
                        .await?;
                    if status == 403 {
                        truth.refused_full = true;
                        return Ok(());
                    }
                    if status != 200 {
                        bail!("consent: status {status}: {text}");
                    }
                    serde_json::from_str(&text)?
                }
                "instructions" => {
                    self.advance(serde_json::json!({"event": "instructions-done"}))
                        .await?
                }
                "tutorial" | "training" | "evaluation" => {
                    offered += 1;
                    if offered > MAX_GAMES {
                        bail!(
                            "offered more than {MAX_GAMES} games: stuck at {}",
                            view.stage
                        );
                    }
                    let people = view.game.as_ref().map_or(1, |g| g.people.len());
                    let (status, text) = self.call("POST", "/study/api/play", "").await?;
                    if status == 409 && people > 1 {
                        truth.waits += 1;
                        self.wait_for_partner().await?;
                    } else if status != 200 {
                        bail!("POST /study/api/play: status {status}: {text}");
                    } else {
                        let t: Ticket = serde_json::from_str(&text).context("play's ticket")?;
                        let reload_now = self.reload && view.stage == "training";
                        if reload_now {
                            self.reload = false;
                            truth.reloads += 1;
                        }
                        self.play(&t.token, view.stage == "training", reload_now)
                            .await
                            .with_context(|| format!("playing a {} game", view.stage))?;
                        truth.games += 1;
                    }
                    self.ok("GET", "/study/api/state", "").await?
                }
                "survey" => {
                    let answers = self.answers(view.survey.as_deref().unwrap_or_default());
                    self.advance(
                        serde_json::json!({"event": "survey-submitted", "answers": answers}),
                    )
                    .await?
                }
                "complete" => {
                    truth.completed = true;
                    return Ok(());
                }
                "declined" => return Ok(()),
                other => bail!("unexpected stage {other:?}"),
            };
        }
    }

    /// Answers drawn from each item's options: a Likert point, or a short text (sometimes none).
    fn answers(
        &mut self,
        items: &[study::SurveyItem],
    ) -> serde_json::Map<String, serde_json::Value> {
        let mut out = serde_json::Map::new();
        for item in items {
            match item.kind {
                study::ItemKind::Likert => {
                    let scale = item.scale.unwrap_or(7).max(1);
                    let point = self.rng.gen_range(1..=scale);
                    out.insert(item.id.clone(), serde_json::json!(point));
                }
                study::ItemKind::Text => {
                    if item.required || self.rng.gen_bool(0.5) {
                        out.insert(
                            item.id.clone(),
                            serde_json::json!("a simulated participant"),
                        );
                    }
                }
            }
        }
        out
    }

    /// Joins the waiting room and polls it until the wait is over.
    async fn wait_for_partner(&mut self) -> anyhow::Result<()> {
        let joined = Instant::now();
        let mut w: WaitView = self.ok("POST", "/study/api/wait", "{}").await?;
        while w.state == "waiting" {
            if joined.elapsed() > LIMIT {
                bail!("still waiting for a partner after {} s", LIMIT.as_secs());
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
            w = self.ok("GET", "/study/api/wait", "").await?;
        }
        Ok(())
    }

    /// Plays the game of `token`: one key per state received, from the student's bots. With
    /// `reload`, drops the socket a third of the way in and reconnects with the same token, as a
    /// reloaded page does. A training round played to its end teaches the student.
    async fn play(&mut self, token: &str, training: bool, reload: bool) -> anyhow::Result<()> {
        let mut ws = client::connect(self.addr, token)
            .await
            .context("websocket")?;
        let ServerMsg::Welcome(welcome) = next(&mut ws).await? else {
            bail!("the first message was not welcome");
        };
        let kitchen = self.kitchens.get(&welcome.layout.name)?;
        let me = welcome.player;
        let labels = welcome
            .roles
            .as_ref()
            .map(|r| r.labels.clone())
            .unwrap_or_default();
        let (mut agent, practice): (Box<dyn bots::Agent + Send>, Option<Practice>) =
            match plan_of(&labels, me).filter(|_| training) {
                Some((plan, role)) => {
                    let (a, p) = self.student.plays(&kitchen, plan, role);
                    (a, Some(p))
                }
                None => (Box::new(self.student.full_task_agent(&kitchen)), None),
            };
        let mut rng = bots::AgentRng::seed_from_u64(self.rng.gen());
        let drop_at = reload.then(|| (welcome.horizon / 3).max(1));
        let mut seq = 0u64;
        let mut seen = 0u32;
        if !welcome.started {
            client::send(&mut ws, &serde_json::json!({"type": "start", "v": 1})).await?;
        }
        let mut state = welcome.state;
        loop {
            let s = kitchen
                .state_from_json(&state)
                .map_err(|e| anyhow::anyhow!("the server's state: {e}"))?;
            let a = agent.act(&kitchen, &s, me, &mut rng);
            seq += 1;
            let msg = serde_json::json!({"type": "action", "v": 1, "seq": seq,
                "action": kitchen::action_to_json(a), "client_time": 0});
            client::send(&mut ws, &msg).await?;
            // Wait for the next state (answering pings), or the end.
            loop {
                match next(&mut ws).await? {
                    ServerMsg::State(m) => {
                        seen += 1;
                        state = m.state;
                        break;
                    }
                    ServerMsg::Ping(p) => {
                        let pong = serde_json::json!({"type": "pong", "v": 1, "id": p.id});
                        client::send(&mut ws, &pong).await?;
                    }
                    ServerMsg::End(end) => {
                        if let (Some(p), sessionlog::EndReason::Horizon) = (practice, end.reason) {
                            self.student.learn(p, &mut self.rng);
                        }
                        return Ok(());
                    }
                    ServerMsg::Error(e) => bail!("the server refused: {}", e.message),
                    _ => {}
                }
            }
            if drop_at.is_some_and(|d| seen == d) {
                drop(ws);
                // The page reloads: its state call, then the same game token again.
                tokio::time::sleep(Duration::from_millis(300)).await;
                self.ok::<serde_json::Value>("GET", "/study/api/state", "")
                    .await?;
                ws = client::connect(self.addr, token)
                    .await
                    .context("websocket after the reload")?;
                let ServerMsg::Welcome(w) = next(&mut ws).await? else {
                    bail!("the first message after the reload was not welcome");
                };
                if !w.started {
                    client::send(&mut ws, &serde_json::json!({"type": "start", "v": 1})).await?;
                }
                state = w.state;
                seq = 0;
            }
        }
    }
}

/// The next server message (within [`LIMIT`]); a closed socket is an error.
async fn next(ws: &mut Socket) -> anyhow::Result<ServerMsg> {
    let v = tokio::time::timeout(LIMIT, client::recv(ws))
        .await
        .with_context(|| format!("no message in {} s", LIMIT.as_secs()))??
        .context("the socket closed")?;
    serde_json::from_value(v).context("a server message that does not parse")
}
