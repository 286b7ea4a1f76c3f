//! The participant's whole journey in real headless Chromium: the entry link with a participant id,
//! landing, consent, instructions, the tutorial, two training rounds (the role banner must say what
//! the teacher chose), the evaluation game, the survey (a Likert point and free text) and the
//! completion code; the admin page (login form, participant listed); then the record on disk. Games are short (50 ms ticks, 10-20 steps) so the walk
//! takes well under a minute. Skips (saying why) without chromium/chromedriver; fails under CI.

use e2e::{which, Chromedriver, Key, Session};
use serde_json::{json, Value};
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(20);

const STUDY: &str = r#"
[study]
name = "e2e-study"
seed = 3
tick_ms = 50

[completion]
code = "E2E-CODE"

[admin]
token = "e2e-admin-token-0123456789"

[tutorial]
layout = "cramped_room"
steps = 10
robot = "stay"

[training]
layout = "teaching_kitchen"
games = 1
rounds_per_game = 2
round_steps = 20

[evaluation]
layout = "teaching_kitchen"
games = 1
steps = 20
partner = "greedy"

[[conditions]]
name = "student-aware"
teacher = "thompson"

[[survey]]
id = "helped"
kind = "likert"
text = "The robot helped me."
scale = 7
anchors = ["no", "yes"]

[[survey]]
id = "comments"
kind = "text"
text = "Comments?"
required = false
"#;

