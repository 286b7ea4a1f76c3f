//! Issue 21 ("Participant journey II"), the study crate's side: what happens when a game's attempts
//! run out (a study-file rule), progress that counts only games that counted, launch placeholders,
//! texts that fit the condition, the waiting room in the duration, a never-consented id moving to
//! a new browser, device refusals in the export and the admin's view, and a two-person game
//! recorded as one (partners named, the partner's keys not a robot's).

use crate::common;

use common::{entry, finished, Scratch};
use std::sync::Arc;
use study::config::AttemptsRule;
use study::view::ParticipantView;
use study::*;

/// The embedded study with `[study]` replaced by `study` (and `extra` appended).
fn config_with(study: &str, extra: &str) -> Arc<StudyConfig> {
    let text = DEFAULT_TOML.replacen(
        "[study]\nname = \"coach\"",
        &format!("[study]\nname = \"coach\"\n{study}"),
        1,
    );
    Arc::new(StudyConfig::parse("t.toml", &format!("{text}\n{extra}")).unwrap())
}

fn assignment(config: &StudyConfig, id: &str, name: &str) -> Assignment {
    let (index, _) = config.condition(name).unwrap();
    Assignment {
        participant: ParticipantId::new(id).unwrap(),
        condition: name.into(),
        index,
        reason: "test".into(),
        counts: vec![0; config.conditions.len()],
        sequence: 0,
        at: 5,
    }
}

fn at_tutorial(config: &Arc<StudyConfig>, id: &str) -> Journey {
    let mut j = Journey::new(Arc::clone(config), &entry(id), 1);
    j.advance(JourneyEvent::Begin, 2).unwrap();
    j.assign(assignment(config, id, "student-aware")).unwrap();
    j.advance(JourneyEvent::Consent { agreed: true }, 4)
        .unwrap();
    j.advance(JourneyEvent::InstructionsDone, 5).unwrap();
    assert_eq!(j.stage(), &Stage::Tutorial);
    j
}

/// Ends the current game with an abort `reason` (started first unless it starts "not_started").
fn abort(j: &mut Journey, reason: &str, at: u64) -> Stage {
    let log = j.game_request().unwrap().log;
    if !reason.starts_with(record::NOT_STARTED) {
        j.advance(JourneyEvent::GameStarted { log: log.clone() }, at)
            .unwrap();
    }
    j.advance(
        JourneyEvent::GameEnded {
            log,
            outcome: GameOutcome::Aborted {
                reason: reason.into(),
            },
        },
        at + 1,
    )
    .unwrap()
}

const START_TIMEOUT: &str = "not_started: start_timeout";
const IDLE: &str = "too_little_play: 0 actions, study.min_actions is 1";

#[test]
fn a_start_timeout_uses_an_attempt_and_the_study_file_says_what_follows() {
    let config = config_with("", "");
    let mut j = at_tutorial(&config, "idle");
    // The issue's case: never pressed Start, then sat idle through the retry (max_attempts = 2).
    // A game never started uses an attempt (security II: asking for games and never playing
    // cannot go on without end), so the idle retry uses the second one.
    assert_eq!(
        abort(&mut j, START_TIMEOUT, 10),
        Stage::Tutorial,
        "one attempt used"
    );
    let v = ParticipantView::of(&j, false);
    assert_eq!((v.progress.done, v.progress.skipped), (0, 0), "{v:?}");
    // The attempts have run out: the default rule moves on, flagged, and the practice is shown
    // as skipped, not done (`offer-again` keeps it: `when_attempts_run_out_the_study_file_decides`).
    assert_eq!(
        abort(&mut j, IDLE, 20),
        Stage::Training { game: 1, round: 1 }
    );
    let v = ParticipantView::of(&j, false);
    assert_eq!(v.progress.done, 0, "no game counted: {v:?}");
    assert_eq!(v.progress.skipped, 1);
    assert_eq!(v.progress.skipped_kinds, ["tutorial"]);
    assert_eq!(j.record().skipped_games(), 1);
}

