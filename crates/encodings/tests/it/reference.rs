//! coach's encodings equal the Python reference's (overcooked-ai 1.1.0) exactly, on every state of every
//! oracle file in `../shared/reference/overcooked_ai/oracle/` (both dynamics) and every state of the real
//! 2019 human trials (`../shared/reference/human/dummy_2019_hh_trials.csv`, old dynamics).
//!
//! All states of a layout go to `tests/python/encode_reference.py` in one request (one Python process
//! for the whole test), which writes the reference's arrays as int16; each is compared value by value.
//! Horizons vary per state so the urgency channel is on for some states and off for others, and
//! `num_pots` varies over 0 to 3. Needs `../shared` and a Python with overcooked_ai_py (`COACH_PYTHON`);
//! without them it skips on a laptop and fails under `CI`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use encodings::{Featurizer, Lossless};
use kitchen::{Kitchen, Layout, State};
use serde_json::{json, Value};

/// The interpreter with overcooked_ai_py importable, or None (skip) outside CI.
fn reference_python() -> Option<String> {
    testdata::python(
        "overcooked_ai_py",
        "this test compares encodings with the Python reference",
    )
}

/// One state to compare, with where it came from and the encoders' parameters.
struct Item {
    source: String,
    json: Value,
    state: State,
    horizon: u32,
    num_pots: usize,
}

/// All states of one (layout, dynamics).
struct Group {
    layout: String,
    old_dynamics: bool,
    kitchen: Kitchen,
    items: Vec<Item>,
}

