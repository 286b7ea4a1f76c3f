//! Replays every recording of the Python reference in `../shared/reference/overcooked_ai/oracle/`
//! and compares, at every step, the whole state as JSON (key and object order included), the sparse
//! and shaped rewards by agent and the events by agent (as a set). Any difference is reported with
//! file, step, field, expected and actual value.

use crate::common;

use std::collections::BTreeSet;

use common::{json_diff, oracle_path, reference_kitchen};
use kitchen::{joint_action_from_json, Event, Kitchen, StepInfo};
use serde_json::Value;

fn read_json(name: &str) -> Option<Value> {
    let path = oracle_path(&format!("oracle/{name}"))?;
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Some(serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

/// Counts what was compared, and collects every mismatch.
#[derive(Default)]
struct Tally {
    files: usize,
    steps: usize,
    mismatches: Vec<String>,
}

impl Tally {
    fn check_state(
        &mut self,
        file: &str,
        step: usize,
        k: &Kitchen,
        s: &kitchen::State,
        expected: &Value,
    ) {
        let mut ours = k.state_to_json(s);
        // A few reference files predate `timestep`; the reader defaults it to 0.
        if expected.get("timestep").is_none() {
            ours.as_object_mut().unwrap().remove("timestep");
        }
        if let Some(d) = json_diff("state", expected, &ours) {
            self.mismatches.push(format!("{file} step {step}: {d}"));
        }
    }

    fn check_rewards(
        &mut self,
        file: &str,
        step: usize,
        what: &str,
        expected: &Value,
        ours: &[f64],
    ) {
        let exp: Vec<f64> = expected
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        if exp != ours {
            self.mismatches.push(format!(
                "{file} step {step}: {what}: expected {exp:?}, got {ours:?}"
            ));
        }
    }
}

fn our_events(info: &StepInfo, n: usize) -> BTreeSet<(String, u64)> {
    (0..n)
        .flat_map(|i| {
            info.events[i]
                .iter()
                .map(move |e| (e.name().to_string(), i as u64))
        })
        .collect()
}

/// An episode file: `states` s_0..s_T, `actions`, per-agent rewards and events.
fn replay_episode(t: &mut Tally, file: &str) {
    let Some(d) = read_json(file) else { return };
    let layout = d["layout"].as_str().unwrap();
    let old = d["old_dynamics"].as_bool().unwrap();
    let k = reference_kitchen(layout, old).unwrap();
    let n = k.num_players();
    let states = d["states"].as_array().unwrap();
    t.files += 1;
    t.check_state(file, 0, &k, &k.start_state(), &states[0]);
    let mut s = k.state_from_json(&states[0]).unwrap();
    let mut info = StepInfo::default();
    for (step, a) in d["actions"].as_array().unwrap().iter().enumerate() {
        let joint = joint_action_from_json(a, n).unwrap();
        k.step(&mut s, &joint, &mut info);
        t.steps += 1;
        t.check_state(file, step + 1, &k, &s, &states[step + 1]);
        t.check_rewards(
            file,
            step,
            "sparse_r_by_agent",
            &d["sparse_r_by_agent"][step],
            &info.sparse[..n],
        );
        t.check_rewards(
            file,
            step,
            "shaped_r_by_agent",
            &d["shaped_r_by_agent"][step],
            &info.shaped[..n],
        );
        let expected: BTreeSet<(String, u64)> = d["events"][step]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| (e[0].as_str().unwrap().to_string(), e[1].as_u64().unwrap()))
            .collect();
        for (name, _) in &expected {
            assert!(
                Event::from_name(name).is_some(),
                "{file}: unknown event {name}"
            );
        }
        let ours = our_events(&info, n);
        if ours != expected {
            t.mismatches.push(format!(
                "{file} step {step}: events: expected {expected:?}, got {ours:?}"
            ));
        }
    }
}

/// The reference's own trajectory JSON: states s_0..s_{T-1} and sparse sums, no final state.
fn replay_trajectory(t: &mut Tally, file: &str) {
    let Some(d) = read_json(file) else { return };
    let k = reference_kitchen("mdp_test", false).unwrap();
    let states = d["ep_states"][0].as_array().unwrap();
    let actions = d["ep_actions"][0].as_array().unwrap();
    let rewards = d["ep_rewards"][0].as_array().unwrap();
    t.files += 1;
    t.check_state(file, 0, &k, &k.start_state(), &states[0]);
    let mut s = k.state_from_json(&states[0]).unwrap();
    let mut info = StepInfo::default();
    let mut total = 0.0;
    for (step, a) in actions.iter().enumerate() {
        let joint = joint_action_from_json(a, 2).unwrap();
        k.step(&mut s, &joint, &mut info);
        t.steps += 1;
        total += info.sparse_total(2);
        if let Some(next) = states.get(step + 1) {
            t.check_state(file, step + 1, &k, &s, next);
        }
        let r = rewards[step].as_f64().unwrap();
        if r != info.sparse_total(2) {
            t.mismatches.push(format!(
                "{file} step {step}: ep_rewards: expected {r}, got {}",
                info.sparse_total(2)
            ));
        }
    }
    let ret = d["ep_returns"][0].as_f64().unwrap();
    if ret != total {
        t.mismatches
            .push(format!("{file}: ep_returns: expected {ret}, got {total}"));
    }
}

#[test]
fn every_oracle_file_replays_exactly() {
    let Some(dir) = oracle_path("oracle") else {
        return;
    };
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|f| f.ends_with(".json"))
        .collect();
    files.sort();
    let mut t = Tally::default();
    let mut handled = 0;
    for f in &files {
        if f.contains("__new__") || f.contains("__old__") {
            replay_episode(&mut t, f);
        } else if f.ends_with(".trajectory.json") {
            replay_trajectory(&mut t, f);
        } else {
            continue;
        }
        handled += 1;
    }
    // The three single-state files are checked by the tests below; everything else must be replayed.
    assert_eq!(
        handled + 3,
        files.len(),
        "an oracle file is neither an episode nor a trajectory: {files:?}"
    );
    eprintln!(
        "conformance: {} files, {} steps compared, {} mismatches",
        t.files,
        t.steps,
        t.mismatches.len()
    );
    assert!(
        t.mismatches.is_empty(),
        "{} mismatches, first ones:\n{}",
        t.mismatches.len(),
        t.mismatches
            .iter()
            .take(15)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert!(t.steps >= 9_000, "only {} steps compared", t.steps);
}

#[test]
fn mdp_test_start_state_matches() {
    let Some(expected) = read_json("mdp_test__start_state.json") else {
        return;
    };
    let k = reference_kitchen("mdp_test", false).unwrap();
    let mut t = Tally::default();
    t.check_state(
        "mdp_test__start_state.json",
        0,
        &k,
        &k.start_state(),
        &expected,
    );
    // Reading it back (no timestep: 0) gives the same state.
    assert_eq!(k.state_from_json(&expected).unwrap(), k.start_state());
    assert!(t.mismatches.is_empty(), "{:?}", t.mismatches);
}

#[test]
fn mdp_test_first_step_matches() {
    let Some(d) = read_json("mdp_test__first_step.json") else {
        return;
    };
    let k = reference_kitchen("mdp_test", false).unwrap();
    let mut s = k.start_state();
    let mut info = StepInfo::default();
    let joint = joint_action_from_json(&serde_json::json!([[0, -1], [1, 0]]), 2).unwrap();
    k.step(&mut s, &joint, &mut info);
    let mut t = Tally::default();
    t.check_state("mdp_test__first_step.json", 1, &k, &s, &d["state"]);
    assert!(t.mismatches.is_empty(), "{:?}", t.mismatches);
    assert_eq!(info.sparse_total(2), d["reward"].as_f64().unwrap());
}

#[test]
fn mdp_test_serialized_state_round_trips() {
    let Some(expected) = read_json("mdp_test__serialized_state.json") else {
        return;
    };
    let k = reference_kitchen("mdp_test", false).unwrap();
    let s = k.state_from_json(&expected).unwrap();
    assert_eq!(s.objects.len(), 4);
    let mut t = Tally::default();
    t.check_state("mdp_test__serialized_state.json", 0, &k, &s, &expected);
    assert!(t.mismatches.is_empty(), "{:?}", t.mismatches);
}
