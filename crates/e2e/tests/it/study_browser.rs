//! The participant's whole journey in real headless Chromium, at 1280×800 and at phone size.
//!
//! At 1280×800: the entry link with a participant id, landing (the computed duration), consent (the
//! study file's texts and researcher details), instructions, the practice game, two training rounds,
//! the final game, the survey (an unanswered question is flagged by the question, then a Likert
//! point and free text) and the completion code with its copy button. At every stage the focus must
//! be on the stage's heading; every game card must name the jobs with the study's labels (never a
//! role id, "Your job" once); the play page must say which game it is and the time left, and end
//! with a visible countdown back to the study page. A game already running (another tab) must be
//! offered as "continue". The practice game's checklist shows what the server found done, and the
//! participant skips it; the play page's live regions, canvas label and kitchen description are
//! checked once. The finished participant's link in another browser shows the code. Then two more
//! participants in the same browser (the page must ask before replacing the first one's session)
//! show the training labels of the other two conditions. The
//! admin page: links hidden at login, participants listed, the purge button (asks, then reports), a
//! seed shown exactly as on disk, the practice attempts' outcomes.
//!
//! At phone size (390×844 at pixel ratio 3 with a phone's user agent and touch, through chromedriver's
//! `mobileEmulation`: a headless window alone is never narrower than about 500 px): the device check
//! refuses before consent, and the refusal (true size, touch only) is in the data directory, once
//! per tab.
//!
//! Screenshots of every stage go to `target/e2e/study-*.png`. Games are short (50 ms ticks, 10-20
//! steps). Skips (saying why) without chromium/chromedriver; fails under CI.

use crate::support;

use e2e::{which, Key, Session};
use serde_json::json;
use std::collections::BTreeSet;
use std::time::{Duration, Instant};
use support::*;

/// The user agent of the emulated phone (Safari on an iPhone 14).
const PHONE_UA: &str =
    "Mozilla/5.0 (iPhone; CPU iPhone OS 17_0 like Mac OS X) AppleWebKit/605.1.15 \
                        (KHTML, like Gecko) Version/17.0 Mobile/15E148 Safari/604.1";

const ADMIN_TOKEN: &str = "e2e-admin-token-0123456789";

const STUDY_HEAD: &str = r#"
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
steps = 40
robot = "stay"
tasks = ["pick-up-onion", "put-onion-in-pot"]
skip_after_s = 0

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

"#;

const STUDY_TEXTS: &str = r#"
[texts]
researcher = "Dr E. Tester, Example University"
contact = "study@example.org"
ethics = "Example University ethics board, ref. E2E-001"
"#;

/// The e2e study file: its own tutorial, training and evaluation, the shared conditions and
/// survey, and its texts.
fn study_file() -> String {
    let tail = testdata::study_file::conditions_and_survey(7);
    format!("{STUDY_HEAD}{tail}{STUDY_TEXTS}")
}

