//! Coming back: a dropped connection resumes the same game; a server restart on the same data
//! directory resumes the participant where they were (same condition, the cut-short game offered
//! again as attempt 2, finished games never replayed).

use crate::study_support;

use serde_json::{json, Value};
use study_support::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dropped_connection_resumes_the_same_game() {
    let data = data_dir("drop");
    let server = start(&data).await;
    let mut b = Browser::new(server.server.addr);
    let mut st = Student::new(1);
    arrive(&mut b, "dropper").await;
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    let token = p["token"].as_str().unwrap().to_string();
    let first = play_game(b.addr, &token, Some(5), &mut st).await;
    assert_eq!(first.reason, "dropped");
    // The page asks again (a reload): the same game, not a new one.
    let again = b.ok("POST", "/study/api/play", Value::Null).await;
    assert_eq!(again["game_id"], p["game_id"]);
    let rest = play_game(b.addr, &token, None, &mut st).await;
    assert_eq!(rest.game_id, first.game_id);
    assert_eq!(rest.reason, "horizon");
    assert_eq!(rest.steps, 15);
    let v = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "training", "{v}");
    assert_eq!(v["game"]["attempt"], 1);
    let (played, last) = finish(&mut b, &mut st).await;
    assert_eq!(last["stage"], "complete");
    assert_eq!(played.len(), 5);
    server.stop().await.unwrap();
    let record: Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("participants/dropper/study.json")).unwrap(),
    )
    .unwrap();
    let attempts: Vec<u64> = record["games"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["attempt"].as_u64().unwrap())
        .collect();
    assert_eq!(attempts, vec![1; 6], "no game was retried");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_server_restart_resumes_the_participant() {
    let data = data_dir("restart");
    let server = start(&data).await;
    let mut b = Browser::new(server.server.addr);
    let mut st = Student::new(1);
    arrive(&mut b, "restarter").await;
    // Tutorial done, then the first training round cut off by the restart mid-game.
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    play_game(b.addr, p["token"].as_str().unwrap(), None, &mut st).await;
    let before = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(before["stage"], "training");
    let condition = server.study.service.store().assignments()[0]
        .condition
        .clone();
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    let cut = play_game(b.addr, p["token"].as_str().unwrap(), Some(5), &mut st).await;
    let cut_game = cut.game_id.clone();
    server.stop().await.unwrap();

    let server = start(&data).await;
    b.addr = server.server.addr;
    // The same browser comes back through the entry link: resumed, not a new participant.
    let v = b
        .ok(
            "POST",
            "/study/api/enter",
            json!({"participant": "restarter"}),
        )
        .await;
    assert_eq!(v["stage"], "training", "{v}");
    assert_eq!(v["detail"], before["detail"]);
    assert_eq!(
        v["game"]["attempt"], 2,
        "the cut-short round is offered again: {v}"
    );
    let (played, last) = finish(&mut b, &mut st).await;
    assert_eq!(last["stage"], "complete");
    assert!(played.iter().all(|g| g.game_id != cut_game));
    // The rest of training (4 rounds, first again) and the evaluation; the tutorial is not replayed.
    assert_eq!(played.len(), 5);
    let assignments = server.study.service.store().assignments();
    assert_eq!(assignments.len(), 1);
    assert_eq!(assignments[0].condition, condition);
    server.stop().await.unwrap();
    let record: Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("participants/restarter/study.json")).unwrap(),
    )
    .unwrap();
    let first = &record["games"][1];
    // Stopped cleanly, the game ended with reason `shutdown` and that was recorded before exit.
    assert_eq!(first["outcome"]["status"], "aborted", "{first}");
    assert_eq!(first["outcome"]["reason"], "shutdown", "{first}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_game_running_at_a_crash_is_recorded_interrupted_and_offered_again() {
    // The data a crashed server leaves: a record whose tutorial was started and never ended.
    let data = data_dir("crash");
    let text = study_toml(2, 40, 40);
    let config = std::sync::Arc::new(study::StudyConfig::parse("t.toml", &text).unwrap());
    {
        let store = study::StudyStore::open(&data, config).unwrap();
        let entry =
            study::Entry::from_query([("participant", "crashed")], &Default::default()).unwrap();
        let mut j = store.enter(&entry, 1).unwrap();
        j.advance(study::JourneyEvent::Begin, 2).unwrap();
        store.assign(&mut j, 3).unwrap();
        j.advance(study::JourneyEvent::Consent { agreed: true }, 3)
            .unwrap();
        j.advance(study::JourneyEvent::InstructionsDone, 4).unwrap();
        let log = j.game_request().unwrap().log;
        j.advance(study::JourneyEvent::GameStarted { log }, 5)
            .unwrap();
        store.save(&j).unwrap();
    }
    let secret = "0123456789abcdef0123456789abcdef";
    std::fs::write(data.join("participants/crashed/access.key"), secret).unwrap();

    let server = start(&data).await;
    let mut b = Browser::new(server.server.addr);
    let mut st = Student::new(1);
    b.cookie = Some(format!("coach_study=crashed.{secret}"));
    let v = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "tutorial", "{v}");
    assert_eq!(v["game"]["attempt"], 2, "{v}");
    let (played, last) = finish(&mut b, &mut st).await;
    assert_eq!(last["stage"], "complete");
    assert_eq!(played.len(), 6);
    server.stop().await.unwrap();
    let record: Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("participants/crashed/study.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(record["games"][0]["outcome"]["reason"], "interrupted");
    assert_eq!(record["games"][1]["attempt"], 2);
}
