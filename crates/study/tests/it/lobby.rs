//! The waiting room with simulated participants: seeded random arrivals across two conditions,
//! some leaving and rejoining, driven the way a server drives it (every arrival and leave at its
//! time, `expire` at each `next_deadline`). Also the study file's `pairing` keys and their errors.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, HashMap};
use study::lobby::{Lobby, LobbyError, LobbyEvent, Room};
use study::pairing::Fallback;
use study::{Millis, ParticipantId, StudyConfig};

fn pid(i: usize) -> ParticipantId {
    ParticipantId::new(&format!("p{i:02}")).unwrap()
}

fn rooms() -> Lobby {
    Lobby::new([
        (
            "pairs".to_string(),
            Room {
                size: 2,
                wait_ms: 60_000,
                fallback: Fallback::Robot("greedy".into()),
            },
        ),
        (
            "trios".to_string(),
            Room {
                size: 3,
                wait_ms: 45_000,
                fallback: Fallback::Retry,
            },
        ),
    ])
}

#[derive(Clone, Copy, Debug)]
enum Act {
    Join(usize),
    Leave(usize),
}

/// 40 participants arriving at seeded random times in the first ten minutes, half of each
/// condition by coin flip; one in five leaves after a while and rejoins later; whoever gets
/// `retry` rejoins once, 10 s later. Returns every event in order, and each participant's condition.
fn simulate(seed: u64) -> (Vec<LobbyEvent>, Vec<&'static str>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut lobby = rooms();
    let mut plan: BTreeMap<(Millis, usize), Act> = BTreeMap::new();
    let mut condition = Vec::new();
    for i in 0..40 {
        condition.push(if rng.gen_bool(0.5) { "pairs" } else { "trios" });
        let arrive = rng.gen_range(0..600_000);
        plan.insert((arrive, i), Act::Join(i));
        if rng.gen_bool(0.2) {
            let leave = arrive + rng.gen_range(1_000..40_000);
            plan.insert((leave, i), Act::Leave(i));
            plan.insert((leave + rng.gen_range(1_000..30_000), i), Act::Join(i));
        }
    }
    let mut events = Vec::new();
    let mut retried = [false; 40];
    loop {
        let next = plan.keys().next().copied();
        let deadline = lobby.next_deadline();
        let new = match (next, deadline) {
            (None, None) => break,
            (Some((t, _)), Some(d)) if d < t => lobby.expire(d).unwrap(),
            (None, Some(d)) => lobby.expire(d).unwrap(),
            (Some(key), _) => {
                let act = plan.remove(&key).unwrap();
                match act {
                    Act::Join(i) => lobby.join(pid(i), condition[i], key.0).unwrap(),
                    // A leave planned for someone already grouped or fallen back is a no-op.
                    Act::Leave(i) => match lobby.leave(&pid(i), key.0) {
                        Ok(ev) => ev,
                        Err(LobbyError::NotWaiting(_)) => {
                            plan.retain(|(_, j), a| !(*j == i && matches!(a, Act::Join(_))));
                            Vec::new()
                        }
                        Err(e) => panic!("{e}"),
                    },
                }
            }
        };
        for e in &new {
            if let LobbyEvent::Fallback {
                participant,
                fallback: Fallback::Retry,
                at,
                ..
            } = e
            {
                let i: usize = participant.to_string()[1..].parse().unwrap();
                if !retried[i] {
                    retried[i] = true;
                    plan.insert((at + 10_000, i), Act::Join(i));
                }
            }
        }
        events.extend(new);
    }
    (events, condition)
}

fn index(p: &ParticipantId) -> usize {
    p.to_string()[1..].parse().unwrap()
}

/// Where `p` stands in the waiting list (they must be in it).
fn position(waiting: &[(usize, String, Millis)], p: &ParticipantId) -> usize {
    waiting.iter().position(|w| w.0 == index(p)).unwrap()
}

#[test]
fn groups_form_in_arrival_order_within_a_condition_and_fallbacks_fire_at_the_timeout() {
    // The asserts in `check` hold for any seed; over these seeds every path is taken.
    let (mut groups, mut fallbacks, mut leaves) = (HashMap::new(), HashMap::new(), 0);
    for seed in 0..8 {
        let (g, f, l) = check(seed);
        for (c, n) in g {
            *groups.entry(c).or_insert(0) += n;
        }
        for (c, n) in f {
            *fallbacks.entry(c).or_insert(0) += n;
        }
        leaves += l;
    }
    for c in ["pairs", "trios"] {
        assert!(groups.get(c).copied().unwrap_or(0) >= 2, "{c}: {groups:?}");
        assert!(
            fallbacks.get(c).copied().unwrap_or(0) >= 1,
            "{c}: {fallbacks:?}"
        );
    }
    assert!(leaves >= 3, "{leaves} leaves");
    eprintln!("groups {groups:?}, fallbacks {fallbacks:?}, leaves {leaves}");
}

