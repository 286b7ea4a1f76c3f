//! Who sees what: declining consent, the participant cookie (an id alone grants nothing), the admin
//! token, and the admin's downloads (only the files the server lists; nothing from a request path).

use crate::study_support;

use serde_json::{json, Value};
use study_support::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn declining_consent_ends_politely_and_is_recorded() {
    let data = data_dir("decline");
    let server = start(&data).await;
    let mut b = Browser::new(server.server.addr);
    b.ok("POST", "/study/api/enter", json!({"participant": "nope"}))
        .await;
    b.ok("POST", "/study/api/advance", json!({"event": "begin"}))
        .await;
    let v = b
        .ok(
            "POST",
            "/study/api/advance",
            json!({"event": "consent", "agreed": false}),
        )
        .await;
    assert_eq!(v["stage"], "declined");
    // Nothing more can happen, and no condition was used up.
    let r = b.call("POST", "/study/api/play", Value::Null).await;
    assert_eq!(r.status, 409, "{}", r.body);
    assert_eq!(server.study.service.store().counts(), vec![0, 0, 0]);
    server.stop().await.unwrap();
    let record: Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("participants/nope/study.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(record["consent"]["agreed"], false);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_participant_id_alone_grants_nothing() {
    let data = data_dir("ids");
    let server = start(&data).await;
    let addr = server.server.addr;
    let mut alice = Browser::new(addr);
    arrive(&mut alice, "alice").await;
    assert!(alice
        .cookie
        .as_deref()
        .unwrap()
        .starts_with("coach_study=alice."));

    // Someone else with alice's id, from another browser: refused, with no cookie set.
    let mut mallory = Browser::new(addr);
    let r = mallory
        .call("POST", "/study/api/enter", json!({"participant": "alice"}))
        .await;
    assert_eq!(r.status, 409, "{}", r.body);
    assert!(mallory.cookie.is_none());
    // A forged cookie naming alice, and no cookie at all: no session.
    for cookie in [
        "coach_study=alice.00000000000000000000000000000000",
        "coach_study=alice",
        "",
    ] {
        let r = request(addr, "GET", "/study/api/state", "", &[("Cookie", cookie)]).await;
        assert_eq!(r.status, 401, "{cookie}: {}", r.body);
        let r = request(addr, "POST", "/study/api/play", "", &[("Cookie", cookie)]).await;
        assert_eq!(r.status, 401, "{cookie}: {}", r.body);
    }
    // Alice's own browser comes back with the same link: resumed.
    let v = alice
        .ok("POST", "/study/api/enter", json!({"participant": "alice"}))
        .await;
    assert_eq!(v["stage"], "tutorial");
    // The page may not send the server's own events.
    let r = alice
        .call(
            "POST",
            "/study/api/advance",
            json!({"event": "game-ended", "log": "tutorial.1.jsonl",
            "outcome": {"status": "aborted", "reason": "x"}}),
        )
        .await;
    assert_eq!(r.status, 409, "{}", r.body);
    // Bad entry links are refused with the reason.
    let r = mallory
        .call("POST", "/study/api/enter", json!({"participant": "../etc"}))
        .await;
    assert_eq!(r.status, 400, "{}", r.body);
    assert!(r.body.contains("participant"), "{}", r.body);

    // The admin's resume link moves alice to a new device.
    let bearer = format!("Bearer {ADMIN}");
    let d = request(
        addr,
        "POST",
        "/admin/api/participants/alice/resume-link",
        "{}",
        &[("Authorization", &bearer)],
    )
    .await;
    assert_eq!(d.status, 200, "{}", d.body);
    let link = d.json()["resume_link"].as_str().unwrap().to_string();
    let mut phone = Browser::new(addr);
    let r = phone.call("GET", &link, Value::Null).await;
    assert_eq!(r.status, 303, "{}", r.body);
    let v = phone.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["participant"], "alice");
    server.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_admin_pages_need_the_token_and_serve_only_listed_files() {
    let data = data_dir("admin");
    let server = start(&data).await;
    let addr = server.server.addr;
    let mut b = Browser::new(addr);
    let mut st = Student::new(2);
    arrive(&mut b, "p1").await;
    let p = b.ok("POST", "/study/api/play", Value::Null).await;
    let token = p["token"].as_str().unwrap().to_string();

    let bearer = format!("Bearer {ADMIN}");
    let auth = [("Authorization", bearer.as_str())];
    for path in [
        "/admin/api/overview",
        "/admin/api/participants/p1",
        "/admin/api/data.tar",
        "/admin/api/tables",
    ] {
        assert_eq!(
            request(addr, "GET", path, "", &[]).await.status,
            401,
            "{path}"
        );
        let wrong = [("Authorization", "Bearer test-admin-token-0123456780")];
        assert_eq!(
            request(addr, "GET", path, "", &wrong).await.status,
            401,
            "{path}"
        );
    }
    // The live view while the game waits for its start, then after some play.
    let live = request(addr, "GET", "/admin/api/participants/p1/live", "", &auth).await;
    assert_eq!(live.status, 200, "{}", live.body);
    let live = live.json();
    assert_eq!(live["playing"], true);
    // Who plays which seat (the pages label chefs from it), and the recipe size of the layout.
    assert_eq!(
        live["people"],
        json!([{"player": live["player"], "participant": "p1"}]),
        "{live}"
    );
    assert_eq!(live["layout"]["max_ingredients"], 3, "{live}");
    play_game(addr, &token, None, &mut st).await;

    let o = request(addr, "GET", "/admin/api/overview", "", &auth)
        .await
        .json();
    assert_eq!(o["conditions"].as_array().unwrap().len(), 3);
    assert_eq!(o["participants"][0]["participant"], "p1");
    assert!(o["participants"][0]["condition"].is_string());

    // Login form: the token once, then a session cookie.
    let bad = request(
        addr,
        "POST",
        "/admin/api/login",
        &json!({"token": "nope"}).to_string(),
        &[],
    )
    .await;
    assert_eq!(bad.status, 401);
    let ok = request(
        addr,
        "POST",
        "/admin/api/login",
        &json!({"token": ADMIN}).to_string(),
        &[],
    )
    .await;
    assert_eq!(ok.status, 200);
    let cookie = ok
        .header("set-cookie")
        .unwrap()
        .split(';')
        .next()
        .unwrap()
        .to_string();
    assert!(cookie.starts_with("coach_admin="));
    let o = request(
        addr,
        "GET",
        "/admin/api/overview",
        "",
        &[("Cookie", &cookie)],
    )
    .await;
    assert_eq!(o.status, 200);
    // A participant's cookie is not an admin's.
    let pc = b.cookie.clone().unwrap();
    assert_eq!(
        request(addr, "GET", "/admin/api/overview", "", &[("Cookie", &pc)])
            .await
            .status,
        401
    );

    let d = request(addr, "GET", "/admin/api/participants/p1", "", &auth)
        .await
        .json();
    let files: Vec<&str> = d["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert!(
        files.contains(&"study.json") && files.contains(&"tutorial.1.jsonl"),
        "{files:?}"
    );
    assert!(!files.contains(&"access.key"));
    let f = request(
        addr,
        "GET",
        "/admin/api/participants/p1/files/tutorial.1.jsonl",
        "",
        &auth,
    )
    .await;
    assert_eq!(f.status, 200);
    assert!(sessionlog::read(&f.body).unwrap().is_complete());
    for path in [
        "/admin/api/participants/p1/files/access.key",
        "/admin/api/participants/p1/files/..%2Fp1%2Fstudy.json",
        "/admin/api/participants/p1/files/..%2F..%2Fassignments.jsonl",
        "/admin/api/participants/..%2F..%2F/files/study.lock",
        "/admin/api/participants/nobody/files/study.json",
    ] {
        let r = request(addr, "GET", path, "", &auth).await;
        assert_eq!(r.status, 404, "{path}: {}", r.body);
    }
    let tar = request(addr, "GET", "/admin/api/data.tar", "", &auth).await;
    assert_eq!(tar.status, 200);
    for name in [
        "study-data/assignments.jsonl",
        "study-data/participants/p1/study.json",
        "study-data/participants/p1/tutorial.1.jsonl",
        "study-data/tables/games.csv",
    ] {
        assert!(tar.body.contains(name), "{name} missing from the archive");
    }
    assert!(!tar.body.contains("access.key"));
    server.stop().await.unwrap();
}

#[tokio::test]
async fn without_a_token_the_admin_pages_do_not_exist() {
    let data = data_dir("noadmin");
    let text = study_toml(2, 40, 40).replace(
        &format!("token = \"{ADMIN}\""),
        "token_env = \"COACH_TEST_UNSET_TOKEN_VAR\"",
    );
    let study = study::StudyConfig::parse("t.toml", &text).unwrap();
    let server = server::study_web::start_study(server_config(&data), study)
        .await
        .unwrap();
    let r = request(
        server.server.addr,
        "GET",
        "/admin/api/overview",
        "",
        &[("Authorization", "Bearer x")],
    )
    .await;
    assert_eq!(r.status, 404);
    // The landing page redirect keeps the entry link's ids.
    let r = request(
        server.server.addr,
        "GET",
        "/?PROLIFIC_PID=abc&STUDY_ID=s&SESSION_ID=t",
        "",
        &[],
    )
    .await;
    assert_eq!(r.status, 303);
    assert_eq!(
        r.header("location"),
        Some("/study/?PROLIFIC_PID=abc&STUDY_ID=s&SESSION_ID=t")
    );
    server.stop().await.unwrap();
}
