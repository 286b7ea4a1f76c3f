//! End to end in real headless Chromium: the server in-process, the browser client from web/, keys
//! pressed through chromedriver, and the game's session log checked for exactly those keys.
//!
//! One test, one game, in phases: the client's self-check page; the play page (role banner, Enter to
//! start, arrows and space, a dropped socket that must come back with the same token, canvas pixels
//! against the terrain, `target/e2e/play.png`); the game's `<data>/games/<id>.jsonl` (those keys at
//! those sequence numbers, and it replays); the replay viewer with that log (`?log=URL` and the file
//! input, seek, play, canvas pixels, `target/e2e/replay.png`).
//! Skips (saying why) without chromium/chromedriver; fails under CI.

use e2e::{which, Chromedriver, Key, Session};
use kitchen::{Action, Event};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

const TICK_MS: u64 = 100;
const HORIZON: u32 = 80;
const WAIT: Duration = Duration::from_secs(10);
const HOLD: Duration = Duration::from_millis(40);
/// Pause after each key: several ticks, so each key lands in a tick of its own even on a busy machine.
const GAP: Duration = Duration::from_millis(TICK_MS * 4);
/// The keys pressed, in order, and the actions they must send.
const PRESSES: [(Key, Action); 6] = [
    (Key::Up, Action::North),       // (1,2) -> (1,1)
    (Key::Left, Action::West),      // face the onion dispenser at (0,1)
    (Key::Space, Action::Interact), // take an onion
    (Key::Right, Action::East),     // -> (2,1); here the socket is dropped
    (Key::Down, Action::South),     // -> (2,2)
    (Key::Space, Action::Interact), // put the onion on the counter at (2,3)
];