/// Runs one seeded simulation, checks every event against the rules, and counts groups and
/// fallbacks by condition, and leaves.
fn check(seed: u64) -> (HashMap<String, usize>, HashMap<String, usize>, usize) {
    let (events, condition) = simulate(seed);
    let size = HashMap::from([("pairs", 2), ("trios", 3)]);
    let wait = HashMap::from([("pairs", 60_000), ("trios", 45_000)]);
    // Who is waiting, per the events alone: participant -> (condition, since), in arrival order.
    let mut waiting: Vec<(usize, String, Millis)> = Vec::new();
    let mut last_at = 0;
    let (mut groups, mut fallbacks, mut leaves) = (HashMap::new(), HashMap::new(), 0);
    for e in &events {
        let at = match e {
            LobbyEvent::Waiting { at, .. }
            | LobbyEvent::Grouped { at, .. }
            | LobbyEvent::Left { at, .. }
            | LobbyEvent::Fallback { at, .. } => *at,
        };
        assert!(
            at >= last_at,
            "{e:?} happens before an earlier event at {last_at}"
        );
        last_at = at;
        match e {
            LobbyEvent::Waiting {
                participant,
                condition: c,
                at,
            } => {
                assert_eq!(c.as_str(), condition[index(participant)]);
                assert!(waiting.iter().all(|w| w.0 != index(participant)));
                waiting.push((index(participant), c.clone(), *at));
            }
            LobbyEvent::Grouped {
                condition: c,
                members,
                waited_ms,
                at,
            } => {
                // The group is the whole queue of its condition, first arrival first, and the
                // newcomer completes it: nobody is passed over and nobody crosses conditions.
                let queue: Vec<&(usize, String, Millis)> =
                    waiting.iter().filter(|w| &w.1 == c).collect();
                assert_eq!(members.len(), size[c.as_str()], "{e:?}");
                assert_eq!(
                    members.iter().map(index).collect::<Vec<_>>(),
                    queue.iter().map(|w| w.0).collect::<Vec<_>>(),
                    "{e:?}"
                );
                for (w, ms) in queue.iter().zip(waited_ms) {
                    assert_eq!(*ms, at - w.2);
                    assert!(*ms < wait[c.as_str()], "{e:?}: waited past the timeout");
                }
                waiting.retain(|w| &w.1 != c);
                *groups.entry(c.clone()).or_insert(0) += 1;
            }
            LobbyEvent::Left {
                participant,
                waited_ms,
                at,
                ..
            } => {
                let i = position(&waiting, participant);
                assert_eq!(*waited_ms, at - waiting[i].2);
                waiting.remove(i);
                leaves += 1;
            }
            LobbyEvent::Fallback {
                participant,
                condition: c,
                fallback,
                waited_ms,
                at,
            } => {
                let i = position(&waiting, participant);
                assert_eq!(*waited_ms, wait[c.as_str()]);
                assert_eq!(
                    *at,
                    waiting[i].2 + wait[c.as_str()],
                    "fired off the timeout"
                );
                let expected = match c.as_str() {
                    "pairs" => Fallback::Robot("greedy".into()),
                    _ => Fallback::Retry,
                };
                assert_eq!(fallback, &expected);
                waiting.remove(i);
                *fallbacks.entry(c.clone()).or_insert(0) += 1;
            }
        }
    }
    assert!(
        waiting.is_empty(),
        "seed {seed}: still waiting at the end: {waiting:?}"
    );
    (groups, fallbacks, leaves)
}

#[test]
fn the_same_seed_gives_the_same_room() {
    assert_eq!(simulate(11), simulate(11));
    assert_ne!(simulate(11).0, simulate(12).0);
}

#[test]
fn a_late_call_still_stamps_the_fallback_at_its_deadline() {
    let mut lobby = rooms();
    lobby.join(pid(1), "pairs", 1_000).unwrap();
    assert_eq!(lobby.next_deadline(), Some(61_000));
    assert!(lobby.expire(60_999).unwrap().is_empty());
    // A deadline that falls on an arrival fires first: p2 does not pair with p1.
    let ev = lobby.join(pid(2), "pairs", 61_000).unwrap();
    assert!(
        matches!(&ev[..], [LobbyEvent::Fallback { at: 61_000, participant, .. }, LobbyEvent::Waiting { .. }] if *participant == pid(1)),
        "{ev:?}"
    );
    let ev = lobby.expire(200_000).unwrap();
    assert!(
        matches!(
            &ev[..],
            [LobbyEvent::Fallback {
                at: 121_000,
                waited_ms: 60_000,
                ..
            }]
        ),
        "{ev:?}"
    );
}

