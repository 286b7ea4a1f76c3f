//! Issue 21's participant journey in real headless Chromium: a phone first, then the computer (the
//! same Prolific link is let in, the refusal stays recorded), texts that fit a fully-assistive
//! condition, a game card that says how long Start may wait, a second tab continuing a running
//! game without a Start box over it, the Back button from a game card and from the completion page
//! (back to the study, never a page reconnecting for ever), progress pills that say what was
//! skipped and stay on one line, a two-line job banner at 1280×800 without scrolling, the
//! completion page naming the platform, a line about the participant's own part after each game,
//! the favicon, and the replay viewer's pause glyph.
//!
//! Screenshots go to `target/e2e/journey-*.png`. Skips (saying why) without chromium/chromedriver;
//! fails under CI.

use crate::support;

use e2e::{which, Key, Session};
use serde_json::json;
use std::time::{Duration, Instant};
use support::*;

const PHONE_UA: &str =
    "Mozilla/5.0 (iPhone; CPU iPhone OS 17_0 like Mac OS X) AppleWebKit/605.1.15 \
                        (KHTML, like Gecko) Version/17.0 Mobile/15E148 Safari/604.1";

/// One fully-assistive condition; a practice game long enough to be running when a second tab
/// takes it over; a long job name so that the play page's banner takes two lines.
const STUDY: &str = r#"
[study]
name = "e2e-journey"
seed = 5
tick_ms = 50

[completion]
code = "E2E-PAID"

[tutorial]
layout = "cramped_room"
steps = 200
robot = "stay"
skip_after_s = 0

[training]
layout = "teaching_kitchen"
games = 1
rounds_per_game = 1
round_steps = 20

[evaluation]
layout = "teaching_kitchen"
games = 1
steps = 20
partner = "greedy"

[[conditions]]
name = "fully-assistive"
teacher = "fully-assistive"

[[survey]]
id = "comments"
kind = "text"
text = "Comments?"
required = false

[texts]
researcher = "Dr E. Tester, Example University"
contact = "study@example.org"
ethics = "Example University ethics board, ref. E2E-021"

[texts.roles]
"whole task" = "cook and serve soups: take onions to the pots, start them cooking, then put each cooked soup on a dish and serve it"
"#;

const LINK: &str = "?PROLIFIC_PID=e2e-mover&STUDY_ID=s1&SESSION_ID=x1";

