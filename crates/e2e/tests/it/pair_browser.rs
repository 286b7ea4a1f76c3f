//! Two people playing one game through the waiting room, in two real headless Chromium sessions
//! (separate profiles, so separate cookies and tabs, one chromedriver).
//!
//! The study's only condition pairs people (`[conditions.pairing] seats = ["human", "human"]`). Both
//! participants walk from the entry link through consent, instructions and one short training round
//! to the final game's card. The first presses "Start the game": the page shows the live "waiting for
//! a partner" line, whose seconds grow (read twice); they stop waiting with the page's button and
//! wait again, and both are in their `lobby.jsonl`. The second presses start: both are grouped and
//! both pages open the one shared game. Each play page names the participant's chef and shows the
//! partner connected; both press keys. The second browser then leaves (another page) and comes back
//! through the study page's "continue" card: meanwhile the first page shows the partner
//! disconnected, and the game resumes when they are back. Both reach the survey and the completion
//! code. The shared log (linked into both participants' directories) names both in
//! `meta.participants`, holds each browser's keys under its own seat, and verifies; the study's
//! export lists the game for both. Alone in a condition whose fallback is `end:<code>`, the page
//! goes from the wait to the completion page with that code and says why.
//!
//! Screenshots: `target/e2e/pair-*.png`. 50 ms ticks, a 40-step training round, a 200-step final
//! game. Skips (saying why) without chromium/chromedriver; fails under CI.

use crate::support;

use e2e::{Key, Session};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::Path;
use std::time::{Duration, Instant};
use study::lobby::LobbyEvent;
use support::*;

const STUDY: &str = r#"
[study]
name = "e2e-pairs"
seed = 5
tick_ms = 50

[completion]
code = "PAIR-CODE"

[tutorial]
enabled = false

[training]
layout = "teaching_kitchen"
games = 1
rounds_per_game = 1
round_steps = 40

[evaluation]
layout = "teaching_kitchen"
games = 1
steps = 200
partner = "greedy"

[[conditions]]
name = "pairs"
teacher = "random"

[conditions.pairing]
seats = ["human", "human"]
wait_s = 30
fallback = "robot:greedy"

[[survey]]
id = "together"
kind = "likert"
text = "Cooking with my partner went well."
scale = 5
anchors = ["no", "yes"]
"#;

/// The first participant (seat 0) and the second (seat 1).
const FIRST: &str = "pair-first";
const SECOND: &str = "pair-second";