#[test]
fn a_participant_walks_the_study_in_headless_chromium() {
    let why = "the end-to-end test drives the browser client in headless Chromium";
    if !testdata::require_tool("chromium", why) || !testdata::require_tool("chromedriver", why) {
        return;
    }
    let started = Instant::now();
    let root = testdata::repo_root();
    let tmp = std::env::temp_dir().join(format!("coach-e2e-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let data = tmp.join("data");
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let mut config = server::Config::default();
    config.server.addr = "127.0.0.1:0".parse().unwrap();
    config.server.data = data.clone();
    config.server.web = Some(root.join("web"));
    config.game.layout = "cramped_room".into();
    let study = study::Config::parse("e2e-study.toml", STUDY).expect("the test study parses");
    let running = rt
        .block_on(server::study::start_study(config, study))
        .expect("study server starts");
    let base = format!("http://{}", running.server.addr);
    let driver = Chromedriver::start(&which("chromedriver").unwrap()).expect("chromedriver starts");
    let browser =
        Session::headless_chromium(&driver, &which("chromium").unwrap(), &tmp.join("chrome"))
            .expect("chromium starts");

    browser
        .goto(&format!("{base}/?participant=e2e-walker"))
        .unwrap();
    click_when_shown(&browser, "landing", "begin");
    click_when_shown(&browser, "consent", "agree");
    click_when_shown(&browser, "instructions", "instructions-done");

    let mut games = Vec::new();
    loop {
        // A stage past the instructions (the click's answer may still be on its way).
        let stage = browser
            .wait_for(
                "location.pathname === '/study/' && document.getElementById('loading').hidden \
                 && ['tutorial', 'training', 'evaluation', 'survey'].includes(window.coachStudy?.view?.stage) \
                 && window.coachStudy.view.stage",
                WAIT,
            )
            .expect("the journey page shows a stage");
        match stage.as_str().unwrap() {
            "tutorial" | "training" | "evaluation" => games.push(play_one(&browser)),
            "survey" => break,
            other => panic!("unexpected stage {other}"),
        }
    }
    assert_eq!(
        games.len(),
        4,
        "tutorial, 2 training rounds, evaluation: {games:?}"
    );

    // The survey: a Likert point and a comment, then the completion code.
    let radio = browser.find("input[name='helped'][value='6']").unwrap();
    browser.click(&radio).unwrap();
    let text = browser.find("textarea[name='comments']").unwrap();
    browser.send_keys(&text, "fun kitchen").unwrap();
    let submit = browser.find("#survey-submit").unwrap();
    browser.click(&submit).unwrap();
    let code = browser
        .wait_for(
            "!document.getElementById('complete').hidden && document.getElementById('code').textContent",
            WAIT,
        )
        .expect("the completion page shows the code");
    assert_eq!(code, json!("E2E-CODE"));

    // The admin page: the login form, then the participant listed as complete.
    browser.goto(&format!("{base}/admin")).unwrap();
    browser
        .wait_for("!document.getElementById('login').hidden", WAIT)
        .expect("the admin page asks for the token");
    let token = browser.find("#token").unwrap();
    browser
        .send_keys(&token, "e2e-admin-token-0123456789")
        .unwrap();
    let login = browser.find("#login-form button").unwrap();
    browser.click(&login).unwrap();
    let row = browser
        .wait_for(
            "!document.getElementById('overview').hidden \
             && document.getElementById('participants').textContent",
            WAIT,
        )
        .expect("the admin page lists the participants");
    let row = row.as_str().unwrap();
    assert!(
        row.contains("e2e-walker") && row.contains("complete"),
        "{row}"
    );

    drop(browser);
    drop(driver);
    rt.block_on(running.stop()).unwrap();
    let record: Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("participants/e2e-walker/study.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(record["stage"]["stage"], "complete");
    assert_eq!(
        record["survey"]["answers"],
        json!({"comments": "fun kitchen", "helped": 6})
    );
    let played: Vec<&str> = record["games"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["outcome"]["status"].as_str().unwrap())
        .collect();
    assert_eq!(played, vec!["finished"; 4]);
    let _ = std::fs::remove_dir_all(&tmp);
    println!(
        "study walk in Chromium took {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

/// From a game stage of the journey page: checks its roles, starts the game, checks the play page's
/// banner says the same, plays it with a few keys, and waits to be back on the journey page.
fn play_one(browser: &Session) -> String {
    let view = js(browser, "return window.coachStudy.view;");
    let g = &view["game"];
    let you = g["roles"][g["you"].as_u64().unwrap() as usize]
        .as_str()
        .unwrap()
        .to_string();
    let shown = js(
        browser,
        "return document.getElementById('game-you').textContent;",
    );
    assert_eq!(
        shown,
        json!(you),
        "journey page names the participant's role"
    );
    let title = g["title"].as_str().unwrap().to_string();
    let play = browser.find("#play").unwrap();
    browser.click(&play).unwrap();
    browser
        .wait_for(
            "location.pathname === '/index.html' && window.coach && window.coach.game.grid \
             && !document.getElementById('start').hidden",
            WAIT,
        )
        .expect("the play page shows its start button");
    let banner = js(
        browser,
        "return document.getElementById('role').textContent;",
    );
    let banner = banner.as_str().unwrap();
    assert!(
        banner.starts_with(&format!("Your role: {you} · Robot: ")),
        "{banner}"
    );
    let overlay = js(
        browser,
        "return document.getElementById('overlay-text').textContent;",
    );
    assert!(overlay.as_str().unwrap().starts_with(&title), "{overlay}");
    browser
        .press(
            &[Key::Enter],
            Duration::from_millis(30),
            Duration::from_millis(100),
        )
        .unwrap();
    browser
        .press(
            &[Key::Up, Key::Left, Key::Space],
            Duration::from_millis(30),
            Duration::from_millis(120),
        )
        .unwrap();
    browser
        .wait_for("location.pathname === '/study/'", WAIT)
        .expect("back on the journey page after the game");
    title
}

fn click_when_shown(browser: &Session, section: &str, button: &str) {
    browser
        .wait_for(
            &format!("!document.getElementById('{section}').hidden"),
            WAIT,
        )
        .unwrap_or_else(|e| panic!("section {section} shows: {e}"));
    let b = browser.find(&format!("#{button}")).unwrap();
    browser.click(&b).unwrap();
}

fn js(browser: &Session, script: &str) -> Value {
    browser
        .execute(script, json!([]))
        .unwrap_or_else(|e| panic!("{script}: {e}"))
}