#[test]
fn leaving_and_rejoining_goes_to_the_back_of_the_queue() {
    let mut lobby = rooms();
    lobby.join(pid(1), "trios", 0).unwrap();
    lobby.join(pid(2), "trios", 1_000).unwrap();
    let w = lobby.wait(&pid(2)).unwrap();
    assert_eq!(
        (w.condition.as_str(), w.since, w.missing),
        ("trios", 1_000, 1)
    );
    let ev = lobby.leave(&pid(1), 5_000).unwrap();
    assert!(
        matches!(
            &ev[..],
            [LobbyEvent::Left {
                waited_ms: 5_000,
                ..
            }]
        ),
        "{ev:?}"
    );
    assert_eq!(lobby.wait(&pid(1)), None);
    lobby.join(pid(1), "trios", 6_000).unwrap();
    let ev = lobby.join(pid(3), "trios", 7_000).unwrap();
    match &ev[..] {
        [LobbyEvent::Waiting { .. }, LobbyEvent::Grouped {
            members, waited_ms, ..
        }] => {
            assert_eq!(members, &[pid(2), pid(1), pid(3)]);
            assert_eq!(waited_ms, &[6_000, 1_000, 0]);
        }
        other => panic!("{other:?}"),
    }
    // A leave after the wait ran out is answered by the fallback.
    lobby.join(pid(4), "trios", 10_000).unwrap();
    let ev = lobby.leave(&pid(4), 55_000).unwrap();
    assert!(
        matches!(&ev[..], [LobbyEvent::Fallback { at: 55_000, .. }]),
        "{ev:?}"
    );
}

#[test]
fn calls_the_room_cannot_honour_are_errors_that_change_nothing() {
    let mut lobby = rooms();
    lobby.join(pid(1), "pairs", 10_000).unwrap();
    assert_eq!(
        lobby.join(pid(1), "trios", 11_000),
        Err(LobbyError::AlreadyWaiting {
            participant: pid(1),
            condition: "pairs".into()
        })
    );
    assert_eq!(
        lobby.join(pid(2), "solo", 11_000),
        Err(LobbyError::NoRoom("solo".into()))
    );
    assert_eq!(
        lobby.leave(&pid(3), 11_000),
        Err(LobbyError::NotWaiting(pid(3)))
    );
    assert_eq!(
        lobby.expire(9_000),
        Err(LobbyError::TimeWentBack {
            now: 9_000,
            last: 10_000
        })
    );
    assert_eq!(lobby.wait(&pid(1)).unwrap().since, 10_000);
}

fn with_pairing(pairing: &str) -> String {
    study::DEFAULT_TOML.replace(
        "teacher = \"random\"\n",
        &format!("teacher = \"random\"\n\n[conditions.pairing]\n{pairing}\n"),
    )
}

#[test]
fn the_study_file_gives_each_grouping_condition_a_room() {
    let c = StudyConfig::parse(
        "study.toml",
        &with_pairing("seats = [\"human\", \"human\"]\nwait_s = 90\nfallback = \"end:NOPARTNER\""),
    )
    .unwrap();
    let p = c.conditions[2].pairing.as_ref().unwrap();
    assert_eq!((p.human_seats(), p.wait_ms()), (vec![0, 1], 90_000));
    assert_eq!(p.fallback, Fallback::End("NOPARTNER".into()));
    let mut lobby = Lobby::for_study(&c);
    assert!(lobby.join(pid(1), "random", 0).is_ok());
    assert_eq!(
        lobby.join(pid(2), "student-aware", 0),
        Err(LobbyError::NoRoom("student-aware".into()))
    );
}

#[test]
fn bad_pairing_keys_name_the_file_and_the_key() {
    for (pairing, field, says) in [
        (
            "seats = [\"human\"]",
            "conditions[2].pairing.seats",
            "1 seats",
        ),
        (
            "seats = [\"greedy\", \"stay\"]",
            "conditions[2].pairing.seats",
            "no \"human\"",
        ),
        (
            "seats = [\"human\", \"human\"]\nwait_s = 0",
            "conditions[2].pairing.wait_s",
            "use 1 to 3600",
        ),
        (
            "seats = [\"human\", \"no-such-bot\"]",
            "conditions[2].pairing.seats[1]",
            "no-such-bot",
        ),
        (
            "seats = [\"human\", \"human\"]\nfallback = \"robot:nobody\"",
            "conditions[2].pairing.fallback",
            "nobody",
        ),
        (
            "seats = [\"human\", \"human\"]\nfallback = \"wait\"",
            "conditions[2].pairing.fallback",
            "not a fallback",
        ),
    ] {
        let e = StudyConfig::parse("study.toml", &with_pairing(pairing)).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("study.toml"), "{text}");
        assert!(
            text.contains(field) && text.contains(says),
            "{pairing}: {text}"
        );
    }
}