#[test]
fn play_and_replay_in_headless_chromium() {
    let why = "the end-to-end test drives the browser client in headless Chromium";
    if !testdata::require_tool("chromium", why) || !testdata::require_tool("chromedriver", why) {
        return;
    }
    let _turn = crate::support::one_browser_at_a_time();
    let started = Instant::now();
    let root = testdata::repo_root();
    let tmp = TempDir::new();
    let out_dir = root.join("target/e2e");
    std::fs::create_dir_all(&out_dir).expect("create target/e2e");
    // The server serves a copy of web/ so the test can put the game's log beside the pages for
    // the viewer's `?log=URL`; the copy is taken now, from the files under test.
    let web = tmp.0.join("web");
    copy_dir(&root.join("web"), &web);

    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let running = rt.block_on(start_server(&tmp.0.join("data"), &web));
    let base = format!("http://{}", running.addr);
    let driver = Chromedriver::start(&which("chromedriver").unwrap()).expect("chromedriver starts");
    let browser =
        Session::headless_chromium(&driver, &which("chromium").unwrap(), &tmp.0.join("chrome"))
            .expect("chromium starts");
    let palette = Palette::from_render_js(&root.join("web/render.js"));

    self_check(&browser, &base);
    let sent = play(&browser, &base, &palette, &out_dir.join("play.png"));
    let (log_path, log) = check_log(&tmp.0.join("data/games"), &sent);
    std::fs::copy(&log_path, out_dir.join("play.jsonl")).unwrap();
    std::fs::copy(&log_path, web.join("play.jsonl")).unwrap();
    println!("session log: {}", out_dir.join("play.jsonl").display());
    replay(
        &browser,
        &base,
        &log_path,
        &log,
        &palette,
        &out_dir.join("replay.png"),
    );

    drop(browser);
    drop(driver);
    rt.block_on(running.stop()).unwrap();
    println!(
        "end-to-end test took {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

/// A server on a free port playing cramped_room against a `stay` robot, with roles for the banner.
async fn start_server(data: &Path, web: &Path) -> server::RunningServer {
    let mut config = server::ServerConfig::default();
    config.server.data = data.to_path_buf();
    config.game.layout = "cramped_room".into();
    config.game.horizon = HORIZON;
    config.game.tick_ms = TICK_MS;
    config.game.human = 0;
    config.game.robots = vec!["stay".into()];
    config.game.seed = Some(7);
    config.game.state_every = 1;
    // The config's game, plus roles as a study's teacher would set them (the client shows its own).
    let mut spec = server::GameSpec::from_config(&config).expect("game spec");
    spec.roles = Some(server::protocol::Roles {
        labels: vec!["fetch onions".into(), "cook and serve".into()],
        title: None,
        instruction: None,
    });
    let app = server::App::new(config, Arc::new(server::OneGame(spec))).expect("app");
    let router = server::router(Arc::clone(&app), server::WebRoot::Dir(web.to_path_buf()));
    let addr = "127.0.0.1:0".parse().unwrap();
    server::start(app, router, addr)
        .await
        .expect("server starts")
}

/// web/selfcheck.html runs the client's pure-JS checks and reports them in `window.selfcheck`.
fn self_check(browser: &Session, base: &str) {
    browser.goto(&format!("{base}/selfcheck.html")).unwrap();
    let report = browser
        .wait_for("window.selfcheck", WAIT)
        .expect("self-check runs");
    assert_eq!(
        report["failed"],
        json!(0),
        "web/selfcheck.js: {}",
        report["failures"]
    );
    assert!(
        report["passed"].as_u64() >= Some(5),
        "self-check ran: {report}"
    );
}

/// Plays the game: returns the `(seq, action)` pairs the page says it sent.
fn play(browser: &Session, base: &str, palette: &Palette, shot: &Path) -> Vec<(u64, Action)> {
    browser.goto(&format!("{base}/?participant=e2e")).unwrap();
    browser
        .wait_for(
            "window.coach && window.coach.game.grid && !document.getElementById('start').hidden",
            WAIT,
        )
        .expect("welcome arrives and the start button shows");
    let role = js(
        browser,
        "return document.getElementById('role').textContent;",
    );
    assert_eq!(
        role,
        json!("Your role: fetch onions · Robot: cook and serve"),
        "role banner"
    );
    let token = js(browser, "return sessionStorage.getItem('coach.token');");
    assert!(
        token.as_str().is_some_and(|t| t.len() >= 16),
        "token kept in sessionStorage: {token}"
    );

    browser.press(&[Key::Enter], HOLD, GAP).unwrap();
    browser
        .wait_for(
            "window.coach.game.started && window.coach.game.tick > 0",
            WAIT,
        )
        .expect("the game ticks after Enter");
    let keys: Vec<Key> = PRESSES.iter().map(|p| p.0).collect();
    browser.press(&keys[..4], HOLD, GAP).unwrap();

    // Drop the socket: the client must come back by itself with the same token and the game go on.
    let before = js(browser, "return window.coach.game.tick;");
    js(browser, "window.coach.conn.ws.close();");
    browser
        .wait_for(
            "document.getElementById('status').dataset.state === 'reconnecting'",
            WAIT,
        )
        .expect("the client notices the drop");
    let back = format!(
        "document.getElementById('status').dataset.state === 'open' && window.coach.game.tick > {before}"
    );
    browser
        .wait_for(&back, WAIT)
        .expect("the client reconnects and the game resumes");
    let token_after = js(browser, "return sessionStorage.getItem('coach.token');");
    assert_eq!(token, token_after, "reconnected with the same token");

    browser.press(&keys[4..], HOLD, GAP).unwrap();
    browser
        .wait_for(
            "/RTT \\d+ ms/.test(document.getElementById('rtt').textContent)",
            WAIT,
        )
        .expect("RTT shown");
    let cells = browser.execute(SAMPLE_CELLS, json!(["play"])).unwrap();
    palette.check(&cells, "play page");
    save(shot, &browser.screenshot().unwrap());

    let sent: Vec<(u64, Action)> = js(browser, "return window.coach.game.sent;")
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["seq"].as_u64().unwrap(), action_of(&s["action"])))
        .collect();
    let want: Vec<Action> = PRESSES.iter().map(|p| p.1).collect();
    assert_eq!(
        sent.iter().map(|s| s.1).collect::<Vec<_>>(),
        want,
        "one action per key press"
    );

    let game_time = Duration::from_millis(TICK_MS * HORIZON as u64) + WAIT;
    browser
        .wait_for("window.coach.game.over", game_time)
        .expect("the game reaches its horizon");
    let over = js(
        browser,
        "return document.getElementById('overlay-text').textContent;",
    );
    assert!(
        over.as_str().unwrap().contains("Game over"),
        "end shown: {over}"
    );
    sent
}

