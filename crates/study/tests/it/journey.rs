//! The participant's journey: the whole path, declining, resuming, aborted games, and refusals.

use crate::common;

use common::{entry, finished};
use std::collections::BTreeMap;
use std::sync::Arc;
use study::*;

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

/// Landing to instructions-done for a participant in `condition`.
fn to_tutorial(condition: &str, id: &str) -> Journey {
    let config = Arc::new(StudyConfig::embedded().unwrap());
    let mut j = Journey::new(Arc::clone(&config), &entry(id), 1);
    assert_eq!(j.advance(JourneyEvent::Begin, 2).unwrap(), Stage::Consent);
    assert_eq!(
        j.advance(JourneyEvent::Consent { agreed: true }, 3),
        Err(JourneyError::NotAssigned)
    );
    j.assign(assignment(&config, id, condition)).unwrap();
    assert_eq!(
        j.advance(JourneyEvent::Consent { agreed: true }, 4)
            .unwrap(),
        Stage::Instructions
    );
    assert_eq!(
        j.advance(JourneyEvent::InstructionsDone, 5).unwrap(),
        Stage::Tutorial
    );
    j
}

/// Plays the current game to the end with outcome `v` (for training) and returns the next stage.
fn play(j: &mut Journey, v: f64, at: u64) -> Stage {
    let req = j.game_request().expect("a game stage has a request");
    j.advance(
        JourneyEvent::GameStarted {
            log: req.log.clone(),
        },
        at,
    )
    .unwrap();
    let v = matches!(req.slot, Slot::Training { .. }).then_some(v);
    j.advance(
        JourneyEvent::GameEnded {
            log: req.log,
            outcome: finished(v),
        },
        at + 1,
    )
    .unwrap()
}

#[test]
fn whole_journey_student_aware() {
    let mut j = to_tutorial("student-aware", "p1");
    let tut = j.game_request().unwrap();
    assert_eq!(
        (tut.robot.as_str(), tut.log.as_str(), tut.human),
        ("stay", "tutorial.1.jsonl", 0)
    );
    assert_eq!(play(&mut j, 0.0, 10), Stage::Training { game: 1, round: 1 });
    let mut roles = Vec::new();
    for k in 0..10u32 {
        let req = j.game_request().unwrap();
        let d = j.record().current_game().unwrap().decision.clone().unwrap();
        assert_eq!(d.teacher_round, k);
        assert_eq!(d.observed, k, "the teacher has seen every earlier round");
        assert_eq!(req.observed_role.as_deref(), Some(d.role.as_str()));
        assert_eq!(
            req.roles[0], d.role,
            "the participant (seat 0) plays the chosen role"
        );
        let other = if d.role == "ingredients" {
            "expert-delivery"
        } else {
            "expert-ingredients"
        };
        assert_eq!(req.robot, other, "the robot plays the other role's expert");
        assert_eq!(req.meta["condition"], "student-aware");
        assert_eq!(req.horizon, 200);
        // The initial phase interleaves the roles: ingredients, delivery, ingredients, delivery.
        if k < 4 {
            assert_eq!((d.phase.as_str(), d.skill), ("initial", (k % 2) as usize));
        } else {
            assert_eq!(d.phase, "adaptive");
        }
        roles.push(d.role);
        let v = if roles.last().unwrap() == "ingredients" {
            0.9
        } else {
            0.2
        };
        play(&mut j, v, 100 + 10 * u64::from(k));
    }
    assert_eq!(j.stage(), &Stage::Evaluation { game: 1 });
    let eval = j.game_request().unwrap();
    assert_eq!(
        (eval.robot.as_str(), eval.observed_role.as_ref()),
        ("greedy", None)
    );
    assert_eq!(play(&mut j, 0.0, 300), Stage::Survey);
    let mut answers = BTreeMap::new();
    answers.insert("robot_helped".to_string(), Answer::Point(9));
    let before = j.record().clone();
    let err = j
        .advance(
            JourneyEvent::SurveySubmitted {
                answers: answers.clone(),
            },
            400,
        )
        .unwrap_err();
    assert!(
        err.to_string().contains("robot_helped") && err.to_string().contains("off the scale"),
        "{err}"
    );
    assert_eq!(j.record(), &before, "a refused event changes nothing");
    answers.insert("robot_helped".into(), Answer::Point(6));
    answers.insert("roles_clear".into(), Answer::Point(7));
    answers.insert("teammate".into(), Answer::Point(1));
    assert_eq!(
        j.advance(JourneyEvent::SurveySubmitted { answers }, 401)
            .unwrap(),
        Stage::Complete
    );
    assert_eq!(j.stage(), &Stage::Complete);
    assert_eq!(j.completion().unwrap().code, "COACH-DONE");
    assert_eq!(j.record().games.len(), 12);
    let names: Vec<&str> = j
        .record()
        .stage_times
        .iter()
        .map(|s| s.stage.name())
        .collect();
    assert_eq!(names.first(), Some(&"landing"));
    assert_eq!(names.last(), Some(&"complete"));
    assert_eq!(
        j.advance(JourneyEvent::Begin, 500).unwrap_err(),
        JourneyError::WrongStage {
            event: "begin",
            stage: "complete"
        }
    );
}

