//! Issue 22's study-side probes as tests, each one an attacker's exact requests on loopback (the
//! attacker's own connections come from 127.0.0.2): unstarted games cannot hold every place, the
//! device-refusal flood stops at its caps, a formula in a survey answer is escaped in data.tar's
//! CSV, a page on another port cannot make the admin's browser change anything, a participant's
//! own secret is no resume link (session fixation), a finished id tells strangers only that it has
//! finished, and the waiting room's joins and leaves are limited per participant.

use crate::study_support;

use serde_json::{json, Value};
use std::net::{IpAddr, SocketAddr};
use std::time::Duration;
use study_support::*;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

const ATTACKER: &str = "127.0.0.2";

/// One raw HTTP/1.1 request from source address `from` (its headers as given: no defaults).
async fn raw_from(from: &str, addr: SocketAddr, head: &str, body: &str) -> Reply {
    let sock = tokio::net::TcpSocket::new_v4().unwrap();
    sock.bind(SocketAddr::new(from.parse::<IpAddr>().unwrap(), 0))
        .unwrap();
    let mut stream = sock.connect(addr).await.expect("connect");
    let req = format!(
        "{head}\r\nHost: {addr}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(req.as_bytes()).await.unwrap();
    let mut raw = Vec::new();
    tokio::time::timeout(LIMIT, stream.read_to_end(&mut raw))
        .await
        .expect("answer in time")
        .expect("read");
    let text = String::from_utf8_lossy(&raw).to_string();
    let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let mut lines = head.lines();
    let status = lines
        .next()
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|s| s.parse().ok())
        .expect("status");
    let headers = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    Reply {
        status,
        headers,
        body: body.to_string(),
    }
}

/// A study server on `data` with `toml`, `max_games` places and a start timeout of `start_ms`.
async fn start_custom(
    data: &std::path::Path,
    toml: &str,
    max_games: usize,
    start_ms: u64,
) -> server::study_web::StudyServer {
    let study = study::StudyConfig::parse("t.toml", toml).expect("test study parses");
    let mut c = server_config(data);
    c.server.max_games = max_games;
    c.net.start_timeout_ms = start_ms;
    server::study_web::start_study(c, study).await.unwrap()
}

