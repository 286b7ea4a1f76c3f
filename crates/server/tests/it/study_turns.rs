//! Journeys shaped by the waiting room, over real HTTP and websockets: a participant alone in a
//! condition whose fallback is `end:<code>` reaches the completion page with that code, and two
//! participants of an in-turn condition train together, the robot teacher teaching them in turn,
//! and play the evaluation together. Joining the room again while the group's game runs queues
//! nobody; a restart empties the room, and the page can tell and join again.

use crate::study_support;

use serde_json::{json, Value};
use std::time::Duration;
use study_support::*;

/// The test study with one condition whose evaluation needs two people, `wait_s` 1 and `fallback`.
fn paired_toml(pairing_extra: &str, fallback: &str) -> String {
    let base = study_toml(1, 10, 40);
    let start = base.find("[[conditions]]").unwrap();
    let end = base.find("[[survey]]").unwrap();
    let condition = format!(
        "[[conditions]]\nname = \"pairs\"\nteacher = \"random\"\n\n[conditions.pairing]\n\
         seats = [\"human\", \"human\"]\nwait_s = 1\nfallback = \"{fallback}\"\n{pairing_extra}\n"
    );
    format!("{}{condition}{}", &base[..start], &base[end..])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn alone_in_an_end_condition_reaches_the_completion_with_the_fallbacks_code() {
    let data = data_dir("turns-end");
    let text = paired_toml("", "end:NO-PARTNER");
    let config = study::StudyConfig::parse("pairs.toml", &text).expect("the study parses");
    let server = server::study_web::start_study(server_config(&data), config)
        .await
        .expect("study server starts");
    let addr = server.server.addr;
    let mut b = Browser::new(addr);
    let mut st = Student::new(77);
    arrive(&mut b, "alone-1").await;
    play_to_evaluation(&mut b, "alone-1", &mut st).await;
    let (w, _) = wait_for_partner(&mut b).await;
    // The page's next look finds the journey at its end, with the fallback's code and no survey.
    let v = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "complete", "wait {w}, state {v}");
    assert_eq!(v["completion"]["code"], "NO-PARTNER", "{v}");
    assert_eq!(v["completion"]["no_partner"], true, "{v}");
    let play = b.call("POST", "/study/api/play", Value::Null).await;
    assert_eq!(play.status, 409, "{}", play.body);
    server.stop().await.expect("the server stops");

    let service = reopen(&data, &text);
    let r = &record_of(&service, "alone-1");
    assert!(r.survey.is_none());
    let c = r.completion.as_ref().unwrap();
    assert_eq!(
        (c.code.as_str(), c.fallback.as_deref()),
        ("NO-PARTNER", Some("end:NO-PARTNER"))
    );
    let eval = r.games.last().unwrap();
    assert_eq!(eval.slot, study::Slot::Evaluation { game: 1 });
    assert!(
        matches!(&eval.outcome, Some(study::GameOutcome::Aborted { reason }) if reason.starts_with(study::record::NO_PARTNER)),
        "{eval:?}"
    );
    let tables = study::export::tables(&data).unwrap();
    assert!(tables.errors.is_empty(), "{:?}", tables.errors);
    let row = &tables.participants[0];
    assert_eq!(
        (row.stage.as_str(), row.fallback.as_str(), row.flagged),
        ("complete", "end:NO-PARTNER", true),
        "{row:?}"
    );
    let game = tables.games.last().unwrap();
    assert_eq!(
        (game.kind.as_str(), game.status.as_str()),
        ("evaluation", "aborted")
    );
    assert!(game.abort_reason.contains("end:NO-PARTNER"), "{game:?}");
}

/// The data directory `data` of the study `text`, opened again after its server stopped.
fn reopen(data: &std::path::Path, text: &str) -> study::Service {
    let config = study::StudyConfig::parse("study.toml", text).expect("the study parses");
    study::Service::open(data, std::sync::Arc::new(config)).expect("the data directory reopens")
}

/// Participant `id`'s record.
fn record_of(service: &study::Service, id: &str) -> study::StudyRecord {
    let pid = study::ParticipantId::new(id).unwrap();
    let j = service
        .journey(&pid, 0)
        .unwrap()
        .expect("the participant has a record");
    j.record().clone()
}

