//! What strangers can repeat at will does not fill the log: bad-token websockets write at most a
//! WARN line per period (with a count), not one each.

#[path = "it/common/mod.rs"]
mod common;

use common::*;
use loadkit::client;
use std::sync::atomic::{AtomicUsize, Ordering};
use tracing::{span, Event, Level, Metadata, Subscriber};

/// Counts WARN and ERROR events.
struct Counter(&'static AtomicUsize);

impl Subscriber for Counter {
    fn enabled(&self, m: &Metadata<'_>) -> bool {
        *m.level() <= Level::WARN
    }
    fn new_span(&self, _: &span::Attributes<'_>) -> span::Id {
        span::Id::from_u64(1)
    }
    fn record(&self, _: &span::Id, _: &span::Record<'_>) {}
    fn record_follows_from(&self, _: &span::Id, _: &span::Id) {}
    fn event(&self, e: &Event<'_>) {
        if *e.metadata().level() <= Level::WARN {
            self.0.fetch_add(1, Ordering::SeqCst);
        }
    }
    fn enter(&self, _: &span::Id) {}
    fn exit(&self, _: &span::Id) {}
}

static WARNINGS: AtomicUsize = AtomicUsize::new(0);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_tokens_do_not_fill_the_log() {
    tracing::subscriber::set_global_default(Counter(&WARNINGS)).unwrap();
    let srv = start(config("quiet", 30, 20)).await;
    for i in 0..200 {
        let mut ws = client::connect(srv.addr, &format!("{i:032x}"))
            .await
            .unwrap();
        let m = next(&mut ws).await;
        assert_eq!(m["code"], "bad_token", "{m}");
    }
    let warned = WARNINGS.load(Ordering::SeqCst);
    assert!(warned <= 3, "{warned} WARN lines for 200 bad tokens");
    let m = client::get_json(srv.addr, "/metrics").await.unwrap();
    assert_eq!(m["refused"], 200, "every refusal is still counted: {m}");
    srv.stop().await.unwrap();
}