fn record(data: &std::path::Path, id: &str) -> Value {
    let text = std::fs::read_to_string(data.join(format!("participants/{id}/study.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Four ids that ask for games and never open them cannot keep a fifth out at `max_games = 4`;
/// each unstarted game uses an attempt (so the counter stops at `max_attempts`) and leaves no log.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unstarted_games_cannot_hold_every_place() {
    let data = data_dir("unstarted");
    let server = start_custom(&data, &study_toml(1, 10, 10), 4, 1000).await;
    let addr = server.server.addr;
    let mut hogs = Vec::new();
    let mut first = Vec::new();
    for i in 0..4 {
        let mut b = Browser::new(addr);
        arrive(&mut b, &format!("hog{i}")).await;
        let t = b.ok("POST", "/study/api/play", Value::Null).await;
        // Asking again while the ticket is out: the same game, never a second place.
        let again = b.ok("POST", "/study/api/play", Value::Null).await;
        assert_eq!(again["game_id"], t["game_id"]);
        first.push(t["game_id"].as_str().unwrap().to_string());
        hogs.push(b);
    }
    assert_eq!(
        server.server.app.registry.active_games(),
        4,
        "every place is held"
    );
    // Past a quarter of the start timeout, an unopened ticket gives way to a participant who plays.
    tokio::time::sleep(Duration::from_millis(400)).await;
    let mut fifth = Browser::new(addr);
    arrive(&mut fifth, "fifth").await;
    let t = fifth.call("POST", "/study/api/play", Value::Null).await;
    assert_eq!(t.status, 200, "the fifth gets a game: {}", t.body);
    let mut st = Student::new(3);
    let played = play_game(addr, t.json()["token"].as_str().unwrap(), None, &mut st).await;
    assert_eq!(played.reason, "horizon");

    // One hog keeps asking: every unstarted game uses an attempt, so after max_attempts (2) the
    // practice game is skipped and flagged, not offered a 21st time.
    let hog = &mut hogs[0];
    let mut attempts = Vec::new();
    for _ in 0..40 {
        let v = hog.ok("GET", "/study/api/state", Value::Null).await;
        if v["stage"] != "tutorial" {
            break;
        }
        attempts.push(v["game"]["attempt"].as_u64().unwrap());
        hog.ok("POST", "/study/api/play", Value::Null).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
    assert!(attempts.iter().all(|&a| a <= 2), "attempts {attempts:?}");
    let r = record(&data, "hog0");
    let tutorial: Vec<&Value> = r["games"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|g| {
            g["slot"]["kind"] == "tutorial" || g["log"].as_str().unwrap().starts_with("tutorial")
        })
        .collect();
    assert_eq!(tutorial.len(), 2, "{r}");
    for g in &tutorial {
        let reason = g["outcome"]["reason"].as_str().unwrap_or("");
        assert!(reason.starts_with("not_started: "), "{g}");
    }
    assert_ne!(r["stage"]["stage"], "tutorial", "{r}");
    // The empty logs are not kept: neither the participant's names nor the server's files.
    for i in 0..4 {
        let dir = data.join(format!("participants/hog{i}"));
        let logs: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".jsonl"))
            .map(|e| e.file_name())
            .collect();
        assert!(logs.is_empty(), "hog{i}: {logs:?}");
    }
    for g in &first {
        assert!(!data.join(format!("games/{g}.jsonl")).exists(), "{g}");
    }
    server.stop().await.unwrap();
}

fn refusal(participant: &str, ua_len: usize, reasons: usize) -> String {
    json!({
        "participant": participant,
        "reasons": vec!["r".repeat(32); reasons],
        "width": 390, "height": 844,
        "user_agent": "u".repeat(ua_len),
    })
    .to_string()
}

/// The issue's flood: the largest refusals a client may send, as fast as it can. The file grows by
/// at most its per-address cap; bad ids and long fields are refused; another address still counts.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_device_refusal_flood_stops_at_its_caps() {
    let data = data_dir("refusals");
    let server = start(&data).await;
    let addr = server.server.addr;
    let post = |from: &'static str, body: String| async move {
        raw_from(
            from,
            addr,
            "POST /study/api/device-refusal HTTP/1.1\r\nContent-Type: application/json",
            &body,
        )
        .await
    };
    for (bad, why) in [
        (refusal("../../etc", 10, 1), "participant"),
        (refusal(&"p".repeat(300), 10, 1), "participant"),
        (refusal("p1", 401, 1), "user_agent"),
        (refusal("p1", 10, 9), "reasons"),
    ] {
        let r = post(ATTACKER, bad).await;
        assert_eq!(r.status, 400, "{why}: {}", r.body);
        assert!(r.body.contains(why), "{why}: {}", r.body);
    }
    let file = data.join(study::refusals::REFUSALS_FILE);
    let (mut ok, mut full) = (0, 0);
    for _ in 0..200 {
        match post(ATTACKER, refusal("p1", 400, 8)).await.status {
            204 => ok += 1,
            429 => full += 1,
            s => panic!("status {s}"),
        }
    }
    let size = std::fs::metadata(&file).unwrap().len();
    println!("refusal flood: 200 posts, {ok} written, {full} refused, file {size} bytes");
    assert!(full > 0 && ok > 0, "{ok} written, {full} refused");
    assert!(size <= study::refusals::MAX_PER_ADDRESS, "{size} bytes");
    let lines = std::fs::read_to_string(&file).unwrap();
    assert!(lines.lines().all(|l| l.len() <= study::refusals::MAX_LINE));
    // Another address has its own share.
    let r = post("127.0.0.1", refusal("p2", 10, 1)).await;
    assert_eq!(r.status, 204, "{}", r.body);
    server.stop().await.unwrap();
}

fn with_links(toml: &str, links: &str) -> String {
    toml.replace("[admin]", &format!("[links]\n{links}\n\n[admin]"))
}

const SECRET: &str = "the-study-secret-0123456789";

