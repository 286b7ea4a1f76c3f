//! `coach teacher` end to end through the built binary: the initial schedule, decisions with
//! estimates, every kind of bad line answered with an error naming the line, and the service
//! continuing after errors.

use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};

/// Feeds `input` to `coach teacher ARGS` and returns the answer lines parsed as JSON.
fn session(args: &[&str], input: &[u8]) -> Vec<Value> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_coach"))
        .arg("teacher")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn coach");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input)
        .expect("write stdin");
    let out = child.wait_with_output().expect("wait");
    assert!(
        out.status.success(),
        "coach teacher failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .expect("utf-8 output")
        .lines()
        .map(|l| {
            serde_json::from_str(l).unwrap_or_else(|e| panic!("answer {l:?} is not JSON: {e}"))
        })
        .collect()
}

/// An interactive session: each request is written only after the previous answer was read, which
/// also proves the service flushes per line.
struct Live {
    child: std::process::Child,
    stdin: std::process::ChildStdin,
    stdout: std::io::BufReader<std::process::ChildStdout>,
}

impl Live {
    fn start(args: &[&str]) -> Live {
        let mut child = Command::new(env!("CARGO_BIN_EXE_coach"))
            .arg("teacher")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("spawn coach");
        let stdin = child.stdin.take().expect("stdin");
        let stdout = std::io::BufReader::new(child.stdout.take().expect("stdout"));
        Live {
            child,
            stdin,
            stdout,
        }
    }

    fn ask(&mut self, line: &str) -> Value {
        use std::io::BufRead;
        writeln!(self.stdin, "{line}").expect("write request");
        self.stdin.flush().expect("flush request");
        let mut answer = String::new();
        self.stdout.read_line(&mut answer).expect("read answer");
        serde_json::from_str(&answer)
            .unwrap_or_else(|e| panic!("answer {answer:?} is not JSON: {e}"))
    }

    fn finish(mut self) {
        drop(self.stdin);
        assert!(self.child.wait().expect("wait").success());
    }
}

/// Ten rounds where skill 0 improves and skill 1 stays poor; returns the decisions.
fn ten_rounds(seed: &str) -> Vec<Value> {
    let mut live = Live::start(&[
        "--skills",
        "2",
        "--strategy",
        "thompson",
        "--init",
        "2",
        "--seed",
        seed,
    ]);
    let mut decisions = Vec::new();
    let mut good = 0.2f64;
    for _ in 0..10 {
        let d = live.ask("{\"decide\": {}}");
        let skill = d["skill"].as_u64().expect("skill");
        let v = if skill == 0 { good } else { 0.2 };
        if skill == 0 {
            good = (good + 0.2).min(1.0);
        }
        let ok = live.ask(&format!(
            "{{\"observe\": {{\"skill\": {skill}, \"v\": {v}}}}}"
        ));
        assert_eq!(ok, serde_json::json!({"ok": true}));
        decisions.push(d);
    }
    live.finish();
    decisions
}

#[test]
fn initial_phase_is_interleaved_then_adaptive_with_estimates() {
    let answers = ten_rounds("3");
    assert_eq!(answers, ten_rounds("3"), "same seed, same answers");
    for d in &answers {
        let p = d["p"].as_array().expect("p");
        assert_eq!(p.len(), 2);
        assert!(p
            .iter()
            .all(|x| (0.0..=1.0).contains(&x.as_f64().expect("number"))));
    }
    let skills: Vec<u64> = answers
        .iter()
        .map(|d| d["skill"].as_u64().expect("skill"))
        .collect();
    assert_eq!(&skills[..4], &[0, 1, 0, 1], "initial phase must be ABAB");
    assert_eq!(answers[0]["phase"], "initial");
    assert_eq!(answers[4]["phase"], "adaptive");
    let p = answers[9]["p"].as_array().expect("p");
    assert!(
        p[0].as_f64().expect("p0") > p[1].as_f64().expect("p1"),
        "estimates {p:?}"
    );
}