#[test]
fn games_played_counts_only_games_that_counted() {
    let config = config_with("", "");
    let mut j = at_tutorial(&config, "counter");
    assert_eq!(abort(&mut j, START_TIMEOUT, 10), Stage::Tutorial);
    let v = ParticipantView::of(&j, false);
    assert_eq!(v.progress.done, 0, "a start timeout is no game played");
    let log = j.game_request().unwrap().log;
    j.advance(JourneyEvent::GameStarted { log: log.clone() }, 20)
        .unwrap();
    j.advance(
        JourneyEvent::GameEnded {
            log,
            outcome: finished(None),
        },
        21,
    )
    .unwrap();
    // A training round cut short, then played: "Games played" moves once, when it counts.
    assert_eq!(abort(&mut j, "disconnect_timeout", 30), j.stage().clone());
    assert_eq!(ParticipantView::of(&j, false).progress.done, 1);
    let log = j.game_request().unwrap().log;
    j.advance(JourneyEvent::GameStarted { log: log.clone() }, 40)
        .unwrap();
    j.advance(
        JourneyEvent::GameEnded {
            log,
            outcome: finished(Some(0.5)),
        },
        41,
    )
    .unwrap();
    let v = ParticipantView::of(&j, false);
    assert_eq!((v.progress.done, v.progress.skipped), (2, 0), "{v:?}");
    assert_eq!(v.progress.total, 12);
}

#[test]
fn when_attempts_run_out_the_study_file_decides() {
    // offer-again: however many idle games, the practice stays.
    let config = config_with("when_attempts_run_out = \"offer-again\"", "");
    assert_eq!(config.study.when_attempts_run_out, AttemptsRule::OfferAgain);
    let mut j = at_tutorial(&config, "again");
    for k in 0..5 {
        assert_eq!(abort(&mut j, IDLE, 10 + 10 * k), Stage::Tutorial);
    }
    assert_eq!(j.game_request().unwrap().attempt, 6);
    // end:<code>: the journey ends there with that code, and the page is told why.
    let text = DEFAULT_TOML
        .replacen(
            "[study]\n",
            "[study]\nwhen_attempts_run_out = \"end:NO-PLAY\"\n",
            1,
        )
        .replace(
            "redirect_url = \"\"",
            "redirect_url = \"https://example.org/done?cc={code}\"",
        );
    let config = Arc::new(StudyConfig::parse("t.toml", &text).unwrap());
    let mut j = at_tutorial(&config, "ender");
    assert_eq!(abort(&mut j, IDLE, 10), Stage::Tutorial);
    assert_eq!(abort(&mut j, IDLE, 20), Stage::Complete);
    let c = j.completion().unwrap();
    assert_eq!(c.code, "NO-PLAY");
    assert_eq!(c.redirect_url, "https://example.org/done?cc=NO-PLAY");
    assert_eq!(c.attempts_ran_out.as_deref(), Some("tutorial"));
    let v = ParticipantView::of(&j, false);
    assert_eq!(
        v.completion.unwrap().attempts_ran_out.as_deref(),
        Some("tutorial")
    );
    // A bad rule names the key.
    let text = DEFAULT_TOML.replacen(
        "[study]\n",
        "[study]\nwhen_attempts_run_out = \"skip\"\n",
        1,
    );
    let e = StudyConfig::parse("t.toml", &text).unwrap_err().to_string();
    assert!(
        e.contains("when_attempts_run_out") && e.contains("offer-again"),
        "{e}"
    );
}

