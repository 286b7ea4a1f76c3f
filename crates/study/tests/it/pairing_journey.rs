//! The journey's side of games with several people: the waiting room's `end:<code>` fallback ends the
//! journey with its code, and a group trains in turn (`pairing.training = "in-turn"`), the teacher
//! teaching one member per round.

use crate::common;

use common::{entry, finished};
use std::sync::Arc;
use study::*;

/// The default study with one condition whose evaluation is played by two people, ending with
/// `end:NO-PARTNER` when nobody comes, and `redirect` as `completion.redirect_url`.
fn paired_study(redirect: &str) -> Arc<StudyConfig> {
    Arc::new(
        StudyConfig::parse("pairs.toml", &study_text(redirect, "random", ""))
            .expect("the paired study parses"),
    )
}

/// The default study's text with one paired condition of `teacher`, extra pairing lines `extra`.
fn study_text(redirect: &str, teacher: &str, extra: &str) -> String {
    let base = config::DEFAULT_TOML;
    let start = base
        .find("[[conditions]]")
        .expect("the default study has conditions");
    let cut = base[start..]
        .find("[[survey]]")
        .map_or(base.len(), |i| start + i);
    format!(
        "{}[[conditions]]\nname = \"pairs\"\nteacher = \"{teacher}\"\n\n[conditions.pairing]\n\
         seats = [\"human\", \"human\"]\nwait_s = 5\nfallback = \"end:NO-PARTNER\"\n{extra}\n{}",
        &base[..start],
        &base[cut..]
    )
    .replace(
        "redirect_url = \"\"",
        &format!("redirect_url = \"{redirect}\""),
    )
}

/// A participant of `config`'s only condition ("pairs"), consented and past the instructions.
fn consented(config: &Arc<StudyConfig>, id: &str) -> Journey {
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
    j.advance(JourneyEvent::Consent { agreed: true }, 4)
        .unwrap();
    j.advance(JourneyEvent::InstructionsDone, 5).unwrap();
    j
}

/// Plays the current game from `at` to the end with `outcome`.
fn play(j: &mut Journey, outcome: GameOutcome, at: u64) {
    let log = j.game_request().expect("a game stage").log;
    j.advance(JourneyEvent::GameStarted { log: log.clone() }, at)
        .unwrap();
    j.advance(JourneyEvent::GameEnded { log, outcome }, at + 1)
        .unwrap();
}

