//! `coach loadtest` through the built binary against a `coach serve` child whose per-address limits
//! are tight: from one address the players meet the limits (429s), spread over loopback source
//! addresses (`--sources`, on by default against loopback) they play with no error.

use crate::common;

use common::{ok, scratch, Server};
use loadkit::figures::{ModeOutcome, Report};
use serde_json::Value;

/// Starts `coach serve --game-only` with per-address limits a dozen players from one address pass.
fn tight_server(name: &str) -> (Server, String) {
    server_with(
        name,
        "max_connections_per_ip = 8\nrequests_per_ip_per_s = 2\nrequest_burst = 8\n",
    )
}

/// Starts `coach serve --game-only` for 1 s games with `net` as its `[net]` table.
fn server_with(name: &str, net: &str) -> (Server, String) {
    let dir = scratch("loadtest", name);
    let config = dir.join("server.toml");
    std::fs::write(
        &config,
        format!(
            "[game]\nlayout = \"cramped_room\"\nhorizon = 20\ntick_ms = 50\nseed = 1\n\n[net]\n{net}"
        ),
    )
    .unwrap();
    common::serve_game_only(&config, &dir.join("data"))
}

/// One `coach loadtest` run of 12 games for 3 s, with `extra` options; its report, as printed.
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

/// The printed report read back into `loadkit::figures::Report`: nothing lost (the type written
/// again is the JSON that was printed), the same with and without the abuse block.
fn typed(printed: &Value) -> Report {
    let report: Report = serde_json::from_value(printed.clone())
        .unwrap_or_else(|e| panic!("the report does not read as the type: {e}: {printed}"));
    assert_eq!(
        &serde_json::to_value(&report).unwrap(),
        printed,
        "the type drops or changes a field"
    );
    report
}

#[test]
fn the_printed_report_parses_into_the_report_type_with_and_without_abuse() {
    // Limits loose enough that the measuring reads and the abuse from 127.0.0.1 are not refused.
    let (server, addr) = server_with(
        "typed",
        "max_connections_per_ip = 1000\nrequests_per_ip_per_s = 1000\nrequest_burst = 1000\n",
    );
    let pid = server.0.id().to_string();
    let plain = load(&addr, &["--pid", &pid]);
    let report = typed(&plain);
    assert_eq!(report.errors, 0, "{plain}");
    assert_eq!(report.games, 12);
    assert!(report.abused.is_none(), "{plain}");
    assert!(report.tick_lateness_ms.ticks > 0, "{plain}");
    assert!(
        report.tick_lateness_ms.p50 <= report.tick_lateness_ms.p99
            && report.tick_lateness_ms.p99 <= report.tick_lateness_ms.p999
            && report.tick_lateness_ms.p999 <= report.tick_lateness_ms.max,
        "{plain}"
    );
    let cpu = report
        .server_cpu
        .expect("--pid gives the server's CPU time");
    // The server stepped 12 games and served their sockets: it used some CPU, and (two cores)
    // at most twice the wall time.
    assert!(cpu.user_s + cpu.system_s > 0.0, "{plain}");
    assert!(
        cpu.user_s + cpu.system_s <= 2.0 * cpu.wall_s + 0.05,
        "{plain}"
    );

    // Abuse modes and a participant (a game-only server has no study: it cannot play).
    let abused = load(
        &addr,
        &["--sessions", "3", "--fuzzers", "1", "--participant"],
    );
    drop(server);
    let report = typed(&abused);
    assert!(
        report.server_cpu.is_none(),
        "no --pid, no CPU figure: {abused}"
    );
    let a = report.abused.expect("the abuse block");
    assert!(
        matches!(a.abuse.sessions, Some(ModeOutcome::Done(ref o)) if o.tried == 3),
        "{abused}"
    );
    assert!(
        a.abuse.fuzzers.is_some() && a.abuse.idle.is_none(),
        "{abused}"
    );
    assert!(a.abuse.healthz.is_some_and(|h| h.ok > 0), "{abused}");
    let p = a.participant.expect("asked for a participant");
    assert!(!p.plays && p.why.is_some(), "{abused}");
    assert!(a.open_fds.before.is_some(), "{abused}");
}
