//! The reference's trajectory JSON and the human-trials CSV: import, replay, export, and errors.

use crate::common;

use common::{oracle_path, reference_kitchen};
use kitchen::{joint_action_from_json, StepInfo};
use serde_json::{json, Value};
use trajectories::{
    episode_from_human_game, episode_from_trajectory, human_trials_from_csv,
    trajectory_from_episodes, TrajectoryFile,
};

fn read(rel: &str) -> Option<String> {
    let path = oracle_path(rel)?;
    Some(std::fs::read_to_string(path).unwrap())
}

#[test]
fn the_reference_trajectory_imports_replays_and_exports() {
    let Some(text) = read("oracle/mdp_test__random_1500.trajectory.json") else {
        return;
    };
    let file = TrajectoryFile::from_json_str(&text).unwrap();
    assert_eq!(file.num_episodes(), 1);
    let k = reference_kitchen("mdp_test", false).unwrap();
    let ep = episode_from_trajectory(&k, &file, 0).unwrap();
    assert_eq!((ep.states.len(), ep.actions.len()), (1500, 1500));
    assert_eq!(ep.dones.iter().filter(|d| **d).count(), 1);
    // Replaying the actions reproduces every recorded state and reward.
    let mut s = ep.states[0].clone();
    let mut info = StepInfo::default();
    for t in 0..ep.actions.len() {
        assert_eq!(s, ep.states[t], "state {t}");
        k.step(&mut s, &ep.actions[t], &mut info);
        assert_eq!(info.sparse_total(2), ep.rewards[t], "reward {t}");
    }
    // Export gives back the same file, key by key (mdp_params modulo the ingredient order the
    // layout file happened to write its orders in).
    let out = trajectory_from_episodes(&k, &[ep], 1500).to_json();
    let orig: Value = serde_json::from_str(&text).unwrap();
    for key in [
        "ep_states",
        "ep_actions",
        "ep_rewards",
        "ep_dones",
        "ep_returns",
        "ep_lengths",
        "env_params",
    ] {
        if let Some(d) = common::json_diff(key, &orig[key], &out[key]) {
            panic!("{d}");
        }
    }
    let sort_orders = |v: &Value| {
        let mut v = v.clone();
        for key in ["start_bonus_orders", "start_all_orders"] {
            for r in v[0][key].as_array_mut().unwrap() {
                let mut names: Vec<String> = r["ingredients"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_str().unwrap().to_string())
                    .collect();
                names.sort();
                r["ingredients"] = json!(names);
            }
        }
        v
    };
    if let Some(d) = common::json_diff(
        "mdp_params",
        &sort_orders(&orig["mdp_params"]),
        &out["mdp_params"],
    ) {
        panic!("{d}");
    }
    // And the written text reads back to the same data.
    let again = TrajectoryFile::from_json_str(&serde_json::to_string(&out).unwrap()).unwrap();
    assert_eq!(again.to_json(), out);
}

#[test]
fn bad_trajectories_name_the_episode_step_and_field() {
    let Some(text) = read("oracle/mdp_test__random_1500.trajectory.json") else {
        return;
    };
    let k = reference_kitchen("mdp_test", false).unwrap();
    let mut file = TrajectoryFile::from_json_str(&text).unwrap();
    file.ep_actions[0][5] = json!([[0, 0], "jump"]);
    assert_eq!(
        episode_from_trajectory(&k, &file, 0)
            .unwrap_err()
            .to_string(),
        "ep_actions[0][5][1]: unknown action \"jump\""
    );
    file.ep_states[0][7]["players"][0]["position"] = json!([0, 0]);
    assert_eq!(
        episode_from_trajectory(&k, &file, 0)
            .unwrap_err()
            .to_string(),
        "ep_states[0][7].players[0].position: (0, 0) is Counter, not floor"
    );
    let err = TrajectoryFile::from_json_str("{\"ep_states\": 3}")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("trajectory JSON: "), "{err}");
}