#[test]
fn labels_pick_the_robot() {
    for (cond, robot, you) in [("fully-assistive", "expert", "free"), ("random", "", "")] {
        let mut j = to_tutorial(cond, "p2");
        play(&mut j, 0.0, 10);
        let req = j.game_request().unwrap();
        let d = j.record().current_game().unwrap().decision.clone().unwrap();
        if cond == "random" {
            assert_eq!((d.phase.as_str(), d.plan.as_str()), ("fixed", "practice"));
            assert_eq!(req.roles[0], d.role);
        } else {
            assert_eq!(d.plan, "fully-assistive");
            assert_eq!((req.robot.as_str(), req.roles[0].as_str()), (robot, you));
        }
    }
}

#[test]
fn declining_ends_politely_and_is_recorded() {
    let config = Arc::new(StudyConfig::embedded().unwrap());
    let mut j = Journey::new(config, &entry("p3"), 1);
    j.advance(JourneyEvent::Begin, 2).unwrap();
    assert_eq!(
        j.advance(JourneyEvent::Consent { agreed: false }, 3)
            .unwrap(),
        Stage::Declined
    );
    assert_eq!(
        j.record().consent.as_ref().map(|c| (c.agreed, c.at)),
        Some((false, 3))
    );
    assert!(j.record().condition.is_none() && j.game_request().is_none() && j.stage().is_final());
    assert!(j
        .advance(JourneyEvent::Consent { agreed: true }, 4)
        .is_err());
}

#[test]
fn resume_continues_and_never_replays() {
    let mut j = to_tutorial("student-aware", "p4");
    play(&mut j, 0.0, 10);
    play(&mut j, 0.7, 20);
    let done = j.record().games[1].log.clone();
    let pending = j.game_request().unwrap();
    let json = serde_json::to_string(j.record()).unwrap();
    let record: StudyRecord = serde_json::from_str(&json).unwrap();
    let mut back = Journey::resume(Arc::new(StudyConfig::embedded().unwrap()), record).unwrap();
    assert_eq!(
        back.game_request().unwrap(),
        pending,
        "same game, same role, same robot after a restart"
    );
    let err = back
        .advance(
            JourneyEvent::GameEnded {
                log: done.clone(),
                outcome: finished(Some(1.0)),
            },
            30,
        )
        .unwrap_err();
    assert!(matches!(err, JourneyError::NotCurrentGame { .. }), "{err}");
    let other = study::config::StudyConfig::parse(
        "x.toml",
        &study::DEFAULT_TOML.replacen("name = \"coach\"", "name = \"other\"", 1),
    )
    .unwrap();
    assert!(Journey::resume(Arc::new(other), j.record().clone()).is_err());
    let cfg = Arc::new(StudyConfig::embedded().unwrap());
    assert!(matches!(
        back.assign(assignment(&cfg, "p4", "random")),
        Err(JourneyError::AlreadyAssigned { .. })
    ));
    back.assign(assignment(&cfg, "p4", "student-aware"))
        .unwrap();
}

