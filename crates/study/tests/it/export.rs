//! The exporter on a synthetic data directory: two participants driven through the journey with
//! real bot-played session logs, exported to tables and CSV.

use crate::common;

use common::{entry, play_log, Scratch};
use std::collections::BTreeMap;
use std::sync::Arc;
use study::*;

/// Drives one participant through the whole study, the participant's seat played by bots.
fn run_participant(store: &StudyStore, id: &str) -> Journey {
    run_with_comment(store, id, "fun, \"really\"")
}

/// As [`run_participant`], with `comment` as the free-text survey answer.
fn run_with_comment(store: &StudyStore, id: &str, comment: &str) -> Journey {
    let cache = teaching::ReferenceCache::new();
    let mut j = store.enter(&entry(id), 1).unwrap();
    j.advance(JourneyEvent::Begin, 2).unwrap();
    store.assign(&mut j, 3).unwrap();
    j.advance(JourneyEvent::Consent { agreed: true }, 4)
        .unwrap();
    j.advance(JourneyEvent::InstructionsDone, 5).unwrap();
    let mut at = 10;
    while let Some(req) = j.game_request() {
        j.advance(
            JourneyEvent::GameStarted {
                log: req.log.clone(),
            },
            at,
        )
        .unwrap();
        let human = req.observed_role.clone().unwrap_or_else(|| "expert".into());
        let path = store.log_path(&j.record().participant, &req.log);
        let log = play_log(&req, &human, &path);
        let kitchen = kitchen::Kitchen::new(layouts::find(&req.layout, &[]).unwrap()).unwrap();
        let outcome = game_outcome(&log, &req, &kitchen, &cache, 2).unwrap();
        j.advance(
            JourneyEvent::GameEnded {
                log: req.log.clone(),
                outcome,
            },
            at + 1,
        )
        .unwrap();
        store.save(&j).unwrap();
        at += 10;
    }
    assert_eq!(j.stage(), &Stage::Survey);
    let mut answers = BTreeMap::new();
    for (k, item) in ["robot_helped", "roles_clear", "teammate"]
        .iter()
        .enumerate()
    {
        answers.insert(item.to_string(), Answer::Point(k as u32 + 3));
    }
    answers.insert("comments".into(), Answer::Text(comment.into()));
    j.advance(JourneyEvent::SurveySubmitted { answers }, at)
        .unwrap();
    store.save(&j).unwrap();
    j
}