/// A participant of `config`'s only condition, played up to the first evaluation game.
fn at_evaluation(config: &Arc<StudyConfig>, id: &str) -> Journey {
    let mut j = consented(config, id);
    let mut at = 10;
    while !matches!(j.stage(), Stage::Evaluation { .. }) {
        let training = matches!(j.game_request().unwrap().slot, Slot::Training { .. });
        play(&mut j, finished(training.then_some(0.5)), at);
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
    assert!(
        matches!(again, Err(JourneyError::WrongStage { .. })),
        "{again:?}"
    );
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
    assert_eq!(
        (c.code.as_str(), c.redirect_url.as_str()),
        ("NO-PARTNER", "")
    );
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

#[test]
fn in_turn_is_refused_where_it_cannot_work() {
    let refused = |teacher: &str, extra: &str| {
        let e = StudyConfig::parse("pairs.toml", &study_text("", teacher, extra)).unwrap_err();
        e.to_string()
    };
    let e = refused("fully-assistive", "training = \"in-turn\"");
    assert!(
        e.contains("conditions[0].pairing.training") && e.contains("fully-assistive"),
        "{e}"
    );
    let e = refused("random-actions", "training = \"in-turn\"");
    assert!(e.contains("conditions[0].pairing.training"), "{e}");
    let one = study_text("", "random", "training = \"in-turn\"").replace(
        "seats = [\"human\", \"human\"]",
        "seats = [\"human\", \"greedy\"]",
    );
    let e = StudyConfig::parse("pairs.toml", &one)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("conditions[0].pairing.training") && e.contains("two or more"),
        "{e}"
    );
    let three = study_text("", "random", "training = \"in-turn\"").replace(
        "seats = [\"human\", \"human\"]",
        "seats = [\"human\", \"human\", \"human\"]",
    );
    let e = StudyConfig::parse("pairs.toml", &three)
        .unwrap_err()
        .to_string();
    assert!(e.contains("conditions[0].pairing.seats"), "{e}");
    let e = refused("random", "training = \"sometimes\"");
    assert!(e.contains("sometimes"), "{e}");
    // The same keys with a teacher that picks roles are fine; "alone" is the default.
    StudyConfig::parse(
        "pairs.toml",
        &study_text("", "thompson", "training = \"in-turn\""),
    )
    .unwrap();
    StudyConfig::parse(
        "pairs.toml",
        &study_text("", "fully-assistive", "training = \"alone\""),
    )
    .unwrap();
}

/// Two participants of the in-turn study, grouped at the first training round (seats 0 and 1).
fn in_turn_pair() -> (Journey, Journey) {
    let text = study_text("", "thompson", "training = \"in-turn\"");
    let config = Arc::new(StudyConfig::parse("pairs.toml", &text).unwrap());
    let mut pair = ["turn-a", "turn-b"].map(|id| {
        let mut j = consented(&config, id);
        play(&mut j, finished(None), 6);
        assert_eq!(j.stage(), &Stage::Training { game: 1, round: 1 });
        j
    });
    let members = vec![
        ParticipantId::new("turn-a").unwrap(),
        ParticipantId::new("turn-b").unwrap(),
    ];
    for j in &mut pair {
        j.advance(
            JourneyEvent::Grouped {
                members: members.clone(),
                seats: vec![0, 1],
            },
            8,
        )
        .unwrap();
    }
    let [a, b] = pair;
    (a, b)
}

/// Plays the shared round: the student's request sets the game; the partner is told its settings.
fn play_round(student: &mut Journey, partner: &mut Journey, v: f64, at: u64) {
    let req = student.game_request().unwrap();
    partner
        .advance(
            JourneyEvent::SharedGame {
                seed: req.seed,
                human: partner.record().group.as_ref().unwrap().seats
                    [partner.record().group.as_ref().unwrap().index],
                roles: req.roles.clone(),
            },
            at,
        )
        .unwrap();
    for (j, v) in [(student, Some(v)), (partner, None)] {
        play(j, finished(v), at + 1);
    }
}

#[test]
fn a_group_is_taught_in_turn_and_only_the_student_is_observed() {
    let (mut a, mut b) = in_turn_pair();
    let rounds = a.config().training_rounds();
    for r in 1..=rounds {
        let (ga, gb) = (
            a.record().current_game().unwrap().clone(),
            b.record().current_game().unwrap().clone(),
        );
        assert_eq!((ga.human, gb.human), (0, 1), "round {r}: the group's seats");
        let a_taught = r % 2 == 1;
        let (student, partner, s_rec, p_rec) = if a_taught {
            (&mut a, &mut b, ga, gb)
        } else {
            (&mut b, &mut a, gb, ga)
        };
        let sid = student.record().participant.clone();
        assert_eq!(s_rec.student.as_ref(), Some(&sid), "round {r}");
        assert_eq!(
            p_rec.student.as_ref(),
            Some(&sid),
            "round {r}: the partner round names the student"
        );
        let d = s_rec
            .decision
            .clone()
            .expect("the student's round has the teacher's decision");
        assert!(
            p_rec.decision.is_none(),
            "round {r}: a partner round has no decision"
        );
        // The teacher has seen only the student's own rounds.
        assert_eq!(d.observed, (r - 1) / 2, "round {r}");
        let req = student.game_request().unwrap();
        assert_eq!(req.observed_role.as_deref(), Some(d.role.as_str()));
        let other = if d.role == "ingredients" {
            "delivery"
        } else {
            "ingredients"
        };
        let me = s_rec.human;
        assert_eq!(req.roles[me], d.role);
        assert_eq!(
            req.roles[1 - me],
            other,
            "the partner plays the complementary role"
        );
        assert_eq!(req.meta["student"], sid.as_str());
        assert!(partner.game_request().unwrap().observed_role.is_none());
        play_round(
            student,
            partner,
            if a_taught { 0.8 } else { 0.3 },
            100 * u64::from(r),
        );
        let p_last = partner
            .record()
            .games
            .iter()
            .rev()
            .find(|g| g.slot == s_rec.slot)
            .unwrap();
        assert_eq!(
            p_last.roles[p_last.human], other,
            "round {r}: the partner's record has the shared roles"
        );
        assert_eq!(p_last.seed, req.seed, "round {r}: the shared game's seed");
    }
    assert_eq!(a.stage(), &Stage::Evaluation { game: 1 });
    assert_eq!(b.stage(), &Stage::Evaluation { game: 1 });
    assert!(
        a.training_group().is_some(),
        "the group stays for the evaluation"
    );
    // Each teacher saw only its own student's rounds, with their own v.
    for (j, v) in [(&a, 0.8), (&b, 0.3)] {
        let seen: Vec<f64> = j
            .record()
            .games
            .iter()
            .filter(|g| g.decision.is_some())
            .filter_map(|g| match &g.outcome {
                Some(GameOutcome::Finished(r)) => r.v,
                _ => None,
            })
            .collect();
        assert_eq!(seen, vec![v; rounds as usize / 2]);
    }
}

#[test]
fn a_partner_leaving_for_good_leaves_the_stayer_training_alone() {
    let (mut a, mut b) = in_turn_pair();
    play_round(&mut a, &mut b, 0.5, 100);
    // Round 2 is b's; b leaves for good before it is played: a trains alone with the robot.
    assert!(a.record().current_game().unwrap().decision.is_none());
    a.advance(
        JourneyEvent::PartnerGone {
            reason: "partner_left".into(),
        },
        200,
    )
    .unwrap();
    let g = a.record().current_game().unwrap().clone();
    assert_eq!(g.student, None, "trained alone");
    let d = g.decision.expect("a's own teacher decides again");
    assert_eq!(d.observed, 1, "nothing of theirs is lost");
    assert!(g.robot.starts_with("expert-"), "{}", g.robot);
    assert!(a.record().group.as_ref().unwrap().left_ms.is_some());
    assert!(a.training_group().is_none());
    // Told twice, nothing changes.
    let before = a.record().clone();
    a.advance(
        JourneyEvent::PartnerGone {
            reason: "again".into(),
        },
        300,
    )
    .unwrap();
    assert_eq!(*a.record(), before);
}

#[test]
fn grouping_is_refused_outside_an_in_turn_condition() {
    let config = paired_study("");
    let mut j = consented(&config, "solo-1");
    let grouped = JourneyEvent::Grouped {
        members: vec![
            ParticipantId::new("solo-1").unwrap(),
            ParticipantId::new("solo-2").unwrap(),
        ],
        seats: vec![0, 1],
    };
    let e = j.advance(grouped.clone(), 6).unwrap_err();
    assert!(
        matches!(e, JourneyError::WrongStage { .. }),
        "tutorial: {e}"
    );
    play(&mut j, finished(None), 7);
    assert_eq!(j.stage(), &Stage::Training { game: 1, round: 1 });
    let e = j.advance(grouped, 9).unwrap_err().to_string();
    assert!(e.contains("does not train in turn"), "{e}");
    assert!(j.record().group.is_none());
}
