//! `coach loadtest` through the built binary against a `coach serve` child whose per-address limits
//! are tight: from one address the players meet the limits (429s), spread over loopback source
//! addresses (`--sources`, on by default against loopback) they play with no error.

use crate::common;

use common::{free_port, healthy, ok, scratch, Server};
use serde_json::Value;
use std::process::{Command, Stdio};

/// Starts `coach serve --game-only` with per-address limits a dozen players from one address pass.
fn tight_server(name: &str) -> (Server, String) {
    let dir = scratch("loadtest", name);
    let config = dir.join("server.toml");
    std::fs::write(
        &config,
        "[game]\nlayout = \"cramped_room\"\nhorizon = 20\ntick_ms = 50\nseed = 1\n\n\
         [net]\nmax_connections_per_ip = 8\nrequests_per_ip_per_s = 2\nrequest_burst = 8\n",
    )
    .unwrap();
    let addr = format!("127.0.0.1:{}", free_port());
    let child = Command::new(env!("CARGO_BIN_EXE_coach"))
        .args(["serve", "--game-only", "--config"])
        .arg(&config)
        .arg("--data")
        .arg(dir.join("data"))
        .args(["--addr", &addr])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("coach serve starts");
    let mut server = Server(child);
    healthy(&addr, &mut server.0);
    (server, addr)
}

/// One `coach loadtest` run of 12 games for 3 s, with `extra` options; its report.
fn load(addr: &str, extra: &[&str]) -> Value {
    let mut args = vec![
        "loadtest",
        "--addr",
        addr,
        "--games",
        "12",
        "--seconds",
        "3",
        "--ramp-ms",
        "200",
    ];
    args.extend_from_slice(extra);
    let out = ok(&args);
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"))
}

#[test]
fn players_from_many_loopback_addresses_pass_limits_one_address_meets() {
    // The default against loopback: 64 source addresses, so 12 games use 12 of them.
    let (server, addr) = tight_server("many");
    let spread = load(&addr, &[]);
    drop(server);
    assert_eq!(spread["sources"], 64, "{spread}");
    assert_eq!(spread["errors"], 0, "{spread}");
    assert!(
        spread["games_completed"].as_u64() >= Some(12),
        "every player finished a 1 s game: {spread}"
    );

    // The same players from one address: the server's limits refuse most of them.
    let (server, addr) = tight_server("one");
    let one = load(&addr, &["--sources", "0"]);
    drop(server);
    assert_eq!(one["sources"], 0, "{one}");
    assert!(one["errors"].as_u64() > Some(0), "{one}");
    assert!(
        one["first_error"]
            .as_str()
            .is_some_and(|e| e.contains("429")),
        "{one}"
    );
}

#[test]
fn sources_against_a_server_off_loopback_are_refused_before_any_traffic() {
    let out = common::coach(&[
        "loadtest",
        "--addr",
        "[::1]:9",
        "--sources",
        "4",
        "--games",
        "1",
    ]);
    assert!(!out.status.success());
    let e = common::stderr(&out);
    assert!(e.contains("--sources 4") && e.contains("[::1]:9"), "{e}");
}