/// A finished participant whose survey comment is the issue's formula: the CSV in data.tar
/// escapes it and the record keeps it; with unsigned links (and per-participant codes) another
/// browser entering with the id learns only that it has finished, not the code.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_finished_id_shows_strangers_no_code_and_the_export_escapes_formulas() {
    let payload = r#"=HYPERLINK("https://evil.example/?x="&A1,"click")"#;
    let data = data_dir("finished");
    let toml = with_links(
        &study_toml(1, 10, 10),
        &format!("secret = \"{SECRET}\"\nper_participant_codes = true"),
    );
    let server = start_custom(&data, &toml, 64, 60_000).await;
    let addr = server.server.addr;
    let mut b = Browser::new(addr);
    let mut st = Student::new(4);
    arrive(&mut b, "fin").await;
    let last = loop {
        let v = b.ok("GET", "/study/api/state", Value::Null).await;
        match v["stage"].as_str().unwrap() {
            "survey" => {
                let answers = json!({"event": "survey-submitted",
                    "answers": {"helped": 5, "comments": payload}});
                break b.ok("POST", "/study/api/advance", answers).await;
            }
            _ => {
                let p = b.ok("POST", "/study/api/play", Value::Null).await;
                play_game(addr, p["token"].as_str().unwrap(), None, &mut st).await;
            }
        }
    };
    let code = study::links::completion_code("TEST-CODE", SECRET, "fin");
    assert_eq!(last["completion"]["code"], code.as_str(), "{last}");
    // The participant's own browser, entering again: the code.
    let again = b
        .ok("POST", "/study/api/enter", json!({"participant": "fin"}))
        .await;
    assert_eq!(again["completion"]["code"], code.as_str());
    // Anyone else with the id: finished, and nothing more.
    let r = Browser::new(addr)
        .call("POST", "/study/api/enter", json!({"participant": "fin"}))
        .await;
    assert_eq!(r.status, 200, "{}", r.body);
    let v = r.json();
    assert_eq!(v["stage"], "complete", "{v}");
    assert_eq!(v["completion"]["code"], "", "{v}");
    assert!(!r.body.contains(&code), "{}", r.body);
    assert_eq!(v["played"], json!([]), "no scores: {v}");
    assert!(r.header("set-cookie").is_none());

    // data.tar: the CSV escapes the formula, the record keeps it.
    let bearer = format!("Bearer {ADMIN}");
    let tar = request(
        addr,
        "GET",
        "/admin/api/data.tar",
        "",
        &[("Authorization", &bearer)],
    )
    .await;
    assert_eq!(tar.status, 200);
    server.stop().await.unwrap();
    let files = untar(tar.body.as_bytes());
    let surveys = &files["study-data/tables/surveys.csv"];
    let cells: Vec<String> = csv::Reader::from_reader(surveys.as_bytes())
        .records()
        .map(|r| r.unwrap()[3].to_string())
        .collect();
    assert!(cells.contains(&format!("'{payload}")), "{surveys}");
    assert!(!cells.iter().any(|c| c.starts_with('=')), "{surveys}");
    let rec: Value =
        serde_json::from_str(&files["study-data/participants/fin/study.json"]).unwrap();
    assert_eq!(rec["survey"]["answers"]["comments"], payload);
}

/// The admin's browser holds the admin cookie; a page on another port of the same host makes it
/// post a `text/plain` form to release a participant. Refused, and nothing changes; the admin page
/// itself (same origin, JSON) still can.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn admin_writes_from_another_origin_are_refused() {
    let data = data_dir("csrf");
    let server = start(&data).await;
    let addr = server.server.addr;
    let mut victim = Browser::new(addr);
    arrive(&mut victim, "victim").await;
    let login = request(
        addr,
        "POST",
        "/admin/api/login",
        &json!({"token": ADMIN}).to_string(),
        &[],
    )
    .await;
    assert_eq!(login.status, 200);
    let admin = login
        .header("set-cookie")
        .unwrap()
        .split(';')
        .next()
        .unwrap()
        .to_string();
    let evil_origin = format!("Origin: http://127.0.0.1:{}", addr.port() + 1);
    let release = "POST /admin/api/participants/victim/release HTTP/1.1";
    for (headers, what) in [
        (format!("{release}\r\nCookie: {admin}\r\nContent-Type: text/plain\r\n{evil_origin}"), "text/plain form from another port"),
        (format!("{release}\r\nCookie: {admin}\r\nContent-Type: application/json\r\n{evil_origin}"), "JSON from another port"),
        (format!("{release}\r\nCookie: {admin}\r\nContent-Type: text/plain\r\nOrigin: http://{addr}"), "text/plain from the same origin"),
        (format!("{release}\r\nCookie: {admin}\r\nContent-Type: application/json\r\nSec-Fetch-Site: same-site"), "same-site fetch"),
        (format!("{release}\r\nCookie: {admin}\r\nContent-Type: application/json"), "no origin at all, with the cookie"),
    ] {
        let r = raw_from(ATTACKER, addr, &headers, "x=1").await;
        assert_eq!(r.status, 403, "{what}: {}", r.body);
        assert_eq!(r.json()["error"], "cross_origin", "{what}");
    }
    // Nothing was released: the victim's browser still holds the id, a stranger cannot take it.
    victim.ok("GET", "/study/api/state", Value::Null).await;
    let r = Browser::new(addr)
        .call("POST", "/study/api/enter", json!({"participant": "victim"}))
        .await;
    assert_eq!(r.status, 409, "{}", r.body);
    // The admin page: same origin, JSON.
    let ok = format!(
        "{release}\r\nCookie: {admin}\r\nContent-Type: application/json\r\nOrigin: http://{addr}"
    );
    let r = raw_from("127.0.0.1", addr, &ok, "{}").await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["released"], true);
    server.stop().await.unwrap();
}