#[test]
fn tables_gather_a_synthetic_study() {
    let dir = Scratch::new("export");
    // A shorter study keeps the bot games quick: 2 training games of 2 rounds of 60 steps.
    let text = DEFAULT_TOML
        .replacen("games = 5", "games = 2", 1)
        .replacen("round_steps = 200", "round_steps = 60", 1)
        .replacen("steps = 200", "steps = 30", 1)
        .replacen("steps = 400", "steps = 60", 1);
    let config = Arc::new(StudyConfig::parse("short.toml", &text).unwrap());
    let store = StudyStore::open(&dir.0, Arc::clone(&config)).unwrap();
    let a = run_participant(&store, "alice");
    let b = run_participant(&store, "bob");
    // A third participant who declined: a participants row, nothing else.
    let mut c = store.enter(&entry("carol"), 1).unwrap();
    c.advance(JourneyEvent::Begin, 2).unwrap();
    c.advance(JourneyEvent::Consent { agreed: false }, 3)
        .unwrap();
    store.save(&c).unwrap();
    drop(store);

    let t = export::tables(&dir.0).unwrap();
    let ids: Vec<&str> = t
        .participants
        .iter()
        .map(|p| p.participant.as_str())
        .collect();
    assert_eq!(ids, ["alice", "bob", "carol"]);
    assert_eq!(t.participants[2].consent, Some(false));
    assert_eq!(t.participants[2].stage, "declined");
    assert_eq!(t.participants[0].stage, "complete");
    assert_ne!(
        t.participants[0].condition, t.participants[1].condition,
        "balanced: two people, two conditions"
    );
    // 1 tutorial + 4 rounds + 1 evaluation each.
    assert_eq!(t.games.len(), 12);
    assert!(t.games.iter().all(|g| g.status == "finished"));
    let steps: u32 = t.games.iter().map(|g| g.steps.unwrap()).sum();
    assert_eq!(t.steps.len() as u32, steps, "one step row per logged step");
    assert_eq!(steps, 2 * (30 + 4 * 60 + 60));
    let training: Vec<&export::GameRow> = t.games.iter().filter(|g| g.kind == "training").collect();
    assert_eq!(t.decisions.len(), training.len());
    for (d, g) in t.decisions.iter().zip(&training) {
        assert_eq!(
            (d.participant.as_str(), d.game, d.round),
            (g.participant.as_str(), g.game, g.round)
        );
        assert_eq!(d.v, g.v);
        assert!(g.v.is_some_and(|v| (0.0..=1.0).contains(&v)));
        if d.plan == "practice" {
            assert_eq!(g.human_role, d.role);
        }
    }
    for j in [&a, &b] {
        let rows: Vec<_> = t
            .games
            .iter()
            .filter(|g| g.participant == j.record().participant.as_str())
            .collect();
        let rec_soups: Vec<u32> = j
            .record()
            .games
            .iter()
            .map(|g| match &g.outcome {
                Some(GameOutcome::Finished(r)) => r.soups,
                _ => u32::MAX,
            })
            .collect();
        assert_eq!(
            rows.iter().map(|g| g.soups.unwrap()).collect::<Vec<_>>(),
            rec_soups
        );
    }
    assert_eq!(t.surveys.len(), 8);

    let out = Scratch::new("csv");
    let paths = t.write_csv(&out.0).unwrap();
    assert_eq!(paths.len(), 7, "six tables and device_refusals.csv");
    assert!(t.errors.is_empty(), "{:?}", t.errors);
    let games = std::fs::read_to_string(out.0.join("games.csv")).unwrap();
    assert_eq!(games.lines().count(), 13);
    assert!(games.starts_with("participant,condition,kind,game,round,attempt,log,"));
    let surveys = std::fs::read_to_string(out.0.join("surveys.csv")).unwrap();
    assert!(
        surveys.contains("\"fun, \"\"really\"\"\""),
        "text answers are quoted:\n{surveys}"
    );
    // An empty table still has the same header the rows would have had.
    let empty = export::Tables::default();
    let out2 = Scratch::new("csv-empty");
    empty.write_csv(&out2.0).unwrap();
    for name in [
        "participants.csv",
        "games.csv",
        "steps.csv",
        "decisions.csv",
        "surveys.csv",
        "errors.csv",
    ] {
        let full = std::fs::read_to_string(out.0.join(name)).unwrap();
        let bare = std::fs::read_to_string(out2.0.join(name)).unwrap();
        assert_eq!(full.lines().next(), bare.lines().next(), "{name} header");
    }
}

#[test]
fn a_finished_game_without_its_log_is_listed_in_errors() {
    let dir = Scratch::new("export-missing");
    let store = StudyStore::open(&dir.0, Arc::new(StudyConfig::embedded().unwrap())).unwrap();
    let mut j = store.enter(&entry("dave"), 1).unwrap();
    j.advance(JourneyEvent::Begin, 2).unwrap();
    store.assign(&mut j, 3).unwrap();
    j.advance(JourneyEvent::Consent { agreed: true }, 4)
        .unwrap();
    j.advance(JourneyEvent::InstructionsDone, 5).unwrap();
    let req = j.game_request().unwrap();
    let outcome = GameOutcome::Finished(GameResult {
        steps: 1,
        soups: 0,
        sparse_total: 0.0,
        human_output: None,
        expert_output: None,
        v: None,
        tasks_done: Vec::new(),
        parts: Vec::new(),
    });
    j.advance(
        JourneyEvent::GameEnded {
            log: req.log.clone(),
            outcome,
        },
        6,
    )
    .unwrap();
    store.save(&j).unwrap();
    let t = export::tables(&dir.0).unwrap();
    assert_eq!(t.participants.len(), 1, "the participant is still exported");
    assert_eq!(
        t.games.len(),
        2,
        "the finished tutorial and the pending round"
    );
    assert_eq!(t.errors.len(), 1, "{:?}", t.errors);
    assert_eq!(t.errors[0].participant, "dave");
    assert_eq!(t.errors[0].file, "participants/dave/tutorial.1.jsonl");
}

