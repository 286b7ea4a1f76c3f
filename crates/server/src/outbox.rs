//! The frames waiting for one connection: a small queue that a slow reader cannot grow.
//!
//! The game must never wait for a client, so it pushes without blocking. When the queue is full, the
//! oldest *state* frame in it is dropped (a newer state supersedes it); control frames (`welcome`,
//! `resumed`, `end`, the close request) are never dropped, and they are few: at most a handful per
//! connection. The connection pops frames in order and sends them.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::Notify;

/// A message for a connection.
#[derive(Clone, Debug, PartialEq)]
pub enum Outgoing {
    /// A state frame: may be dropped for a newer one when the client reads too slowly.
    State(String),
    /// Any other frame (`welcome`, `resumed`, `end`): always delivered, in order.
    Control(String),
    /// Close the socket with this code and reason.
    Close(u16, &'static str),
}

struct Inner {
    queue: Mutex<VecDeque<Outgoing>>,
    ready: Notify,
    closed: AtomicBool,
    states_max: usize,
}

impl Inner {
    fn lock(&self) -> std::sync::MutexGuard<'_, VecDeque<Outgoing>> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The game's end of a connection's queue; dropping it tells the connection no more will come.
pub struct Sender(Arc<Inner>);

/// The connection's end of the queue.
pub struct Receiver(Arc<Inner>);

/// A queue that holds at most `states_max` state frames (at least 1).
pub fn channel(states_max: usize) -> (Sender, Receiver) {
    let inner = Arc::new(Inner {
        queue: Mutex::new(VecDeque::new()),
        ready: Notify::new(),
        closed: AtomicBool::new(false),
        states_max: states_max.max(1),
    });
    (Sender(Arc::clone(&inner)), Receiver(inner))
}

impl Sender {
    /// Queues `out` without waiting; returns how many stale state frames were dropped for it (0 or 1).
    pub fn push(&self, out: Outgoing) -> u32 {
        let mut q = self.0.lock();
        let mut dropped = 0;
        if matches!(out, Outgoing::State(_)) {
            let states = q.iter().filter(|o| matches!(o, Outgoing::State(_))).count();
            if states >= self.0.states_max {
                if let Some(i) = q.iter().position(|o| matches!(o, Outgoing::State(_))) {
                    q.remove(i);
                    dropped = 1;
                }
            }
        }
        q.push_back(out);
        drop(q);
        self.0.ready.notify_one();
        dropped
    }
}

impl Drop for Sender {
    fn drop(&mut self) {
        self.0.closed.store(true, Ordering::Release);
        self.0.ready.notify_one();
    }
}

impl Receiver {
    /// The next frame, or `None` once the sender is gone and the queue is empty. Cancel-safe.
    pub async fn recv(&mut self) -> Option<Outgoing> {
        loop {
            if let Some(out) = self.0.lock().pop_front() {
                return Some(out);
            }
            if self.0.closed.load(Ordering::Acquire) {
                return None;
            }
            // `notify_one` leaves a permit when nobody waits, so a push between the check and
            // here is not missed.
            self.0.ready.notified().await;
        }
    }
}

impl std::fmt::Debug for Sender {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("outbox::Sender")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drain(rx: &mut Receiver) -> Vec<Outgoing> {
        let mut v = Vec::new();
        while let Some(o) = rx.0.lock().pop_front() {
            v.push(o);
        }
        v
    }

    #[test]
    fn a_full_queue_drops_the_oldest_state_and_keeps_control_frames() {
        let (tx, mut rx) = channel(3);
        assert_eq!(tx.push(Outgoing::Control("welcome".into())), 0);
        for i in 0..3 {
            assert_eq!(tx.push(Outgoing::State(format!("s{i}"))), 0);
        }
        assert_eq!(tx.push(Outgoing::Control("resumed".into())), 0);
        // Full of states: each new state drops the oldest one, never a control frame.
        assert_eq!(tx.push(Outgoing::State("s3".into())), 1);
        assert_eq!(tx.push(Outgoing::State("s4".into())), 1);
        assert_eq!(tx.push(Outgoing::Control("end".into())), 0);
        assert_eq!(tx.push(Outgoing::Close(1000, "game over")), 0);
        let got = drain(&mut rx);
        let want = vec![
            Outgoing::Control("welcome".into()),
            Outgoing::State("s2".into()),
            Outgoing::Control("resumed".into()),
            Outgoing::State("s3".into()),
            Outgoing::State("s4".into()),
            Outgoing::Control("end".into()),
            Outgoing::Close(1000, "game over"),
        ];
        assert_eq!(got, want);
    }

    #[tokio::test]
    async fn the_receiver_sees_the_queue_out_then_the_end() {
        let (tx, mut rx) = channel(2);
        let waiter = tokio::spawn(async move {
            let mut got = Vec::new();
            while let Some(o) = rx.recv().await {
                got.push(o);
            }
            got
        });
        tokio::task::yield_now().await;
        tx.push(Outgoing::Control("a".into()));
        tx.push(Outgoing::State("b".into()));
        drop(tx);
        let got = waiter.await.unwrap();
        assert_eq!(
            got,
            vec![Outgoing::Control("a".into()), Outgoing::State("b".into())]
        );
    }
}
