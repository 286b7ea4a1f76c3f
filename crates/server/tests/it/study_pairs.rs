//! The waiting room over real HTTP and websockets: 40 simulated participants arrive at seeded
//! random times (the last four alone, late) in two conditions whose evaluation game is played by two people. Pairs form only
//! within a condition, in arrival order; a participant alone for `wait_s` gets the condition's
//! fallback at that time (a robot partner, or an end with a code); some pairs lose a person's socket
//! mid-game and it reconnects; every game log verifies and the study exports.

use crate::study_support;

use rand::{Rng as _, SeedableRng};
use serde_json::{json, Value};
use std::collections::{BTreeMap, HashSet};
use std::time::Duration;
use study_support::*;

const PEOPLE: usize = 40;
/// The participant who leaves their partner mid-game for good.
const LEAVER: usize = 3;

fn pairs_toml() -> String {
    let base = study_toml(1, 10, 40);
    let start = base.find("[[conditions]]").unwrap();
    let end = base.find("[[survey]]").unwrap();
    let conditions = r#"
[[conditions]]
name = "pairs-robot"
teacher = "random"

[conditions.pairing]
seats = ["human", "human"]
wait_s = 2
fallback = "robot:greedy"

[[conditions]]
name = "pairs-end"
teacher = "random"

[conditions.pairing]
seats = ["human", "human"]
wait_s = 1
fallback = "end:NO-PARTNER"

"#;
    format!("{}{conditions}{}", &base[..start], &base[end..])
}

/// How one participant's evaluation went.
#[derive(Debug)]
struct Outcome {
    id: String,
    /// The wait's end as the page saw it: `grouped` or `fallback`.
    state: String,
    fallback: Option<String>,
    /// Wall time from joining the room to seeing its end.
    seen_after: Duration,
    played: Option<Played>,
    /// The study's last view.
    last: Value,
}

