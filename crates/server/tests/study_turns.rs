//! Journeys shaped by the waiting room, over real HTTP and websockets: a participant alone in a
//! condition whose fallback is `end:<code>` reaches the completion page with that code.

mod study_support;

use serde_json::{json, Value};
use std::time::{Duration, Instant};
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
    let server = server::study::start_study(server_config(&data), config)
        .await
        .expect("study server starts");
    let addr = server.server.addr;
    let mut b = Browser::new(addr);
    let mut st = Student::new(77);
    arrive(&mut b, "alone-1").await;
    loop {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        match v["stage"].as_str().unwrap() {
            "tutorial" | "training" => {
                let p = b.ok("POST", "/study/api/play", Value::Null).await;
                play_game(addr, p["token"].as_str().unwrap(), None, &mut st).await;
            }
            "evaluation" => break,
            other => panic!("unexpected stage {other}: {v}"),
        }
    }
    let joined = Instant::now();
    let mut w = b.ok("POST", "/study/api/wait", json!({})).await;
    while w["state"] == "waiting" {
        assert!(joined.elapsed() < LIMIT, "still waiting: {w}");
        tokio::time::sleep(Duration::from_millis(50)).await;
        w = b.ok("GET", "/study/api/wait", Value::Null).await;
    }
    // The page's next look finds the journey at its end, with the fallback's code and no survey.
    let v = b.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "complete", "wait {w}, state {v}");
    assert_eq!(v["completion"]["code"], "NO-PARTNER", "{v}");
    assert_eq!(v["completion"]["no_partner"], true, "{v}");
    let play = b.call("POST", "/study/api/play", Value::Null).await;
    assert_eq!(play.status, 409, "{}", play.body);
    server.stop().await.expect("the server stops");

    let service = study::Service::open(
        &data,
        std::sync::Arc::new(study::StudyConfig::parse("pairs.toml", &text).unwrap()),
    )
    .unwrap();
    let pid = study::ParticipantId::new("alone-1").unwrap();
    let j = service.journey(&pid, 0).unwrap().unwrap();
    let r = j.record();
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