/// The issue's fixation: Mallory sends a victim `/study/resume?p=mallory&k=<her own secret>`.
/// Refused (only the researcher's links resume), and the victim's own id stays theirs. The
/// researcher's link is good once; a browser holding another session is asked first.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_the_researchers_resume_links_move_a_session() {
    let data = data_dir("fixation");
    let server = start(&data).await;
    let addr = server.server.addr;
    let mut mallory = Browser::new(addr);
    arrive(&mut mallory, "mallory").await;
    let k = mallory.cookie.clone().unwrap();
    let k = k.rsplit('.').next().unwrap().to_string();
    let mut victim = Browser::new(addr);
    for link in [
        format!("/study/resume?p=mallory&k={k}"),
        format!("/study/resume?p=mallory&r={k}"),
    ] {
        let r = victim.call("GET", &link, Value::Null).await;
        assert_eq!(r.status, 403, "{link}: {}", r.body);
        assert_eq!(r.json()["error"], "bad_resume");
        assert!(r.header("set-cookie").is_none(), "{link}");
        assert!(victim.cookie.is_none());
    }
    // The victim's own id is still free to them.
    arrive(&mut victim, "victim").await;
    let v = victim.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["participant"], "victim");

    // The researcher makes a resume link for the victim, who opens it on a new device.
    let bearer = format!("Bearer {ADMIN}");
    let made = request(
        addr,
        "POST",
        "/admin/api/participants/victim/resume-link",
        "{}",
        &[("Authorization", &bearer)],
    )
    .await;
    assert_eq!(made.status, 200, "{}", made.body);
    let link = made.json()["resume_link"].as_str().unwrap().to_string();
    assert!(!link.contains(
        victim
            .cookie
            .as_deref()
            .unwrap()
            .rsplit('.')
            .next()
            .unwrap()
    ));
    // Opened in Mallory's browser: asked first, nothing switched, the link not used up.
    let r = mallory.call("GET", &link, Value::Null).await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert!(
        r.body.contains("Switch participant?") && r.body.contains("mallory"),
        "{}",
        r.body
    );
    assert!(r.header("set-cookie").is_none());
    // A cross-origin post of the confirmation is refused.
    let (p, token) = link.split_once("p=").unwrap().1.split_once("&r=").unwrap();
    let form = format!("p={p}&r={token}");
    let post = |origin: String| {
        format!("POST /study/resume HTTP/1.1\r\nContent-Type: application/x-www-form-urlencoded\r\n{origin}")
    };
    let r = raw_from(
        ATTACKER,
        addr,
        &post(format!("Origin: http://127.0.0.1:{}", addr.port() + 1)),
        &form,
    )
    .await;
    assert_eq!(r.status, 403, "{}", r.body);
    // The new device (no session): switched, and the old browser loses the id.
    let mut phone = Browser::new(addr);
    let r = phone.call("GET", &link, Value::Null).await;
    assert_eq!(r.status, 303, "{}", r.body);
    assert_eq!(
        phone.ok("GET", "/study/api/state", Value::Null).await["participant"],
        "victim"
    );
    let r = victim.call("GET", "/study/api/state", Value::Null).await;
    assert_eq!(
        r.status, 401,
        "the old browser's session is gone: {}",
        r.body
    );
    // Good for one use.
    let r = Browser::new(addr).call("GET", &link, Value::Null).await;
    assert_eq!(r.status, 403, "{}", r.body);
    // The confirmation form, from the study's own page, switches Mallory's browser to a new link.
    let made = request(
        addr,
        "POST",
        "/admin/api/participants/victim/resume-link",
        "{}",
        &[("Authorization", &bearer)],
    )
    .await;
    let link = made.json()["resume_link"].as_str().unwrap().to_string();
    let (p, token) = link.split_once("p=").unwrap().1.split_once("&r=").unwrap();
    let cookie = mallory.cookie.clone().unwrap();
    let head = format!(
        "{}\r\nCookie: {cookie}",
        post(format!("Origin: http://{addr}"))
    );
    let r = raw_from("127.0.0.1", addr, &head, &format!("p={p}&r={token}")).await;
    assert_eq!(r.status, 303, "{}", r.body);
    assert!(r
        .header("set-cookie")
        .unwrap()
        .starts_with("coach_study=victim."));
    server.stop().await.unwrap();
}

