//! The frames a game sends: the state after each step to every open socket (each person's frame
//! acknowledging their own key), and control frames to all or all but one.
//!
//! A socket's queue never blocks the tick: a full queue drops its oldest stale state (counted as
//! `frames_dropped`), never a control frame ([`crate::outbox`]).

use super::{Counters, Game};
use crate::metrics::Metrics;
use crate::outbox::{self, Outgoing};
use crate::protocol::{StateFrame, V};
use sessionlog::Num;
use std::sync::atomic::Ordering::Relaxed;

impl Game {
    /// Queues `frame` for every open connection, or for every one but `except`'s.
    pub(super) fn send_all(&mut self, frame: impl Fn() -> Outgoing, except: Option<usize>) {
        for seat in self.people.iter().filter(|s| Some(s.player) != except) {
            if let Some((_, tx)) = &seat.conn {
                push(&mut self.counters, &self.metrics, tx, frame());
            }
        }
    }

    /// Sends the state after this tick's step to every open socket: the frame is written once
    /// into the game's reused buffer (again only for a person whose acknowledged key differs),
    /// straight from the state ([`kitchen::json::view::StateView`]), with no JSON value built.
    pub(super) fn send_state(&mut self, wall_ms: f64) {
        let n = self.joint.len();
        let sparse: Vec<Num> = self.info.sparse[..n].iter().copied().map(Num).collect();
        let events: Vec<(&'static str, usize)> = self.info.events[..n]
            .iter()
            .enumerate()
            .flat_map(|(agent, set)| set.iter().map(move |e| (e.name(), agent)))
            .collect();
        let mut frame = StateFrame {
            ty: "state",
            v: V,
            tick: self.state.timestep,
            server_time: Num(wall_ms),
            state: self.kitchen.state_view(&self.state),
            score: Num(self.score),
            steps_left: self.spec.horizon.saturating_sub(self.state.timestep),
            sparse: &sparse,
            events: &events,
            ack_seq: None,
        };
        let mut written = false;
        for seat in &self.people {
            let Some((_, tx)) = &seat.conn else {
                continue;
            };
            let ack = self.acks.iter().find(|k| k.0 == seat.player).map(|k| k.1);
            if ack != frame.ack_seq || !written {
                frame.ack_seq = ack;
                self.frame_buf.clear();
                // Writing to a `Vec` fails only on a serializer error, which these types never give.
                let _ = serde_json::to_writer(&mut self.frame_buf, &frame);
                written = true;
            }
            // serde_json writes valid UTF-8.
            let text = String::from_utf8_lossy(&self.frame_buf).into_owned();
            push(&mut self.counters, &self.metrics, tx, Outgoing::State(text));
        }
    }
}

/// Queues `out` for `tx` (a full queue drops a stale state), counting what it dropped.
pub(super) fn push(counters: &mut Counters, metrics: &Metrics, tx: &outbox::Sender, out: Outgoing) {
    let dropped = tx.push(out);
    if dropped > 0 {
        // The client reads too slowly; a newer state superseded the dropped one.
        counters.frames_dropped += dropped;
        metrics
            .frames_dropped
            .fetch_add(u64::from(dropped), Relaxed);
    }
}
