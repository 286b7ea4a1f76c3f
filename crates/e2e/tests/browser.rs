//! End to end in real headless Chromium: the server in-process, the browser client from web/, keys
//! pressed through chromedriver, and the game's session log checked for exactly those keys.
//!
//! One test, one game, in this order: open the play page, press Enter to start, press arrows and space,
//! drop the socket and check the client comes back with the same token, press more keys, check the
//! canvas pixels against the kitchen's terrain, save `target/e2e/play.png`, let the game run to its
//! horizon, read `<data>/games/<id>.jsonl` (and verify it by replay), then load that log into the
//! replay viewer through its file input, check its canvas, and save `target/e2e/replay.png`.
//! Skips (saying why) without chromium/chromedriver; fails under CI.

use e2e::{Chromedriver, Key, Session};
use kitchen::Action;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const TICK_MS: u64 = 100;
const HORIZON: u32 = 60;
const WAIT: Duration = Duration::from_secs(10);

/// The full path of `tool` on PATH.
fn which(tool: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join(tool)).find(|p| p.is_file())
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

/// `PALETTE.<name>` from web/render.js as RGB, read from the source so the test and the drawing agree.
fn palette(render_js: &str, name: &str) -> [u8; 3] {
    let key = format!("  {name}: '#");
    let at = render_js.find(&key).unwrap_or_else(|| panic!("web/render.js: PALETTE.{name} not found"));
    let hex = &render_js[at + key.len()..at + key.len() + 6];
    let n = u32::from_str_radix(hex, 16).unwrap_or_else(|_| panic!("PALETTE.{name}: bad colour {hex}"));
    [(n >> 16) as u8, (n >> 8) as u8, n as u8]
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

/// Checks that free floor and free counter cells show the palette colours; returns how many matched.
fn check_canvas(cells: &Value, floor: [u8; 3], counter: [u8; 3], page: &str) -> usize {
    let cells = cells.as_array().unwrap_or_else(|| panic!("{page}: pixel sample is not a list"));
    let mut checked = 0;
    for c in cells {
        if c["busy"] == json!(true) {
            continue;
        }
        let want = match c["kind"].as_str() {
            Some(" ") => floor,
            Some("X") => counter,
            _ => continue, // stations have their own drawings on top
        };
        let got: Vec<i64> = c["rgb"].as_array().unwrap().iter().map(|v| v.as_i64().unwrap()).collect();
        let close = got.iter().zip(want).all(|(g, w)| (g - w as i64).abs() <= 3);
        assert!(close, "{page}: cell ({}, {}) {:?} shows {got:?}, expected {want:?}", c["x"], c["y"], c["kind"]);
        checked += 1;
    }
    checked
}

fn save(path: &Path, png: &[u8]) {
    std::fs::create_dir_all(path.parent().unwrap()).expect("create target/e2e");
    std::fs::write(path, png).expect("write screenshot");
    assert!(png.starts_with(b"\x89PNG"), "screenshot is not a PNG");
    println!("screenshot: {}", path.display());
}

fn action_of(v: &Value) -> Action {
    kitchen::action_from_json(v).unwrap_or_else(|e| panic!("page sent {v}: {e}"))
}

#[test]
fn play_and_replay_in_headless_chromium() {
    let why = "the end-to-end test drives the browser client in headless Chromium";
    if !testdata::require_tool("chromium", why) || !testdata::require_tool("chromedriver", why) {
        return;
    }
    let started = Instant::now();
    let root = testdata::repo_root();
    let tmp = TempDir::new();
    let out_dir = root.join("target/e2e");

    let mut config = server::Config::default();
    config.server.addr = "127.0.0.1:0".parse().unwrap();
    config.server.data = tmp.0.join("data");
    config.server.web = Some(root.join("web"));
    config.game.layout = "cramped_room".into();
    config.game.horizon = HORIZON;
    config.game.tick_ms = TICK_MS;
    config.game.human = 0;
    config.game.robots = vec!["stay".into()];
    config.game.seed = Some(7);
    config.game.state_every = 1;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let running = rt.block_on(server::start_default(config)).expect("server starts");
    let base = format!("http://{}", running.addr);

    let driver = Chromedriver::start(&which("chromedriver").unwrap()).expect("chromedriver starts");
    let flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1000,760",
    ];
    let mut args: Vec<String> = flags.iter().map(|s| s.to_string()).collect();
    args.push(format!("--user-data-dir={}", tmp.0.join("chrome").display()));
    let browser = Session::chromium(&driver, &which("chromium").unwrap(), &args).expect("chromium starts");

    // --- play ---
    browser.goto(&format!("{base}/?participant=e2e")).unwrap();
    browser
        .wait_for("window.coach && window.coach.game.grid && !document.getElementById('start').hidden", WAIT)
        .expect("welcome arrives and the start button shows");
    let token = browser.execute("return sessionStorage.getItem('coach.token');", json!([])).unwrap();
    assert!(token.as_str().is_some_and(|t| t.len() >= 16), "token kept in sessionStorage: {token}");
    let hold = Duration::from_millis(40);
    let gap = Duration::from_millis(TICK_MS * 3); // each key lands in a tick of its own
    browser.press(&[Key::Enter], hold, gap).unwrap();
    browser.wait_for("window.coach.game.started && window.coach.game.tick > 0", WAIT).expect("the game ticks");

    // Up to (1,1), face the onion dispenser at (0,1), take an onion, turn east.
    browser.press(&[Key::Up, Key::Left, Key::Space, Key::Right], hold, gap).unwrap();

    // Drop the socket: the client must come back by itself with the same token and the game go on.
    let before = browser.execute("return window.coach.game.tick;", json!([])).unwrap();
    browser.execute("window.coach.conn.ws.close();", json!([])).unwrap();
    browser
        .wait_for("document.getElementById('status').dataset.state === 'reconnecting'", WAIT)
        .expect("the client notices the drop");
    browser
        .wait_for(
            &format!("document.getElementById('status').dataset.state === 'open' && window.coach.game.tick > {before}"),
            WAIT,
        )
        .expect("the client reconnects and the game resumes");
    let token_after = browser.execute("return sessionStorage.getItem('coach.token');", json!([])).unwrap();
    assert_eq!(token, token_after, "reconnected with the same token");

    // Down to (2,2), then put the onion on the counter at (2,3).
    browser.press(&[Key::Down, Key::Space], hold, gap).unwrap();
    browser.wait_for("/RTT \\d+ ms/.test(document.getElementById('rtt').textContent)", WAIT).expect("RTT shown");

    let render_js = std::fs::read_to_string(root.join("web/render.js")).expect("read web/render.js");
    let floor = palette(&render_js, "floor");
    let counter = palette(&render_js, "counter");
    let cells = browser.execute(SAMPLE_CELLS, json!(["play"])).unwrap();
    let checked = check_canvas(&cells, floor, counter, "play page");
    assert!(checked >= 8, "play page: only {checked} free floor/counter cells checked");
    save(&out_dir.join("play.png"), &browser.screenshot().unwrap());

    let sent = browser.execute("return window.coach.game.sent;", json!([])).unwrap();
    let sent: Vec<(u64, Action)> = sent
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["seq"].as_u64().unwrap(), action_of(&s["action"])))
        .collect();
    let pressed = [
        Action::North,
        Action::West,
        Action::Interact,
        Action::East,
        Action::South,
        Action::Interact,
    ];
    assert_eq!(sent.iter().map(|s| s.1).collect::<Vec<_>>(), pressed, "one action per key press");

    let game_time = Duration::from_millis(TICK_MS * HORIZON as u64) + WAIT;
    browser.wait_for("window.coach.game.over", game_time).expect("the game reaches its horizon");
    let over_text = browser.execute("return document.getElementById('overlay-text').textContent;", json!([])).unwrap();
    assert!(over_text.as_str().unwrap().contains("Game over"), "end shown: {over_text}");

    // --- the server's log holds exactly those key presses ---
    let games = tmp.0.join("data/games");
    let logs: Vec<PathBuf> = std::fs::read_dir(&games)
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
    for (seq, action) in &sent {
        let step = log
            .steps
            .iter()
            .find(|s| s.extra.get("key").and_then(|k| k["seq"].as_u64()) == Some(*seq))
            .unwrap_or_else(|| panic!("no step applied key seq {seq} ({action:?})"));
        assert_eq!(step.joint_action[0], *action, "step {} applied seq {seq}", step.t);
    }
    let human_moves = log.steps.iter().filter(|s| s.joint_action[0] != Action::Stay).count();
    assert_eq!(human_moves, pressed.len(), "no actions beyond the key presses");
    let picked = log.steps.iter().any(|s| s.events_by_agent[0].contains(kitchen::Event::OnionPickup));
    assert!(picked, "the chef took an onion from the dispenser");
    let kept = out_dir.join("play.jsonl");
    std::fs::write(&kept, &text).unwrap();
    println!("session log: {}", kept.display());

    // --- the replay viewer plays that log ---
    browser.goto(&format!("{base}/replay.html")).unwrap();
    let input = browser.find("#file").unwrap();
    browser.send_keys(&input, &logs[0].to_string_lossy()).unwrap();
    browser.wait_for("window.coach.view.log !== null", WAIT).expect("the viewer loads the log");
    let frames = browser.execute("return window.coach.view.log.frames.length;", json!([])).unwrap();
    assert_eq!(frames, json!(HORIZON + 1), "start state plus one frame per step");
    // Seek to just after the onion pickup, as a user dragging the slider would.
    let pickup = log
        .steps
        .iter()
        .find(|s| s.events_by_agent[0].contains(kitchen::Event::OnionPickup))
        .map(|s| s.t + 1)
        .unwrap();
    browser
        .execute(
            "const s = document.getElementById('seek'); s.value = String(arguments[0]); s.dispatchEvent(new Event('input'));",
            json!([pickup]),
        )
        .unwrap();
    let held = browser
        .execute("const v = window.coach.view; return v.log.frames[v.frame].state.players[0].held_object;", json!([]))
        .unwrap();
    assert_eq!(held["name"], json!("onion"), "frame {pickup} shows the chef holding the onion");
    let cells = browser.execute(SAMPLE_CELLS, json!(["replay"])).unwrap();
    let checked = check_canvas(&cells, floor, counter, "replay viewer");
    assert!(checked >= 8, "replay viewer: only {checked} cells checked");
    save(&out_dir.join("replay.png"), &browser.screenshot().unwrap());

    drop(browser);
    drop(driver);
    rt.block_on(running.stop()).unwrap();
    println!("end-to-end test took {:.1} s", started.elapsed().as_secs_f64());
}
