//! What the study's browser tests share: a study server on a free port with its data directory,
//! headless Chromium sessions on it, and the page checks every stage needs (the section shown with
//! the focus on its heading and readable contrast, ids clicked and read).

#![allow(dead_code)] // each test file uses a different subset

use e2e::{which, Chromedriver, Session};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How long a page may take to show what a test waits for (generous: the machine may be loaded).
pub const WAIT: Duration = Duration::from_secs(20);

/// A study server, its data directory and the browsers on it.
pub struct Walk {
    rt: tokio::runtime::Runtime,
    server: Option<server::study_web::StudyServer>,
    /// The server's address, `http://127.0.0.1:PORT`.
    pub base: String,
    /// The study's data directory.
    pub data: PathBuf,
    /// The test's scratch directory (browser profiles, data).
    pub tmp: PathBuf,
    shots: PathBuf,
    /// The screenshots' file-name prefix, e.g. `study-`.
    prefix: &'static str,
    /// The study file the server runs.
    pub config: study::StudyConfig,
}

impl Walk {
    /// Starts a study server running `toml` (named `origin` in errors) on a fresh data directory
    /// under `coach-e2e-NAME-PID`; screenshots go to `target/e2e/PREFIXNAME.png`.
    pub fn start(name: &str, origin: &str, toml: &str, prefix: &'static str) -> Walk {
        let root = testdata::repo_root();
        let tmp = std::env::temp_dir().join(format!("coach-e2e-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        let data = tmp.join("data");
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap();
        let mut config = server::ServerConfig::default();
        config.server.addr = "127.0.0.1:0".parse().unwrap();
        config.server.data = data.clone();
        config.server.web = Some(root.join("web"));
        config.game.layout = "cramped_room".into();
        let study = study::StudyConfig::parse(origin, toml).expect("the test study parses");
        let server = rt
            .block_on(server::study_web::start_study(config, study.clone()))
            .expect("study server starts");
        let base = format!("http://{}", server.server.addr);
        let shots = root.join("target/e2e");
        std::fs::create_dir_all(&shots).expect("create target/e2e");
        Walk {
            rt,
            server: Some(server),
            base,
            data,
            tmp,
            shots,
            prefix,
            config: study,
        }
    }

    /// A headless Chromium of `size` with its own profile directory `profile` (its own cookies).
    pub fn browser(&self, driver: &Chromedriver, profile: &str, size: (u32, u32)) -> Session {
        Session::headless_chromium_sized(
            driver,
            &which("chromium").unwrap(),
            &self.tmp.join(profile),
            size,
        )
        .expect("chromium starts")
    }

    /// Saves the browser's viewport as `target/e2e/PREFIXNAME.png`.
    pub fn shot(&self, browser: &Session, name: &str) {
        let png = browser.screenshot().unwrap();
        assert!(png.starts_with(b"\x89PNG"), "screenshot is not a PNG");
        std::fs::write(self.shots.join(format!("{}{name}.png", self.prefix)), png).unwrap();
    }

    /// Stops the server and removes the scratch directory.
    pub fn stop(mut self) {
        if let Some(s) = self.server.take() {
            self.rt.block_on(s.stop()).unwrap();
        }
        let _ = std::fs::remove_dir_all(&self.tmp);
    }
}

/// chromedriver, started; None (after printing why) without chromium or chromedriver, a failure
/// under CI.
pub fn tools() -> Option<Serial<Chromedriver>> {
    // The study walks are slow tests (a minute or more each); `browser.rs` is the short one.
    if !testdata::slow("walking the study in headless Chromium") {
        return None;
    }
    let why = "the end-to-end test drives the browser client in headless Chromium";
    if !testdata::require_tool("chromium", why) || !testdata::require_tool("chromedriver", why) {
        return None;
    }
    let turn = one_browser_at_a_time();
    let driver = Chromedriver::start(&which("chromedriver").unwrap()).expect("chromedriver starts");
    Some(Serial {
        inner: driver,
        _turn: turn,
    })
}

/// `T` held while this test has the browser turn ([`one_browser_at_a_time`]).
pub struct Serial<T> {
    inner: T,
    _turn: std::sync::MutexGuard<'static, ()>,
}

impl<T> std::ops::Deref for Serial<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.inner
    }
}

/// The browser tests take turns: they share one binary (`tests/it/`), and two Chromium walks at
/// once on a loaded 2-core machine time out where each alone passes (each was its own binary, run
/// one after another). A test that failed while holding the turn does not block the others.
pub fn one_browser_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());
    TURN.lock().unwrap_or_else(|e| e.into_inner())
}
/// Waits for the journey page to show a game card or the survey; its stage.
pub fn game_or_survey(browser: &Session) -> String {
    browser
        .wait_for(
            "location.pathname === '/study/' && document.getElementById('loading').hidden \
             && ['tutorial', 'training', 'evaluation', 'survey'].includes(window.coachStudy?.view?.stage) \
             && window.coachStudy.view.stage",
            WAIT,
        )
        .expect("the journey page shows a stage")
        .as_str()
        .unwrap()
        .to_string()
}