#[test]
fn launch_placeholders_are_named_and_the_pilot_note_goes_with_the_details() {
    let c = StudyConfig::embedded().unwrap();
    let fields: Vec<String> = launch_warnings(&c).into_iter().map(|(f, _)| f).collect();
    assert_eq!(
        fields,
        [
            "texts.consent",
            "texts.researcher",
            "texts.contact",
            "texts.ethics",
            "completion.code",
            "completion.redirect_url"
        ]
    );
    let consent = texts::PageTexts::of(&c).consent;
    assert!(consent.contains("pilot text"), "{consent}");
    assert!(consent.contains("researchers' names, contact details and ethics approval"));
    // Details set: the note is gone (the default consent is still flagged as a placeholder).
    let text = format!(
        "{DEFAULT_TOML}\n[texts]\nresearcher = \"Dr R\"\ncontact = \"r@x.example\"\nethics = \"Board 1\"\n"
    )
    .replace(
        "code = \"COACH-DONE\"\nredirect_url = \"\"",
        "code = \"C0DE\"\nredirect_url = \"https://app.prolific.com/submissions/complete?cc={code}\"",
    );
    let c = StudyConfig::parse("t.toml", &text).unwrap();
    let consent = texts::PageTexts::of(&c).consent;
    assert!(!consent.contains("pilot text"), "{consent}");
    assert!(!consent.contains("have not filled in"), "{consent}");
    let fields: Vec<String> = launch_warnings(&c).into_iter().map(|(f, _)| f).collect();
    assert_eq!(fields, ["texts.consent"]);
    // Only the contact missing: the note says just that.
    let c = StudyConfig::parse("t.toml", &text.replace("contact = \"r@x.example\"\n", "")).unwrap();
    let consent = texts::PageTexts::of(&c).consent;
    assert!(
        consent.contains("filled in their contact details in"),
        "{consent}"
    );
}

/// The instructions a participant of `condition` reads.
fn instructions(config: &Arc<StudyConfig>, condition: &str) -> String {
    let mut j = Journey::new(Arc::clone(config), &entry("reader"), 1);
    j.advance(JourneyEvent::Begin, 2).unwrap();
    j.assign(assignment(config, "reader", condition)).unwrap();
    j.advance(JourneyEvent::Consent { agreed: true }, 4)
        .unwrap();
    ParticipantView::of(&j, false).instructions.unwrap()
}

const PAIRED: &str = r#"
[[conditions]]
name = "pairs"
teacher = "random"

[conditions.pairing]
seats = ["human", "human"]
wait_s = 120
fallback = "robot:greedy"
"#;

#[test]
fn texts_fit_the_condition() {
    let c = config_with("", "");
    let taught = instructions(&c, "student-aware");
    assert!(
        taught.contains("Each round it gives you one job"),
        "{taught}"
    );
    assert!(taught.contains("a new robot partner"), "{taught}");
    // Fully assistive: never told the robot gives them a job.
    let assisted = instructions(&c, "fully-assistive");
    assert!(!assisted.contains("one job"), "{assisted}");
    assert!(
        assisted.contains("do the whole task by itself"),
        "{assisted}"
    );
    assert!(!assisted.contains('{'), "no placeholder left: {assisted}");
    let random = instructions(&c, "random");
    assert!(random.contains("one job"), "{random}");
    // A pairing condition's final game is with a person, and the landing page (before the
    // condition is known) says what is true of every condition.
    let c = config_with("", PAIRED);
    let paired = instructions(&c, "pairs");
    assert!(paired.contains("another participant"), "{paired}");
    assert!(!paired.contains("new robot partner"), "{paired}");
    let landing = texts::PageTexts::of(&c).landing;
    assert!(
        landing.contains("a new partner (a robot, or another participant"),
        "{landing}"
    );
    assert!(!landing.contains('{'), "{landing}");
    // The study file's own wording wins.
    let c = config_with(
        "",
        "[conditions.texts]\ntraining = \"you and the robot take turns.\"\nfinal_partner = \"a friend\"\n",
    );
    let own = instructions(&c, "random");
    assert!(own.contains("you and the robot take turns."), "{own}");
    assert!(own.contains("with a friend"), "{own}");
}