#[test]
fn aborted_games_are_retried_then_skipped() {
    let mut j = to_tutorial("student-aware", "p5");
    play(&mut j, 0.0, 10);
    let first = j.game_request().unwrap();
    j.advance(
        JourneyEvent::GameStarted {
            log: first.log.clone(),
        },
        11,
    )
    .unwrap();
    assert!(matches!(
        j.advance(
            JourneyEvent::GameStarted {
                log: first.log.clone()
            },
            12
        ),
        Err(JourneyError::AlreadyStarted(_))
    ));
    // A server restart mid-game: the attempt is closed and a second one offered with the same decision.
    assert_eq!(
        j.interrupted(13).unwrap(),
        Stage::Training { game: 1, round: 1 }
    );
    let second = j.game_request().unwrap();
    assert_eq!(
        (second.attempt, second.log.as_str()),
        (2, "training-g1-r1.2.jsonl")
    );
    assert_eq!(second.roles, first.roles);
    assert_ne!(second.seed, first.seed);
    let aborted = GameOutcome::Aborted {
        reason: "disconnect_timeout".into(),
    };
    // max_attempts = 2: the second abort skips the round, and the teacher saw nothing from it.
    assert_eq!(
        j.advance(
            JourneyEvent::GameEnded {
                log: second.log,
                outcome: aborted
            },
            14
        )
        .unwrap(),
        Stage::Training { game: 1, round: 2 }
    );
    assert_eq!(
        j.record()
            .current_game()
            .unwrap()
            .decision
            .as_ref()
            .unwrap()
            .observed,
        0
    );
    let req = j.game_request().unwrap();
    let err = j
        .advance(
            JourneyEvent::GameEnded {
                log: req.log.clone(),
                outcome: finished(None),
            },
            15,
        )
        .unwrap_err();
    assert!(matches!(err, JourneyError::Observation { .. }), "{err}");
    let err = j
        .advance(
            JourneyEvent::GameEnded {
                log: req.log,
                outcome: finished(Some(1.5)),
            },
            15,
        )
        .unwrap_err();
    assert!(err.to_string().contains("1.5"), "{err}");
}

#[test]
fn same_participant_same_decisions() {
    let run = |id: &str| {
        let mut j = to_tutorial("student-aware", id);
        play(&mut j, 0.0, 10);
        (0..10)
            .map(|k| {
                let role = j.game_request().unwrap().roles[0].clone();
                play(&mut j, if k % 3 == 0 { 0.1 } else { 0.8 }, 20 + k);
                role
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run("same"), run("same"));
}

#[test]
fn entry_from_query() {
    let on = study::config::ProlificSection {
        enabled: true,
        required: false,
    };
    let only = study::config::ProlificSection {
        enabled: true,
        required: true,
    };
    let off = study::config::ProlificSection {
        enabled: false,
        required: false,
    };
    let pid = "5f0c1a2b3c4d5e6f7a8b9c0d";
    let e = Entry::from_query(
        [
            ("PROLIFIC_PID", pid),
            ("STUDY_ID", "s1"),
            ("SESSION_ID", "x2"),
            ("utm", "?"),
        ],
        &on,
    )
    .unwrap();
    assert_eq!(e.participant.as_str(), pid);
    assert_eq!(e.prolific.unwrap().session_id, "x2");
    assert_eq!(
        Entry::from_query([("participant", "ab-1")], &on)
            .unwrap()
            .participant
            .as_str(),
        "ab-1"
    );
    type Case<'a> = (
        &'a [(&'a str, &'a str)],
        &'a study::config::ProlificSection,
        &'a str,
    );
    let cases: &[Case] = &[
        (&[], &on, "no participant id"),
        (&[("participant", "ab-1")], &only, "run through Prolific"),
        (
            &[("participant", "../etc")],
            &on,
            "participant: contains '.'",
        ),
        (&[("participant", "")], &on, "participant: is empty"),
        (&[("participant", &"x".repeat(65))], &on, "at most 64"),
        (
            &[("PROLIFIC_PID", pid), ("STUDY_ID", "s1")],
            &on,
            "SESSION_ID: is empty",
        ),
        (
            &[
                ("PROLIFIC_PID", pid),
                ("STUDY_ID", "s1"),
                ("SESSION_ID", "x"),
                ("participant", "other"),
            ],
            &on,
            "disagree",
        ),
        (
            &[("participant", "a"), ("participant", "b")],
            &on,
            "given twice",
        ),
        (&[("PROLIFIC_PID", pid)], &off, "no participant id"),
    ];
    for (pairs, p, want) in cases {
        let err = Entry::from_query(pairs.iter().copied(), p)
            .unwrap_err()
            .to_string();
        assert!(err.contains(want), "{pairs:?}: expected {want:?} in {err}");
    }
}