/// Waits until section `id` is shown with the focus on its heading.
pub fn at_stage(browser: &Session, id: &str) {
    browser
        .wait_for(
            &format!(
                "(() => {{ const s = document.getElementById('{id}'); \
                 return !s.hidden && document.activeElement === s.querySelector('h2'); }})()"
            ),
            WAIT,
        )
        .unwrap_or_else(|e| {
            let focus = js(
                browser,
                "return document.activeElement && document.activeElement.outerHTML.slice(0, 120);",
            );
            panic!("section {id} shows with the focus on its heading: {e} (focus: {focus})")
        });
    let low = contrast_failures(browser, id);
    assert!(
        low.is_empty(),
        "section {id}: text below WCAG AA contrast: {low:?}"
    );
}

/// The visible text of section `id` whose colour contrast against its background is below WCAG 2
/// AA (4.5:1, or 3:1 for large text); disabled controls are exempt, as WCAG exempts them.
pub fn contrast_failures(browser: &Session, id: &str) -> Vec<String> {
    let script = format!(
        r#"
const parse = c => {{ const m = /^rgba?\(([^)]+)\)$/.exec(c); if (!m) return null;
  const p = m[1].split(',').map(Number); return [p[0], p[1], p[2], p.length > 3 ? p[3] : 1]; }};
const lin = v => {{ v /= 255; return v <= 0.03928 ? v / 12.92 : Math.pow((v + 0.055) / 1.055, 2.4); }};
const lum = c => 0.2126 * lin(c[0]) + 0.7152 * lin(c[1]) + 0.0722 * lin(c[2]);
const over = (top, under) => [0, 1, 2].map(i => top[i] * top[3] + under[i] * (1 - top[3])).concat([1]);
const background = el => {{
  const layers = [];
  for (let e = el; e; e = e.parentElement) {{
    const c = parse(getComputedStyle(e).backgroundColor);
    if (c && c[3] > 0) {{ layers.push(c); if (c[3] >= 1) break; }}
  }}
  let bg = [255, 255, 255, 1];
  for (let i = layers.length - 1; i >= 0; i--) bg = over(layers[i], bg);
  return bg;
}};
const low = [];
for (const el of document.getElementById('{id}').querySelectorAll('*')) {{
  const cs = getComputedStyle(el);
  const own = [...el.childNodes].some(n => n.nodeType === 3 && n.textContent.trim());
  if (!own || el.disabled || el.getClientRects().length === 0) continue;
  if (cs.visibility === 'hidden' || Number(cs.opacity) === 0) continue;
  const fg0 = parse(cs.color); if (!fg0) continue;
  const bg = background(el), fg = over(fg0, bg);
  const [a, b] = [lum(fg), lum(bg)];
  const ratio = (Math.max(a, b) + 0.05) / (Math.min(a, b) + 0.05);
  const size = parseFloat(cs.fontSize), bold = Number(cs.fontWeight) >= 700;
  const need = size >= 24 || (bold && size >= 18.66) ? 3 : 4.5;
  if (ratio < need) low.push(`${{el.tagName.toLowerCase()}} "${{el.textContent.trim().slice(0, 40)}}" ${{ratio.toFixed(2)}}:1 (${{cs.color}} on rgb(${{bg.slice(0, 3).map(Math.round)}}))`);
}}
return low;"#
    );
    js(browser, &script)
        .as_array()
        .map(|a| {
            a.iter()
                .map(|v| v.as_str().unwrap_or("?").to_string())
                .collect()
        })
        .unwrap_or_default()
}

/// From the landing page to the first game card: begin, agree to the consent, read the
/// instructions (each stage shown with the focus on its heading).
pub fn through_consent(browser: &Session) {
    at_stage(browser, "landing");
    click(browser, "begin");
    at_stage(browser, "consent");
    click(browser, "agree");
    at_stage(browser, "instructions");
    click(browser, "instructions-done");
}

/// From a game card: presses its start button and waits for the play page's own start button.
pub fn open_play_page(browser: &Session) {
    click(browser, "play");
    browser
        .wait_for(
            "location.pathname === '/index.html' && window.coach && window.coach.game.grid \
             && !document.getElementById('start').hidden",
            WAIT,
        )
        .unwrap_or_else(|e| panic!("the play page shows its start button: {e}"));
}

/// Clicks the element with id `id`.
pub fn click(browser: &Session, id: &str) {
    let b = browser.find(&format!("#{id}")).unwrap();
    browser.click(&b).unwrap();
}

/// The visible text of the element with id `id`, trimmed.
pub fn text_of(browser: &Session, id: &str) -> String {
    js(
        browser,
        &format!("return document.getElementById('{id}').innerText;"),
    )
    .as_str()
    .unwrap_or_default()
    .trim()
    .to_string()
}

/// Participant `who`'s `study.json` record in the data directory `data`.
pub fn record_of(data: &Path, who: &str) -> Value {
    let path = data.join(format!("participants/{who}/study.json"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// Runs `script` (a function body) in the page; its value.
pub fn js(browser: &Session, script: &str) -> Value {
    browser
        .execute(script, json!([]))
        .unwrap_or_else(|e| panic!("{script}: {e}"))
}
