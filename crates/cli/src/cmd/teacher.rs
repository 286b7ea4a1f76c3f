//! `coach teacher`: the student-aware teacher as a line-oriented JSON service on stdin/stdout, so a
//! task written in any language can drive it. One request per line, one answer per line, flushed.
//!
//! Requests: `{"observe": {"skill": k, "v": x}}` answers `{"ok": true}`; `{"decide": {}}` answers
//! `{"skill": k, "p": [...], "phase": "initial"|"adaptive"|"fixed"}`. Any bad line answers
//! `{"error": "line N: ..."}` and the service keeps going; end of input ends it.

use anyhow::Context;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Map, Value};
use std::io::{BufRead, Write};
use teacher::{EstimatorKind, Phase, Strategy, Teacher, TeacherConfig};

/// Longest accepted request line in bytes (without the newline).
pub const MAX_LINE: usize = 64 * 1024;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Number of sub-skills K.
    #[arg(long)]
    pub skills: usize,
    /// Strategy: thompson, drift, paper, paper-drift, round-robin, random.
    #[arg(long, default_value = "thompson")]
    pub strategy: String,
    /// Estimator: filter (Laplace–Kalman) or map (T-SKIRT-style MAP).
    #[arg(long, default_value = "filter")]
    pub estimator: String,
    /// Initial interleaved practices per skill.
    #[arg(long, default_value_t = 2)]
    pub init: usize,
    /// Seed of the teacher's random draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs the service until end of input.
pub fn run(args: Args) -> anyhow::Result<()> {
    let strategy: Strategy = args.strategy.parse().context("--strategy")?;
    let estimator: EstimatorKind = args.estimator.parse().context("--estimator")?;
    let mut cfg = TeacherConfig::new(args.skills, strategy);
    cfg.estimator = estimator;
    cfg.init_per_skill = args.init;
    let teacher = Teacher::new(cfg).context("--skills")?;
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    serve(teacher, args.seed, stdin.lock(), stdout.lock())
}

/// Serves requests from `input` to `output` until end of input (exposed for in-process use).
pub fn serve<R: BufRead, W: Write>(
    mut teacher: Teacher,
    seed: u64,
    mut input: R,
    mut output: W,
) -> anyhow::Result<()> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut line_no = 0usize;
    let mut buf = Vec::new();
    loop {
        let Some(too_long) =
            read_line_limited(&mut input, &mut buf, MAX_LINE).context("reading stdin")?
        else {
            break;
        };
        line_no += 1;
        let answer = if too_long {
            Err(format!("line is longer than {MAX_LINE} bytes"))
        } else {
            handle(&mut teacher, &mut rng, &buf)
        };
        let out = match answer {
            Ok(v) => v,
            Err(e) => json!({ "error": format!("line {line_no}: {e}") }),
        };
        writeln!(output, "{out}").context("writing stdout")?;
        output.flush().context("flushing stdout")?;
    }
    Ok(())
}

/// Reads one line into `buf` (without the newline, CR stripped); keeps at most `max` bytes and reports
/// whether the line was longer. None at end of input.
fn read_line_limited<R: BufRead>(
    r: &mut R,
    buf: &mut Vec<u8>,
    max: usize,
) -> std::io::Result<Option<bool>> {
    buf.clear();
    let mut too_long = false;
    let mut any = false;
    loop {
        let chunk = r.fill_buf()?;
        if chunk.is_empty() {
            return Ok(any.then_some(too_long));
        }
        any = true;
        let (part, done) = match chunk.iter().position(|&b| b == b'\n') {
            Some(i) => (&chunk[..i], Some(i + 1)),
            None => (chunk, None),
        };
        let room = max + 1 - buf.len().min(max + 1);
        buf.extend_from_slice(&part[..part.len().min(room)]);
        if buf.len() > max {
            too_long = true;
            buf.truncate(max);
        }
        let used = done.unwrap_or(part.len());
        r.consume(used);
        if done.is_some() {
            if buf.last() == Some(&b'\r') {
                buf.pop();
            }
            return Ok(Some(too_long));
        }
    }
}

/// Answers one request line.
fn handle(teacher: &mut Teacher, rng: &mut ChaCha8Rng, line: &[u8]) -> Result<Value, String> {
    let text = std::str::from_utf8(line).map_err(|e| format!("not UTF-8 ({e})"))?;
    if text.trim().is_empty() {
        return Err("empty line (expected a JSON object)".into());
    }
    let value: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let Value::Object(obj) = value else {
        return Err("expected a JSON object like {\"decide\": {}}".into());
    };
    if obj.len() != 1 {
        return Err(format!(
            "expected exactly one key (\"observe\" or \"decide\"), got {}",
            obj.len()
        ));
    }
    let (key, body) = obj.into_iter().next().expect("one key");
    match key.as_str() {
        "observe" => {
            let body = as_object(&body, "observe")?;
            check_keys(body, "observe", &["skill", "v"])?;
            let skill = body
                .get("skill")
                .ok_or("observe: missing \"skill\"")?
                .as_u64()
                .ok_or("observe.skill: expected a non-negative integer")?;
            let v = body
                .get("v")
                .ok_or("observe: missing \"v\"")?
                .as_f64()
                .ok_or("observe.v: expected a number")?;
            let skill =
                usize::try_from(skill).map_err(|_| "observe.skill: too large".to_string())?;
            teacher
                .observe(skill, v)
                .map_err(|e| format!("observe: {e}"))?;
            Ok(json!({ "ok": true }))
        }
        "decide" => {
            let body = as_object(&body, "decide")?;
            check_keys(body, "decide", &[])?;
            let d = teacher.decide(rng);
            let phase = match d.phase {
                Phase::Initial => "initial",
                Phase::Adaptive => "adaptive",
                Phase::Fixed => "fixed",
            };
            Ok(json!({ "skill": d.skill, "p": d.p, "phase": phase }))
        }
        other => Err(format!(
            "unknown key {other:?} (expected \"observe\" or \"decide\")"
        )),
    }
}

fn as_object<'a>(v: &'a Value, what: &str) -> Result<&'a Map<String, Value>, String> {
    v.as_object()
        .ok_or_else(|| format!("{what}: expected an object"))
}

fn check_keys(obj: &Map<String, Value>, what: &str, allowed: &[&str]) -> Result<(), String> {
    match obj.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => Err(format!("{what}: unknown key {k:?}")),
        None => Ok(()),
    }
}