#[test]
fn a_participant_goes_from_phone_to_computer_and_back_and_forth_in_headless_chromium() {
    let Some(driver) = tools() else { return };
    let walk = Walk::start("journey", "e2e-journey.toml", STUDY, "journey-");
    let base = &walk.base;

    // 1. The phone: refused before consent, and recorded.
    let phone = Session::headless_chromium_mobile(
        &driver,
        &which("chromium").unwrap(),
        &walk.tmp.join("phone"),
        (390, 844),
        3.0,
        PHONE_UA,
    )
    .expect("chromium starts emulating a phone");
    phone.goto(&format!("{base}/{LINK}")).unwrap();
    at_stage(&phone, "device");
    assert!(text_of(&phone, "device").contains("open the same link on a computer"));
    let deadline = Instant::now() + WAIT;
    while study::refusals::read_refusals(&walk.data)
        .unwrap()
        .is_empty()
    {
        assert!(Instant::now() < deadline, "the refusal is recorded");
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(phone);

    // 2. The same link on the computer: the study, not "already in use".
    let browser = walk.browser(&driver, "computer", (1280, 800));
    browser.goto(&format!("{base}/{LINK}")).unwrap();
    at_stage(&browser, "landing");
    walk.shot(&browser, "01-landing-after-phone");
    click(&browser, "begin");
    at_stage(&browser, "consent");
    let consent = text_of(&browser, "consent");
    assert!(consent.contains("Dr E. Tester"), "{consent}");
    assert!(
        !consent.contains("pilot text"),
        "details set, no pilot note: {consent}"
    );
    click(&browser, "agree");
    at_stage(&browser, "instructions");
    let told = text_of(&browser, "instructions-text");
    assert!(
        !told.contains("one job") && told.contains("do the whole task by itself"),
        "the fully-assistive participant is told what the robot does: {told}"
    );
    walk.shot(&browser, "02-instructions-fully-assistive");
    click(&browser, "instructions-done");
    assert_eq!(
        study::refusals::read_refusals(&walk.data).unwrap().len(),
        1,
        "the refusal stays"
    );

    // 3. The practice card says Start must be pressed in time, and how long.
    assert_eq!(game_or_survey(&browser), "tutorial");
    at_stage(&browser, "game");
    let length = text_of(&browser, "game-length");
    assert!(length.contains("press Start within 60 seconds"), "{length}");
    // The favicon is there (no 404 in the console).
    let icon = js(
        &browser,
        "return fetch('/favicon.ico').then((r) => [r.status, r.headers.get('content-type')]);",
    );
    assert_eq!(icon, json!([200, "image/x-icon"]));

    // 4. A second tab: the game runs in "another tab" (a socket of this page, started), the card
    // offers to continue it, and the play page then shows the running kitchen, no Start box.
    js(
        &browser,
        "window.__other = null; \
         fetch('/study/api/play', {method: 'POST'}).then((r) => r.json()).then(({ token }) => { \
           const ws = new WebSocket(`ws://${location.host}/ws?token=${token}`); \
           ws.onmessage = (m) => { const t = JSON.parse(m.data).type; \
             if (t === 'welcome') ws.send(JSON.stringify({type: 'start', v: 1})); \
             if (t === 'state') window.__other = 'running'; }; \
           window.__ws = ws; }); \
         return null;",
    );
    browser
        .wait_for("window.__other === 'running'", WAIT)
        .expect("the other tab's game runs");
    browser
        .execute("location.reload(); return null;", json!([]))
        .unwrap();
    let running = browser
        .wait_for(
            "!document.getElementById('game').hidden && !document.getElementById('game-running').hidden \
             && document.getElementById('game-running').textContent",
            WAIT,
        )
        .expect("the running game is offered");
    assert!(
        !running.as_str().unwrap().contains("perhaps in another tab"),
        "{running}"
    );
    walk.shot(&browser, "03-continue-card");
    click(&browser, "play");
    browser
        .wait_for(
            "location.pathname === '/index.html' && window.coach && window.coach.game.started \
             && window.coach.game.tick > 0",
            WAIT,
        )
        .expect("the play page joins the running game");
    std::thread::sleep(Duration::from_millis(400));
    let boxed = js(
        &browser,
        "return [document.getElementById('overlay').hidden, document.getElementById('start').hidden];",
    );
    assert_eq!(
        boxed,
        json!([true, true]),
        "no Start box over a running game"
    );
    // 1280×800 with the job banner on two lines: nothing scrolls.
    let fit = js(
        &browser,
        "const r = document.getElementById('role'); const cs = getComputedStyle(r); \
         const line = parseFloat(cs.lineHeight) || 1.4 * parseFloat(cs.fontSize); \
         return [r.getBoundingClientRect().height > 1.6 * line, \
                 document.documentElement.scrollHeight <= window.innerHeight, \
                 document.documentElement.scrollHeight, window.innerHeight];",
    );
    assert_eq!(fit[0], json!(true), "the banner wraps: {fit}");
    assert_eq!(fit[1], json!(true), "the page does not scroll: {fit}");
    walk.shot(&browser, "04-continued-two-line-banner");
    // Play the practice to its end, pressing keys.
    let deadline = Instant::now() + Duration::from_secs(40);
    while js(&browser, "return window.coach.game.over;") != json!(true) {
        assert!(Instant::now() < deadline, "the practice game ends");
        browser
            .press(
                &[Key::Up, Key::Left, Key::Space, Key::Down, Key::Right],
                Duration::from_millis(30),
                Duration::from_millis(60),
            )
            .unwrap();
    }
    click(&browser, "back");
    browser
        .wait_for("location.pathname === '/study/'", WAIT)
        .expect("back on the study page");

    // 5. The next card tells the participant their own part in the last game.
    assert_eq!(game_or_survey(&browser), "training");
    at_stage(&browser, "game");
    let last = text_of(&browser, "last-game");
    assert!(
        last.starts_with("Your last game:") && last.contains(" You "),
        "{last}"
    );
    assert!(last.contains("the robot"), "{last}");
    walk.shot(&browser, "05-card-with-last-game");

    // 6. The Back button from a game card: the ended game's play page goes back to the study.
    back_returns_to_the_study(&browser, "game");

    // Play the training round and the final game.
    for _ in 0..2 {
        assert_ne!(game_or_survey(&browser), "survey");
        open_play_page(&browser);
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
            .wait_for("!document.getElementById('back').hidden", WAIT)
            .expect("the game ends");
        click(&browser, "back");
        browser
            .wait_for("location.pathname === '/study/'", WAIT)
            .unwrap();
    }
    assert_eq!(game_or_survey(&browser), "survey");
    at_stage(&browser, "survey");
    pills_on_one_line(&browser);
    click(&browser, "survey-submit");

    // 7. Completion: the platform named, the pills on one line, and Back leads here again.
    at_stage(&browser, "complete");
    assert_eq!(text_of(&browser, "code"), "E2E-PAID");
    assert_eq!(
        text_of(&browser, "platform-line"),
        "Enter this code on Prolific to finish and be paid."
    );
    assert!(text_of(&browser, "last-game-done").contains(" You "));
    pills_on_one_line(&browser);
    walk.shot(&browser, "06-complete-prolific");
    back_returns_to_the_study(&browser, "complete");

    // 8. The replay viewer's pause label is drawn with a real glyph (not the missing-glyph box).
    browser.goto(&format!("{base}/replay.html")).unwrap();
    let glyphs = js(
        &browser,
        "return fetch('/replay.js').then((r) => r.text()).then((src) => { \
         const m = /textContent = '(.) pause'/.exec(src); \
         const c = document.createElement('canvas'); c.width = 40; c.height = 40; const g = c.getContext('2d'); \
         const font = getComputedStyle(document.getElementById('play')).font; \
         const draw = (ch) => { g.clearRect(0, 0, 40, 40); g.font = font; g.fillText(ch, 4, 30); \
           return [...g.getImageData(0, 0, 40, 40).data].join(','); }; \
         return [m && m[1], m ? draw(m[1]) === draw('\\u{E000}') : null, draw('\\u{23F8}') === draw('\\u{E000}')]; });",
    );
    assert_ne!(glyphs[0], json!(null), "the pause label is found: {glyphs}");
    assert_eq!(
        glyphs[1],
        json!(false),
        "the pause glyph is drawn: {glyphs}"
    );
    println!("the old ⏸ glyph is missing in this browser: {}", glyphs[2]);

    drop(browser);
    drop(driver);
    let record = record_of(&walk.data, "e2e-mover");
    walk.stop();
    assert_eq!(record["stage"]["stage"], "complete");
}

/// The participant presses Back from section `from`: the play page it lands on (its game over)
/// leads back to the study page at once, showing `from` again (never reconnecting for ever).
fn back_returns_to_the_study(browser: &Session, from: &str) {
    js(
        browser,
        "window.__before = true; history.back(); return null;",
    );
    browser
        .wait_for(
            "!window.__before && location.pathname === '/study/' && document.readyState === 'complete'",
            WAIT,
        )
        .unwrap_or_else(|e| {
            let at = js(browser, "return [location.href, document.getElementById('overlay-text')?.textContent];");
            panic!("Back from {from} ends on the study page: {e} (at {at})")
        });
    at_stage(browser, from);
}

/// Every progress pill on one line (the same top).
fn pills_on_one_line(browser: &Session) {
    let tops = js(
        browser,
        "return [...document.querySelectorAll('#parts li')].map((li) => Math.round(li.getBoundingClientRect().top));",
    );
    let tops: Vec<i64> = serde_json::from_value(tops).unwrap();
    assert!(tops.len() >= 6, "{tops:?}");
    assert!(
        tops.windows(2).all(|w| w[0] == w[1]),
        "the pills wrap: {tops:?}"
    );
}
