//! Data survives bad files: a corrupt participant record does not block the admin's overview or the
//! data download, and what a participant is shown never holds a server path.

use crate::study_support;

use serde_json::Value;
use study_support::*;

/// Two participants arrive; the server stops; `bob`'s record is cut in half; the server restarts.
async fn study_with_a_corrupt_record(name: &str) -> (StudyServer, std::path::PathBuf) {
    let data = data_dir(name);
    let server = start(&data).await;
    for id in ["alice", "bob"] {
        let mut b = Browser::new(server.server.addr);
        arrive(&mut b, id).await;
    }
    server.stop().await.unwrap();
    let record = data.join("participants/bob/study.json");
    let text = std::fs::read_to_string(&record).unwrap();
    std::fs::write(&record, &text[..text.len() / 2]).unwrap();
    (start(&data).await, data)
}

use server::study_web::StudyServer;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_corrupt_record_is_listed_and_the_rest_is_served() {
    let (server, _data) = study_with_a_corrupt_record("corrupt").await;
    let addr = server.server.addr;
    let bearer = format!("Bearer {ADMIN}");
    let auth = [("Authorization", bearer.as_str())];

    let o = request(addr, "GET", "/admin/api/overview", "", &auth).await;
    assert_eq!(o.status, 200, "{}", o.body);
    let o = o.json();
    let ids: Vec<&str> = o["participants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["participant"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["alice"], "{o}");
    let errors = o["errors"].as_array().expect("an errors list");
    assert_eq!(errors.len(), 1, "{o}");
    assert_eq!(errors[0]["participant"], "bob");
    assert!(errors[0]["file"].as_str().unwrap().ends_with("study.json"));
    assert!(!errors[0]["reason"].as_str().unwrap().is_empty());

    let tar = request(addr, "GET", "/admin/api/data.tar", "", &auth).await;
    assert_eq!(tar.status, 200, "{}", tar.body);
    for name in [
        "study-data/participants/alice/study.json",
        "study-data/participants/bob/study.json",
        "study-data/tables/participants.csv",
        "study-data/tables/errors.csv",
    ] {
        assert!(tar.body.contains(name), "{name} missing from the archive");
    }
    let errors_csv = tar
        .body
        .split("participant,file,reason\n")
        .nth(1)
        .expect("errors.csv with its header");
    assert!(errors_csv.starts_with("bob,"), "{errors_csv:.200}");

    // The participant with the broken record is told something went wrong, without a server path.
    let mut b = Browser::new(addr);
    let r = b
        .call(
            "POST",
            "/study/api/enter",
            serde_json::json!({"participant": "bob"}),
        )
        .await;
    assert_eq!(r.status, 500, "{}", r.body);
    let msg = r.json()["message"].as_str().unwrap_or("").to_string();
    assert!(
        !msg.contains('/'),
        "a server path shown to a participant: {msg}"
    );
    assert!(!msg.is_empty());
    // Everyone else carries on.
    let mut a = Browser::new(addr);
    let r = a
        .call(
            "POST",
            "/study/api/enter",
            serde_json::json!({"participant": "carol"}),
        )
        .await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["stage"], Value::from("landing"));
    server.stop().await.unwrap();
}
