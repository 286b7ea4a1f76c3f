//! The frames a game sends: the state after each step to every open socket (each person's frame
//! acknowledging their own key), and control frames to all or all but one.
//!
//! A socket's queue never blocks the tick: a full queue drops its oldest stale state (counted as
//! `frames_dropped`), never a control frame ([`crate::outbox`]).

use super::{Counters, Game};
use crate::metrics::Metrics;
use crate::outbox::{self, Outgoing};
use crate::protocol::{self, StateMsg, V};
use sessionlog::num::nums;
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

    /// Sends the state after this tick's step to every open socket; gives the state's JSON back for
    /// the log.
    pub(super) fn send_state(
        &mut self,
        wall_ms: f64,
        state: serde_json::Value,
    ) -> serde_json::Value {
        let n = self.joint.len();
        let mut frame = String::new();
        let mut msg = StateMsg {
            v: V,
            tick: self.state.timestep,
            server_time: Num(wall_ms),
            state,
            score: Num(self.score),
            steps_left: self.spec.horizon.saturating_sub(self.state.timestep),
            sparse: nums(&self.info.sparse[..n]),
            events: StateMsg::events_of(&self.info.events[..n]),
            ack_seq: None,
        };
        // Each person's frame acknowledges their own key; the last one open gets the frame itself
        // (one person: no copy).
        let mut open = self.people.iter().filter(|s| s.conn.is_some()).count();
        for seat in &self.people {
            let Some((_, tx)) = &seat.conn else {
                continue;
            };
            let ack = self.acks.iter().find(|k| k.0 == seat.player).map(|k| k.1);
            if ack != msg.ack_seq || frame.is_empty() {
                msg.ack_seq = ack;
                frame = protocol::state_frame(&msg);
            }
            open -= 1;
            let out = if open == 0 {
                std::mem::take(&mut frame)
            } else {
                frame.clone()
            };
            push(&mut self.counters, &self.metrics, tx, Outgoing::State(out));
        }
        msg.state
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