/// A human-trials CSV made from two oracle episodes, rows interleaved, in the demo's own cell forms
/// (pandas index column, single-quoted joint actions with `'INTERACT'`).
fn csv_from_episodes(episodes: &[(&str, &Value)]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(std::iter::once("").chain(trajectories::human::COLUMNS))
        .unwrap();
    let steps = episodes[0].1["actions"].as_array().unwrap().len();
    let mut row = 0;
    for t in 0..steps {
        for (trial, d) in episodes {
            let action = d["actions"][t]
                .to_string()
                .replace('"', "'")
                .replace("interact", "INTERACT");
            let reward: f64 = d["sparse_r_by_agent"][t]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r.as_f64().unwrap())
                .sum();
            let score: f64 = (0..=t)
                .map(|u| {
                    d["sparse_r_by_agent"][u]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|r| r.as_f64().unwrap())
                        .sum::<f64>()
                })
                .sum();
            w.write_record([
                row.to_string(),
                d["states"][t].to_string(),
                action,
                reward.to_string(),
                format!("{}", 400 - t),
                score.to_string(),
                format!("{:.1}", t as f64 * 0.2),
                (t + 1).to_string(),
                "['XXPXX', 'O  2O', 'X1  X', 'XDXSX']".to_string(),
                d["layout"].as_str().unwrap().to_string(),
                trial.to_string(),
                "worker_a".to_string(),
                "worker_b".to_string(),
                "True".to_string(),
                "False".to_string(),
            ])
            .unwrap();
            row += 1;
        }
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

#[test]
fn human_trials_csv_groups_games_and_replays() {
    let (Some(a), Some(b)) = (
        read("oracle/cramped_room__new__greedy.json"),
        read("oracle/cramped_room__new__mixed.json"),
    ) else {
        return;
    };
    let (a, b): (Value, Value) = (
        serde_json::from_str(&a).unwrap(),
        serde_json::from_str(&b).unwrap(),
    );
    let csv_text = csv_from_episodes(&[("trial-a", &a), ("trial-b", &b)]);
    let games = human_trials_from_csv(&csv_text).unwrap();
    assert_eq!(games.len(), 2);
    assert_eq!(
        (games[0].trial_id.as_str(), games[1].trial_id.as_str()),
        ("trial-a", "trial-b")
    );
    let k = reference_kitchen("cramped_room", false).unwrap();
    for (game, d) in games.iter().zip([&a, &b]) {
        assert_eq!(game.layout_name, "cramped_room");
        assert_eq!(game.steps.len(), 400);
        assert_eq!(game.steps[0].player_is_human, [true, false]);
        assert_eq!(game.steps[0].player_ids[1], "worker_b");
        let ep = episode_from_human_game(&k, game).unwrap();
        let mut s = ep.states[0].clone();
        let mut info = StepInfo::default();
        for t in 0..ep.actions.len() {
            assert_eq!(
                ep.actions[t],
                joint_action_from_json(&d["actions"][t], 2).unwrap()
            );
            assert_eq!(s, ep.states[t], "{} state {t}", game.trial_id);
            k.step(&mut s, &ep.actions[t], &mut info);
            assert_eq!(info.sparse_total(2), ep.rewards[t]);
        }
        assert_eq!(
            game.steps.last().unwrap().score,
            d["total_sparse"].as_f64().unwrap()
        );
    }
}

#[test]
fn bad_human_trials_csv_names_row_and_column() {
    let missing = "state,joint_action,trial_id,layout_name\n{},[],1,x\n";
    assert_eq!(
        human_trials_from_csv(missing).unwrap_err().to_string(),
        "header: missing column \"reward\""
    );
    let bad_state = "state,joint_action,reward,trial_id,layout_name\n{\"players\": []},\"[[0,0],[0,0]]\",0,1,x\n{oops,\"[[0,0],[0,0]]\",0,1,x\n";
    let err = human_trials_from_csv(bad_state).unwrap_err().to_string();
    assert!(
        err.starts_with("row 3, column state: invalid JSON"),
        "{err}"
    );
    let bad_reward =
        "state,joint_action,reward,trial_id,layout_name\n{},\"[[0,0],[0,0]]\",lots,1,x\n";
    assert_eq!(
        human_trials_from_csv(bad_reward).unwrap_err().to_string(),
        "row 2, column reward: expected a number, got \"lots\""
    );
    let Some(k) = reference_kitchen("cramped_room", false) else {
        return;
    };
    let bad_action = format!(
        "state,joint_action,reward,trial_id,layout_name\n\"{}\",\"[[0,0],'jump']\",0,1,x\n",
        k.state_to_json(&k.start_state())
            .to_string()
            .replace('"', "\"\"")
    );
    let games = human_trials_from_csv(&bad_action).unwrap();
    assert_eq!(
        episode_from_human_game(&k, &games[0])
            .unwrap_err()
            .to_string(),
        "row 2, column joint_action[1]: unknown action \"jump\""
    );
}