/// Signed links cover the study and the platform's parameters; a first-format link is refused
/// with a message that says what to do.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn signed_links_cover_the_study_and_prolific_ids() {
    let data = data_dir("signed-v2");
    let toml = with_links(
        &study_toml(1, 10, 10),
        &format!("secret = \"{SECRET}\"\nsigned = true"),
    );
    let server = start_custom(&data, &toml, 64, 60_000).await;
    let addr = server.server.addr;
    let ids = [
        ("PROLIFIC_PID", "pp1"),
        ("STUDY_ID", "st1"),
        ("SESSION_ID", "se1"),
    ];
    let sig = study::links::sign_entry(SECRET, "test-study", ids);
    let body = |study_id: &str, session: &str, sig: &str| json!({"PROLIFIC_PID": "pp1", "STUDY_ID": study_id, "SESSION_ID": session, "sig": sig});
    let other_study = study::links::sign_entry(SECRET, "another-study", ids);
    for (b, what) in [
        (body("st2", "se1", &sig), "forged STUDY_ID"),
        (body("st1", "se2", &sig), "forged SESSION_ID"),
        (body("st1", "se1", &other_study), "another study's link"),
    ] {
        let r = Browser::new(addr).call("POST", "/study/api/enter", b).await;
        assert_eq!(r.status, 403, "{what}: {}", r.body);
        assert_eq!(r.json()["error"], "bad_link", "{what}");
    }
    // A link of the first format: the HMAC of the id alone, 32 hex digits.
    let old = "0123456789abcdef0123456789abcdef";
    let r = Browser::new(addr)
        .call(
            "POST",
            "/study/api/enter",
            json!({"participant": "alice", "sig": old}),
        )
        .await;
    assert_eq!(r.status, 403, "{}", r.body);
    assert_eq!(r.json()["error"], "old_link");
    assert!(
        r.json()["message"].as_str().unwrap().contains("new link"),
        "{}",
        r.body
    );
    let v = Browser::new(addr)
        .ok("POST", "/study/api/enter", body("st1", "se1", &sig))
        .await;
    assert_eq!(v["participant"], "pp1");
    server.stop().await.unwrap();
}

/// One client joining and leaving the waiting room in a loop: refused past the per-participant
/// budget, so its `lobby.jsonl` stops growing.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn joining_and_leaving_the_room_is_limited_per_participant() {
    let base = study_toml(1, 10, 10);
    let start_at = base.find("[[conditions]]").unwrap();
    let end_at = base.find("[[survey]]").unwrap();
    let toml = format!(
        "{}[[conditions]]\nname = \"pairs\"\nteacher = \"random\"\n\n[conditions.pairing]\n\
         seats = [\"human\", \"human\"]\nwait_s = 600\nfallback = \"robot:greedy\"\n\n{}",
        &base[..start_at],
        &base[end_at..]
    );
    let data = data_dir("lobby-toggle");
    let server = start_custom(&data, &toml, 64, 60_000).await;
    let addr = server.server.addr;
    let mut b = Browser::new(addr);
    let mut st = Student::new(8);
    arrive(&mut b, "toggler").await;
    play_to_evaluation(&mut b, "toggler", &mut st).await;
    let (mut ok, mut limited) = (0, 0);
    for i in 0..60 {
        let r = b
            .call("POST", "/study/api/wait", json!({"leave": i % 2 == 1}))
            .await;
        match r.status {
            200 => ok += 1,
            429 => limited += 1,
            s => panic!("status {s}: {}", r.body),
        }
    }
    let lines = std::fs::read_to_string(data.join("participants/toggler/lobby.jsonl"))
        .unwrap()
        .lines()
        .count();
    println!("lobby toggle: 60 calls, {ok} answered, {limited} limited, {lines} lines");
    assert!(limited > 0, "{ok} answered");
    assert!(lines <= 2 * 12, "{lines} lines in lobby.jsonl");
    server.stop().await.unwrap();
}