/// The one log in `games`: complete, replays, and applied each sent key at its step and no other.
fn check_log(games: &Path, sent: &[(u64, Action)]) -> (PathBuf, sessionlog::Log) {
    let logs: Vec<PathBuf> = std::fs::read_dir(games)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
        .collect();
    assert_eq!(logs.len(), 1, "one game log in {}", games.display());
    let text = std::fs::read_to_string(&logs[0]).unwrap();
    let log = sessionlog::read(&text).unwrap_or_else(|e| panic!("{}: {e}", logs[0].display()));
    assert!(log.is_complete(), "log has its end record");
    assert_eq!(log.steps.len(), HORIZON as usize);
    sessionlog::verify(&log).unwrap_or_else(|d| panic!("log does not replay: {d}"));
    for (seq, action) in sent {
        let step = log
            .steps
            .iter()
            .find(|s| s.extra.get("key").and_then(|k| k["seq"].as_u64()) == Some(*seq))
            .unwrap_or_else(|| panic!("no step applied key seq {seq} ({action:?})"));
        assert_eq!(
            step.joint_action[0], *action,
            "step {} applied seq {seq}",
            step.t
        );
    }
    let moves = log
        .steps
        .iter()
        .filter(|s| s.joint_action[0] != Action::Stay)
        .count();
    assert_eq!(moves, sent.len(), "no actions beyond the key presses");
    assert!(
        first_pickup(&log).is_some(),
        "the chef took an onion from the dispenser"
    );
    (logs[0].clone(), log)
}

/// The frame just after the human's first onion pickup.
fn first_pickup(log: &sessionlog::Log) -> Option<u32> {
    let step = log
        .steps
        .iter()
        .find(|s| s.events_by_agent[0].contains(Event::OnionPickup))?;
    Some(step.t + 1)
}

/// The replay viewer: `?log=URL&t=N` opens at a frame; seek, play and the file input work.
fn replay(
    browser: &Session,
    base: &str,
    file: &Path,
    log: &sessionlog::Log,
    palette: &Palette,
    shot: &Path,
) {
    let pickup = first_pickup(log).unwrap();
    browser
        .goto(&format!("{base}/replay.html?log=play.jsonl&t={pickup}"))
        .unwrap();
    browser
        .wait_for("window.coach.view.log !== null", WAIT)
        .expect("the viewer fetches ?log=");
    let frames = js(browser, "return window.coach.view.log.frames.length;");
    assert_eq!(
        frames,
        json!(HORIZON + 1),
        "start state plus one frame per step"
    );
    let held = js(
        browser,
        "const v = window.coach.view; return v.log.frames[v.frame].state.players[0].held_object;",
    );
    assert_eq!(
        held["name"],
        json!("onion"),
        "frame {pickup} shows the chef holding the onion"
    );
    let cells = browser.execute(SAMPLE_CELLS, json!(["replay"])).unwrap();
    palette.check(&cells, "replay viewer");
    save(shot, &browser.screenshot().unwrap());

    // Seek as a user dragging the slider would, then play at 8x for a few frames.
    let seek = "const s = document.getElementById('seek'); s.value = '2'; s.dispatchEvent(new Event('input'));";
    js(browser, seek);
    assert_eq!(
        js(browser, "return window.coach.view.frame;"),
        json!(2),
        "seek"
    );
    js(browser, "const s = document.getElementById('speed'); s.value = '8'; s.dispatchEvent(new Event('change'));");
    browser.click(&browser.find("#play").unwrap()).unwrap();
    browser
        .wait_for("window.coach.view.frame >= 6", WAIT)
        .expect("playback advances");
    browser.click(&browser.find("#play").unwrap()).unwrap();
    assert_eq!(
        js(browser, "return window.coach.view.playing;"),
        json!(false),
        "paused"
    );

    // The file input loads the same log.
    browser.goto(&format!("{base}/replay.html")).unwrap();
    let input = browser.find("#file").unwrap();
    browser.send_keys(&input, &file.to_string_lossy()).unwrap();
    browser
        .wait_for("window.coach.view.log !== null", WAIT)
        .expect("the viewer loads the chosen file");
    let frames = js(browser, "return window.coach.view.log.frames.length;");
    assert_eq!(frames, json!(HORIZON + 1), "file input: same log");
}