async fn participant(addr: std::net::SocketAddr, i: usize, delay: Duration) -> Outcome {
    tokio::time::sleep(delay).await;
    let mut b = Browser::new(addr);
    let mut st = Student::new(5000 + i as u64);
    let id = format!("pair-{i:02}");
    arrive(&mut b, &id).await;
    play_to_evaluation(&mut b, &id, &mut st).await;
    // Before the room: playing is refused.
    let early = b.call("POST", "/study/api/play", Value::Null).await;
    assert_eq!(early.status, 409, "{id}: {}", early.body);
    let (wait, seen_after) = wait_for_partner(&mut b).await;
    let state = wait["state"].as_str().unwrap().to_string();
    let fallback = wait["fallback"].as_str().map(str::to_string);
    let play = b.call("POST", "/study/api/play", Value::Null).await;
    let played = if fallback.as_deref().is_some_and(|f| f.starts_with("end:")) {
        // The fallback ended the journey: no game to play, the completion has the fallback's code.
        assert_eq!(play.status, 409, "{id}: {}", play.body);
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        assert_eq!(v["stage"], "complete", "{id}: {v}");
        assert_eq!(v["completion"]["code"], "NO-PARTNER", "{id}: {v}");
        None
    } else {
        assert_eq!(play.status, 200, "{id}: {}", play.body);
        let token = play.json()["token"].as_str().unwrap().to_string();
        // Participant 3 leaves their pair for good: the partner is told and moves on.
        if i == LEAVER && state == "grouped" {
            let cut = play_game(addr, &token, Some(8), &mut st).await;
            let last = b.ok("GET", "/study/api/state", Value::Null).await;
            return Outcome {
                id,
                state,
                fallback,
                seen_after,
                played: Some(cut),
                last,
            };
        }
        // Every fifth participant loses their socket mid-game and comes back with the same token.
        if i.is_multiple_of(5) {
            let cut = play_game(addr, &token, Some(8), &mut st).await;
            assert_eq!(cut.reason, "dropped");
        }
        Some(play_game(addr, &token, None, &mut st).await)
    };
    let mut last = b.ok("GET", "/study/api/state", Value::Null).await;
    if last["stage"] == "survey" {
        let answers = json!({"event": "survey-submitted", "answers": {"helped": 5}});
        last = b.ok("POST", "/study/api/advance", answers).await;
    }
    Outcome {
        id,
        state,
        fallback,
        seen_after,
        played,
        last,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn forty_participants_pair_up_within_their_condition_or_get_the_fallback_on_time() {
    let data = data_dir("pairs");
    let study =
        study::StudyConfig::parse("pairs.toml", &pairs_toml()).expect("the pairs study parses");
    let server = server::study_web::start_study(server_config(&data), study)
        .await
        .expect("study server starts");
    let addr = server.server.addr;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let mut tasks = Vec::new();
    for i in 0..PEOPLE {
        // Most arrive within 6 s; the last four come alone, 3 s apart (past both waits).
        let ms = if i < PEOPLE - 4 {
            rng.gen_range(0..6000)
        } else {
            8000 + 3000 * (i - (PEOPLE - 4)) as u64
        };
        let delay = Duration::from_millis(ms);
        tasks.push(tokio::spawn(participant(addr, i, delay)));
    }
    let mut outcomes = Vec::new();
    for t in tasks {
        outcomes.push(t.await.expect("participant task"));
    }
    server.stop().await.expect("the server stops");

    let service = study::Service::open(
        &data,
        std::sync::Arc::new(study::StudyConfig::parse("pairs.toml", &pairs_toml()).unwrap()),
    )
    .expect("the data directory reopens");
    let condition_of = |id: &str| -> String {
        let pid = study::ParticipantId::new(id).unwrap();
        let j = service.journey(&pid, 0).unwrap().unwrap();
        j.record().condition.as_ref().unwrap().condition.clone()
    };
    let mut groups: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let (mut grouped, mut fell_back, mut partner_left) = (0, 0, 0);
    for o in &outcomes {
        let pid = study::ParticipantId::new(&o.id).unwrap();
        let events = service.lobby_events(&pid).unwrap();
        let cond = condition_of(&o.id);
        let waited_at = events.iter().find_map(|e| match e {
            study::lobby::LobbyEvent::Waiting { at, .. } => Some(*at),
            _ => None,
        });
        let waited_at = waited_at.unwrap_or_else(|| panic!("{}: no wait logged", o.id));
        match o.state.as_str() {
            "grouped" => {
                grouped += 1;
                let Some(study::lobby::LobbyEvent::Grouped {
                    members, condition, ..
                }) = events
                    .iter()
                    .find(|e| matches!(e, study::lobby::LobbyEvent::Grouped { .. }))
                else {
                    panic!("{}: grouped but no group logged: {events:?}", o.id)
                };
                assert_eq!(*condition, cond, "{}", o.id);
                for m in members {
                    assert_eq!(
                        condition_of(m.as_str()),
                        cond,
                        "{} paired across conditions",
                        o.id
                    );
                }
                let played = o.played.as_ref().unwrap();
                groups
                    .entry(played.game_id.clone())
                    .or_default()
                    .push(o.id.clone());
                assert!(
                    ["horizon", "partner_left", "dropped"].contains(&played.reason.as_str()),
                    "{}: {played:?}",
                    o.id
                );
                partner_left += usize::from(played.reason == "partner_left");
            }
            "fallback" => {
                fell_back += 1;
                let wait_ms: u64 = if cond == "pairs-robot" { 2000 } else { 1000 };
                let Some(study::lobby::LobbyEvent::Fallback { at, fallback, .. }) = events
                    .iter()
                    .find(|e| matches!(e, study::lobby::LobbyEvent::Fallback { .. }))
                else {
                    panic!("{}: fallback not logged: {events:?}", o.id)
                };
                // On time: the deadline is arrival + wait, and the page saw it soon after.
                assert_eq!(*at, waited_at + wait_ms, "{}", o.id);
                assert!(
                    o.seen_after >= Duration::from_millis(wait_ms)
                        && o.seen_after < Duration::from_millis(wait_ms + 1500),
                    "{}: fallback seen after {:?}",
                    o.id,
                    o.seen_after
                );
                let expect = if cond == "pairs-robot" {
                    "robot:greedy"
                } else {
                    "end:NO-PARTNER"
                };
                assert_eq!(fallback.to_string(), expect);
                assert_eq!(o.fallback.as_deref(), Some(expect));
            }
            other => panic!("{}: the wait ended as {other}", o.id),
        }
        if o.played.as_ref().is_some_and(|p| p.reason != "dropped") {
            assert_eq!(o.last["stage"], "complete", "{}: {}", o.id, o.last);
        }
    }
    println!(
        "{grouped} grouped, {fell_back} fallbacks, {} shared games",
        groups.len()
    );
    // The leaver's partner (if the leaver was grouped) was told and finished the study.
    let leaver_grouped = outcomes[LEAVER].state == "grouped";
    assert_eq!(
        partner_left,
        usize::from(leaver_grouped),
        "{:?}",
        outcomes[LEAVER]
    );
    assert!(
        grouped >= 10 && fell_back >= 4,
        "{grouped} grouped, {fell_back} fallbacks"
    );
    // Each shared game has exactly its two members, both of whom played it.
    for (game, members) in &groups {
        assert_eq!(members.len(), 2, "game {game}: {members:?}");
        // The one log is in both members' directories, naming each at their seat.
        for m in members {
            let dir = data.join("participants").join(m);
            let (name, shared) = std::fs::read_dir(&dir)
                .unwrap()
                .filter_map(|e| {
                    let path = e.ok()?.path();
                    let name = path.file_name()?.to_str()?.to_string();
                    if !name.ends_with(".jsonl") || name == "lobby.jsonl" {
                        return None;
                    }
                    Some((
                        name,
                        sessionlog::read(&std::fs::read_to_string(&path).ok()?).ok()?,
                    ))
                })
                .find(|(_, log)| log.header.meta["game_id"] == game.as_str())
                .unwrap_or_else(|| panic!("{m}: no link to game {game}"));
            let seats = &shared.header.meta["participants"];
            let seat = seats
                .as_array()
                .unwrap()
                .iter()
                .position(|p| *p == json!(m))
                .unwrap_or_else(|| panic!("{m}: {seats}"));
            assert_eq!(shared.header.agents, ["human", "human"]);
            // The member's record has the shared game's real seed and their own seat.
            let record = service
                .journey(&study::ParticipantId::new(m).unwrap(), 0)
                .unwrap()
                .unwrap()
                .record()
                .clone();
            let g = record.games.iter().find(|g| g.log == name).unwrap();
            assert_eq!(
                (Some(g.seed), g.human),
                (shared.header.seed, seat),
                "{m}: {g:?}"
            );
        }
    }
    let ids: HashSet<_> = outcomes.iter().map(|o| o.id.clone()).collect();
    assert_eq!(ids.len(), PEOPLE);

    // Every game log verifies.
    let mut logs = 0;
    for entry in std::fs::read_dir(data.join("games")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let log = sessionlog::read(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        sessionlog::verify(&log).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        logs += 1;
    }
    assert!(logs > PEOPLE, "{logs} logs");
    // The study exports, without errors.
    let tables = study::export::tables(&data).unwrap();
    assert!(tables.errors.is_empty(), "{:?}", tables.errors);
    assert_eq!(tables.participants.len(), PEOPLE);
    // The fallback is flagged per participant; everyone waited once.
    for o in &outcomes {
        let row = tables
            .participants
            .iter()
            .find(|r| r.participant == o.id)
            .unwrap();
        assert_eq!(row.waits, 1, "{row:?}");
        assert_eq!(
            row.fallback,
            o.fallback.clone().unwrap_or_default(),
            "{row:?}"
        );
    }
}