#[test]
fn a_corrupt_record_is_listed_and_the_others_are_exported() {
    let dir = Scratch::new("export-corrupt");
    let store = StudyStore::open(&dir.0, Arc::new(StudyConfig::embedded().unwrap())).unwrap();
    for id in ["erin", "frank", "gina"] {
        let mut j = store.enter(&entry(id), 1).unwrap();
        j.advance(JourneyEvent::Begin, 2).unwrap();
        store.save(&j).unwrap();
    }
    drop(store);
    let record = dir.0.join("participants/frank/study.json");
    let text = std::fs::read_to_string(&record).unwrap();
    std::fs::write(&record, &text[..text.len() / 2]).unwrap();
    let t = export::tables(&dir.0).expect("the export carries on past a corrupt record");
    let ids: Vec<&str> = t
        .participants
        .iter()
        .map(|p| p.participant.as_str())
        .collect();
    assert_eq!(ids, ["erin", "gina"]);
    assert_eq!(t.errors.len(), 1, "{:?}", t.errors);
    assert_eq!(t.errors[0].participant, "frank");
    assert_eq!(t.errors[0].file, "participants/frank/study.json");
    assert!(t.errors[0].reason.contains("EOF"), "{}", t.errors[0].reason);
    let out = Scratch::new("export-corrupt-csv");
    t.write_csv(&out.0).unwrap();
    let errors = std::fs::read_to_string(out.0.join("errors.csv")).unwrap();
    assert!(
        errors.starts_with("participant,file,reason\nfrank,participants/frank/study.json,"),
        "{errors}"
    );
}

/// The issue's formula payload: a spreadsheet opening `surveys.csv` must not run it, while the
/// record keeps the participant's exact words and numbers stay numbers.
#[test]
fn a_formula_in_a_survey_answer_is_escaped_in_the_csv_and_kept_in_the_record() {
    let payload = r#"=HYPERLINK("https://evil.example/?x="&A1,"click")"#;
    let dir = Scratch::new("export-formula");
    let text = DEFAULT_TOML
        .replacen("games = 5", "games = 1", 1)
        .replacen("round_steps = 200", "round_steps = 20", 1)
        .replacen("steps = 200", "steps = 10", 1)
        .replacen("steps = 400", "steps = 20", 1);
    let config = Arc::new(StudyConfig::parse("short.toml", &text).unwrap());
    let store = StudyStore::open(&dir.0, Arc::clone(&config)).unwrap();
    run_with_comment(&store, "mallory", payload);
    run_with_comment(&store, "-1", "-2");
    drop(store);
    let record = std::fs::read_to_string(dir.0.join("participants/mallory/study.json")).unwrap();
    let record: serde_json::Value = serde_json::from_str(&record).unwrap();
    assert_eq!(
        record["survey"]["answers"]["comments"], payload,
        "the record keeps it"
    );
    let t = export::tables(&dir.0).unwrap();
    let out = Scratch::new("export-formula-csv");
    t.write_csv(&out.0).unwrap();
    let mut csv = csv::Reader::from_path(out.0.join("surveys.csv")).unwrap();
    let cells: Vec<(String, String, String)> = csv
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[0].to_string(), r[2].to_string(), r[3].to_string())
        })
        .collect();
    let comment = |who: &str| {
        cells
            .iter()
            .find(|(p, item, _)| p == who && item == "comments")
            .map(|(_, _, a)| a.clone())
            .unwrap()
    };
    assert_eq!(comment("mallory"), format!("'{payload}"));
    assert_eq!(comment("-1"), "-2", "a plain number stays a number");
    assert!(
        cells.iter().any(|(p, _, _)| p == "-1"),
        "an id that is a number stays as is"
    );
    let raw = std::fs::read_to_string(out.0.join("surveys.csv")).unwrap();
    assert!(
        !raw.lines().any(|l| l
            .split(',')
            .any(|c| c.trim_start_matches('"').starts_with('='))),
        "no cell starts with '=':\n{raw}"
    );
}
