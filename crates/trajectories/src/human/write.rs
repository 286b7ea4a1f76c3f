//! Writing [`HumanGame`]s as the reference's raw human-trials CSV, cell by cell in the spelling of the
//! real 2019 files: `state` as Python's `json.dumps` writes it (`", "` and `": "` separators),
//! `joint_action` as the demo's Python literal (`[[0, -1], 'INTERACT']`), numbers as Python floats
//! (`0.0`, `0.15`), `cur_gameloop` as an integer, `layout` as a Python list of grid rows and the
//! `is_human` flags as `True`/`False`. [`super::read`] reads back what this writes.

use serde_json::Value;

use super::HumanGame;
use kitchen::{joint_action_to_json, Action, Error, Layout};

/// The raw schema's columns, in the reference's order.
pub const COLUMNS: [&str; 14] = [
    "state",
    "joint_action",
    "reward",
    "time_left",
    "score",
    "time_elapsed",
    "cur_gameloop",
    "layout",
    "layout_name",
    "trial_id",
    "player_0_id",
    "player_1_id",
    "player_0_is_human",
    "player_1_is_human",
];

/// The games as human-trials CSV text (header row first), games in the order given.
pub fn human_trials_to_csv(games: &[HumanGame]) -> Result<String, Error> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let failed = |e: csv::Error| Error::Syntax {
        what: "human-trials CSV".into(),
        message: e.to_string(),
    };
    w.write_record(COLUMNS).map_err(failed)?;
    for g in games {
        for s in &g.steps {
            let mut state = String::new();
            python_style(&s.state, '"', &mut state);
            let mut action = String::new();
            python_style(&s.joint_action, '\'', &mut action);
            let human = |b: bool| if b { "True" } else { "False" };
            let cells = [
                state.as_str(),
                &action,
                &py_float(s.reward),
                &py_float(s.time_left),
                &py_float(s.score),
                &py_float(s.time_elapsed),
                &s.cur_gameloop.to_string(),
                &g.layout,
                &g.layout_name,
                &g.trial_id,
                &s.player_ids[0],
                &s.player_ids[1],
                human(s.player_is_human[0]),
                human(s.player_is_human[1]),
            ];
            let cells: Vec<_> = cells.iter().map(|c| report::safe_cell(c)).collect();
            w.write_record(cells.iter().map(|c| c.as_bytes()))
                .map_err(failed)?;
        }
    }
    let bytes = w.into_inner().map_err(|e| Error::Syntax {
        what: "human-trials CSV".into(),
        message: e.to_string(),
    })?;
    String::from_utf8(bytes).map_err(|e| Error::Syntax {
        what: "human-trials CSV".into(),
        message: e.to_string(),
    })
}

/// A layout's `layout` cell: its grid rows (player start digits included) as a Python list.
pub fn layout_cell(layout: &Layout) -> String {
    let rows: Vec<Value> = layout
        .grid_string()
        .lines()
        .map(|r| Value::String(r.to_string()))
        .collect();
    let mut out = String::new();
    python_style(&Value::Array(rows), '\'', &mut out);
    out
}

/// A `joint_action` cell's value as the demo wrote it: `[dx, dy]` moves and `"INTERACT"`.
pub fn joint_action_value(joint: &[Action]) -> Value {
    let mut v = joint_action_to_json(joint);
    if let Value::Array(xs) = &mut v {
        for x in xs.iter_mut().filter(|x| x.is_string()) {
            *x = Value::from("INTERACT");
        }
    }
    v
}

/// A number as Python's `repr(float)` spells the usual cases (`0.0`, `20.0`, `0.15`, `inf`).
fn py_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else if x.fract() == 0.0 && x.abs() < 1e16 {
        format!("{x:.1}")
    } else {
        format!("{x}")
    }
}

/// `v` with Python's separators (`", "`, `": "`); strings in `quote`. With `'"'` this is the JSON
/// `json.dumps` writes; with `'\''` it is the Python literal `str()` writes (`None`, `True`).
fn python_style(v: &Value, quote: char, out: &mut String) {
    let python = quote == '\'';
    match v {
        Value::Null => out.push_str(if python { "None" } else { "null" }),
        Value::Bool(b) => out.push_str(match (python, b) {
            (true, true) => "True",
            (true, false) => "False",
            (false, true) => "true",
            (false, false) => "false",
        }),
        Value::Number(n) => out.push_str(&n.to_string()),
        Value::String(s) if python => {
            out.push('\'');
            for c in s.chars() {
                if c == '\'' || c == '\\' {
                    out.push('\\');
                }
                out.push(c);
            }
            out.push('\'');
        }
        Value::String(s) => out.push_str(&Value::String(s.clone()).to_string()),
        Value::Array(xs) => {
            out.push('[');
            for (i, x) in xs.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                python_style(x, quote, out);
            }
            out.push(']');
        }
        Value::Object(m) => {
            out.push('{');
            for (i, (k, x)) in m.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                python_style(&Value::String(k.clone()), quote, out);
                out.push_str(": ");
                python_style(x, quote, out);
            }
            out.push('}');
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn formula_text_is_escaped_numbers_stay_and_the_file_round_trips() {
        use super::super::{read::human_trials_from_csv, HumanGame, HumanStep};
        let payload = r#"=HYPERLINK("https://evil.example/?x="&A1,"click")"#;
        let game = HumanGame {
            trial_id: "-7x".into(),
            layout_name: "@cramped".into(),
            layout: "['X']".into(),
            steps: vec![HumanStep {
                row: 2,
                state: serde_json::json!({"a": 1}),
                joint_action: serde_json::json!([[0, -1], "INTERACT"]),
                reward: -1.0,
                time_left: 1.5,
                score: 0.0,
                time_elapsed: 0.0,
                cur_gameloop: -1,
                player_ids: [payload.into(), "-1".into()],
                player_is_human: [true, false],
            }],
        };
        let text = human_trials_to_csv(std::slice::from_ref(&game)).unwrap();
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let row = r.records().next().unwrap().unwrap();
        let at = |name: &str| &row[COLUMNS.iter().position(|c| *c == name).unwrap()];
        assert_eq!(at("player_0_id"), format!("'{payload}"));
        assert_eq!(at("trial_id"), "'-7x");
        assert_eq!(at("layout_name"), "'@cramped");
        assert_eq!(at("player_1_id"), "-1", "a number stays a number");
        assert_eq!(at("reward"), "-1.0");
        assert_eq!(at("cur_gameloop"), "-1");
        assert_eq!(human_trials_from_csv(&text).unwrap(), vec![game]);
    }

    use super::*;
    use serde_json::json;

    #[test]
    fn cells_are_spelt_as_the_2019_files_spell_them() {
        let mut s = String::new();
        python_style(
            &json!({"players": [{"position": [6, 2], "held_object": null}], "timestep": 0}),
            '"',
            &mut s,
        );
        assert_eq!(
            s,
            r#"{"players": [{"position": [6, 2], "held_object": null}], "timestep": 0}"#
        );
        let mut a = String::new();
        python_style(&json!([[0, -1], "INTERACT"]), '\'', &mut a);
        assert_eq!(a, "[[0, -1], 'INTERACT']");
        assert_eq!(
            [0.0, 20.0, 0.15, 180.0, f64::INFINITY, -1.0].map(py_float),
            ["0.0", "20.0", "0.15", "180.0", "inf", "-1.0"]
        );
    }
}
