//! The practice game's checklist (`[tutorial] tasks`): a game that leaves a task undone is offered
//! again, the tasks done are in the record, skipping is allowed only from `skip_after_s` on and
//! before an attempt starts, and bad checklists are refused naming the key.

use crate::common;

use common::entry;
use std::sync::Arc;
use study::tutorial::TutorialTask::{self, *};
use study::*;

const TASKS: &str = "[tutorial]\nenabled = true\nlayout = \"cramped_room\"\nsteps = 200\nrobot = \"stay\"\nhuman = 0\n\
                     tasks = [\"pick-up-onion\", \"put-onion-in-pot\", \"pick-up-dish\", \"serve-soup\"]\n";

fn config(extra: &str) -> Arc<StudyConfig> {
    let text = DEFAULT_TOML.replacen(
        "[tutorial]\nenabled = true\nlayout = \"cramped_room\"\nsteps = 200\nrobot = \"stay\"\nhuman = 0\n",
        &format!("{TASKS}{extra}"),
        1,
    );
    assert!(
        text.contains("pick-up-dish"),
        "the default file's [tutorial] moved"
    );
    Arc::new(StudyConfig::parse("t.toml", &text).unwrap())
}

/// A participant at the practice game, which was first offered at t = 5 ms.
fn at_tutorial(config: &Arc<StudyConfig>) -> Journey {
    let mut j = Journey::new(Arc::clone(config), &entry("t1"), 1);
    j.advance(JourneyEvent::Begin, 2).unwrap();
    let (index, _) = config.condition("random").unwrap();
    j.assign(Assignment {
        participant: ParticipantId::new("t1").unwrap(),
        condition: "random".into(),
        index,
        reason: "test".into(),
        counts: vec![0; config.conditions.len()],
        sequence: 0,
        at: 3,
    })
    .unwrap();
    j.advance(JourneyEvent::Consent { agreed: true }, 4)
        .unwrap();
    assert_eq!(
        j.advance(JourneyEvent::InstructionsDone, 5).unwrap(),
        Stage::Tutorial
    );
    j
}

/// Plays the current practice game to its end having done `done`.
fn play(j: &mut Journey, done: &[TutorialTask], at: u64) -> Stage {
    let req = j.game_request().unwrap();
    assert_eq!(
        req.tasks,
        [PickUpOnion, PutOnionInPot, PickUpDish, ServeSoup]
    );
    let log = req.log.clone();
    j.advance(JourneyEvent::GameStarted { log: log.clone() }, at)
        .unwrap();
    let outcome = GameOutcome::Finished(GameResult {
        steps: 200,
        soups: 0,
        sparse_total: 0.0,
        human_output: None,
        expert_output: None,
        v: None,
        tasks_done: done.to_vec(),
        parts: Vec::new(),
    });
    j.advance(JourneyEvent::GameEnded { log, outcome }, at + 1)
        .unwrap()
}

#[test]
fn an_unfinished_checklist_is_offered_again_until_done() {
    let c = config("");
    let mut j = at_tutorial(&c);
    assert_eq!(play(&mut j, &[PickUpOnion], 10), Stage::Tutorial);
    assert_eq!(play(&mut j, &[], 20), Stage::Tutorial);
    // Past study.max_attempts (2): the checklist is not an attempt budget.
    assert_eq!(
        play(&mut j, &[PickUpOnion, PutOnionInPot, PickUpDish], 30),
        Stage::Tutorial
    );
    let view = view::ParticipantView::of(&j, false);
    let g = view.game.unwrap();
    assert_eq!(g.attempt, 4);
    assert_eq!(g.tasks_done, [PickUpOnion, PutOnionInPot, PickUpDish]);
    assert_eq!(g.skip_at_ms, None, "skipping is not allowed by default");
    let refused = j.advance(JourneyEvent::TutorialSkipped, 1_000_000);
    assert!(refused.is_err(), "{refused:?}");
    let all = [PickUpOnion, PutOnionInPot, PickUpDish, ServeSoup];
    assert_eq!(
        play(&mut j, &all, 40),
        Stage::Training { game: 1, round: 1 }
    );
    let tutorial: Vec<_> = j
        .record()
        .games
        .iter()
        .filter(|g| g.slot == Slot::Tutorial)
        .collect();
    assert_eq!(tutorial.len(), 4);
    let Some(GameOutcome::Finished(r)) = &tutorial[3].outcome else {
        panic!("{:?}", tutorial[3]);
    };
    assert_eq!(r.tasks_done, all, "the record keeps what was done");
    // The record round-trips with the tasks (their ids on disk).
    let text = serde_json::to_string(j.record()).unwrap();
    assert!(text.contains("\"tasks_done\":[\"pick-up-onion\""), "{text}");
    let back: StudyRecord = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, j.record());
}

