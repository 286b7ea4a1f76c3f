//! The key mailbox: what one person's connections write and the game's tick reads, without a channel.
//!
//! Each person has one slot holding their latest key (a newer key overwrites an unread one and is
//! counted as `superseded`, so keys cannot pile up) and a few round-trip times. Connections put; the
//! tick takes whatever is there. The locks are held for a swap only, so the tick never waits on a
//! client.

use kitchen::Action;
use sessionlog::input::KeyRecord;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
use std::sync::Mutex;

/// The player's key as it arrived, waiting for the next tick.
#[derive(Clone, Debug)]
pub(crate) struct Key {
    pub seq: u64,
    pub action: Action,
    pub client_time: f64,
    pub recv_ms: f64,
    pub conn: u64,
}

impl Key {
    /// The key as the step record keeps it.
    pub(super) fn record(&self, player: Option<usize>, superseded: u32) -> KeyRecord {
        KeyRecord {
            player,
            seq: self.seq,
            client_time: self.client_time,
            recv_ms: super::round3(self.recv_ms),
            conn: self.conn,
            superseded,
        }
    }
}

/// One person's mailbox: their latest key and round-trip times, read by the tick.
#[derive(Default)]
pub(crate) struct Mailbox {
    /// The latest key not yet applied.
    pub input: Mutex<Option<Key>>,
    /// Keys overwritten before a tick applied them (reset each tick).
    pub superseded: AtomicU32,
    /// Round-trip times (ms) measured since the last tick; a few at most, extra ones are dropped.
    pub rtt_ms: Mutex<Vec<f64>>,
}

impl Mailbox {
    /// Puts a key in the slot, replacing an unread one.
    pub fn put_key(&self, key: Key) {
        let mut slot = self.input.lock().unwrap_or_else(|p| p.into_inner());
        if slot.replace(key).is_some() {
            self.superseded.fetch_add(1, Relaxed);
        }
    }

    /// Records a round-trip time.
    pub fn put_rtt(&self, ms: f64) {
        let mut v = self.rtt_ms.lock().unwrap_or_else(|p| p.into_inner());
        if v.len() < 16 {
            v.push(ms);
        }
    }

    /// Takes the waiting key (if any) and how many keys it superseded.
    pub(super) fn take_key(&self) -> (Option<Key>, u32) {
        let key = self.input.lock().unwrap_or_else(|e| e.into_inner()).take();
        (key, self.superseded.swap(0, Relaxed))
    }

    /// Moves the round-trip times measured since the last tick into `out` (emptied first), keeping
    /// both buffers.
    pub(super) fn take_rtts(&self, out: &mut Vec<f64>) {
        out.clear();
        let mut v = self.rtt_ms.lock().unwrap_or_else(|e| e.into_inner());
        out.extend(v.drain(..).map(super::round3));
    }
}
