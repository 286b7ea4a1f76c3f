//! `study.target_per_condition`: assignment fills the conditions toward the target, and once every
//! condition has its participants a new id gets the "this study is full" answer with `[full]`'s
//! code and redirect; so does someone who entered before it filled up and consents after. Every
//! refusal is a line of `full-refusals.jsonl`; returning participants are never turned away; the
//! admin's overview carries the target.

use crate::study_support;

use serde_json::{json, Value};
use study_support::*;

fn full_study() -> study::StudyConfig {
    let text = study_toml(1, 20, 20)
        .replace(
            "new_ids_per_ip_per_minute = 10000",
            "new_ids_per_ip_per_minute = 10000\ntarget_per_condition = 2",
        )
        .replace(
            "[admin]",
            "[full]\ncode = \"FULL-CODE\"\nredirect_url = \"https://example.org/back?cc={code}\"\n\n[admin]",
        );
    study::StudyConfig::parse("full.toml", &text).expect("the study parses")
}

async fn consent(b: &mut Browser, id: &str) -> Reply {
    let v = b
        .ok("POST", "/study/api/enter", json!({"participant": id}))
        .await;
    assert_eq!(v["stage"], "landing", "{v}");
    b.ok("POST", "/study/api/advance", json!({"event": "begin"}))
        .await;
    b.call(
        "POST",
        "/study/api/advance",
        json!({"event": "consent", "agreed": true}),
    )
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_study_turns_new_ids_away_with_its_own_code_and_records_it() {
    let data = data_dir("full");
    let server = server::study_web::start_study(server_config(&data), full_study())
        .await
        .expect("the study starts");
    let addr = server.server.addr;

    // One who enters now and consents only once the study is full.
    let mut late = Browser::new(addr);
    let v = late
        .ok("POST", "/study/api/enter", json!({"participant": "late-1"}))
        .await;
    assert_eq!(v["stage"], "landing");

    // Six consent: two per condition, balanced toward the target.
    let mut first = None;
    for i in 0..6 {
        let mut b = Browser::new(addr);
        let r = consent(&mut b, &format!("p-{i}")).await;
        assert_eq!(r.status, 200, "p-{i}: {}", r.body);
        if i == 0 {
            first = Some(b);
        }
    }
    assert_eq!(server.study.service.store().counts(), vec![2, 2, 2]);
    assert!(server.study.service.store().is_full());

    // A new id: refused with the full page's code and redirect, and no record is made.
    let mut b = Browser::new(addr);
    let r = b
        .call("POST", "/study/api/enter", json!({"participant": "new-1"}))
        .await;
    assert_eq!(r.status, 403, "{}", r.body);
    let body = r.json();
    assert_eq!(body["error"], "study_full", "{body}");
    assert_eq!(body["full"]["code"], "FULL-CODE");
    assert_eq!(
        body["full"]["redirect_url"],
        "https://example.org/back?cc=FULL-CODE"
    );
    assert!(!data.join("participants").join("new-1").exists());

    // The one who entered before: refused at consent, never assigned.
    late.ok("POST", "/study/api/advance", json!({"event": "begin"}))
        .await;
    let r = late
        .call(
            "POST",
            "/study/api/advance",
            json!({"event": "consent", "agreed": true}),
        )
        .await;
    assert_eq!(r.status, 403, "{}", r.body);
    assert_eq!(r.json()["error"], "study_full");
    assert_eq!(server.study.service.store().counts(), vec![2, 2, 2]);

    // A participant already in goes on as before.
    let mut p0 = first.unwrap();
    let v = p0.ok("GET", "/study/api/state", Value::Null).await;
    assert_eq!(v["stage"], "instructions", "{v}");
    let r = p0
        .call("POST", "/study/api/enter", json!({"participant": "p-0"}))
        .await;
    assert_eq!(r.status, 200, "{}", r.body);

    // The admin's bars read against the target.
    let bearer = format!("Bearer {ADMIN}");
    let o = request(
        addr,
        "GET",
        "/admin/api/overview",
        "",
        &[("Authorization", &bearer)],
    )
    .await;
    assert_eq!(o.status, 200, "{}", o.body);
    for c in o.json()["conditions"].as_array().unwrap() {
        assert_eq!(c["target"], 2, "{c}");
        assert_eq!(c["count"], 2, "{c}");
    }
    server.stop().await.unwrap();

    let refusals = study::full::read(&data).unwrap();
    let who: Vec<(&str, &str)> = refusals
        .iter()
        .map(|r| (r.participant.as_str(), r.stage.as_str()))
        .collect();
    assert_eq!(who, vec![("new-1", "enter"), ("late-1", "consent")]);
}

#[test]
fn a_target_of_zero_is_refused_with_its_field() {
    let text = study_toml(1, 20, 20).replace(
        "new_ids_per_ip_per_minute = 10000",
        "new_ids_per_ip_per_minute = 10000\ntarget_per_condition = 0",
    );
    let e = study::StudyConfig::parse("zero.toml", &text).unwrap_err();
    assert_eq!(
        e.field.as_deref(),
        Some("study.target_per_condition"),
        "{e}"
    );
}

/// The admin's Results frame: `/admin/api/report.html` is the researcher's only, `?check=1` reads
/// nothing, and the page carries a policy of its own (sandboxed, its inline styles allowed, framed
/// only by this site) instead of the admin page's, which would block its styles.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_results_page_is_the_admins_sandboxed_and_framed_only_by_this_site() {
    let data = data_dir("results-page");
    let server = start(&data).await;
    let addr = server.server.addr;
    let bearer = format!("Bearer {ADMIN}");
    let anon = request(addr, "GET", "/admin/api/report.html", "", &[]).await;
    assert_eq!(anon.status, 401, "{}", anon.body);
    let auth = [("Authorization", bearer.as_str())];
    let check = request(addr, "GET", "/admin/api/report.html?check=1", "", &auth).await;
    assert_eq!(check.status, 204, "{}", check.body);
    let page = request(addr, "GET", "/admin/api/report.html?t=1", "", &auth).await;
    assert_eq!(page.status, 200, "{}", page.body);
    assert!(page.body.contains("<html"), "{}", page.body);
    let csp = page.header("content-security-policy").unwrap_or_default();
    for part in [
        "sandbox",
        "style-src 'unsafe-inline'",
        "frame-ancestors 'self'",
    ] {
        assert!(csp.contains(part), "{part}: {csp}");
    }
    assert!(!csp.contains("script-src"), "no script at all: {csp}");
    assert_eq!(page.header("x-frame-options"), Some("SAMEORIGIN"));
}
