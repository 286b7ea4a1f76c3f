//! A full disk leaves no debris: a refused game leaves no empty log, a failed save no temp file, and
//! participants are never shown the server's paths.
//!
//! The disk is "filled" with `RLIMIT_FSIZE = 0` for this process (its own test binary, so no other
//! test shares the limit): every write to a regular file then fails with `EFBIG`, as on a full disk.

#![cfg(unix)]

#[path = "it/study_support/mod.rs"]
mod study_support;

use loadkit::client;
use rustix::process::{getrlimit, setrlimit, Resource, Rlimit};
use serde_json::Value;
use std::path::Path;
use study_support::*;

fn set_file_size_limit(limit: Option<u64>) {
    let hard = getrlimit(Resource::Fsize).maximum;
    setrlimit(
        Resource::Fsize,
        Rlimit {
            current: limit.or(hard),
            maximum: hard,
        },
    )
    .expect("setrlimit(RLIMIT_FSIZE)");
}

/// Every file under `dir` with its size.
fn files(dir: &Path) -> Vec<(String, u64)> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.push((rel, e.metadata().unwrap().len()));
            }
        }
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_disk_leaves_no_debris_and_shows_no_paths() {
    // At the limit the kernel sends SIGXFSZ, which would kill the test; with a handler installed
    // the write fails with EFBIG instead, which is what a full disk looks like to the server.
    let _xfsz = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::from_raw(25)).unwrap();
    let data = data_dir("full-disk");
    let mut cfg = server_config(&data);
    cfg.server.plain_games_in_study = true;
    let study = study::StudyConfig::parse("t.toml", &study_toml(2, 40, 40)).unwrap();
    let server = server::study_web::start_study(cfg, study).await.unwrap();
    let addr = server.server.addr;
    let mut alice = Browser::new(addr);
    arrive(&mut alice, "alice").await;
    let plain = client::new_session(addr, None).await.unwrap();
    let before = files(&data);

    set_file_size_limit(Some(0));
    // A plain game cannot write its log header: refused, and no file is left.
    let mut ws = client::connect(addr, &plain).await.unwrap();
    let m = client::recv(&mut ws).await.unwrap().unwrap();
    assert_eq!(m["type"], "error", "{m}");
    assert_eq!(m["code"], "server_error", "{m}");
    // A study game: the same, and the participant's message names no path.
    let r = alice.call("POST", "/study/api/play", Value::Null).await;
    assert_eq!(r.status, 503, "{}", r.body);
    // A newcomer whose first record cannot be saved.
    let mut bob = Browser::new(addr);
    let r2 = bob
        .call(
            "POST",
            "/study/api/enter",
            serde_json::json!({"participant": "bob"}),
        )
        .await;
    set_file_size_limit(None);

    assert_eq!(r2.status, 500, "{}", r2.body);
    let root = data.canonicalize().unwrap().display().to_string();
    for body in [&r.body, &r2.body] {
        let msg = serde_json::from_str::<Value>(body).unwrap()["message"]
            .as_str()
            .unwrap()
            .to_string();
        assert!(
            !msg.contains(&root) && !msg.contains(".tmp") && !msg.contains("participants/"),
            "a server path shown to a participant: {msg}"
        );
    }
    let after = files(&data);
    for (name, size) in &after {
        assert!(!name.contains(".tmp"), "a temp file left behind: {name}");
        assert!(
            !(name.ends_with(".jsonl") && *size == 0),
            "an empty log left behind: {name}"
        );
    }
    let new: Vec<_> = after.iter().filter(|f| !before.contains(f)).collect();
    assert!(new.is_empty(), "files written on a full disk: {new:?}");

    // With room again, the study goes on.
    let p = alice.call("POST", "/study/api/play", Value::Null).await;
    assert_eq!(p.status, 200, "{}", p.body);
    server.stop().await.unwrap();
}