#[test]
fn the_duration_counts_the_waiting_room() {
    let plain = texts::duration(&config_with("", ""));
    let paired = texts::duration(&config_with("", PAIRED));
    assert_eq!(plain.wait_seconds, 0.0);
    assert_eq!(paired.wait_seconds, 120.0, "one final game, 120 s wait");
    assert_eq!(paired.max_minutes, plain.max_minutes + 2);
    assert_eq!(paired.min_minutes, plain.min_minutes);
}

#[test]
fn an_id_that_never_consented_moves_to_a_new_browser_and_the_refusal_stays() {
    let dir = Scratch::new("move");
    let config = Arc::new(StudyConfig::embedded().unwrap());
    let service = Service::open(&dir.0, Arc::clone(&config)).unwrap();
    let phone = service
        .enter(&entry("mover"), None, "phone-secret", 1)
        .unwrap();
    assert!(phone.issued && phone.created);
    let refusal = refusals::Refusal {
        participant: Some("mover".into()),
        reasons: vec!["touch-only".into()],
        width: 390,
        height: 844,
        user_agent: "iPhone".into(),
    };
    refusals::record_refusal(&dir.0, &refusal, 2).unwrap();
    // The computer: no cookie, and the id moves (the phone's secret is no longer valid).
    let computer = service
        .enter(&entry("mover"), None, "computer-secret", 3)
        .unwrap();
    assert!(computer.issued && !computer.created);
    let id = ParticipantId::new("mover").unwrap();
    assert!(service.authenticate(&id, "computer-secret"));
    assert!(!service.authenticate(&id, "phone-secret"));
    assert_eq!(refusals::read_refusals(&dir.0).unwrap().len(), 1);
    // The admin sees the refusal; a purge keeps the id.
    let (summaries, _) = service.summaries(10).unwrap();
    assert!(summaries[0].device_refused);
    assert!(service.purge_unplayed(10_000_000, 0).unwrap().is_empty());
    assert!(service
        .data_files()
        .unwrap()
        .iter()
        .any(|f| f.rel == refusals::REFUSALS_FILE));
    let t = export::tables(&dir.0).unwrap();
    assert_eq!(t.device_refusals.len(), 1);
    assert_eq!(t.device_refusals[0].reasons, "touch-only");
    assert_eq!(t.participants[0].device_refusals, 1);
    // Once consented, another browser is refused as before.
    service
        .advance(&id, JourneyEvent::Begin, 4)
        .and_then(|_| service.advance(&id, JourneyEvent::Consent { agreed: true }, 5))
        .unwrap();
    let e = service.enter(&entry("mover"), None, "third-secret", 6);
    assert!(matches!(e, Err(ServiceError::InUse)), "{e:?}");
    // A purge never takes a refused id, even an unplayed one idle for long.
    let other = Scratch::new("purge");
    let service = Service::open(&other.0, config).unwrap();
    service.enter(&entry("junk"), None, "s1", 1).unwrap();
    service.enter(&entry("phone"), None, "s2", 1).unwrap();
    refusals::record_refusal(
        &other.0,
        &refusals::Refusal {
            participant: Some("phone".into()),
            ..refusal
        },
        2,
    )
    .unwrap();
    let purged = service.purge_unplayed(10_000_000, 0).unwrap();
    assert_eq!(purged, [ParticipantId::new("junk").unwrap()]);
}

/// Plays `req` with bots in both seats and writes a log whose header says two people played it:
/// `me` in the participant's seat and `partner` in the other.
fn pair_log(req: &GameRequest, me: &str, partner: &str, path: &std::path::Path) -> u32 {
    let played = common::play_log(req, "greedy", path);
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut header: serde_json::Value = serde_json::from_str(&lines[0]).unwrap();
    let mut seats = vec![serde_json::Value::Null; 2];
    seats[req.human] = me.into();
    seats[1 - req.human] = partner.into();
    header["agents"] = serde_json::json!(["human", "human"]);
    header["meta"]["participants"] = serde_json::Value::Array(seats);
    lines[0] = header.to_string();
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
    played.steps.len() as u32
}

