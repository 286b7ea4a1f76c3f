//! The server's console gets one INFO line per participant stage change, naming nobody but the id
//! (its own test binary: the log subscriber is global to the process).

#[path = "it/common/mod.rs"]
mod common;

use common::{entry, Scratch};
use std::sync::{Arc, Mutex};
use study::*;
use tracing::field::{Field, Visit};
use tracing::{span, Event, Level, Metadata, Subscriber};

static LINES: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Keeps the message of every INFO event.
struct Lines;

struct Message(String);

impl Visit for Message {
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.0 = format!("{value:?}");
        }
    }
}

impl Subscriber for Lines {
    fn enabled(&self, m: &Metadata<'_>) -> bool {
        *m.level() <= Level::INFO
    }
    fn new_span(&self, _: &span::Attributes<'_>) -> span::Id {
        span::Id::from_u64(1)
    }
    fn record(&self, _: &span::Id, _: &span::Record<'_>) {}
    fn record_follows_from(&self, _: &span::Id, _: &span::Id) {}
    fn event(&self, e: &Event<'_>) {
        if *e.metadata().level() == Level::INFO {
            let mut m = Message(String::new());
            e.record(&mut m);
            LINES.lock().unwrap().push(m.0);
        }
    }
    fn enter(&self, _: &span::Id) {}
    fn exit(&self, _: &span::Id) {}
}

#[test]
fn every_stage_change_is_one_info_line_with_the_id_only() {
    tracing::subscriber::set_global_default(Lines).unwrap();
    let dir = Scratch::new("stage-log");
    let config = Arc::new(StudyConfig::embedded().unwrap());
    let service = Service::open(&dir.0, config).unwrap();
    let mut p = entry("logged-1");
    p.prolific = Some(ProlificIds {
        pid: "logged-1".into(),
        study_id: "SECRET-STUDY".into(),
        session_id: "SECRET-SESSION".into(),
    });
    service.enter(&p, None, "s", 1).unwrap();
    let id = p.participant.clone();
    service.advance(&id, JourneyEvent::Begin, 2).unwrap();
    // A refused event changes nothing and logs nothing.
    assert!(service
        .advance(&id, JourneyEvent::InstructionsDone, 3)
        .is_err());
    service
        .advance(&id, JourneyEvent::Consent { agreed: true }, 4)
        .unwrap();
    service
        .advance(&id, JourneyEvent::InstructionsDone, 5)
        .unwrap();
    let lines: Vec<String> = LINES
        .lock()
        .unwrap()
        .iter()
        .filter(|l| l.starts_with("study: "))
        .cloned()
        .collect();
    assert_eq!(
        lines,
        [
            "study: participant logged-1: new, at landing",
            "study: participant logged-1: landing -> consent",
            "study: participant logged-1: consent -> instructions",
            "study: participant logged-1: instructions -> tutorial",
        ]
    );
    assert!(lines.iter().all(|l| !l.contains("SECRET")));
}
