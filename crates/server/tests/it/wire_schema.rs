//! The wire schema holds: a non-finite reward reaches the browser as `"inf"`, never `null` (over a
//! real websocket); `web/play.js` names every `EndReason`; and docs/protocol.md matches the message
//! types (every example parses into its type and writes back the same, every type, field, end
//! reason and error code is documented).

use crate::common;

use common::*;
use serde_json::{json, Value};
use server::protocol::{parse_client, ClientMsg, ErrorCode, ServerMsg};
use sessionlog::{EndReason, Num};
use std::collections::BTreeSet;
use std::path::Path;

fn repo_file(rel: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// JSON text as a Python literal (the layout format), for the values a state holds.
fn python_literal(v: &Value) -> String {
    match v {
        Value::Null => "None".into(),
        Value::Bool(b) => if *b { "True" } else { "False" }.into(),
        Value::Number(n) => n.to_string(),
        Value::String(s) => serde_json::to_string(s).unwrap(),
        Value::Array(a) => format!(
            "[{}]",
            a.iter().map(python_literal).collect::<Vec<_>>().join(", ")
        ),
        Value::Object(o) => format!(
            "{{{}}}",
            o.iter()
                .map(|(k, v)| format!(
                    "{}: {}",
                    serde_json::to_string(k).unwrap(),
                    python_literal(v)
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A layout whose only order pays an infinite bonus, with player 1 (index 0) holding a ready soup
/// above the serving counter, facing it: one `interact` earns `inf`.
fn infinite_reward_layout(dir: &Path) -> std::path::PathBuf {
    let grid = "XXPXX\n               O2  O\n               X  1X\n               XDXSX";
    let onions = r#"{"ingredients": ["onion", "onion", "onion"]}"#;
    let base = format!(
        "{{\"grid\": \"\"\"{grid}\"\"\", \"start_all_orders\": [{onions}], \"start_bonus_orders\": [{onions}], \"order_bonus\": float('inf')}}"
    );
    let layout = kitchen::Layout::parse("test", "infinite_bonus", &base).expect("base layout");
    let k = kitchen::Kitchen::new(layout).expect("kitchen");
    let mut start = k.state_to_json(&k.start_state());
    let pos = start["players"][0]["position"].clone();
    let item = |name: &str| json!({"name": name, "position": pos});
    start["players"][0]["orientation"] = json!([0, 1]);
    start["players"][0]["held_object"] = json!({
        "name": "soup", "position": pos,
        "_ingredients": [item("onion"), item("onion"), item("onion")],
        "cooking_tick": 20, "is_cooking": false, "is_ready": true, "is_idle": false,
        "cook_time": 20, "_cooking_tick": 20,
    });
    let text = format!(
        "{}, \"start_state\": {}}}",
        base.trim_end_matches('}'),
        python_literal(&start)
    );
    let path = dir.join("infinite_bonus.layout");
    std::fs::write(&path, text).unwrap();
    path
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_infinite_reward_reaches_the_client_as_inf_not_null() {
    let mut cfg = config("inf", 4, 60);
    let layout = infinite_reward_layout(&cfg.server.data);
    cfg.game.layout = layout.display().to_string();
    cfg.game.robots = vec!["stay".into()];
    let srv = start(cfg.clone()).await;
    let (_, mut ws, welcome) = join(srv.addr).await;
    assert_eq!(welcome["player"], 0, "{welcome}");
    start_game(&mut ws).await;
    act(&mut ws, 1, json!("interact")).await;
    let mut states = Vec::new();
    let end = loop {
        let m = next(&mut ws).await;
        match m["type"].as_str() {
            Some("state") => states.push(m),
            Some("ping") => pong(&mut ws, &m).await,
            Some("end") => break m,
            _ => {}
        }
    };
    let paid = states
        .iter()
        .find(|s| s["ack_seq"] == 1)
        .unwrap_or_else(|| panic!("no state acknowledged the interact: {states:?}"));
    assert_eq!(paid["sparse"], json!(["inf", 0]), "{paid}");
    assert_eq!(paid["score"], "inf", "{paid}");
    assert_eq!(end["score"], "inf", "{end}");
    for m in states.iter().chain([&end]) {
        assert!(
            !m["score"].is_null(),
            "a score reached the wire as null: {m}"
        );
        let typed: ServerMsg =
            serde_json::from_value(m.clone()).unwrap_or_else(|e| panic!("{e}: {m}"));
        if let ServerMsg::State(s) = typed {
            assert!(s.sparse.iter().all(|x| !x.0.is_nan()), "{m}");
        }
    }
    match serde_json::from_value::<ServerMsg>(end.clone()).unwrap() {
        ServerMsg::End(e) => assert_eq!(e.score, Num(f64::INFINITY)),
        other => panic!("not an end: {other:?}"),
    }
    srv.stop().await.unwrap();
    // The log spells it the same way and replays.
    let game = welcome["game_id"].as_str().unwrap();
    let (log, summary) = verified_log(&cfg.server.data, game);
    assert_eq!(summary.end_reason, Some(EndReason::Horizon));
    assert_eq!(log.end.unwrap().sparse_total, f64::INFINITY);
}

#[test]
fn play_js_names_every_end_reason() {
    let js = repo_file("web/play.js");
    let start = js
        .find("const END_REASONS = {")
        .expect("END_REASONS in web/play.js");
    let block = &js[start..start + js[start..].find("};").expect("END_REASONS ends")];
    for r in EndReason::ALL {
        assert!(
            block.contains(&format!("\n  {}: '", r.as_str())),
            "web/play.js END_REASONS has no entry for `{r}`"
        );
    }
}

/// The ```json blocks of a markdown text.
fn json_blocks(md: &str) -> Vec<Value> {
    md.split("```json\n")
        .skip(1)
        .map(|b| {
            let body = &b[..b.find("```").expect("closed code block")];
            serde_json::from_str(body)
                .unwrap_or_else(|e| panic!("docs example is not JSON ({e}): {body}"))
        })
        .collect()
}

/// The table rows of `section` (from its `## ` heading to the next), by their first cell.
fn table_rows<'a>(md: &'a str, section: &str) -> Vec<(&'a str, &'a str)> {
    let start = md
        .find(&format!("## {section}\n"))
        .unwrap_or_else(|| panic!("no section {section}"));
    let body = &md[start + 3..];
    let body = &body[..body.find("\n## ").unwrap_or(body.len())];
    body.lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').collect();
            let first = cells.get(1)?.trim().strip_prefix('`')?.strip_suffix('`')?;
            Some((first, l))
        })
        .collect()
}

#[test]
fn protocol_doc_matches_the_types() {
    let md = repo_file("docs/protocol.md");
    let server_rows = table_rows(&md, "Server → client");
    let client_rows = table_rows(&md, "Client → server");
    let names = |rows: &[(&str, &str)]| {
        rows.iter()
            .map(|r| r.0.to_string())
            .collect::<BTreeSet<_>>()
    };
    let set = |xs: &[&str]| xs.iter().map(|x| x.to_string()).collect::<BTreeSet<_>>();
    assert_eq!(
        names(&server_rows),
        set(&ServerMsg::TYPES),
        "server message types in the doc's table"
    );
    assert_eq!(
        names(&client_rows),
        set(&ClientMsg::TYPES),
        "client message types in the doc's table"
    );

    let examples_at = md.find("## Examples\n").expect("an Examples section");
    let split = md
        .find("### Server → client examples")
        .expect("server examples");
    let client_examples = json_blocks(&md[examples_at..split]);
    let server_examples = json_blocks(&md[split..]);
    let mut examples = BTreeSet::new();
    let tagged = client_examples
        .into_iter()
        .map(|e| (false, e))
        .chain(server_examples.into_iter().map(|e| (true, e)));
    for (from_server, ex) in tagged {
        let ty = ex["type"]
            .as_str()
            .unwrap_or_else(|| panic!("example without type: {ex}"))
            .to_string();
        let row = if from_server {
            let r = server_rows
                .iter()
                .find(|r| r.0 == ty)
                .unwrap_or_else(|| panic!("unknown server type `{ty}`"));
            let typed: ServerMsg = serde_json::from_value(ex.clone())
                .unwrap_or_else(|e| panic!("docs example of `{ty}` does not parse: {e}: {ex}"));
            let back: Value = serde_json::from_str(&typed.to_frame()).unwrap();
            assert_eq!(
                back, ex,
                "docs example of `{ty}` does not write back the same"
            );
            r.1
        } else {
            let r = client_rows
                .iter()
                .find(|r| r.0 == ty)
                .unwrap_or_else(|| panic!("unknown client type `{ty}`"));
            parse_client(&ex.to_string(), 4096)
                .unwrap_or_else(|e| panic!("docs example of `{ty}` is refused: {e:?}"));
            r.1
        };
        for field in ex.as_object().unwrap().keys() {
            if field != "type" && field != "v" {
                assert!(
                    row.contains(&format!("`{field}`")),
                    "`{ty}` table row does not list field `{field}`"
                );
            }
        }
        examples.insert((from_server, ty));
    }
    let all: BTreeSet<(bool, String)> = ServerMsg::TYPES
        .iter()
        .map(|t| (true, t.to_string()))
        .chain(ClientMsg::TYPES.iter().map(|t| (false, t.to_string())))
        .collect();
    assert_eq!(
        examples, all,
        "every message type has an example in docs/protocol.md"
    );

    let end_row = server_rows.iter().find(|r| r.0 == "end").unwrap().1;
    for r in EndReason::ALL {
        assert!(
            end_row.contains(&format!("`{r}`")),
            "the `end` row does not list reason `{r}`"
        );
    }
    let codes = &md[md.find("Error codes:").expect("an error code list")..];
    let codes = &codes[..codes.find("\n\n").unwrap_or(codes.len())];
    for c in ErrorCode::ALL {
        assert!(
            codes.contains(&format!("`{c}`")),
            "error code `{c}` is not documented"
        );
    }
}

#[test]
fn the_state_frame_is_the_typed_state_message() {
    let msg = server::protocol::StateMsg {
        v: server::protocol::V,
        tick: 3,
        server_time: Num(1.5),
        state: json!({"players": []}),
        score: Num(f64::NEG_INFINITY),
        steps_left: 2,
        sparse: vec![Num(f64::NAN), Num(20.0)],
        events: vec![("soup_delivery".into(), 1)],
        ack_seq: None,
    };
    let text = server::protocol::state_frame(&msg);
    assert_eq!(text, ServerMsg::State(msg).to_frame());
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        (&v["score"], &v["sparse"]),
        (&json!("-inf"), &json!(["nan", 20]))
    );
}
