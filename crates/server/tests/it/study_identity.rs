//! Participant identity: with `[links] signed` only the holder of an id's signed link can enter with
//! it; completion codes are per participant and verify with the study secret; a finished participant
//! opening their link in another browser is shown their code; the admin can release an id someone
//! else took, so the real person gets in.

use crate::study_support;

use serde_json::{json, Value};
use study_support::*;

const SECRET: &str = "the-study-secret-0123456789";

async fn start_signed(name: &str) -> server::study_web::StudyServer {
    let data = data_dir(name);
    let text = study_toml(1, 20, 20)
        .replace(
            "[admin]",
            &format!("[links]\nsecret = \"{SECRET}\"\nsigned = true\nper_participant_codes = true\n\n[admin]"),
        )
        .replace(
            "code = \"TEST-CODE\"",
            "code = \"TEST-CODE\"\nredirect_url = \"https://example.org/done?cc={code}\"",
        );
    let study = study::StudyConfig::parse("t.toml", &text).unwrap();
    server::study_web::start_study(server_config(&data), study)
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_signed_links_enter_and_codes_are_per_participant() {
    let server = start_signed("signed").await;
    let addr = server.server.addr;
    // No sig, a wrong sig, another participant's sig: refused, and nothing is created.
    let sign = |id: &str| study::links::sign_entry(SECRET, "test-study", [("participant", id)]);
    let alice_sig = sign("alice");
    for body in [
        json!({"participant": "alice"}),
        json!({"participant": "alice", "sig": format!("v2-{}", "0".repeat(32))}),
        json!({"participant": "alice", "sig": sign("bob")}),
    ] {
        let r = Browser::new(addr)
            .call("POST", "/study/api/enter", body)
            .await;
        assert_eq!(r.status, 403, "{}", r.body);
        assert_eq!(r.json()["error"], "bad_link");
    }
    assert!(!server
        .study
        .service
        .store()
        .participant_dir(&study::ParticipantId::new("alice").unwrap())
        .exists());
    let mut b = Browser::new(addr);
    let v = b
        .ok(
            "POST",
            "/study/api/enter",
            json!({"participant": "alice", "sig": alice_sig}),
        )
        .await;
    assert_eq!(v["stage"], "landing");
    for e in [
        json!({"event": "begin"}),
        json!({"event": "consent", "agreed": true}),
        json!({"event": "instructions-done"}),
    ] {
        b.ok("POST", "/study/api/advance", e).await;
    }
    let mut st = Student::new(9);
    let (_, last) = finish(&mut b, &mut st).await;
    assert_eq!(last["stage"], "complete", "{last}");
    let code = last["completion"]["code"].as_str().unwrap();
    assert_eq!(
        code,
        study::links::completion_code("TEST-CODE", SECRET, "alice")
    );
    assert!(study::links::verify_code(
        "TEST-CODE",
        SECRET,
        "alice",
        code
    ));
    assert!(!study::links::verify_code("TEST-CODE", SECRET, "bob", code));
    assert_eq!(
        last["completion"]["redirect_url"],
        format!("https://example.org/done?cc={code}"),
        "the redirect carries this participant's code"
    );

    // Finished, then her signed link in another browser (no cookie): her code, not "in use", and
    // no session (the new browser still cannot read her state); an unsigned guess stays refused.
    let mut other = Browser::new(addr);
    let r = other
        .call(
            "POST",
            "/study/api/enter",
            json!({"participant": "alice", "sig": alice_sig}),
        )
        .await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["stage"], "complete", "{}", r.body);
    assert_eq!(r.json()["completion"]["code"], code, "{}", r.body);
    assert!(r.header("set-cookie").is_none(), "no session is issued");
    let r = other.call("GET", "/study/api/state", Value::Null).await;
    assert_eq!(r.status, 401, "{}", r.body);
    let r = Browser::new(addr)
        .call("POST", "/study/api/enter", json!({"participant": "alice"}))
        .await;
    assert_eq!(r.status, 403, "{}", r.body);
    server.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_taken_id_is_explained_and_the_admin_can_release_it() {
    let data = data_dir("release");
    let server = start(&data).await;
    let addr = server.server.addr;
    let mut squatter = Browser::new(addr);
    // Consented, so the id is held (before consent it would move to the next browser).
    arrive(&mut squatter, "carol").await;
    let mut carol = Browser::new(addr);
    let r = carol
        .call("POST", "/study/api/enter", json!({"participant": "carol"}))
        .await;
    assert_eq!(r.status, 409);
    assert_eq!(r.json()["error"], "id_in_use");
    assert!(r.json()["message"]
        .as_str()
        .unwrap()
        .contains("contact the researchers"));

    let bearer = format!("Bearer {ADMIN}");
    let auth = [("Authorization", bearer.as_str())];
    let rel = request(
        addr,
        "POST",
        "/admin/api/participants/carol/release",
        "",
        &auth,
    )
    .await;
    assert_eq!(rel.status, 200, "{}", rel.body);
    assert_eq!(rel.json()["released"], true);
    // Without the token, nothing is released.
    let r = request(
        addr,
        "POST",
        "/admin/api/participants/carol/release",
        "",
        &[],
    )
    .await;
    assert_eq!(r.status, 401);

    let v = carol
        .ok("POST", "/study/api/enter", json!({"participant": "carol"}))
        .await;
    assert_eq!(v["participant"], "carol");
    // The squatter's cookie no longer works.
    let r = squatter.call("GET", "/study/api/state", Value::Null).await;
    assert_eq!(r.status, 401, "{}", r.body);
    server.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_phone_then_the_computer_moves_the_id_and_keeps_the_refusal() {
    let data = data_dir("phone-move");
    let server = start(&data).await;
    let addr = server.server.addr;
    // The phone enters, and its device check is refused (recorded).
    let mut phone = Browser::new(addr);
    let v = phone
        .ok("POST", "/study/api/enter", json!({"participant": "dora"}))
        .await;
    assert_eq!(v["stage"], "landing");
    let refusal = json!({"participant": "dora", "reasons": ["small-window", "touch-only"],
        "width": 390, "height": 844, "user_agent": "iPhone"});
    let r = phone
        .call("POST", "/study/api/device-refusal", refusal)
        .await;
    assert_eq!(r.status, 204, "{}", r.body);
    // The same link on the computer: in, not "already in use".
    let mut computer = Browser::new(addr);
    let r = computer
        .call("POST", "/study/api/enter", json!({"participant": "dora"}))
        .await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert!(
        r.header("set-cookie").is_some(),
        "a session for the computer"
    );
    let r = phone.call("GET", "/study/api/state", Value::Null).await;
    assert_eq!(r.status, 401, "the phone's session is gone: {}", r.body);
    arrive_from_landing(&mut computer).await;
    // The admin sees the refusal on the id, counts it, keeps it from a purge and downloads it.
    let bearer = format!("Bearer {ADMIN}");
    let auth = [("Authorization", bearer.as_str())];
    let o = request(addr, "GET", "/admin/api/overview", "", &auth).await;
    assert_eq!(o.status, 200, "{}", o.body);
    let o = o.json();
    assert_eq!(o["device_refusals"], 1, "{o}");
    assert_eq!(o["participants"][0]["device_refused"], true, "{o}");
    let tar = request(addr, "GET", "/admin/api/data.tar", "", &auth).await;
    assert_eq!(tar.status, 200);
    assert!(tar.body.contains("study-data/device-refusals.jsonl"));
    assert!(tar.body.contains("study-data/tables/device_refusals.csv"));
    assert!(
        tar.body.contains("small-window;touch-only"),
        "the refusal's row"
    );
    // Consented on the computer: a third browser is refused, and says who to contact.
    let r = Browser::new(addr)
        .call("POST", "/study/api/enter", json!({"participant": "dora"}))
        .await;
    assert_eq!(r.status, 409, "{}", r.body);
    assert_eq!(r.json()["error"], "id_in_use");
    let lines = study::refusals::read_refusals(&data).unwrap();
    assert_eq!(lines.len(), 1, "the refusal stays recorded");
    server.stop().await.unwrap();
}

/// From the landing page: begins and consents.
async fn arrive_from_landing(b: &mut Browser) {
    b.ok("POST", "/study/api/advance", json!({"event": "begin"}))
        .await;
    let v = b
        .ok(
            "POST",
            "/study/api/advance",
            json!({"event": "consent", "agreed": true}),
        )
        .await;
    assert_eq!(v["stage"], "instructions", "{v}");
}