#[test]
fn two_people_meet_in_the_waiting_room_and_play_one_game_in_headless_chromium() {
    let Some(driver) = tools() else { return };
    let started = Instant::now();
    let walk = Walk::start("pairs", "e2e-pairs.toml", STUDY, "pair-");
    let a = walk.browser(&driver, "first", (1280, 800));
    let b = walk.browser(&driver, "second", (1280, 800));
    to_the_final_game(&walk, &a, FIRST);
    to_the_final_game(&walk, &b, SECOND);
    // Played with a person: the card names the other chef "your partner", and both do the whole task.
    for s in [&a, &b] {
        let others = text_of(s, "game-others"); // innerText: as styled (upper case)
        assert!(others.eq_ignore_ascii_case("your partner"), "{others}");
        let (you, other) = (text_of(s, "game-you"), text_of(s, "game-robot"));
        assert_eq!(you, other, "both people do the whole task");
    }

    // The first one waits: the time waited grows while the page polls.
    click(&a, "play");
    let first = waited_s(&a, 0);
    let later = waited_s(&a, first + 1);
    assert!(later > first, "{first} s, then {later} s");
    let button = js(&a, "return document.getElementById('play').disabled;");
    assert_eq!(button, json!(true), "no second start while waiting");
    walk.shot(&a, "waiting");
    // They stop waiting with the page's button, and wait again with the start button.
    click(&a, "waiting-leave");
    a.wait_for(
        "document.getElementById('waiting-status').textContent.startsWith('You stopped waiting') \
         && document.getElementById('waiting-leave').hidden && !document.getElementById('play').disabled",
        WAIT,
    )
    .expect("the page says they stopped waiting and offers the start button again");
    lobby_kinds(&walk.data, FIRST, &["waiting", "left"]);
    click(&a, "play");
    waited_s(&a, 0);
    lobby_kinds(&walk.data, FIRST, &["waiting", "left", "waiting"]);

    // The second one arrives: both are grouped and both pages open the game.
    click(&b, "play");
    let [pa, pb] = [&a, &b].map(on_play_page);
    assert_eq!(
        (pa.you.as_str(), pb.you.as_str()),
        ("P1 (blue)", "P2 (orange)")
    );
    assert_eq!(pa.partner, "Partner: P2 (orange), connected");
    assert_eq!(pb.partner, "Partner: P1 (blue), connected");
    let job = |p: &PlayPage| p.banner.split(" · ").next().unwrap_or_default().to_string();
    assert_eq!(job(&pa), job(&pb), "both banners give the same job");
    for p in [&pa, &pb] {
        assert!(
            p.banner.starts_with("Your job: ") && p.banner.contains(" · Partner: "),
            "the job banner names the partner as a person: {}",
            p.banner
        );
    }
    let grouped = lobby_kinds(&walk.data, SECOND, &["waiting", "grouped"]);
    let LobbyEvent::Grouped { members, .. } = &grouped[1] else {
        unreachable!("checked by kind")
    };
    assert_eq!(
        members.iter().map(|m| m.as_str()).collect::<Vec<_>>(),
        [FIRST, SECOND]
    );
    lobby_kinds(
        &walk.data,
        FIRST,
        &["waiting", "left", "waiting", "grouped"],
    );

    // One start is not enough: the game waits for both.
    press(&a, &[Key::Enter]);
    a.wait_for(
        "window.coach.game.ready && !window.coach.game.started \
         && document.getElementById('overlay-text').textContent.includes('partner to be ready')",
        WAIT,
    )
    .expect("the first page waits for the partner to be ready");
    press(&b, &[Key::Enter]);
    for s in [&a, &b] {
        s.wait_for(
            "window.coach.game.started && window.coach.game.tick > 0 \
             && document.getElementById('overlay').hidden",
            WAIT,
        )
        .expect("both pages play once both are ready");
    }
    walk.shot(&a, "play-first");
    walk.shot(&b, "play-second");
    press(&a, &[Key::Up, Key::Left, Key::Space]);
    press(&b, &[Key::Down, Key::Right, Key::Space]);
    let mut sent = [sent_keys(&a), sent_keys(&b)];
    assert!(
        sent.iter().all(|k| !k.is_empty()),
        "both pages sent keys: {sent:?}"
    );

    // The second leaves for another page: the first sees the partner disconnected.
    b.goto("about:blank").unwrap();
    let away = a
        .wait_for(
            "document.getElementById('partner').textContent.endsWith('disconnected') \
             && !document.getElementById('overlay').hidden \
             && document.getElementById('overlay-text').textContent",
            WAIT,
        )
        .unwrap_or_else(|e| {
            panic!(
                "the first page shows the partner's disconnection: {e} ({})",
                page(&a)
            )
        });
    assert!(
        away.as_str().unwrap().contains("lost their connection"),
        "{away}"
    );
    walk.shot(&a, "partner-away");
    // They come back through the study page, which offers the running game.
    b.goto(&format!("{}/study/", walk.base)).unwrap();
    let label = b
        .wait_for(
            "window.coachStudy?.view?.stage === 'evaluation' && !document.getElementById('game').hidden \
             && document.getElementById('play').textContent",
            WAIT,
        )
        .expect("the study page offers the running game");
    assert_eq!(label, json!("Continue the game here"));
    click(&b, "play");
    let back = on_play_page(&b);
    assert_eq!(back.you, "P2 (orange)");
    for s in [&a, &b] {
        s.wait_for(
            "window.coach.game.started && document.getElementById('overlay').hidden \
             && document.getElementById('partner').textContent.endsWith(', connected')",
            WAIT,
        )
        .expect("the game resumes on both pages");
    }
    press(&b, &[Key::Left, Key::Space]);
    sent[1].extend(sent_keys(&b));

    // Both finish the game and the study.
    for (s, who) in [(&a, FIRST), (&b, SECOND)] {
        let notice = s
            .wait_for(
                "!document.getElementById('back').hidden && document.getElementById('overlay-text').textContent",
                Duration::from_secs(40),
            )
            .expect("the game ends with the way back");
        assert!(
            notice.as_str().unwrap().contains("time is up"),
            "{who}: {notice}"
        );
        click(s, "back");
        assert_eq!(game_or_survey(s), "survey", "{who}");
        at_stage(s, "survey");
        let point = s.find("input[name='together'][value='4']").unwrap();
        s.click(&point).unwrap();
        click(s, "survey-submit");
        at_stage(s, "complete");
        assert_eq!(text_of(s, "code"), "PAIR-CODE", "{who}");
    }
    drop((a, b));
    drop(driver);

    // The export lists the final game for both, as finished, and both waits (two for the first);
    // both links are the one game's log.
    let data = &walk.data;
    let tables = study::export::tables(data).expect("the study exports");
    assert!(tables.errors.is_empty(), "{:?}", tables.errors);
    for (who, waits) in [(FIRST, 2), (SECOND, 1)] {
        let row = tables
            .participants
            .iter()
            .find(|r| r.participant == who)
            .unwrap();
        assert_eq!((row.waits, row.fallback.as_str()), (waits, ""), "{row:?}");
    }
    let mut game_ids = Vec::new();
    for who in [FIRST, SECOND] {
        let rows: Vec<_> = tables
            .games
            .iter()
            .filter(|g| g.participant == who && g.kind == "evaluation")
            .collect();
        assert_eq!(rows.len(), 1, "{who}: {rows:?}");
        assert_eq!(rows[0].status, "finished", "{who}: {:?}", rows[0]);
        // Recorded as a two-person game: the partner named as a participant, no robot.
        let other = if who == FIRST { SECOND } else { FIRST };
        assert_eq!(
            (
                rows[0].robot.as_str(),
                rows[0].partner.as_str(),
                rows[0].partner_kind.as_str()
            ),
            ("", other, "participant"),
            "{who}: {:?}",
            rows[0]
        );
        let steps: Vec<_> = tables
            .steps
            .iter()
            .filter(|s| s.participant == who && s.log == rows[0].log)
            .collect();
        assert!(
            steps
                .iter()
                .all(|s| s.robot_action.is_empty() && !s.partner_action.is_empty()),
            "{who}: the partner's keys are not a robot's"
        );
        let path = data.join("participants").join(who).join(&rows[0].log);
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let log = sessionlog::read(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let summary =
            sessionlog::verify(&log).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(summary.steps, 200, "{who}");
        assert_eq!(log.header.agents, ["human", "human"]);
        assert_eq!(log.header.meta["participants"], json!([FIRST, SECOND]));
        keys_under_their_seats(&log, &sent);
        // The game paused while the second was away: their disconnect, their reconnect, a resume.
        let notes: Vec<(&str, Option<u64>)> = log
            .notes
            .iter()
            .map(|n| {
                (
                    n.kind.as_str(),
                    n.extra.get("player").and_then(Value::as_u64),
                )
            })
            .collect();
        for note in [
            ("disconnect", Some(1)),
            ("reconnect", Some(1)),
            ("resume", None),
        ] {
            assert!(notes.contains(&note), "{who}: no {note:?} in {notes:?}");
        }
        game_ids.push(log.header.meta["game_id"].clone());
    }
    assert_eq!(game_ids[0], game_ids[1], "one game, linked twice");
    // Coming back to the running game did not put the second in the waiting room again.
    lobby_kinds(data, SECOND, &["waiting", "grouped"]);
    walk.stop();
    println!(
        "two people's study in Chromium took {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

/// What a play page shows once connected: the participant's chef, the partner line and the job
/// banner.
struct PlayPage {
    you: String,
    partner: String,
    banner: String,
}

/// Waits for the play page to have its game and to show the partner connected.
fn on_play_page(browser: &Session) -> PlayPage {
    browser
        .wait_for(
            "location.pathname === '/index.html' && window.coach && window.coach.game.grid \
                 && document.getElementById('partner')?.textContent.endsWith(', connected')",
            WAIT,
        )
        .unwrap_or_else(|e| {
            panic!(
                "the play page shows the partner connected: {e} ({})",
                page(browser)
            )
        });
    PlayPage {
        you: text_of(browser, "you"),
        partner: text_of(browser, "partner"),
        banner: text_of(browser, "role"),
    }
}

/// Where the browser is and what its page says, for a failure's message.
fn page(browser: &Session) -> Value {
    js(
        browser,
        "return location.href + ' | ' + document.body.innerText.slice(0, 600);",
    )
}

/// From the entry link to the final game's card: landing, consent, instructions, and the training
/// round (played again if the server did not count it).
fn to_the_final_game(walk: &Walk, browser: &Session, who: &str) {
    browser
        .goto(&format!("{}/?participant={who}", walk.base))
        .unwrap();
    through_consent(browser);
    while game_or_survey(browser) == "training" {
        at_stage(browser, "game");
        open_play_page(browser);
        press(browser, &[Key::Enter]);
        browser
            .wait_for("window.coach.game.started", WAIT)
            .expect("the training round starts");
        press(browser, &[Key::Up, Key::Space]);
        browser
            .wait_for("!document.getElementById('back').hidden", WAIT)
            .expect("the training round ends");
        click(browser, "back");
    }
    assert_eq!(game_or_survey(browser), "evaluation", "{who}");
    at_stage(browser, "game");
}

/// Waits until the waiting line shows at least `at_least` seconds waited; the seconds shown.
fn waited_s(browser: &Session, at_least: u64) -> u64 {
    let script = format!(
        "(() => {{ const s = document.getElementById('waiting-status'); \
         const m = s && !s.hidden && /^Waiting for a partner… (\\d+) s so far \\(at most 30 s\\)\\.$/.exec(s.textContent); \
         return m && Number(m[1]) >= {at_least} && `${{m[1]}}`; }})()"
    );
    let shown = browser.wait_for(&script, WAIT).unwrap_or_else(|e| {
        let line = js(
            browser,
            "return document.getElementById('waiting-status')?.textContent ?? null;",
        );
        panic!("the page shows the time waited (at least {at_least} s): {e} (line: {line})")
    });
    shown.as_str().unwrap().parse().unwrap()
}

/// The participant's waiting-room events, once their kinds are `kinds` (the server writes them
/// just after answering the page).
fn lobby_kinds(data: &Path, who: &str, kinds: &[&str]) -> Vec<LobbyEvent> {
    let path = data.join("participants").join(who).join("lobby.jsonl");
    let deadline = Instant::now() + WAIT;
    loop {
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let events: Vec<LobbyEvent> = text
            .lines()
            .map(|l| {
                serde_json::from_str(l).unwrap_or_else(|e| panic!("{}: {e}: {l}", path.display()))
            })
            .collect();
        let seen: Vec<&str> = events.iter().map(kind).collect();
        if seen == kinds {
            return events;
        }
        assert!(
            Instant::now() < deadline,
            "{}: {seen:?}, expected {kinds:?}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn kind(e: &LobbyEvent) -> &'static str {
    match e {
        LobbyEvent::Waiting { .. } => "waiting",
        LobbyEvent::Grouped { .. } => "grouped",
        LobbyEvent::Left { .. } => "left",
        LobbyEvent::Fallback { .. } => "fallback",
    }
}

/// Presses `keys` in turn, each held 30 ms with 90 ms after it (more than a tick, so none is
/// overwritten before the game applies it).
fn press(browser: &Session, keys: &[Key]) {
    browser
        .press(keys, Duration::from_millis(30), Duration::from_millis(90))
        .unwrap();
}

/// The actions the page has sent, by sequence number.
fn sent_keys(browser: &Session) -> HashMap<u64, Value> {
    let sent = js(browser, "return window.coach.game.sent;");
    sent.as_array()
        .unwrap()
        .iter()
        .map(|k| (k["seq"].as_u64().unwrap(), k["action"].clone()))
        .collect()
}

/// Every key the log applied is one its seat's browser sent (same sequence number, same action),
/// and both seats have some.
fn keys_under_their_seats(log: &sessionlog::Log, sent: &[HashMap<u64, Value>; 2]) {
    let mut applied = [0usize; 2];
    for step in &log.steps {
        for (player, key) in sessionlog::input::keys_of(&step.extra, 0).expect("the keys read") {
            let action = kitchen::action_to_json(step.joint_action[player]);
            assert_eq!(
                sent[player].get(&key.seq),
                Some(&action),
                "step {}: seat {player}'s key {} is not what its browser sent",
                step.t,
                key.seq
            );
            applied[player] += 1;
        }
    }
    assert!(
        applied[0] > 0 && applied[1] > 0,
        "keys applied by seat: {applied:?}"
    );
}

#[test]
fn alone_in_a_condition_that_ends_without_a_partner_the_page_shows_the_fallbacks_code() {
    let Some(driver) = tools() else { return };
    let study = STUDY.replace("wait_s = 30", "wait_s = 1").replace(
        "fallback = \"robot:greedy\"",
        "fallback = \"end:NO-PARTNER\"",
    );
    let walk = Walk::start("pairs-end", "e2e-pairs-end.toml", &study, "pair-");
    let a = walk.browser(&driver, "alone", (1280, 800));
    to_the_final_game(&walk, &a, "pair-alone");
    click(&a, "play");
    // After the wait, the study ends there: the completion page, the fallback's code, why, no survey.
    at_stage(&a, "complete");
    assert_eq!(text_of(&a, "code"), "NO-PARTNER");
    let why = js(
        &a,
        "const p = document.getElementById('no-partner-line'); return p && !p.hidden ? p.textContent : '';",
    );
    assert!(
        why.as_str()
            .unwrap_or_default()
            .contains("No partner could be found"),
        "{why}"
    );
    let finished = js(
        &a,
        "return document.getElementById('finished-line').hidden;",
    );
    assert_eq!(finished, json!(true), "no 'you have finished' beside it");
    let ticked = js(
        &a,
        "return [...document.querySelectorAll('#parts li.done')].map((li) => li.textContent);",
    );
    assert_eq!(
        ticked,
        json!(["Consent", "Instructions", "Training"]),
        "not the final game or questions"
    );
    walk.shot(&a, "no-partner");
    let record = record_of(&walk.data, "pair-alone");
    assert_eq!(
        record["completion"]["fallback"], "end:NO-PARTNER",
        "{record}"
    );
    assert!(record["survey"].is_null(), "no survey: {record}");
    drop(a);
    drop(driver);
    walk.stop();
}
