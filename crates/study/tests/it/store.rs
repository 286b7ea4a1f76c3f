//! The study store: balanced and unique assignment under many simultaneous arrivals, durability
//! across a restart, the single-writer lock, and a cut-off assignment log; the data directory's
//! listings that the export, the download and the cli's readers share.

use crate::common;

use common::{entry, Scratch};
use std::sync::Arc;
use study::{Assigner, StudyConfig, StudyStore};

fn config() -> Arc<StudyConfig> {
    Arc::new(StudyConfig::embedded().unwrap())
}

#[test]
fn assigner_is_least_filled_and_deterministic() {
    let a = Assigner::new(vec!["a".into(), "b".into(), "c".into()], 7);
    let p = a.pick(&[3, 3, 2], 8);
    assert_eq!(
        (p.index, p.reason.as_str()),
        (2, "least filled: counts [3,3,2]")
    );
    let p = a.pick(&[2, 3, 2], 7);
    assert!(p.index == 0 || p.index == 2);
    assert!(
        p.reason.ends_with("tie among a, c broken at random"),
        "{}",
        p.reason
    );
    assert_eq!(
        a.pick(&[2, 3, 2], 7),
        p,
        "same counts and sequence, same pick"
    );
    // Ties are broken differently across sequence numbers (not always the first).
    let firsts: std::collections::HashSet<usize> =
        (0..40).map(|s| a.pick(&[0, 0, 0], s).index).collect();
    assert_eq!(firsts.len(), 3);
}

#[test]
fn many_simultaneous_arrivals_are_balanced_unique_and_durable() {
    let dir = Scratch::new("concurrent");
    let store = Arc::new(StudyStore::open(&dir.0, config()).unwrap());
    let threads: Vec<_> = (0..48)
        .map(|i| {
            let store = Arc::clone(&store);
            std::thread::spawn(move || {
                // Participants 0..8 arrive from 4 tabs at once each: they must get one condition.
                let id = format!("p{}", if i < 32 { i % 8 } else { i });
                let mut j = store.enter(&entry(&id), 1000 + i).unwrap();
                let a = store.assign(&mut j, 2000 + i).unwrap();
                (id, a.condition)
            })
        })
        .collect();
    let results: Vec<(String, String)> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    let participants = 8 + 16;
    for (id, cond) in &results {
        assert!(
            results
                .iter()
                .filter(|(i, _)| i == id)
                .all(|(_, c)| c == cond),
            "{id} got two conditions"
        );
    }
    assert_eq!(
        store.counts(),
        vec![8, 8, 8],
        "24 participants over 3 conditions"
    );
    let log = std::fs::read_to_string(dir.0.join("assignments.jsonl")).unwrap();
    assert_eq!(log.lines().count(), participants);
    let seqs: Vec<u64> = store.assignments().iter().map(|a| a.sequence).collect();
    assert_eq!(seqs, (0..participants as u64).collect::<Vec<_>>());
    for a in store.assignments() {
        let j = store.load(&a.participant).unwrap().unwrap();
        assert_eq!(
            j.record().condition.as_ref(),
            Some(&a),
            "record and log agree"
        );
    }
    let leftovers: Vec<_> =
        std::fs::read_dir(store.participant_dir(&study::ParticipantId::new("p0").unwrap()))
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
    assert_eq!(leftovers, ["study.json"], "no temp files left behind");
    // A second server on the same data directory is refused while this one runs.
    let err = StudyStore::open(&dir.0, config()).unwrap_err();
    assert!(err.to_string().contains("another coach server"), "{err}");
    drop(store);
    // Restart: counts come back from the log, and the next participant continues the balance.
    let store = StudyStore::open(&dir.0, config()).unwrap();
    assert_eq!(store.counts(), vec![8, 8, 8]);
    assert_eq!(store.participants().unwrap().len(), participants);
    let mut j = store.enter(&entry("late"), 9).unwrap();
    let a = store.assign(&mut j, 10).unwrap();
    assert_eq!(a.sequence, participants as u64);
    assert!(
        a.reason.starts_with("least filled: counts [8,8,8]"),
        "{}",
        a.reason
    );
    let mut again = store.load(&a.participant).unwrap().unwrap();
    assert_eq!(
        store.assign(&mut again, 11).unwrap(),
        a,
        "a returning participant keeps their condition"
    );
}

#[test]
fn log_wins_over_a_record_saved_before_the_crash() {
    let dir = Scratch::new("crash");
    let store = StudyStore::open(&dir.0, config()).unwrap();
    let mut j = store.enter(&entry("c1"), 1).unwrap();
    let a = store.assign(&mut j, 2).unwrap();
    // Simulate a crash after the append but before the record was saved with the condition.
    let fresh = study::Journey::new(config(), &entry("c1"), 1);
    store.save(&fresh).unwrap();
    drop(store);
    let log = dir.0.join("assignments.jsonl");
    let mut text = std::fs::read_to_string(&log).unwrap();
    text.push_str("{\"participant\":\"c2\",\"cond"); // a cut-off append
    std::fs::write(&log, text).unwrap();
    let store = StudyStore::open(&dir.0, config()).unwrap();
    assert_eq!(
        std::fs::read_to_string(&log).unwrap().lines().count(),
        1,
        "the cut-off line is dropped"
    );
    let mut j = store.load(&a.participant).unwrap().unwrap();
    assert!(j.record().condition.is_none());
    assert_eq!(store.assign(&mut j, 3).unwrap(), a);
    assert_eq!(store.counts().iter().sum::<u32>(), 1);
}

