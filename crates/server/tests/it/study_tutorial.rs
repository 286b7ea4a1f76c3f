//! The practice game's checklist on the real server: key presses over the websocket, the kitchen's
//! events in the game's log, and the server's check of them (the page's word is never asked). A
//! participant who did every task moves on to training; one who did only the first is offered the
//! practice game again and sees what was done; skipping goes through the journey.

use crate::study_support;

use kitchen::Action::{self, *};
use loadkit::client;
use serde_json::{json, Value};
use study_support::*;

fn tutorial_study() -> study::StudyConfig {
    let text = study_toml(1, 20, 20).replacen(
        "[tutorial]\nlayout = \"cramped_room\"\nsteps = 15\n",
        "[tutorial]\nlayout = \"cramped_room\"\nsteps = 25\n\
         tasks = [\"pick-up-onion\", \"put-onion-in-pot\", \"pick-up-dish\"]\nskip_after_s = 0\n",
        1,
    );
    assert!(
        text.contains("pick-up-dish"),
        "the test study's [tutorial] moved"
    );
    study::StudyConfig::parse("tutorial.toml", &text).unwrap()
}

/// Cramped room, player 0 from (1, 2): up, face the onions, take one; right, face the pot, put it
/// in; back left and down, face the dishes, take one.
const ALL_TASKS: [Action; 10] = [
    North, West, Interact, East, North, Interact, West, South, South, Interact,
];

/// Plays the practice game of `token` pressing `keys`, one per state, then nothing; returns the end.
async fn press(addr: std::net::SocketAddr, token: &str, keys: &[Action]) -> Value {
    let mut ws = client::connect(addr, token).await.unwrap();
    let welcome = next(&mut ws).await;
    assert_eq!(welcome["type"], "welcome", "{welcome}");
    assert_eq!(welcome["player"], 0);
    client::send(&mut ws, &json!({"type": "start", "v": 1}))
        .await
        .unwrap();
    let mut keys = keys.iter();
    let mut seq = 0;
    loop {
        let m = next(&mut ws).await;
        match m["type"].as_str() {
            Some("state") => {
                if let Some(a) = keys.next() {
                    seq += 1;
                    let msg = json!({"type": "action", "v": 1, "seq": seq,
                        "action": kitchen::action_to_json(*a), "client_time": 0});
                    client::send(&mut ws, &msg).await.unwrap();
                }
            }
            Some("end") => return m,
            _ => {}
        }
    }
}

/// The state once the game's end is recorded (the watcher or this request settles it).
async fn after_game(b: &mut Browser, attempt: u64) -> Value {
    let deadline = tokio::time::Instant::now() + LIMIT;
    loop {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        if v["stage"] != "tutorial" || v["game"]["attempt"] != attempt {
            return v;
        }
        assert!(tokio::time::Instant::now() < deadline, "still {v}");
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_server_checks_the_practice_checklist_from_the_kitchen_events() {
    let data = data_dir("tutorial");
    let server = server::study_web::start_study(server_config(&data), tutorial_study())
        .await
        .unwrap();
    let addr = server.server.addr;

    // Only the onion: the practice game is offered again, with what was done.
    let mut some = Browser::new(addr);
    let v = arrive(&mut some, "onion-only").await;
    assert_eq!(v["stage"], "tutorial", "{v}");
    assert_eq!(
        v["game"]["tasks"],
        json!(["pick-up-onion", "put-onion-in-pot", "pick-up-dish"])
    );
    let p = some.ok("POST", "/study/api/play", Value::Null).await;
    let end = press(addr, p["token"].as_str().unwrap(), &ALL_TASKS[..3]).await;
    assert_eq!(end["reason"], "horizon", "{end}");
    let v = after_game(&mut some, 1).await;
    assert_eq!(v["stage"], "tutorial", "offered again: {v}");
    assert_eq!(v["game"]["attempt"], 2, "{v}");
    assert_eq!(v["game"]["tasks_done"], json!(["pick-up-onion"]), "{v}");

    // Every task: on to training, and the record says what was done.
    let mut all = Browser::new(addr);
    arrive(&mut all, "all-tasks").await;
    let p = all.ok("POST", "/study/api/play", Value::Null).await;
    press(addr, p["token"].as_str().unwrap(), &ALL_TASKS).await;
    let v = after_game(&mut all, 1).await;
    assert_eq!(v["stage"], "training", "{v}");
    let record: Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("participants/all-tasks/study.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        record["games"][0]["outcome"]["tasks_done"],
        json!(["pick-up-onion", "put-onion-in-pot", "pick-up-dish"]),
        "{record}"
    );

    // The onion-only participant skips (skip_after_s = 0): the pending attempt is recorded skipped.
    let v = some
        .ok(
            "POST",
            "/study/api/advance",
            json!({"event": "tutorial-skipped"}),
        )
        .await;
    assert_eq!(v["stage"], "training", "{v}");
    let r = some
        .call(
            "POST",
            "/study/api/advance",
            json!({"event": "tutorial-skipped"}),
        )
        .await;
    assert_eq!(r.status, 409, "not at the tutorial any more: {}", r.body);
    server.stop().await.unwrap();

    // games.csv says what each practice attempt did: the first attempts, then the skipped one.
    let tables = study::export::tables(&data).unwrap();
    let practice = |who: &str| -> Vec<(String, String)> {
        let rows = tables
            .games
            .iter()
            .filter(|g| g.participant == who && g.kind == "tutorial");
        rows.map(|g| (g.status.clone(), g.tasks_done.clone()))
            .collect()
    };
    let row = |status: &str, done: &str| (status.to_string(), done.to_string());
    assert_eq!(
        practice("all-tasks"),
        [row(
            "finished",
            "pick-up-onion;put-onion-in-pot;pick-up-dish"
        )]
    );
    assert_eq!(
        practice("onion-only"),
        [row("finished", "pick-up-onion"), row("aborted", "")]
    );
}
