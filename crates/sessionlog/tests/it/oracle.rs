//! The reference's own recorded episodes, rewritten as session logs, verify with zero divergences.
//!
//! This checks the format against ground truth rather than against itself: the states, rewards and
//! event names come from the Python reference (`../shared/reference/overcooked_ai/oracle`), so a
//! log field spelled or filled differently from the reference would show up as a divergence here.

use serde_json::{json, Value};
use sessionlog::{read, verify, Place};

/// Builds the log text of one oracle episode file.
fn oracle_log(oracle: &Value, layout_source: &str) -> String {
    let n = oracle["actions"].as_array().unwrap().len();
    let dynamics = if oracle["old_dynamics"] == true {
        "old"
    } else {
        "new"
    };
    let header = json!({
        "type": "header", "format": "coach-session-log", "version": 1, "coach_version": "oracle",
        "layout": {"name": oracle["layout"], "source": layout_source},
        "dynamics": dynamics, "seed": oracle["numpy_seed"],
        "agents": [oracle["agents"], oracle["agents"]],
        "horizon": oracle["horizon"], "state_every": 1,
        "start_state": oracle["states"][0],
    });
    let mut lines = vec![header];
    let (mut shaped, mut sparse, mut soups) = ([0.0f64; 2], [0.0f64; 2], 0);
    for t in 0..n {
        let mut events = vec![Vec::<Value>::new(), Vec::new()];
        for ev in oracle["events"][t].as_array().unwrap() {
            let agent = ev[1].as_u64().unwrap() as usize;
            events[agent].push(ev[0].clone());
            soups += (ev[0] == "soup_delivery") as u32;
        }
        for k in 0..2 {
            sparse[k] += oracle["sparse_r_by_agent"][t][k].as_f64().unwrap();
            shaped[k] += oracle["shaped_r_by_agent"][t][k].as_f64().unwrap();
        }
        lines.push(json!({
            "type": "step", "t": t, "joint_action": oracle["actions"][t],
            "sparse_r_by_agent": oracle["sparse_r_by_agent"][t],
            "shaped_r_by_agent": oracle["shaped_r_by_agent"][t],
            "events_by_agent": events, "state": oracle["states"][t + 1],
        }));
    }
    lines.push(json!({
        "type": "end", "steps": n, "reason": "horizon", "sparse_total": sparse[0] + sparse[1],
        "sparse_by_agent": sparse, "shaped_by_agent": shaped, "soups": soups,
    }));
    lines.iter().map(|l| format!("{l}\n")).collect()
}

#[test]
fn reference_episodes_verify_as_session_logs() {
    let Some(dir) = testdata::reference("overcooked_ai") else {
        return;
    };
    let mut checked = 0;
    let mut entries: Vec<_> = std::fs::read_dir(dir.join("oracle"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.contains("__new__") || name.contains("__old__")
        })
        .collect();
    entries.sort();
    for path in entries {
        let oracle: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        if oracle.get("sparse_r_by_agent").is_none() {
            continue;
        }
        let layout = oracle["layout"].as_str().unwrap();
        let source =
            std::fs::read_to_string(dir.join("layouts").join(format!("{layout}.layout"))).unwrap();
        let text = oracle_log(&oracle, &source);
        let log = read(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let summary = verify(&log).unwrap_or_else(|d| panic!("{}: {d}", path.display()));
        assert_eq!(
            summary.steps as usize,
            oracle["actions"].as_array().unwrap().len()
        );
        assert_eq!(
            summary.tally.sparse_total(),
            oracle["total_sparse"].as_f64().unwrap()
        );
        checked += 1;

        // A one-point change to the reference's shaped reward is named at its step.
        if checked == 1 {
            let mut lines: Vec<Value> = text
                .lines()
                .map(|l| serde_json::from_str(l).unwrap())
                .collect();
            lines[101]["shaped_r_by_agent"][0] = json!(77);
            let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
            let d = verify(&read(&text).unwrap()).unwrap_err();
            assert_eq!(
                (d.place, d.field.as_str()),
                (Place::Step(100), "shaped_r_by_agent[0]")
            );
        }
    }
    assert!(checked >= 24, "only {checked} oracle episodes found");
}
