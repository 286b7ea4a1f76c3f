//! The journey's side of games with several people: the waiting room's `end:<code>` fallback ends the
//! journey with its code.

mod common;

use common::entry;
use std::sync::Arc;
use study::*;

/// The default study with one condition whose evaluation is played by two people, ending with
/// `end:NO-PARTNER` when nobody comes, and `redirect` as `completion.redirect_url`.
fn paired_study(redirect: &str) -> Arc<StudyConfig> {
    let base = config::DEFAULT_TOML;
    let start = base.find("[[conditions]]").expect("the default study has conditions");
    let cut = base[start..]
        .find("[[survey]]")
        .map_or(base.len(), |i| start + i);
    let text = format!(
        "{}[[conditions]]\nname = \"pairs\"\nteacher = \"random\"\n\n[conditions.pairing]\n\
         seats = [\"human\", \"human\"]\nwait_s = 5\nfallback = \"end:NO-PARTNER\"\n\n{}",
        &base[..start],
        &base[cut..]
    )
    .replace(
        "redirect_url = \"\"",
        &format!("redirect_url = \"{redirect}\""),
    );
    Arc::new(StudyConfig::parse("pairs.toml", &text).expect("the paired study parses"))
}

fn finished(v: Option<f64>) -> GameOutcome {
    GameOutcome::Finished(GameResult {
        steps: 200,
        soups: 2,
        sparse_total: 40.0,
        human_output: None,
        expert_output: None,
        v,
        tasks_done: Vec::new(),
    })
}

/// A participant of `config`'s only condition, played up to the first evaluation game.
fn at_evaluation(config: &Arc<StudyConfig>, id: &str) -> Journey {
    let mut j = Journey::new(Arc::clone(config), &entry(id), 1);
    j.advance(JourneyEvent::Begin, 2).unwrap();
    j.assign(Assignment {
        participant: ParticipantId::new(id).unwrap(),
        condition: "pairs".into(),
        index: 0,
        reason: "test".into(),
        counts: vec![0],
        sequence: 0,
        at: 3,
    })
    .unwrap();
    j.advance(JourneyEvent::Consent { agreed: true }, 4).unwrap();
    j.advance(JourneyEvent::InstructionsDone, 5).unwrap();
    let mut at = 10;
    while !matches!(j.stage(), Stage::Evaluation { .. }) {
        let req = j.game_request().expect("a game stage");
        j.advance(JourneyEvent::GameStarted { log: req.log.clone() }, at)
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
    j
}

#[test]
fn no_partner_ends_the_journey_with_the_fallbacks_code() {
    let config = paired_study("https://example.org/done?cc={code}");
    assert!(!config.survey.is_empty(), "the study has a survey to skip");
    let mut j = at_evaluation(&config, "alone-1");
    let games_before = j.record().games.len();
    let stage = j
        .advance(
            JourneyEvent::NoPartner {
                code: "NO-PARTNER".into(),
            },
            5000,
        )
        .unwrap();
    assert_eq!(stage, Stage::Complete, "no survey after a no-partner end");
    let r = j.record();
    assert_eq!(r.games.len(), games_before, "no game is offered again");
    let g = r.games.last().unwrap();
    assert_eq!(g.slot, Slot::Evaluation { game: 1 });
    let Some(GameOutcome::Aborted { reason }) = &g.outcome else {
        panic!("the evaluation is recorded aborted: {g:?}")
    };
    assert!(reason.starts_with(record::NO_PARTNER), "{reason}");
    assert!(reason.contains("end:NO-PARTNER"), "{reason}");
    assert_eq!(g.ended_ms, Some(5000));
    let c = r.completion.as_ref().unwrap();
    assert_eq!(c.code, "NO-PARTNER");
    assert_eq!(c.redirect_url, "https://example.org/done?cc=NO-PARTNER");
    assert_eq!(c.fallback.as_deref(), Some("end:NO-PARTNER"));
    assert!(r.survey.is_none());
    assert_eq!(r.skipped_games(), 1, "the evaluation counts as skipped");
    let view = view::ParticipantView::of(&j, false);
    let shown = view.completion.unwrap();
    assert!(shown.no_partner);
    assert_eq!(shown.code, "NO-PARTNER");
    // Nothing more can happen.
    let again = j.advance(JourneyEvent::NoPartner { code: "X".into() }, 6000);
    assert!(matches!(again, Err(JourneyError::WrongStage { .. })), "{again:?}");
}

#[test]
fn a_redirect_without_the_code_sends_nobody_after_a_no_partner_end() {
    let config = paired_study("https://example.org/thanks");
    let mut j = at_evaluation(&config, "alone-2");
    j.advance(
        JourneyEvent::NoPartner {
            code: "NO-PARTNER".into(),
        },
        5000,
    )
    .unwrap();
    let c = j.completion().unwrap();
    assert_eq!((c.code.as_str(), c.redirect_url.as_str()), ("NO-PARTNER", ""));
}

#[test]
fn no_partner_is_refused_for_a_game_being_played_and_changes_nothing() {
    let config = paired_study("");
    let mut j = at_evaluation(&config, "alone-3");
    let log = j.game_request().unwrap().log;
    j.advance(JourneyEvent::GameStarted { log }, 4000).unwrap();
    let before = j.record().clone();
    let e = j
        .advance(
            JourneyEvent::NoPartner {
                code: "NO-PARTNER".into(),
            },
            5000,
        )
        .unwrap_err();
    assert!(e.to_string().contains("being played"), "{e}");
    assert_eq!(*j.record(), before);
}
