//! The admin's purge button (`POST /admin/api/purge`): admins only, a few a minute server-wide, and
//! it deletes only participants who never played.

mod study_support;

use serde_json::json;
use study_support::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn purges_are_for_admins_and_throttled_and_keep_those_who_played() {
    let data = data_dir("purge-throttle");
    let server = start(&data).await;
    let addr = server.server.addr;
    for n in 0..3 {
        let mut b = Browser::new(addr);
        b.ok(
            "POST",
            "/study/api/enter",
            json!({"participant": format!("junk{n}")}),
        )
        .await;
    }
    let mut real = Browser::new(addr);
    arrive(&mut real, "real").await;
    let body = r#"{"idle_minutes": 0}"#;
    // No token: refused, nothing deleted, and the budget is not spent.
    let r = request(addr, "POST", "/admin/api/purge", body, &[]).await;
    assert_eq!(r.status, 401, "{}", r.body);
    assert!(data.join("participants/junk0").is_dir());

    let bearer = format!("Bearer {ADMIN}");
    let auth = [("Authorization", bearer.as_str())];
    let r = request(addr, "POST", "/admin/api/purge", body, &auth).await;
    assert_eq!(r.status, 200, "{}", r.body);
    assert_eq!(r.json()["purged"], 3, "{}", r.body);
    assert!(
        data.join("participants/real").is_dir(),
        "a consented participant stays"
    );
    let budget = server::study::admin::PURGES_PER_MINUTE;
    for _ in 1..budget {
        let r = request(addr, "POST", "/admin/api/purge", body, &auth).await;
        assert_eq!(r.status, 200, "{}", r.body);
        assert_eq!(r.json()["purged"], 0, "{}", r.body);
    }
    let r = request(addr, "POST", "/admin/api/purge", body, &auth).await;
    assert_eq!(
        r.status,
        429,
        "purge {} in a minute: {}",
        budget + 1,
        r.body
    );
    assert_eq!(r.json()["error"], "throttled");
    assert!(r.json()["message"].as_str().unwrap().contains("a minute"));
    // A malformed request is refused with a reason, not a panic.
    let r = request(addr, "POST", "/admin/api/purge", r#"{"idle": 1}"#, &auth).await;
    assert!(
        r.status == 400 || r.status == 422,
        "{} {}",
        r.status,
        r.body
    );
    server.stop().await.unwrap();
}