/// A simulated participant who plays every game through the page's calls: before a game the page
/// looks at the waiting room and waits there when the game needs it. Returns every game played.
async fn journey(addr: std::net::SocketAddr, id: &str, seed: u64) -> (Vec<Played>, Value) {
    let mut b = Browser::new(addr);
    let mut st = Student::new(seed);
    arrive(&mut b, id).await;
    let mut played = Vec::new();
    loop {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        match v["stage"].as_str().unwrap() {
            "tutorial" | "training" | "evaluation" => {
                let w = b.ok("GET", "/study/api/wait", Value::Null).await;
                if w["group_size"].as_u64() >= Some(2) {
                    let (w, _) = wait_for_partner(&mut b).await;
                    let robot = w["fallback"]
                        .as_str()
                        .is_some_and(|f| f.starts_with("robot:"));
                    assert!(w["state"] == "grouped" || robot, "{id}: {w}");
                }
                let p = b.ok("POST", "/study/api/play", Value::Null).await;
                let token = p["token"].as_str().unwrap().to_string();
                played.push(play_game(addr, &token, None, &mut st).await);
            }
            "survey" => {
                let answers = json!({"event": "survey-submitted", "answers": {"helped": 5}});
                b.ok("POST", "/study/api/advance", answers).await;
            }
            "complete" => return (played, v),
            other => panic!("{id}: unexpected stage {other}: {v}"),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_people_train_in_turn_and_play_the_evaluation_together() {
    let data = data_dir("turns-in-turn");
    let text = paired_toml("training = \"in-turn\"", "end:NO-PARTNER")
        .replace("teacher = \"random\"", "teacher = \"thompson\"")
        .replace("wait_s = 1", "wait_s = 30")
        .replace("games = 1\nrounds_per_game", "games = 2\nrounds_per_game");
    let config = study::StudyConfig::parse("turns.toml", &text).expect("the study parses");
    let rounds = config.training_rounds();
    assert_eq!(rounds, 4);
    let server = server::study_web::start_study(server_config(&data), config)
        .await
        .expect("study server starts");
    let addr = server.server.addr;
    let a = tokio::spawn(journey(addr, "turn-a", 1));
    tokio::time::sleep(Duration::from_millis(300)).await;
    let b = tokio::spawn(journey(addr, "turn-b", 2));
    let (played_a, last_a) = a.await.unwrap();
    let (played_b, last_b) = b.await.unwrap();
    server.stop().await.expect("the server stops");
    for last in [&last_a, &last_b] {
        assert_eq!(last["completion"]["code"], "TEST-CODE", "{last}");
    }
    // The tutorial alone, then every training round and the evaluation in the same games.
    assert_eq!(played_a.len(), 1 + rounds as usize + 1, "{played_a:?}");
    assert_eq!(played_b.len(), played_a.len(), "{played_b:?}");
    assert_ne!(
        played_a[0].game_id, played_b[0].game_id,
        "the tutorial is played alone"
    );
    for (x, y) in played_a[1..].iter().zip(&played_b[1..]) {
        assert_eq!(x.game_id, y.game_id, "a shared game: {x:?} {y:?}");
        assert_eq!(x.reason, "horizon", "{x:?}");
    }

    let service = reopen(&data, &text);
    let record = |id: &str| record_of(&service, id);
    let (ra, rb) = (record("turn-a"), record("turn-b"));
    let ids = ["turn-a", "turn-b"];
    for (me, r) in [&ra, &rb].into_iter().enumerate() {
        let group = r.group.as_ref().expect("the group is recorded");
        assert_eq!(
            group.members,
            ids.map(|i| study::ParticipantId::new(i).unwrap())
        );
        assert_eq!(
            (group.index, group.seats.clone(), group.left_ms),
            (me, vec![0, 1], None)
        );
        let training: Vec<_> = r
            .games
            .iter()
            .filter(|g| matches!(g.slot, study::Slot::Training { .. }))
            .collect();
        assert_eq!(
            training.len(),
            rounds as usize,
            "one attempt per round: {training:?}"
        );
        let mut observed = 0;
        for (k, g) in training.iter().enumerate() {
            let student = ids[k % 2];
            assert_eq!(
                g.student.as_ref().map(|s| s.as_str()),
                Some(student),
                "{g:?}"
            );
            assert_eq!(g.human, me, "each plays their own seat: {g:?}");
            let Some(study::GameOutcome::Finished(res)) = &g.outcome else {
                panic!("round {k} not finished: {g:?}")
            };
            if student == ids[me] {
                let d = g
                    .decision
                    .as_ref()
                    .expect("the student's round has a decision");
                assert_eq!(d.observed, observed, "only their own rounds were observed");
                assert!(res.v.is_some(), "{g:?}");
                assert_eq!(g.roles[me], d.role);
                observed += 1;
            } else {
                assert!(
                    g.decision.is_none() && res.v.is_none(),
                    "a partner round: {g:?}"
                );
            }
        }
    }
    // The partner's record has the shared game's real seed and roles (the student's).
    for (k, (ga, gb)) in ra
        .games
        .iter()
        .zip(&rb.games)
        .filter(|(g, _)| !matches!(g.slot, study::Slot::Tutorial))
        .enumerate()
    {
        assert_eq!((ga.slot, ga.log.as_str()), (gb.slot, gb.log.as_str()));
        assert_eq!(ga.seed, gb.seed, "game {k}: one shared seed");
        assert_eq!(
            ga.roles, gb.roles,
            "game {k}: the same roles on both screens"
        );
        // Both directories link the same log, which names the student of a training round.
        let log_of = |id: &str| {
            let path = data.join("participants").join(id).join(&ga.log);
            sessionlog::read(&std::fs::read_to_string(&path).unwrap()).unwrap()
        };
        let (la, lb) = (log_of("turn-a"), log_of("turn-b"));
        assert_eq!(la.header.meta["game_id"], lb.header.meta["game_id"]);
        assert_eq!(la.header.meta["participants"], json!(ids));
        assert_eq!(la.header.agents, ["human", "human"]);
        assert_eq!(
            la.header.seed,
            Some(ga.seed),
            "game {k}: the records have the game's seed"
        );
        if let Some(student) = &ga.student {
            assert_eq!(la.header.meta["student"], student.as_str());
        }
    }
    // Each person waited once, at the first training round.
    for id in ids {
        let events = service
            .lobby_events(&study::ParticipantId::new(id).unwrap())
            .unwrap();
        let waits = events
            .iter()
            .filter(|e| matches!(e, study::lobby::LobbyEvent::Waiting { .. }))
            .count();
        assert_eq!(waits, 1, "{id}: {events:?}");
    }
    for entry in std::fs::read_dir(data.join("games")).unwrap() {
        let path = entry.unwrap().path();
        let log = sessionlog::read(&std::fs::read_to_string(&path).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        sessionlog::verify(&log).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
    let tables = study::export::tables(&data).unwrap();
    assert!(tables.errors.is_empty(), "{:?}", tables.errors);
    let students: Vec<(String, String)> = tables
        .games
        .iter()
        .filter(|g| g.kind == "training")
        .map(|g| (g.participant.clone(), g.student.clone()))
        .collect();
    let expect: Vec<(String, String)> = ids
        .iter()
        .flat_map(|p| (0..rounds as usize).map(move |k| (p.to_string(), ids[k % 2].to_string())))
        .collect();
    assert_eq!(students, expect);
    let decisions: Vec<&str> = tables
        .decisions
        .iter()
        .map(|d| d.participant.as_str())
        .collect();
    assert_eq!(
        decisions,
        ["turn-a", "turn-a", "turn-b", "turn-b"],
        "a decision per own round"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_partner_leaving_for_good_leaves_the_stayer_training_alone() {
    let data = data_dir("turns-leave");
    let text = paired_toml("training = \"in-turn\"", "robot:greedy")
        .replace("teacher = \"random\"", "teacher = \"thompson\"")
        .replace("wait_s = 1", "wait_s = 5")
        .replace("games = 1\nrounds_per_game", "games = 2\nrounds_per_game");
    let config = study::StudyConfig::parse("turns.toml", &text).expect("the study parses");
    let server = server::study_web::start_study(server_config(&data), config)
        .await
        .expect("study server starts");
    let addr = server.server.addr;
    let stayer = tokio::spawn(journey(addr, "stay-a", 3));
    // The leaver plays the tutorial and the first round, then drops in the second and never returns.
    let mut b = Browser::new(addr);
    let mut st = Student::new(4);
    arrive(&mut b, "leave-b").await;
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    play_game(addr, p["token"].as_str().unwrap(), None, &mut st).await;
    let (w, _) = wait_for_partner(&mut b).await;
    assert_eq!(w["state"], "grouped", "{w}");
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    let first = play_game(addr, p["token"].as_str().unwrap(), None, &mut st).await;
    assert_eq!(first.reason, "horizon");
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    let cut = play_game(addr, p["token"].as_str().unwrap(), Some(3), &mut st).await;
    assert_eq!(cut.reason, "dropped");
    let (played, last) = stayer.await.unwrap();
    assert_eq!(last["stage"], "complete", "{last}");
    assert!(
        played.iter().any(|p| p.reason == "partner_left"),
        "{played:?}"
    );
    server.stop().await.expect("the server stops");

    let service = reopen(&data, &text);
    let record = |id: &str| record_of(&service, id);
    let (ra, rb) = (record("stay-a"), record("leave-b"));
    for r in [&ra, &rb] {
        let g = r.group.as_ref().unwrap();
        assert!(
            g.left_ms.is_some(),
            "{}: the group broke up: {g:?}",
            r.participant
        );
    }
    let training: Vec<_> = ra
        .games
        .iter()
        .filter(|g| matches!(g.slot, study::Slot::Training { .. }))
        .collect();
    // Round 1 with b, round 2 with b cut short, then round 2 again and the rest alone.
    assert_eq!(training.len(), 5, "{training:?}");
    // Cut short by the partner: offered again without using up an attempt.
    assert!(
        matches!(&training[1].outcome, Some(o @ study::GameOutcome::Aborted { reason })
            if reason.starts_with(study::record::PARTNER_GONE) && o.free_retry()),
        "{:?}",
        training[1]
    );
    assert!(training[0].student.is_some() && training[1].student.is_some());
    for (k, g) in training.iter().enumerate().skip(2) {
        assert_eq!(g.student, None, "alone after the partner left: {g:?}");
        assert!(
            g.robot.starts_with("expert-"),
            "the robot teacher's robot: {g:?}"
        );
        let d = g.decision.as_ref().expect("the stayer's teacher decides");
        assert!(matches!(&g.outcome, Some(study::GameOutcome::Finished(r)) if r.v.is_some()));
        // Every observation of their own earlier rounds (with b or alone) is kept.
        let before = training[..k]
            .iter()
            .filter(|t| t.decision.is_some())
            .filter(
                |t| matches!(&t.outcome, Some(study::GameOutcome::Finished(r)) if r.v.is_some()),
            )
            .count();
        assert_eq!(d.observed as usize, before, "{d:?}");
    }
    let tables = study::export::tables(&data).unwrap();
    assert!(tables.errors.is_empty(), "{:?}", tables.errors);
    let row = tables
        .participants
        .iter()
        .find(|r| r.participant == "stay-a")
        .unwrap();
    assert_eq!(
        row.fallback, "robot:greedy",
        "the evaluation was played with a robot: {row:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn alone_at_the_first_in_turn_round_a_robot_fallback_trains_alone() {
    let data = data_dir("turns-robot");
    let text = paired_toml("training = \"in-turn\"", "robot:greedy")
        .replace("teacher = \"random\"", "teacher = \"thompson\"");
    let config = study::StudyConfig::parse("turns.toml", &text).expect("the study parses");
    let rounds = config.training_rounds() as usize;
    let server = server::study_web::start_study(server_config(&data), config)
        .await
        .expect("study server starts");
    let (played, last) = journey(server.server.addr, "solo-a", 5).await;
    server.stop().await.expect("the server stops");
    assert_eq!(last["completion"]["code"], "TEST-CODE", "{last}");
    assert_eq!(played.len(), 1 + rounds + 1, "{played:?}");
    let service = reopen(&data, &text);
    let r = record_of(&service, "solo-a");
    assert!(r.group.is_none(), "no group formed");
    let training: Vec<_> = r
        .games
        .iter()
        .filter(|g| matches!(g.slot, study::Slot::Training { .. }))
        .collect();
    assert_eq!(training.len(), rounds);
    for g in &training {
        assert_eq!(g.student, None, "trained alone: {g:?}");
        assert!(
            g.decision.is_some() && g.robot.starts_with("expert-"),
            "{g:?}"
        );
    }
    // The first round's log says the robot stood in; the participant waited again before the
    // evaluation (and got the fallback again), and the export flags it.
    let first = data.join("participants/solo-a").join(&training[0].log);
    let log = sessionlog::read(&std::fs::read_to_string(first).unwrap()).unwrap();
    assert_eq!(log.header.meta["fallback"], "robot:greedy");
    let tables = study::export::tables(&data).unwrap();
    assert!(tables.errors.is_empty(), "{:?}", tables.errors);
    let row = &tables.participants[0];
    assert_eq!(
        (row.waits, row.fallback.as_str()),
        (2, "robot:greedy"),
        "{row:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn joining_the_room_while_the_groups_game_runs_is_not_a_new_arrival() {
    let data = data_dir("turns-rejoin");
    let text = paired_toml("", "retry").replace("wait_s = 1", "wait_s = 30");
    let config = study::StudyConfig::parse("pairs.toml", &text).expect("the study parses");
    let server = server::study_web::start_study(server_config(&data), config)
        .await
        .expect("study server starts");
    let addr = server.server.addr;
    let (mut a, mut b) = (Browser::new(addr), Browser::new(addr));
    for (br, id, seed) in [(&mut a, "rejoin-a", 5), (&mut b, "rejoin-b", 6)] {
        arrive(br, id).await;
        play_to_evaluation(br, id, &mut Student::new(seed)).await;
    }
    b.ok("POST", "/study/api/wait", json!({})).await;
    let (w, _) = wait_for_partner(&mut a).await;
    assert_eq!(w["state"], "grouped", "{w}");
    let ticket = a.ok("POST", "/study/api/play", Value::Null).await;
    // Back on the study page with the game running (another tab, the back button): asking to wait
    // again answers `playing` and queues nobody.
    for _ in 0..2 {
        let again = a.ok("POST", "/study/api/wait", json!({})).await;
        assert_eq!(again["state"], "playing", "{again}");
    }
    let same = a.ok("POST", "/study/api/play", Value::Null).await;
    assert_eq!(same["game_id"], ticket["game_id"], "{same}");
    server.stop().await.expect("the server stops");
    let lobby = std::fs::read_to_string(data.join("participants/rejoin-a/lobby.jsonl")).unwrap();
    let kinds: Vec<Value> = lobby
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap()["kind"].clone())
        .collect();
    assert_eq!(kinds, ["waiting", "grouped"], "{lobby}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restart_empties_the_room_and_the_waiting_page_joins_again() {
    let data = data_dir("turns-restart");
    let text = paired_toml("", "retry").replace("wait_s = 1", "wait_s = 30");
    let config = study::StudyConfig::parse("pairs.toml", &text).expect("the study parses");
    let server = server::study_web::start_study(server_config(&data), config.clone())
        .await
        .expect("study server starts");
    let mut a = Browser::new(server.server.addr);
    arrive(&mut a, "restart-a").await;
    play_to_evaluation(&mut a, "restart-a", &mut Student::new(9)).await;
    let w = a.ok("POST", "/study/api/wait", json!({})).await;
    assert_eq!(w["state"], "waiting", "{w}");
    server.stop().await.expect("the server stops");

    let server = server::study_web::start_study(server_config(&data), config)
        .await
        .expect("study server starts again");
    a.addr = server.server.addr;
    // What waiting.js reads as "the room forgot me": no place, a game that needs a partner.
    let lost = a.ok("GET", "/study/api/wait", Value::Null).await;
    assert_eq!(
        (&lost["state"], &lost["group_size"]),
        (&json!("none"), &json!(2)),
        "{lost}"
    );
    let play = a.call("POST", "/study/api/play", Value::Null).await;
    assert_eq!(play.status, 409, "no game before a partner: {}", play.body);
    let again = a.ok("POST", "/study/api/wait", json!({})).await;
    assert_eq!(again["state"], "waiting", "{again}");
    server.stop().await.expect("the server stops");
    let lobby = std::fs::read_to_string(data.join("participants/restart-a/lobby.jsonl")).unwrap();
    assert_eq!(lobby.lines().count(), 2, "two waits on disk: {lobby}");
}