#[test]
fn a_two_person_game_names_the_partner_and_keeps_their_keys_out_of_robot_action() {
    let dir = Scratch::new("pair");
    let config = Arc::new(StudyConfig::embedded().unwrap());
    let store = StudyStore::open(&dir.0, Arc::clone(&config)).unwrap();
    let mut j = store.enter(&entry("ann"), 1).unwrap();
    j.advance(JourneyEvent::Begin, 2).unwrap();
    store.assign(&mut j, 3).unwrap();
    j.advance(JourneyEvent::Consent { agreed: true }, 4)
        .unwrap();
    j.advance(JourneyEvent::InstructionsDone, 5).unwrap();
    let mut at = 10;
    while !matches!(j.stage(), Stage::Evaluation { .. }) {
        let req = j.game_request().unwrap();
        j.advance(
            JourneyEvent::GameStarted {
                log: req.log.clone(),
            },
            at,
        )
        .unwrap();
        let v = matches!(req.slot, Slot::Training { .. }).then_some(0.5);
        j.advance(
            JourneyEvent::GameEnded {
                log: req.log,
                outcome: finished(v),
            },
            at + 1,
        )
        .unwrap();
        at += 10;
    }
    store.save(&j).unwrap();
    let service = Service::over(store);
    let id = ParticipantId::new("ann").unwrap();
    let req = j.game_request().unwrap();
    let games_log = dir.0.join("games-eval.jsonl");
    let steps = pair_log(&req, "ann", "bob", &games_log);
    service.game_started(&id, &req.log, &games_log, at).unwrap();
    let kitchens = |name: &str| -> Result<Arc<kitchen::Kitchen>, String> {
        let layout = layouts::find(name, &[]).map_err(|e| e.to_string())?;
        kitchen::Kitchen::new(layout)
            .map(Arc::new)
            .map_err(|e| e.to_string())
    };
    let cache = teaching::ReferenceCache::new();
    let end = GameEnd {
        reason: sessionlog::EndReason::Horizon,
        steps,
        games_log: games_log.clone(),
    };
    let j = service
        .game_ended(&id, &req.log, &end, &kitchens, &cache, at + 1)
        .unwrap();
    let g = j.record().games.iter().find(|g| g.log == req.log).unwrap();
    assert_eq!(g.robot, "", "nobody robotic played: {g:?}");
    assert_eq!(
        g.partners,
        [record::Partner {
            player: 1 - req.human,
            kind: record::PartnerKind::Participant,
            name: "bob".into()
        }]
    );
    // The participant's line about the game names the partner, not a robot.
    let played = ParticipantView::of(&j, false).played;
    let line = &played.last().unwrap().line;
    assert!(
        line.starts_with("You ") && line.contains("your partner"),
        "{line}"
    );
    assert!(!line.contains("robot"), "{line}");
    let t = export::tables(&dir.0).unwrap();
    let row = t.games.iter().find(|r| r.log == req.log).unwrap();
    assert_eq!(
        (
            row.robot.as_str(),
            row.partner.as_str(),
            row.partner_kind.as_str()
        ),
        ("", "bob", "participant")
    );
    // A robot game names its robot the same way.
    let tutorial = t.games.iter().find(|r| r.kind == "tutorial").unwrap();
    assert_eq!(
        (tutorial.partner.as_str(), tutorial.partner_kind.as_str()),
        ("stay", "robot")
    );
    let steps: Vec<_> = t.steps.iter().filter(|s| s.log == req.log).collect();
    assert!(!steps.is_empty());
    assert!(steps.iter().all(|s| s.robot_action.is_empty()));
    assert!(steps.iter().all(|s| !s.partner_action.is_empty()));
}