#[test]
fn a_log_naming_an_unknown_condition_is_refused() {
    let dir = Scratch::new("unknown");
    std::fs::write(
        dir.0.join("assignments.jsonl"),
        "{\"participant\":\"x\",\"condition\":\"gone\",\"index\":0,\"reason\":\"r\",\"counts\":[0],\"sequence\":0,\"at\":1}\n",
    )
    .unwrap();
    let err = StudyStore::open(&dir.0, config()).unwrap_err().to_string();
    assert!(
        err.contains("assignments.jsonl:1") && err.contains("\"gone\""),
        "{err}"
    );
}

#[test]
fn temp_files_of_unfinished_saves_are_removed_at_open() {
    let dir = Scratch::new("store-tmp");
    let store = StudyStore::open(&dir.0, config()).unwrap();
    let j = store.enter(&entry("hana"), 1).unwrap();
    drop(store);
    let pdir = dir.0.join("participants/hana");
    for junk in [".study.json.tmp0", ".study.json.tmp17", ".access.key.tmp"] {
        std::fs::write(pdir.join(junk), "half").unwrap();
    }
    let store = StudyStore::open(&dir.0, config()).unwrap();
    let mut left: Vec<String> = std::fs::read_dir(&pdir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["study.json"]);
    assert_eq!(
        store
            .load(&j.record().participant)
            .unwrap()
            .unwrap()
            .record(),
        j.record()
    );
}

#[test]
fn the_data_directory_is_listed_by_the_store_for_every_reader() {
    let dir = Scratch::new("store-listing");
    assert_eq!(
        study::store::game_logs(&dir.0).unwrap(),
        None,
        "no study here"
    );
    let store = StudyStore::open(&dir.0, config()).unwrap();
    for id in ["kai", "ana"] {
        store.enter(&entry(id), 1).unwrap();
    }
    let ana = dir.0.join("participants/ana");
    for name in [
        "tutorial.0.jsonl",
        "eval.0.jsonl",
        "lobby.jsonl",
        ".eval.0.jsonl.tmp",
    ] {
        std::fs::write(ana.join(name), "{}\n").unwrap();
    }
    std::fs::write(dir.0.join("participants/kai/train.1.0.jsonl"), "{}\n").unwrap();
    // The game logs: by participant, then name; the waiting room's log is no game.
    let logs: Vec<(String, String)> = study::store::game_logs(&dir.0)
        .unwrap()
        .unwrap()
        .into_iter()
        .map(|l| {
            let name = l.path.file_name().unwrap().to_string_lossy().into_owned();
            (l.participant.to_string(), name)
        })
        .collect();
    assert_eq!(
        logs,
        [
            ("ana".to_string(), "eval.0.jsonl".to_string()),
            ("ana".to_string(), "tutorial.0.jsonl".to_string()),
            ("kai".to_string(), "train.1.0.jsonl".to_string()),
        ]
    );
    assert_eq!(
        study::store::participant_of(&ana.join("eval.0.jsonl")).map(|p| p.to_string()),
        Some("ana".to_string())
    );
    assert_eq!(study::store::participant_of(&dir.0.join("x.jsonl")), None);
    // The download: the study-wide logs, then each participant's record and logs, each named.
    let files: Vec<(String, Option<String>)> = study::store::data_files(&dir.0)
        .unwrap()
        .into_iter()
        .map(|f| (f.rel, f.participant.map(|p| p.to_string())))
        .collect();
    let some = |s: &str| Some(s.to_string());
    assert_eq!(
        files,
        [
            ("assignments.jsonl".to_string(), None),
            ("participants/ana/eval.0.jsonl".to_string(), some("ana")),
            ("participants/ana/lobby.jsonl".to_string(), some("ana")),
            ("participants/ana/study.json".to_string(), some("ana")),
            ("participants/ana/tutorial.0.jsonl".to_string(), some("ana")),
            ("participants/kai/study.json".to_string(), some("kai")),
            ("participants/kai/train.1.0.jsonl".to_string(), some("kai")),
        ]
    );
    // The records, for the export and the results: a broken one is a reason, not a stop.
    std::fs::write(dir.0.join("participants/kai/study.json"), "{").unwrap();
    let records = study::store::read_records(&dir.0).unwrap();
    assert_eq!(records.len(), 2);
    assert_eq!(records[0].1.as_ref().unwrap().participant.as_str(), "ana");
    assert!(records[1].1.is_err(), "kai's record is cut off");
}
