//! Guessing the admin token is slow however it is tried: wrong Bearer tokens wait like wrong logins,
//! one failed attempt at a time across the server, while the right token never waits.

mod study_support;

use std::time::{Duration, Instant};
use study_support::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wrong_bearer_tokens_are_slowed_down_and_the_right_one_is_not() {
    let data = data_dir("admin-guess");
    let server = start(&data).await;
    let addr = server.server.addr;
    let t = Instant::now();
    let guesses: Vec<_> = (0..8)
        .map(|i| {
            tokio::spawn(async move {
                let bearer = format!("Bearer guess-{i:020}");
                request(
                    addr,
                    "GET",
                    "/admin/api/overview",
                    "",
                    &[("Authorization", &bearer)],
                )
                .await
                .status
            })
        })
        .collect();
    // While the guesses queue up, the admin's own request answers at once.
    tokio::time::sleep(Duration::from_millis(50)).await;
    let bearer = format!("Bearer {ADMIN}");
    let right = Instant::now();
    let ok = request(
        addr,
        "GET",
        "/admin/api/overview",
        "",
        &[("Authorization", &bearer)],
    )
    .await;
    assert_eq!(ok.status, 200);
    assert!(
        right.elapsed() < Duration::from_millis(200),
        "{:?}",
        right.elapsed()
    );
    for g in guesses {
        assert_eq!(g.await.unwrap(), 401);
    }
    // 8 guesses, one at a time, 250 ms each.
    assert!(
        t.elapsed() >= Duration::from_millis(1900),
        "8 wrong tokens answered in {:?}",
        t.elapsed()
    );
    server.stop().await.unwrap();
}