#[test]
fn bad_lines_get_errors_naming_the_line_and_the_service_continues() {
    let long = format!(
        "{{\"decide\": {{}}, \"pad\": \"{}\"}}\n",
        "x".repeat(70 * 1024)
    );
    let mut input = Vec::new();
    input.extend_from_slice(b"not json\n");
    input.extend_from_slice(b"{\"observe\": {\"skill\": 2, \"v\": 0.5}}\n");
    input.extend_from_slice(b"{\"observe\": {\"skill\": 0, \"v\": 1.5}}\n");
    input.extend_from_slice(b"{\"observe\": {\"skill\": 0, \"v\": 0.5, \"w\": 1}}\n");
    input.extend_from_slice(b"{\"teach\": {}}\n");
    input.extend_from_slice(long.as_bytes());
    input.extend_from_slice(b"[1, 2]\n");
    input.extend_from_slice(b"{\"observe\": {\"skill\": -1, \"v\": 0.5}}\n");
    input.extend_from_slice(b"{\"observe\": {\"skill\": 1, \"v\": 0.5}}\n");
    input.extend_from_slice(b"{\"decide\": {}}\n");
    let out = session(&["--skills", "2", "--strategy", "round-robin"], &input);
    assert_eq!(out.len(), 10, "one answer per line: {out:?}");
    let expect = [
        (1, "not JSON"),
        (2, "skill 2 out of range"),
        (3, "not in [0, 1]"),
        (4, "unknown key \"w\""),
        (5, "unknown key \"teach\""),
        (6, "longer than 65536 bytes"),
        (7, "expected a JSON object"),
        (8, "non-negative integer"),
    ];
    for (i, (line, what)) in expect.iter().enumerate() {
        let e = out[i]["error"]
            .as_str()
            .unwrap_or_else(|| panic!("line {line}: no error in {:?}", out[i]));
        assert!(e.starts_with(&format!("line {line}: ")), "{e}");
        assert!(
            e.contains(what),
            "line {line}: {e:?} should mention {what:?}"
        );
    }
    assert_eq!(out[8], serde_json::json!({"ok": true}));
    // Only the valid observation counted: round-robin is now at round 1, i.e. skill 1.
    assert_eq!(out[9]["skill"], 1);
}

#[test]
fn bad_arguments_fail_with_a_message() {
    let out = Command::new(env!("CARGO_BIN_EXE_coach"))
        .args(["teacher", "--skills", "2", "--strategy", "greedy"])
        .stdin(Stdio::null())
        .output()
        .expect("run coach");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown strategy \"greedy\""), "{err}");
}

#[test]
fn teach_sim_prints_a_table_per_scenario_and_writes_plots_and_numbers() {
    let dir = std::env::temp_dir().join(format!("coach-teach-sim-test-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_coach"))
        .args([
            "teach-sim",
            "--students",
            "8",
            "--scenarios",
            "asym,unlearnable",
        ])
        .args([
            "--teachers",
            "thompson,paper,round-robin,oracle",
            "--threads",
            "2",
            "--out-dir",
        ])
        .arg(&dir)
        .output()
        .expect("run coach teach-sim");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8(out.stdout).expect("utf-8");
    for needle in ["## asym", "## unlearnable", "| thompson ", "| oracle "] {
        assert!(table.contains(needle), "missing {needle:?} in\n{table}");
    }
    let json: Value =
        serde_json::from_slice(&std::fs::read(dir.join("teach-sim.json")).expect("json written"))
            .expect("valid JSON");
    assert_eq!(json["cells"].as_array().expect("cells").len(), 8);
    for f in ["teach-sim.csv", "curves.csv", "curves.svg", "curves.png"] {
        assert!(
            std::fs::metadata(dir.join(f))
                .map(|m| m.len() > 0)
                .unwrap_or(false),
            "{f} not written"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    let bad = Command::new(env!("CARGO_BIN_EXE_coach"))
        .args([
            "teach-sim",
            "--teachers",
            "random-actions",
            "--students",
            "1",
        ])
        .output()
        .expect("run coach teach-sim");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no abstract-world model"));
}