#[test]
fn a_participant_walks_the_study_in_headless_chromium_at_1280x800() {
    let Some(driver) = tools() else { return };
    let started = Instant::now();
    let walk = Walk::start("study", "e2e-study.toml", &study_file(), "study-");
    let browser = walk.browser(&driver, "chrome", (1280, 800));
    let base = &walk.base;
    let texts = study::texts::PageTexts::of(&walk.config);

    browser
        .goto(&format!("{base}/?participant=e2e-walker"))
        .unwrap();
    at_stage(&browser, "landing");
    // The platform's ids leave the address bar once entered (history.replaceState).
    let search = browser
        .execute("return location.search;", json!([]))
        .unwrap();
    assert_eq!(search, json!(""), "the id is gone from the address bar");
    // The contrast check finds light grey on white (2.85:1), and then it is gone again.
    js(
        &browser,
        "const p = document.createElement('p'); p.id = 'pale'; p.textContent = 'pale'; \
         p.style.color = '#999'; p.style.background = '#fff'; \
         document.getElementById('landing').append(p);",
    );
    let pale = contrast_failures(&browser, "landing");
    assert!(
        pale.len() == 1 && pale[0].contains("\"pale\" 2.85:1"),
        "{pale:?}"
    );
    js(&browser, "document.getElementById('pale').remove();");
    let landing = text_of(&browser, "landing-text");
    let d = texts.duration;
    assert!(
        landing.contains(&format!(
            "about {} to {} minutes",
            d.min_minutes, d.max_minutes
        )),
        "the landing page gives the computed duration: {landing}"
    );
    walk.shot(&browser, "desktop-01-landing");
    click(&browser, "begin");
    at_stage(&browser, "consent");
    let consent = text_of(&browser, "consent");
    for fact in [
        "Dr E. Tester",
        "study@example.org",
        "ref. E2E-001",
        "voluntary",
    ] {
        assert!(consent.contains(fact), "consent names {fact}: {consent}");
    }
    walk.shot(&browser, "desktop-02-consent");
    click(&browser, "agree");
    at_stage(&browser, "instructions");
    walk.shot(&browser, "desktop-03-instructions");
    click(&browser, "instructions-done");

    let mut games = Vec::new();
    loop {
        let stage = game_or_survey(&browser);
        match stage.as_str() {
            "tutorial" | "training" | "evaluation" => {
                let n = games.len();
                if n == 0 {
                    second_tab_is_offered_as_continue(&browser);
                }
                if n == 1 && stage == "tutorial" {
                    skip_practice(&walk, &browser, true);
                    continue;
                }
                games.push(play_one(&walk, &browser, &texts, n));
            }
            "survey" => break,
            other => panic!("unexpected stage {other}"),
        }
    }
    assert_eq!(
        games.len(),
        4,
        "tutorial, 2 training rounds, evaluation: {games:?}"
    );

    // The survey: Submit with the required question unanswered flags that question, by its text.
    at_stage(&browser, "survey");
    click(&browser, "survey-submit");
    let flagged = browser
        .wait_for(
            "(() => { const f = document.querySelector('fieldset.item[data-id=\"helped\"]'); \
             const e = f.querySelector('.item-error'); \
             return !e.hidden && f.contains(document.activeElement) && e.textContent; })()",
            WAIT,
        )
        .expect("the unanswered question is flagged beside it, with the focus in it");
    assert!(flagged.as_str().unwrap().contains("Please answer"));
    walk.shot(&browser, "desktop-08-survey-error");
    let radio = browser.find("input[name='helped'][value='6']").unwrap();
    browser.click(&radio).unwrap();
    let text = browser.find("textarea[name='comments']").unwrap();
    browser.send_keys(&text, "fun kitchen").unwrap();
    click(&browser, "survey-submit");
    at_stage(&browser, "complete");
    let code = text_of(&browser, "code");
    assert_eq!(code, "E2E-CODE");
    click(&browser, "copy");
    let copied = browser
        .wait_for("document.getElementById('copied').textContent", WAIT)
        .expect("the copy button says what it did");
    assert!(!copied.as_str().unwrap().is_empty());
    walk.shot(&browser, "desktop-09-complete");

    // The same link in another browser (no cookie): the completion, not "already in use", but
    // without the code (unsigned links: the id is no proof, issue 22), and the id leaves the
    // address bar as after every entry.
    let other = walk.browser(&driver, "other", (1280, 800));
    other
        .goto(&format!("{base}/?participant=e2e-walker"))
        .unwrap();
    at_stage(&other, "complete");
    assert_eq!(text_of(&other, "code"), "");
    let search = other.execute("return location.search;", json!([])).unwrap();
    assert_eq!(search, json!(""), "the id is gone from the address bar");
    drop(other);

    // Two more participants in this browser: the page asks before replacing the first one's
    // session; their first training cards show the other conditions' labels.
    let mut conditions = BTreeSet::new();
    for (before, who) in [("e2e-walker", "e2e-second"), ("e2e-second", "e2e-third")] {
        browser.goto(&format!("{base}/?participant={who}")).unwrap();
        at_stage(&browser, "switch");
        let asked = text_of(&browser, "switch");
        assert!(asked.contains(before) && asked.contains(who), "{asked}");
        if who == "e2e-second" {
            walk.shot(&browser, "desktop-10-switch");
        }
        click(&browser, "switch-go");
        through_consent(&browser);
        assert_eq!(game_or_survey(&browser), "tutorial");
        play_one(&walk, &browser, &texts, 99);
        assert_eq!(game_or_survey(&browser), "tutorial");
        skip_practice(&walk, &browser, false);
        assert_eq!(game_or_survey(&browser), "training");
        game_card_labels(&browser, &texts);
        walk.shot(&browser, &format!("desktop-11-training-card-{who}"));
        let record = record_of(&walk.data, who);
        conditions.insert(
            record["condition"]["condition"]
                .as_str()
                .unwrap()
                .to_string(),
        );
    }
    conditions.insert(
        record_of(&walk.data, "e2e-walker")["condition"]["condition"]
            .as_str()
            .unwrap()
            .to_string(),
    );
    assert_eq!(
        conditions.len(),
        3,
        "each participant got another condition: {conditions:?}"
    );

    admin_page(&walk, &browser);

    drop(browser);
    drop(driver);
    let data = walk.data.clone();
    let record = record_of(&data, "e2e-walker");
    walk.stop();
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
    // The practice game twice: played (the onion only), then skipped.
    assert_eq!(
        played,
        ["finished", "aborted", "finished", "finished", "finished"]
    );
    assert_eq!(
        record["games"][1]["outcome"]["reason"],
        study::journey::SKIPPED
    );
    println!(
        "study walk in Chromium took {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn a_phone_is_asked_to_use_a_computer_and_the_refusal_is_recorded() {
    let Some(driver) = tools() else { return };
    let walk = Walk::start("phone", "e2e-study.toml", &study_file(), "study-");
    let browser = Session::headless_chromium_mobile(
        &driver,
        &which("chromium").unwrap(),
        &walk.tmp.join("phone"),
        (390, 844),
        3.0,
        PHONE_UA,
    )
    .expect("chromium starts emulating a phone");
    browser
        .goto(&format!("{}/?participant=e2e-phone", walk.base))
        .unwrap();
    at_stage(&browser, "device");
    let why = text_of(&browser, "device");
    assert!(why.contains("computer"), "{why}");
    walk.shot(&browser, "phone-01-device-check");
    let path = walk.data.join(study::refusals::REFUSALS_FILE);
    let deadline = Instant::now() + WAIT;
    let lines = loop {
        let lines = study::refusals::read_refusals(&walk.data).unwrap();
        if !lines.is_empty() || Instant::now() > deadline {
            break lines;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(lines.len(), 1, "one refusal in {}", path.display());
    let r = &lines[0].refusal;
    assert_eq!(r.participant.as_deref(), Some("e2e-phone"));
    assert!(r.reasons.contains(&"small-window".to_string()), "{r:?}");
    assert!(r.reasons.contains(&"touch-only".to_string()), "{r:?}");
    assert_eq!(
        (r.width, r.height),
        (390, 844),
        "the phone's true size: {r:?}"
    );
    assert!(r.user_agent.contains("iPhone"), "{r:?}");
    // A reload shows the same page and does not record the refusal twice.
    browser.goto(&format!("{}/study/", walk.base)).unwrap();
    at_stage(&browser, "device");
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(study::refusals::read_refusals(&walk.data).unwrap().len(), 1);
    drop(browser);
    drop(driver);
    walk.stop();
}

/// The admin page: nothing but the login before logging in; then the participants, and one
/// participant's record with their seeds exactly as on disk and a replay link per game.
fn admin_page(walk: &Walk, browser: &Session) {
    browser.goto(&format!("{}/admin", walk.base)).unwrap();
    browser
        .wait_for("!document.getElementById('login').hidden", WAIT)
        .expect("the admin page asks for the token");
    let links = js(
        browser,
        "return document.getElementById('admin-links').hidden;",
    );
    assert_eq!(
        links,
        json!(true),
        "no download or log-out link on the login screen"
    );
    walk.shot(browser, "desktop-12-admin-login");
    let token = browser.find("#token").unwrap();
    browser.send_keys(&token, ADMIN_TOKEN).unwrap();
    let login = browser.find("#login-form button").unwrap();
    browser.click(&login).unwrap();
    let rows = browser
        .wait_for(
            "!document.getElementById('overview').hidden \
             && document.getElementById('participants').textContent",
            WAIT,
        )
        .expect("the admin page lists the participants");
    let rows = rows.as_str().unwrap();
    assert!(
        rows.contains("e2e-walker") && rows.contains("complete"),
        "{rows}"
    );
    let chart = text_of(browser, "chart");
    assert!(chart.contains("1 complete"), "{chart}");
    walk.shot(browser, "desktop-13-admin-overview");
    // The purge button asks first (saying how many it would delete), then reports; every
    // participant here consented, so none goes.
    js(
        browser,
        "window.__asked = null; window.confirm = (m) => { window.__asked = m; return true; }; \
         document.getElementById('purge-minutes').value = '0'; return null;",
    );
    click(browser, "purge");
    let purged = browser
        .wait_for("document.getElementById('purge-result').textContent", WAIT)
        .expect("the purge reports");
    assert_eq!(purged, json!("Purged 0 participant(s)."));
    let asked = js(browser, "return window.__asked;");
    assert!(asked.as_str().unwrap().contains("(about 0 now)"), "{asked}");
    let summary = browser.find("#csv-box summary").unwrap();
    browser.click(&summary).unwrap();
    let tables = browser
        .wait_for(
            "document.querySelectorAll('#csv table').length > 0 \
             && [...document.querySelectorAll('#csv h4')].map((h) => h.textContent).join(' | ')",
            WAIT,
        )
        .expect("the CSV tables are previewed");
    assert!(tables.as_str().unwrap().contains("games.csv"), "{tables}");
    let open = browser
        .wait_for(
            "[...document.querySelectorAll('#participants tr')].findIndex((tr) => tr.textContent.startsWith('e2e-walker')) + 1",
            WAIT,
        )
        .unwrap();
    let link = browser
        .find(&format!("#participants tr:nth-child({open}) a"))
        .unwrap();
    browser.click(&link).unwrap();
    let seeds = browser
        .wait_for(
            "!document.getElementById('detail').hidden \
             && document.getElementById('detail-id').textContent === 'e2e-walker' \
             && document.querySelectorAll('#games tr').length > 0 \
             && [...document.querySelectorAll('#games tr')].map((tr) => tr.children[4].textContent)",
            WAIT,
        )
        .unwrap_or_else(|e| {
            let html = js(browser, "return document.getElementById('detail').outerHTML.slice(0, 3000);");
            panic!("the participant's games are listed: {e}: {html}")
        });
    let on_disk: Vec<String> = record_of(&walk.data, "e2e-walker")["games"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["seed"].as_u64().expect("a u64 seed").to_string())
        .collect();
    assert_eq!(seeds, json!(on_disk), "seeds shown exactly as on disk");
    let replays = js(
        browser,
        "return document.querySelectorAll('#games a[href^=\"/replay.html?log=\"]').length;",
    );
    assert_eq!(replays, json!(4), "a replay link for every game played");
    // The practice game's two attempts: what the checklist found, then the skip.
    let outcomes = js(
        browser,
        "return [...document.querySelectorAll('#games tr')].map((tr) => tr.children[7].textContent);",
    );
    let recorded = &record_of(&walk.data, "e2e-walker")["games"][0]["outcome"]["tasks_done"];
    let first = outcomes[0].as_str().unwrap();
    assert_eq!(
        first.contains("checklist: pick-up-onion"),
        !recorded.is_null(),
        "{first} vs {recorded}"
    );
    assert_eq!(outcomes[1], json!("aborted: skipped by the participant"));
    walk.shot(browser, "desktop-14-admin-participant");
}

/// Back at the practice card after a game that cannot have done the second checklist task (the
/// walk's keys at most pick up an onion): the card ticks what the server recorded for that game
/// and asks again; the participant skips.
fn skip_practice(walk: &Walk, browser: &Session, shot: bool) {
    let ticked = browser
        .wait_for(
            "!document.getElementById('game-tasks').hidden && !document.getElementById('tasks-again').hidden \
             && [...document.querySelectorAll('#task-list li')].map((li) => `${li.className}:${li.textContent}`)",
            WAIT,
        )
        .expect("the checklist shows what the server found done");
    let ticked: Vec<String> = serde_json::from_value(ticked).unwrap();
    assert_eq!(ticked.len(), 2, "{ticked:?}");
    let who = js(browser, "return window.coachStudy.view.participant;");
    let record = record_of(&walk.data, who.as_str().unwrap());
    let recorded = &record["games"]
        .as_array()
        .unwrap()
        .iter()
        .rev()
        .find(|g| g["outcome"]["status"] == "finished")
        .unwrap()["outcome"]["tasks_done"];
    let onion = recorded == &json!(["pick-up-onion"]);
    assert!(onion || recorded.is_null(), "at most the onion: {recorded}");
    let mark = if onion { "done:" } else { ":" };
    assert!(
        ticked[0].starts_with(&format!("{mark}Pick up an onion")),
        "{ticked:?} vs {recorded}"
    );
    assert!(ticked[1].starts_with(":Put it in the pot"), "{ticked:?}");
    if shot {
        walk.shot(browser, "desktop-04b-practice-checklist");
    }
    js(browser, "window.confirm = () => true; return null;");
    browser
        .wait_for(
            "!document.getElementById('skip-box').hidden && !document.getElementById('skip').disabled",
            WAIT,
        )
        .expect("skipping is allowed at once (skip_after_s = 0)");
    click(browser, "skip");
    browser
        .wait_for("window.coachStudy.view.stage !== 'tutorial'", WAIT)
        .expect("skipping moves on");
}

/// A game started elsewhere (the play request of another tab) is offered as "continue here".
fn second_tab_is_offered_as_continue(browser: &Session) {
    js(
        browser,
        "window.__played = null; fetch('/study/api/play', {method: 'POST'}).then((r) => { window.__played = r.status; }); return null;",
    );
    browser
        .wait_for("window.__played", WAIT)
        .expect("the game starts");
    browser
        .execute("location.reload(); return null;", json!([]))
        .unwrap();
    let label = browser
        .wait_for(
            "!document.getElementById('game').hidden && !document.getElementById('game-running').hidden \
             && document.getElementById('play').textContent",
            WAIT,
        )
        .expect("the running game is offered");
    assert_eq!(label, json!("Continue the game here"));
}

/// The game card's labels: the study's role names (never a role id), "Your job" once, the focus
/// on the title.
fn game_card_labels(browser: &Session, texts: &study::texts::PageTexts) -> String {
    at_stage(browser, "game");
    let view = js(browser, "return window.coachStudy.view;");
    let g = &view["game"];
    let you = g["roles"][g["you"].as_u64().unwrap() as usize]
        .as_str()
        .unwrap()
        .to_string();
    let shown = text_of(browser, "game-you");
    assert_eq!(
        shown, texts.roles[&you],
        "the card names the participant's job ({you})"
    );
    let robot = text_of(browser, "game-robot");
    assert!(
        texts.roles.values().any(|v| *v == robot),
        "the robot's job is a label, not an id: {robot}"
    );
    // textContent: innerText would give the label's CSS upper case.
    let card = js(
        browser,
        "return document.getElementById('game').textContent;",
    );
    let card = card.as_str().unwrap();
    assert_eq!(card.matches("Your job").count(), 1, "{card}");
    assert!(
        card.contains("seconds"),
        "the card gives the length: {card}"
    );
    you
}

/// From a game card: checks its labels, starts the game, checks the play page (game and time
/// left, the job banner), plays a few keys, sees the countdown back, goes back.
fn play_one(walk: &Walk, browser: &Session, texts: &study::texts::PageTexts, n: usize) -> String {
    let you = game_card_labels(browser, texts);
    let title = text_of(browser, "game-title");
    if n < 4 {
        walk.shot(browser, &format!("desktop-{:02}-card-{n}", 4 + n));
    }
    open_play_page(browser);
    assert_eq!(
        text_of(browser, "where"),
        title,
        "the play page names the game"
    );
    let banner = text_of(browser, "role");
    assert!(
        banner.starts_with(&format!("Your job: {} · Robot: ", texts.roles[&you])),
        "{banner}"
    );
    browser
        .press(
            &[Key::Enter],
            Duration::from_millis(30),
            Duration::from_millis(100),
        )
        .unwrap();
    let time = browser
        .wait_for(
            "window.coach.game.started && /^\\d+:\\d\\d$/.test(document.getElementById('time').textContent) \
             && document.getElementById('time').textContent",
            WAIT,
        )
        .expect("the play page shows the time left");
    assert!(time.as_str().unwrap().starts_with("0:"), "{time}");
    if n == 0 {
        walk.shot(browser, "desktop-05-play");
        play_page_speaks_only_when_it_matters(browser);
    }
    browser
        .press(
            &[Key::Up, Key::Left, Key::Space],
            Duration::from_millis(30),
            Duration::from_millis(120),
        )
        .unwrap();
    let notice = browser
        .wait_for(
            "!document.getElementById('back').hidden && document.getElementById('overlay-text').textContent",
            WAIT,
        )
        .expect("the end of the game says it goes back");
    assert!(
        notice
            .as_str()
            .unwrap()
            .contains("Back to the study page in"),
        "{notice}"
    );
    if n == 0 {
        walk.shot(browser, "desktop-06-game-over");
    }
    click(browser, "back");
    browser
        .wait_for("location.pathname === '/study/'", WAIT)
        .expect("back on the journey page after the game");
    title
}

/// The play page's accessibility: the only live regions are the announcer (role, game over) and the
/// kitchen's description (not the score panel, which changes every tick); the canvas has a text
/// alternative, and "Describe the kitchen" says in words where the participant is.
fn play_page_speaks_only_when_it_matters(browser: &Session) {
    let live = js(
        browser,
        "return [...document.querySelectorAll('[aria-live]')].map((e) => e.id);",
    );
    assert_eq!(live, json!(["announce", "description"]), "live regions");
    let label = js(
        browser,
        "return document.getElementById('kitchen').getAttribute('aria-label');",
    );
    assert!(
        label.as_str().unwrap().contains("described in words"),
        "{label}"
    );
    // A script click keeps the keyboard focus where the game's keys go.
    js(
        browser,
        "document.getElementById('describe').click(); return null;",
    );
    let said = browser
        .wait_for(
            "!document.getElementById('description').hidden && document.getElementById('description').textContent",
            WAIT,
        )
        .expect("the kitchen is described in words");
    assert!(
        said.as_str()
            .unwrap()
            .contains("You are at column 2, row 3"),
        "{said}"
    );
}
