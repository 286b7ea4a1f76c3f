//! The open-file soft limit is raised to the hard limit at start, and the raise is logged. This
//! file is its own test process, so lowering the limit here affects nothing else.

#![cfg(unix)]

use rustix::process::{getrlimit, setrlimit, Resource, Rlimit};
use std::fmt::Write as _;
use std::sync::Mutex;
use tracing::field::{Field, Visit};
use tracing::{span, Event, Metadata, Subscriber};

static LINES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Keeps every event's message.
struct Capture;

struct Message(String);

impl Visit for Message {
    fn record_debug(&mut self, f: &Field, v: &dyn std::fmt::Debug) {
        if f.name() == "message" {
            let _ = write!(self.0, "{v:?}");
        }
    }
}

impl Subscriber for Capture {
    fn enabled(&self, _: &Metadata<'_>) -> bool {
        true
    }
    fn new_span(&self, _: &span::Attributes<'_>) -> span::Id {
        span::Id::from_u64(1)
    }
    fn record(&self, _: &span::Id, _: &span::Record<'_>) {}
    fn record_follows_from(&self, _: &span::Id, _: &span::Id) {}
    fn event(&self, e: &Event<'_>) {
        let mut m = Message(String::new());
        e.record(&mut m);
        LINES.lock().unwrap().push(m.0);
    }
    fn enter(&self, _: &span::Id) {}
    fn exit(&self, _: &span::Id) {}
}

#[test]
fn a_low_soft_limit_is_raised_to_the_hard_limit_and_logged() {
    let l = getrlimit(Resource::Nofile);
    let hard = l.maximum.unwrap_or(1 << 20).min(1 << 20);
    if hard <= 64 {
        println!("skipped: the hard open-file limit is {hard}, nothing to raise to");
        return;
    }
    setrlimit(
        Resource::Nofile,
        Rlimit {
            current: Some(64),
            maximum: l.maximum,
        },
    )
    .expect("lowering the soft limit");
    assert_eq!(getrlimit(Resource::Nofile).current, Some(64));

    let got = tracing::subscriber::with_default(Capture, server::serve::raise_fd_limit);

    assert_eq!(got, Some(hard), "the limit raise_fd_limit reports");
    assert_eq!(
        getrlimit(Resource::Nofile).current,
        Some(hard),
        "the limit in force"
    );
    let lines = LINES.lock().unwrap();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("raised from 64") && l.contains(&hard.to_string())),
        "no log line names the raise: {lines:?}"
    );
}
