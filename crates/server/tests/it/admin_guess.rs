//! Guessing the admin token is slow however it is tried: wrong Bearer tokens wait like wrong logins,
//! one failed attempt at a time across the server, while the right token never waits.

use crate::study_support;

use std::time::{Duration, Instant};
use study_support::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wrong_bearer_tokens_are_slowed_down_and_the_right_one_is_not() {
    let data = data_dir("admin-guess");
    let server = start(&data).await;
    let addr = server.server.addr;
    let t = Instant::now();
    let answered = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let guesses: Vec<_> = (0..8)
        .map(|i| {
            let answered = answered.clone();
            tokio::spawn(async move {
                let bearer = format!("Bearer guess-{i:020}");
                let status = request(
                    addr,
                    "GET",
                    "/admin/api/overview",
                    "",
                    &[("Authorization", &bearer)],
                )
                .await
                .status;
                answered.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                status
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
    // Not a wall-clock bound: the right token was answered before the queued guesses were (they
    // take 8 x 250 ms one at a time); its time is a printed figure.
    let before = answered.load(std::sync::atomic::Ordering::SeqCst);
    println!(
        "the right token answered in {:?}, after {before} of 8 wrong ones",
        right.elapsed()
    );
    assert!(before < 8, "the right token waited behind all 8 guesses");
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
