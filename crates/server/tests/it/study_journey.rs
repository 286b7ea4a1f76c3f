//! The whole study over real HTTP and websockets: simulated participants (a bot on the keyboard,
//! one action per tick) walk landing → consent → instructions → tutorial → training rounds →
//! evaluation → survey → completion code, many at once, in every condition.

use crate::study_support;

use serde_json::{json, Value};
use std::collections::BTreeMap;
use study_support::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twelve_participants_walk_the_study_in_every_condition() {
    let data = data_dir("twelve");
    let (games, round, eval) = (3, 100, 150);
    let server = start_with(&data, games, round, eval).await;
    let addr = server.server.addr;
    let mut tasks = Vec::new();
    for i in 0..12 {
        tasks.push(tokio::spawn(async move {
            let mut b = Browser::new(addr);
            let mut st = Student::new(1000 + i);
            let id = format!("sim-{i:02}");
            let after = arrive(&mut b, &id).await;
            assert_eq!(after["stage"], "tutorial", "{after}");
            let (played, last) = finish(&mut b, &mut st).await;
            (id, played, last)
        }));
    }
    let mut results = Vec::new();
    for t in tasks {
        results.push(t.await.expect("participant task"));
    }
    for (id, played, last) in &results {
        assert_eq!(last["stage"], "complete", "{id}: {last}");
        assert_eq!(last["completion"]["code"], "TEST-CODE");
        // tutorial + 3 x 2 training rounds + 1 evaluation, each played once to the horizon
        assert_eq!(played.len(), 8, "{id}: {played:?}");
        assert!(
            played.iter().all(|p| p.reason == "horizon"),
            "{id}: {played:?}"
        );
        let ids: std::collections::HashSet<_> = played.iter().map(|p| p.game_id.clone()).collect();
        assert_eq!(ids.len(), 8, "{id}: a game was replayed");
    }
    // Balanced assignment: 12 participants over 3 conditions.
    assert_eq!(server.study.service.store().counts(), vec![4, 4, 4]);

    // The admin sees everyone complete.
    let bearer = format!("Bearer {ADMIN}");
    let o = request(
        addr,
        "GET",
        "/admin/api/overview",
        "",
        &[("Authorization", &bearer)],
    )
    .await;
    assert_eq!(o.status, 200, "{}", o.body);
    let o = o.json();
    let stages: Vec<_> = o["participants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["stage"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(stages.len(), 12);
    assert!(stages.iter().all(|s| s == "complete"), "{stages:?}");

    server.stop().await.unwrap();

    // One directory per participant: the record and every game's session log, complete and valid.
    for (id, _, _) in &results {
        let dir = data.join("participants").join(id);
        let record: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap())
                .unwrap();
        assert_eq!(record["stage"]["stage"], "complete");
        for g in record["games"].as_array().unwrap() {
            let log = dir.join(g["log"].as_str().unwrap());
            let text = std::fs::read_to_string(&log).unwrap();
            let parsed = sessionlog::read(&text).unwrap();
            assert!(parsed.is_complete(), "{}", log.display());
            assert_eq!(parsed.header.meta["participant"], json!(id));
        }
    }

    // The export: every table, with one row per participant, game, decision, answer.
    let tables = study::export::tables(&data).unwrap();
    assert_eq!(tables.participants.len(), 12);
    assert_eq!(tables.games.len(), 12 * 8);
    assert_eq!(tables.decisions.len(), 12 * 6);
    assert_eq!(tables.surveys.len(), 12 * 2);
    assert_eq!(
        tables.steps.len(),
        12 * (15 + 2 * games * round + eval) as usize
    );
    let out = data.join("export");
    let written = tables.write_csv(&out).unwrap();
    let names: Vec<_> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().to_string())
        .collect();
    assert_eq!(
        names,
        [
            "participants.csv",
            "games.csv",
            "steps.csv",
            "decisions.csv",
            "surveys.csv",
            "device_refusals.csv",
            "errors.csv"
        ],
        "every table, the device refusals' too"
    );
    assert!(tables.errors.is_empty(), "{:?}", tables.errors);

    print_table(&tables);
}

/// The simulated-participant summary: per condition, participants, mean training and evaluation
/// scores, and how the teacher allocated the training rounds.
fn print_table(t: &study::export::Tables) {
    #[derive(Default)]
    struct Row {
        participants: std::collections::BTreeSet<String>,
        training: Vec<f64>,
        evaluation: Vec<f64>,
        plans: BTreeMap<String, u32>,
    }
    let mut rows: BTreeMap<String, Row> = BTreeMap::new();
    for g in &t.games {
        let r = rows.entry(g.condition.clone()).or_default();
        r.participants.insert(g.participant.clone());
        let score = g.sparse_total.unwrap_or(0.0);
        match g.kind.as_str() {
            "training" => r.training.push(score),
            "evaluation" => r.evaluation.push(score),
            _ => {}
        }
    }
    for d in &t.decisions {
        let r = rows.entry(d.condition.clone()).or_default();
        let key = if d.plan == "practice" {
            format!("practice:{}", d.role)
        } else {
            d.plan.clone()
        };
        *r.plans.entry(key).or_default() += 1;
        *r.plans.entry(format!("phase:{}", d.phase)).or_default() += 1;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    println!("condition        n  train_score/round  eval_score  teacher's rounds");
    for (c, r) in &rows {
        let plans: Vec<String> = r.plans.iter().map(|(k, n)| format!("{k}={n}")).collect();
        println!(
            "{c:<16} {:>2}  {:>17.1}  {:>10.1}  {}",
            r.participants.len(),
            mean(&r.training),
            mean(&r.evaluation),
            plans.join(" ")
        );
    }
}