fn kitchen_for(reference: &Path, layout: &str, old: bool) -> Kitchen {
    let path = reference.join(format!("overcooked_ai/layouts/{layout}.layout"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut l = Layout::parse(&path.display().to_string(), layout, &text).unwrap();
    l.old_dynamics = old;
    Kitchen::new(l).unwrap()
}

/// The varied parameters of the `n`-th state: horizons around the urgency threshold (on at
/// `horizon - timestep < 40`), and 0 to 3 pots.
fn params(n: usize, timestep: u32) -> (u32, usize) {
    let horizon = match n % 4 {
        0 => 400,
        1 => timestep + 39,
        2 => timestep + 40,
        _ => timestep.saturating_sub(3),
    };
    let num_pots = [2, 1, 2, 3, 0][n % 5];
    (horizon, num_pots)
}

impl Group {
    fn push(&mut self, source: String, json: Value) {
        let state = self
            .kitchen
            .state_from_json(&json)
            .unwrap_or_else(|e| panic!("{source}: {e}"));
        let (horizon, num_pots) = params(self.items.len(), state.timestep);
        self.items.push(Item {
            source,
            json,
            state,
            horizon,
            num_pots,
        });
    }
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every two-player state in the oracle files and the human trials, grouped by layout and dynamics.
fn gather(reference: &Path) -> Vec<Group> {
    let mut groups: Vec<Group> = Vec::new();
    let mut group = |layout: &str, old: bool| -> usize {
        if let Some(i) = groups
            .iter()
            .position(|g| g.layout == layout && g.old_dynamics == old)
        {
            return i;
        }
        groups.push(Group {
            layout: layout.into(),
            old_dynamics: old,
            kitchen: kitchen_for(reference, layout, old),
            items: Vec::new(),
        });
        groups.len() - 1
    };
    let mut pending: Vec<(usize, String, Value)> = Vec::new();
    let oracle = reference.join("overcooked_ai/oracle");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&oracle)
        .unwrap_or_else(|e| panic!("{}: {e}", oracle.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let d = read_json(path);
        let (layout, old, states): (String, bool, Vec<Value>) = if let Some(s) = d.get("states") {
            (
                d["layout"].as_str().unwrap().into(),
                d["old_dynamics"].as_bool().unwrap(),
                s.as_array().unwrap().clone(),
            )
        } else if let Some(eps) = d.get("ep_states") {
            let layout = d["mdp_params"][0]["layout_name"].as_str().unwrap().into();
            (layout, false, eps[0].as_array().unwrap().clone())
        } else if let Some(s) = d.get("state") {
            ("mdp_test".into(), false, vec![s.clone()])
        } else {
            ("mdp_test".into(), false, vec![d.clone()])
        };
        let g = group(&layout, old);
        for (t, s) in states.into_iter().enumerate() {
            pending.push((g, format!("{name} state {t}"), s));
        }
    }
    let csv_path = reference.join("human/dummy_2019_hh_trials.csv");
    let mut rdr =
        csv::Reader::from_path(&csv_path).unwrap_or_else(|e| panic!("{}: {e}", csv_path.display()));
    let headers = rdr.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (state_col, layout_col) = (col("state"), col("layout_name"));
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.unwrap();
        let layout = match &rec[layout_col] {
            "random3" => "counter_circuit_o_1order",
            "random0" => "forced_coordination",
            other => other,
        }
        .to_string();
        let s: Value = serde_json::from_str(&rec[state_col]).unwrap();
        let g = group(&layout, true);
        pending.push((g, format!("dummy_2019_hh_trials.csv row {}", row + 1), s));
    }
    for (g, source, s) in pending {
        groups[g].push(source, s);
    }
    groups
}

/// Runs the reference on every group; returns its int16 output.
fn run_reference(py: &str, groups: &[Group]) -> Vec<i16> {
    let dir = std::env::temp_dir().join(format!("coach-encodings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let request = json!({
        "groups": groups.iter().map(|g| json!({
            "layout": g.layout,
            "old_dynamics": g.old_dynamics,
            "items": g.items.iter().map(|i| json!({
                "state": i.json, "horizon": i.horizon, "num_pots": i.num_pots,
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    let req_path = dir.join("request.json");
    let out_path = dir.join("reference.bin");
    std::fs::write(&req_path, serde_json::to_vec(&request).unwrap()).unwrap();
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/encode_reference.py");
    let out = Command::new(py)
        .arg(&script)
        .arg("batch")
        .arg(&req_path)
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "encode_reference.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&out_path).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    bytes
        .chunks_exact(2)
        .map(|b| i16::from_le_bytes([b[0], b[1]]))
        .collect()
}

const CHANNEL_NAMES: [&str; 26] = [
    "player_primary_loc",
    "player_other_loc",
    "player_primary_orientation_0",
    "player_primary_orientation_1",
    "player_primary_orientation_2",
    "player_primary_orientation_3",
    "player_other_orientation_0",
    "player_other_orientation_1",
    "player_other_orientation_2",
    "player_other_orientation_3",
    "pot_loc",
    "counter_loc",
    "onion_disp_loc",
    "tomato_disp_loc",
    "dish_disp_loc",
    "serve_loc",
    "onions_in_pot",
    "tomatoes_in_pot",
    "onions_in_soup",
    "tomatoes_in_soup",
    "soup_cook_time_remaining",
    "soup_done",
    "dishes",
    "onions",
    "tomatoes",
    "urgency",
];

#[derive(Default)]
struct Tally {
    states: usize,
    urgent: usize,
    lossless_values: usize,
    featurized_values: usize,
    lossless_mismatched_states: usize,
    featurized_mismatched_states: usize,
    examples: Vec<String>,
}

impl Tally {
    fn note(&mut self, msg: String) {
        if self.examples.len() < 20 {
            self.examples.push(msg);
        }
    }
}

#[test]
fn both_encodings_equal_the_python_references_on_every_recorded_state() {
    let Some(reference) = testdata::reference("") else {
        return;
    };
    let Some(py) = reference_python() else { return };
    let groups = gather(&reference);
    let expected = run_reference(&py, &groups);

    let mut t = Tally::default();
    let mut at = 0;
    for g in &groups {
        let mut lossless: HashMap<u32, Lossless> = HashMap::new();
        let mut featurizers: HashMap<usize, Featurizer> = HashMap::new();
        for item in &g.items {
            t.states += 1;
            let enc = lossless
                .entry(item.horizon)
                .or_insert_with(|| Lossless::new(&g.kitchen, item.horizon).unwrap());
            let [w, h, c] = enc.shape();
            let mut got = vec![0i32; 2 * enc.len()];
            enc.encode(&item.state, &mut got)
                .unwrap_or_else(|e| panic!("{}: {e}", item.source));
            let want = &expected[at..at + got.len()];
            at += got.len();
            t.lossless_values += got.len();
            if (item.horizon as i64) - (item.state.timestep as i64) < 40 {
                t.urgent += 1;
            }
            if let Some(i) = (0..got.len()).find(|&i| got[i] != want[i] as i32) {
                t.lossless_mismatched_states += 1;
                let (p, r) = (i / (w * h * c), i % (w * h * c));
                let (x, y, ch) = (r / (h * c), r / c % h, r % c);
                t.note(format!(
                    "{} ({}{}, horizon {}): lossless player {p} [{x}][{y}] {}: reference {}, coach {}",
                    item.source,
                    g.layout,
                    if g.old_dynamics { ", old dynamics" } else { "" },
                    item.horizon,
                    CHANNEL_NAMES[ch],
                    want[i],
                    got[i]
                ));
            }
            let f = featurizers
                .entry(item.num_pots)
                .or_insert_with(|| Featurizer::new(&g.kitchen, item.num_pots).unwrap());
            let mut got = vec![0f32; 2 * f.len()];
            f.encode(&item.state, &mut got)
                .unwrap_or_else(|e| panic!("{}: {e}", item.source));
            let want = &expected[at..at + got.len()];
            at += got.len();
            t.featurized_values += got.len();
            if let Some(i) = (0..got.len()).find(|&i| got[i] != want[i] as f32) {
                t.featurized_mismatched_states += 1;
                t.note(format!(
                    "{} ({}{}, num_pots {}): featurized player {} [{}]: reference {}, coach {}",
                    item.source,
                    g.layout,
                    if g.old_dynamics { ", old dynamics" } else { "" },
                    item.num_pots,
                    i / f.len(),
                    i % f.len(),
                    want[i],
                    got[i]
                ));
            }
        }
    }
    assert_eq!(
        at,
        expected.len(),
        "the reference wrote more values than compared"
    );
    eprintln!(
        "compared {} states in {} (layout, dynamics) groups ({} with urgency on): {} lossless and {} \
         featurized values; mismatched states: lossless {}, featurized {}",
        t.states,
        groups.len(),
        t.urgent,
        t.lossless_values,
        t.featurized_values,
        t.lossless_mismatched_states,
        t.featurized_mismatched_states
    );
    assert!(
        t.examples.is_empty(),
        "{} lossless and {} featurized states differ from the reference; first ones:\n{}",
        t.lossless_mismatched_states,
        t.featurized_mismatched_states,
        t.examples.join("\n")
    );
    // 24 episodes of 401 states, the mdp_test files and 3,546 human-trial rows.
    assert!(t.states > 14_000, "only {} states compared", t.states);
    assert!(
        t.urgent > 3_000,
        "urgency was on in only {} states",
        t.urgent
    );
}
