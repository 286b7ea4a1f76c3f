//! `coach study simulate` then `coach study report` through the built binary, on a short study:
//! simulated kitchen students walk the real server's journey in every condition, the report's
//! three files are written, the ground truth stays out of the data directory, the logs record the
//! tick actually used, and an independent reading of the logs (tests/python/check_report.py, with
//! scipy) gives the same n, means, CIs, shares and Welch p-values as report.json.

use crate::common;

use common::{ok, scratch};
use serde_json::Value;

/// A short study: 15-step practice, 1 training game of 2 rounds of 100 steps, a 300-step
/// evaluation, 20 ms ticks (2 ms at --speed 10), the default three conditions.
const SHORT_HEAD: &str = r#"
[study]
name = "rehearsal"
seed = 11
tick_ms = 20

[completion]
code = "DONE"

[tutorial]
layout = "cramped_room"
steps = 15
robot = "stay"

[training]
layout = "teaching_kitchen"
games = 1
rounds_per_game = 2
round_steps = 100

[evaluation]
layout = "teaching_kitchen"
games = 1
steps = 300
partner = "greedy"

"#;

#[test]
fn a_rehearsal_completes_every_condition_and_its_report_reads_the_same_in_python() {
    let dir = scratch("rehearsal", "short");
    let study = dir.join("study.toml");
    let short = format!(
        "{SHORT_HEAD}{}",
        testdata::study_file::conditions_and_survey(5)
    );
    std::fs::write(&study, short).unwrap();
    let data = dir.join("data");
    let truth = dir.join("truth.json");
    let out = ok(&[
        "study",
        "simulate",
        "--participants",
        "7",
        "--data",
        data.to_str().unwrap(),
        "--study",
        study.to_str().unwrap(),
        "--seed",
        "3",
        "--speed",
        "10",
        "--truth",
        truth.to_str().unwrap(),
    ]);
    let summary: Value = serde_json::from_str(out.trim()).expect("one JSON line");
    assert_eq!(summary["completed"], 7, "{summary}");
    assert_eq!(summary["failed"], 0, "{summary}");
    assert_eq!(summary["tick_ms"], 2, "{summary}");

    // The ground truth: one student per participant, hidden parameters included, outside the data.
    let t: Value = serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    let people = t["participants"].as_array().unwrap();
    assert_eq!(people.len(), 7);
    assert!(people
        .iter()
        .all(|p| p["start"]["theta"].is_array() && p["completed"] == true));
    let conditions: std::collections::BTreeSet<&str> = people
        .iter()
        .map(|p| p["condition"].as_str().unwrap())
        .collect();
    assert_eq!(
        conditions.len(),
        3,
        "every condition is rehearsed: {conditions:?}"
    );
    let walk = |d: &std::path::Path| -> Vec<std::path::PathBuf> {
        let mut all = Vec::new();
        let mut stack = vec![d.to_path_buf()];
        while let Some(p) = stack.pop() {
            for e in std::fs::read_dir(&p).unwrap().flatten() {
                if e.path().is_dir() {
                    stack.push(e.path());
                } else {
                    all.push(e.path());
                }
            }
        }
        all
    };
    let files = walk(&data);
    assert!(files.iter().all(|f| !f.ends_with("truth.json")));
    // Every game log records the tick used (20 ms / 10).
    let logs: Vec<_> = files
        .iter()
        .filter(|f| {
            f.starts_with(data.join("games")) && f.extension().is_some_and(|e| e == "jsonl")
        })
        .collect();
    assert!(logs.len() >= 7 * 4, "{} logs", logs.len());
    for l in &logs {
        let text = std::fs::read_to_string(l).unwrap();
        let header: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
        assert_eq!(
            header["meta"]["tick_ms"].as_f64(),
            Some(2.0),
            "{}",
            l.display()
        );
    }

    // The report.
    let report_dir = dir.join("report");
    ok(&[
        "study",
        "report",
        data.to_str().unwrap(),
        "--out",
        report_dir.to_str().unwrap(),
    ]);
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(report_dir.join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["study"], "rehearsal");
    assert_eq!(report["participants"], 7);
    let n: u64 = report["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["n"].as_u64().unwrap())
        .sum();
    assert_eq!(n + report["excluded"].as_u64().unwrap(), 7);
    assert_eq!(
        report["tests"].as_array().unwrap().len(),
        4,
        "2 tests x 2 other conditions"
    );
    assert_eq!(report["effects"].as_array().unwrap().len(), 2);
    for c in report["conditions"].as_array().unwrap() {
        assert_eq!(c["training"].as_array().unwrap().len(), 2, "{c}");
    }
    let csv = std::fs::read_to_string(report_dir.join("measures.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 7, "{csv}");
    let html = std::fs::read_to_string(report_dir.join("report.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("student-aware"));
    assert!(
        !html.contains("<script") && !html.contains("src=\"http"),
        "self-contained, no script"
    );

    // The independent reading.
    let Some(py) = testdata::python("scipy", "the independent reading of the logs (scipy)") else {
        return;
    };
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/check_report.py");
    let check = std::process::Command::new(py)
        .arg(&script)
        .arg(&data)
        .arg(report_dir.join("report.json"))
        .output()
        .unwrap();
    let welch_p: Vec<&Value> = report["tests"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["test"] == "welch-t")
        .map(|t| &t["p"])
        .collect();
    eprintln!("welch p: {welch_p:?}");
    assert!(
        check.status.success(),
        "python disagrees with report.json:\n{}{}",
        String::from_utf8_lossy(&check.stdout),
        String::from_utf8_lossy(&check.stderr)
    );
}