// ---- helpers --------------------------------------------------------------------------------

/// Runs a script with no arguments.
fn js(browser: &Session, script: &str) -> Value {
    browser
        .execute(script, json!([]))
        .unwrap_or_else(|e| panic!("{script}: {e}"))
}

/// Samples the centre pixel of every cell of the page's kitchen canvas, with the terrain letter and
/// whether a player or object sits there, all read in one JS turn so they describe the same frame.
const SAMPLE_CELLS: &str = r#"
const g = arguments[0] === 'play' ? window.coach.game : null;
const v = arguments[0] === 'replay' ? window.coach.view : null;
const grid = g ? g.grid : v.log.grid;
const state = g ? g.state : v.log.frames[v.log.frames[v.frame].shown].state;
const canvas = document.getElementById('kitchen');
const ctx = canvas.getContext('2d');
const sx = canvas.width / grid.width, sy = canvas.height / grid.height;
const busy = new Set([...state.players.map(p => p.position.join(',')), ...state.objects.map(o => o.position.join(','))]);
const out = [];
for (let y = 0; y < grid.height; y++) for (let x = 0; x < grid.width; x++) {
  const d = ctx.getImageData(Math.floor((x + 0.5) * sx), Math.floor((y + 0.5) * sy), 1, 1).data;
  out.push({x, y, kind: grid.cells[y][x], busy: busy.has(x + ',' + y), rgb: [d[0], d[1], d[2]]});
}
return out;
"#;

/// The floor and counter colours of web/render.js's `PALETTE`, read from the source so the test and
/// the drawing cannot drift apart.
struct Palette {
    floor: [u8; 3],
    counter: [u8; 3],
}

impl Palette {
    fn from_render_js(path: &Path) -> Palette {
        let text = std::fs::read_to_string(path).expect("read web/render.js");
        let colour = |name: &str| {
            let key = format!("  {name}: '#");
            let at = text
                .find(&key)
                .unwrap_or_else(|| panic!("web/render.js: PALETTE.{name} not found"));
            let hex = &text[at + key.len()..at + key.len() + 6];
            let n = u32::from_str_radix(hex, 16)
                .unwrap_or_else(|_| panic!("PALETTE.{name}: bad colour {hex}"));
            [(n >> 16) as u8, (n >> 8) as u8, n as u8]
        };
        Palette {
            floor: colour("floor"),
            counter: colour("counter"),
        }
    }

    /// Asserts that every free floor and free counter cell shows its colour, and that there are enough.
    fn check(&self, cells: &Value, page: &str) {
        let cells = cells
            .as_array()
            .unwrap_or_else(|| panic!("{page}: pixel sample is not a list"));
        let mut checked = 0;
        for c in cells.iter().filter(|c| c["busy"] == json!(false)) {
            let want = match c["kind"].as_str() {
                Some(" ") => self.floor,
                Some("X") => self.counter,
                _ => continue, // stations have their own drawings on top
            };
            let got: Vec<i64> = c["rgb"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_i64().unwrap())
                .collect();
            let close = got.iter().zip(want).all(|(g, w)| (g - w as i64).abs() <= 3);
            assert!(
                close,
                "{page}: cell ({}, {}) {:?} shows {got:?}, expected {want:?}",
                c["x"], c["y"], c["kind"]
            );
            checked += 1;
        }
        // cramped_room has 4 free floor cells and 8 counters, less what chefs and items cover.
        assert!(
            checked >= 8,
            "{page}: only {checked} free floor/counter cells checked"
        );
    }
}

fn save(path: &Path, png: &[u8]) {
    assert!(png.starts_with(b"\x89PNG"), "screenshot is not a PNG");
    std::fs::create_dir_all(path.parent().unwrap()).expect("create target/e2e");
    std::fs::write(path, png).expect("write screenshot");
    println!("screenshot: {}", path.display());
}

fn action_of(v: &Value) -> Action {
    kitchen::action_from_json(v).unwrap_or_else(|e| panic!("page sent {v}: {e}"))
}

/// Copies the files (not subdirectories) of `from` into a new directory `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            std::fs::copy(&path, to.join(path.file_name().unwrap())).unwrap();
        }
    }
}

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> TempDir {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or_default();
        let dir = std::env::temp_dir().join(format!("coach-e2e-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
