//! The admin page's CSV preview comes from `GET /admin/api/tables`: typed rows built on
//! `study::export`, the same safe cells as the download's tables. A free-text answer with a newline
//! is one cell, a formula is escaped, long cells are cut, and the endpoint needs the admin token and
//! takes nothing but `?rows=N`.

use crate::study_support;

use serde_json::{json, Value};
use study_support::*;

/// Plays `id` through the study and answers the survey's free-text question with `comment`.
async fn participant_says(addr: std::net::SocketAddr, id: &str, comment: &str) {
    let mut b = Browser::new(addr);
    let mut st = Student::new(3);
    arrive(&mut b, id).await;
    loop {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        match v["stage"].as_str().unwrap() {
            "survey" => {
                let answers = json!({"event": "survey-submitted",
                    "answers": {"helped": 4, "comments": comment}});
                b.ok("POST", "/study/api/advance", answers).await;
                return;
            }
            "tutorial" | "training" | "evaluation" => {
                let p = b.ok("POST", "/study/api/play", Value::Null).await;
                play_game(addr, p["token"].as_str().unwrap(), None, &mut st).await;
            }
            other => panic!("unexpected stage {other}: {v}"),
        }
    }
}

fn table<'a>(v: &'a Value, name: &str) -> &'a Value {
    v["tables"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == name)
        .unwrap_or_else(|| panic!("no {name} in {v}"))
}

/// The column `name` of a previewed table.
fn column(t: &Value, name: &str) -> Vec<String> {
    let at = t["header"]
        .as_array()
        .unwrap()
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}: {t}"));
    t["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[at].as_str().unwrap().to_string())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_csv_preview_keeps_newlines_in_their_cell_and_escapes_formulas() {
    let data = data_dir("admin-tables");
    let server = start_with(&data, 1, 10, 10).await;
    let addr = server.server.addr;
    let two_lines = "it was fun,\nbut \"the robot\" was slow";
    let formula = r#"=HYPERLINK("https://evil.example/?x="&A1,"click")"#;
    let long = "x".repeat(1000);
    participant_says(addr, "newline", two_lines).await;
    participant_says(addr, "formula", formula).await;
    participant_says(addr, "long", &long).await;

    let bearer = format!("Bearer {ADMIN}");
    let auth = [("Authorization", bearer.as_str())];
    let r = request(addr, "GET", "/admin/api/tables?rows=8", "", &auth).await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.header("cache-control"), Some("no-store"));
    let v = r.json();
    let names: Vec<_> = v["tables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["name"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        names,
        [
            "participants.csv",
            "games.csv",
            "steps.csv",
            "decisions.csv",
            "surveys.csv",
            "device_refusals.csv",
            "errors.csv"
        ]
    );
    let surveys = table(&v, "surveys.csv");
    let comments = column(surveys, "answer");
    // One cell, newline and quotes inside it; the formula as the CSV file holds it.
    assert!(comments.contains(&two_lines.to_string()), "{surveys}");
    assert!(comments.contains(&format!("'{formula}")), "{surveys}");
    assert!(!comments.iter().any(|c| c.starts_with('=')), "{surveys}");
    let cut = format!("{}…", "x".repeat(study::export::PREVIEW_CELL_CHARS));
    assert!(comments.contains(&cut), "{surveys}");
    // Every row has the header's width.
    let width = surveys["header"].as_array().unwrap().len();
    for t in v["tables"].as_array().unwrap() {
        let w = t["header"].as_array().unwrap().len();
        assert!(
            t["rows"]
                .as_array()
                .unwrap()
                .iter()
                .all(|r| r.as_array().unwrap().len() == w),
            "{t}"
        );
    }
    assert!(width >= 4, "{surveys}");
    // At most 8 rows shown of the whole count.
    let steps = table(&v, "steps.csv");
    let total = steps["total_rows"].as_u64().unwrap() as usize;
    assert!(total > 8, "{steps}");
    assert_eq!(steps["rows"].as_array().unwrap().len(), 8);

    // The preview's cells are the download's: the first rows of participants.csv in data.tar.
    let tar = request(addr, "GET", "/admin/api/data.tar", "", &auth).await;
    assert_eq!(tar.status, 200);
    let files = untar(tar.body.as_bytes());
    let csv_text = &files["study-data/tables/participants.csv"];
    let mut reader = csv::Reader::from_reader(csv_text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_string)
        .collect();
    let records: Vec<Vec<String>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect();
    let participants = table(&v, "participants.csv");
    assert_eq!(participants["header"], json!(header));
    assert_eq!(participants["rows"], json!(records));
    assert_eq!(participants["total_rows"], json!(records.len()));

    // A larger request is capped.
    let r = request(addr, "GET", "/admin/api/tables?rows=100000", "", &auth).await;
    assert_eq!(r.status, 200);
    let shown = table(&r.json(), "steps.csv")["rows"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(shown, total.min(study::export::PREVIEW_ROWS));
    server.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_csv_preview_needs_the_admin_token_and_takes_only_rows() {
    let data = data_dir("admin-tables-refused");
    let server = start_with(&data, 1, 10, 10).await;
    let addr = server.server.addr;
    let r = request(addr, "GET", "/admin/api/tables", "", &[]).await;
    assert_eq!(r.status, 401, "{}", r.body);
    assert!(!r.body.contains("tables"), "{}", r.body);
    let r = request(
        addr,
        "GET",
        "/admin/api/tables",
        "",
        &[("Authorization", "Bearer wrong-token-0123456789")],
    )
    .await;
    assert_eq!(r.status, 401);
    let bearer = format!("Bearer {ADMIN}");
    let auth = [("Authorization", bearer.as_str())];
    for bad in [
        "?rows=abc",
        "?rows=-1",
        "?path=../../etc/passwd",
        "?rows=1&file=x",
    ] {
        let r = request(addr, "GET", &format!("/admin/api/tables{bad}"), "", &auth).await;
        assert_eq!(r.status, 400, "{bad}: {}", r.body);
        assert_eq!(r.json()["error"], "bad_request", "{bad}: {}", r.body);
    }
    // No participants yet: every table, each with its header and no rows.
    let r = request(addr, "GET", "/admin/api/tables", "", &auth).await;
    assert_eq!(r.status, 200, "{}", r.body);
    for t in r.json()["tables"].as_array().unwrap() {
        assert_eq!(t["total_rows"], 0, "{t}");
        assert!(!t["header"].as_array().unwrap().is_empty(), "{t}");
    }
    server.stop().await.unwrap();
}