#[test]
fn skipping_is_allowed_from_skip_after_s_and_only_before_a_game_starts() {
    let c = config("skip_after_s = 30\n");
    let mut j = at_tutorial(&c);
    assert_eq!(j.tutorial_skip_at(), Some(5 + 30_000));
    let early = j
        .advance(JourneyEvent::TutorialSkipped, 5 + 29_999)
        .unwrap_err();
    assert!(early.to_string().contains("skipped in 1 s"), "{early}");
    assert_eq!(play(&mut j, &[PickUpOnion], 10), Stage::Tutorial);
    let req = j.game_request().unwrap();
    j.advance(
        JourneyEvent::GameStarted {
            log: req.log.clone(),
        },
        40_000,
    )
    .unwrap();
    let playing = j
        .advance(JourneyEvent::TutorialSkipped, 40_001)
        .unwrap_err();
    assert!(playing.to_string().contains("being played"), "{playing}");
    // Cut short after study.max_attempts: still the checklist's, offered again, then skipped.
    j.advance(
        JourneyEvent::GameEnded {
            log: req.log,
            outcome: GameOutcome::Aborted {
                reason: "disconnect".into(),
            },
        },
        40_002,
    )
    .unwrap();
    assert_eq!(
        j.advance(JourneyEvent::TutorialSkipped, 40_003).unwrap(),
        Stage::Training { game: 1, round: 1 }
    );
    let skipped = j
        .record()
        .games
        .iter()
        .rfind(|g| g.slot == Slot::Tutorial)
        .unwrap();
    assert_eq!(
        skipped.outcome,
        Some(GameOutcome::Aborted {
            reason: study::journey::SKIPPED.into()
        })
    );
    assert!(j
        .record()
        .stage_times
        .iter()
        .any(|s| s.stage == Stage::Training { game: 1, round: 1 } && s.at == 40_003));
}

#[test]
fn bad_checklists_are_refused_naming_the_key() {
    let cases = [
        (
            "tasks = [\"pick-up-onion\", \"pick-up-onion\"]\n",
            "tutorial.tasks[1]: \"pick-up-onion\" is listed twice",
        ),
        (
            "tasks = [\"juggle\"]\n",
            "tutorial.tasks[0]: unknown variant `juggle`",
        ),
        (
            "skip_after_s = 4000\n",
            "tutorial.skip_after_s: 4000 s; use 0 to 3600",
        ),
    ];
    for (line, want) in cases {
        let text = DEFAULT_TOML.replacen("human = 0\n", &format!("human = 0\n{line}"), 1);
        let err = StudyConfig::parse("t.toml", &text).unwrap_err().to_string();
        assert!(err.contains(want), "{want:?} in {err}");
    }
    let text = DEFAULT_TOML.replacen(
        "[texts]",
        "[texts.tasks]\njuggle = \"Juggle three onions.\"\n\n[texts]",
        1,
    );
    let text = if text.contains("juggle") {
        text
    } else {
        format!("{DEFAULT_TOML}\n[texts.tasks]\njuggle = \"Juggle three onions.\"\n")
    };
    let err = StudyConfig::parse("t.toml", &text).unwrap_err().to_string();
    assert!(
        err.contains("texts.tasks.juggle: not a tutorial task"),
        "{err}"
    );
    let text = DEFAULT_TOML.replacen(
        "[tutorial]\nenabled = true",
        "[tutorial]\nenabled = false\ntasks = [\"pick-up-onion\"]",
        1,
    );
    let err = StudyConfig::parse("t.toml", &text).unwrap_err().to_string();
    assert!(
        err.contains("tutorial.tasks: needs tutorial.enabled"),
        "{err}"
    );
}

#[test]
fn a_layout_without_the_tiles_of_a_task_is_refused() {
    let dir = common::Scratch::new("tutorial-layout");
    // A tomato kitchen: no onions.
    let layout = "{\n\"grid\": \"\"\"XXPXX\nT1 2S\nXXDXX\"\"\",\n\"start_all_orders\": [{\"ingredients\": [\"tomato\", \"tomato\", \"tomato\"]}],\n}\n";
    std::fs::write(dir.0.join("tomatoes.layout"), layout).unwrap();
    let text = DEFAULT_TOML.replacen(
        "[tutorial]\nenabled = true\nlayout = \"cramped_room\"",
        "[tutorial]\nenabled = true\nlayout = \"tomatoes\"\ntasks = [\"pick-up-dish\", \"put-onion-in-pot\"]",
        1,
    );
    let err = StudyConfig::parse_with_dirs("t.toml", &text, std::slice::from_ref(&dir.0))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("tutorial.tasks[1]: \"put-onion-in-pot\" needs a tile of kind OnionDispenser"),
        "{err}"
    );
}
