//! Process-wide counters and the tick-lateness histogram, served as JSON at `GET /metrics`.
//!
//! Everything is a relaxed atomic, so recording from hundreds of game tasks costs a few nanoseconds and
//! never takes a lock on the tick path. The histogram's buckets are exposed raw so that a load test can
//! take a snapshot before and after and compute percentiles of just its own run.

use serde_json::{json, Value};
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::Duration;

/// Fine buckets: 10 µs wide up to 10 ms.
const FINE_US: u64 = 10;
const FINE: usize = 1000;
/// Coarse buckets: 1 ms wide from 10 ms up to 1 s; later samples go to the last bucket.
const COARSE_US: u64 = 1000;
const COARSE: usize = 990;

/// A fixed-bucket latency histogram in microseconds.
pub struct Histogram {
    buckets: Vec<AtomicU64>,
    max_us: AtomicU64,
}

impl Default for Histogram {
    fn default() -> Histogram {
        Histogram {
            buckets: (0..FINE + COARSE + 1).map(|_| AtomicU64::new(0)).collect(),
            max_us: AtomicU64::new(0),
        }
    }
}

impl Histogram {
    /// Records one sample.
    pub fn record(&self, d: Duration) {
        let us = d.as_micros().min(u64::MAX as u128) as u64;
        self.buckets[bucket_of(us)].fetch_add(1, Relaxed);
        self.max_us.fetch_max(us, Relaxed);
    }

    /// Non-empty buckets as `[upper_edge_us, count]`, plus the maximum.
    pub fn to_json(&self) -> Value {
        let buckets: Vec<[u64; 2]> = self
            .buckets
            .iter()
            .enumerate()
            .filter_map(|(i, c)| {
                let c = c.load(Relaxed);
                (c > 0).then(|| [upper_edge_us(i), c])
            })
            .collect();
        let total: u64 = buckets.iter().map(|b| b[1]).sum();
        json!({
            "count": total,
            "max_us": self.max_us.load(Relaxed),
            "p50_ms": report::buckets_quantile_ms(&buckets, 0.50),
            "p99_ms": report::buckets_quantile_ms(&buckets, 0.99),
            "buckets": buckets,
        })
    }
}

fn bucket_of(us: u64) -> usize {
    if us < FINE as u64 * FINE_US {
        (us / FINE_US) as usize
    } else {
        (FINE + ((us - FINE as u64 * FINE_US) / COARSE_US) as usize).min(FINE + COARSE)
    }
}

fn upper_edge_us(i: usize) -> u64 {
    if i < FINE {
        (i as u64 + 1) * FINE_US
    } else {
        FINE as u64 * FINE_US + (i - FINE + 1) as u64 * COARSE_US
    }
}

/// The server's counters.
#[derive(Default)]
pub struct Metrics {
    /// How late each tick fired against its schedule.
    pub tick_lateness: Histogram,
    /// Games spawned since start.
    pub games_started: AtomicU64,
    /// Games that have written their end record.
    pub games_ended: AtomicU64,
    /// Ticks at which a robot's action was not ready (the robot stayed).
    pub robot_late: AtomicU64,
    /// State frames dropped because a client's send queue was full.
    pub frames_dropped: AtomicU64,
    /// Websocket connections accepted since start.
    pub connections: AtomicU64,
    /// Client messages rejected with an `error`.
    pub bad_messages: AtomicU64,
    /// Websockets refused (bad token, server full, game not startable).
    pub refused: AtomicU64,
    /// Limits WARN lines about refused websockets, which anyone can cause.
    pub refused_log: LogLimiter,
}

/// At most one log line per period for something a stranger can repeat at will (bad tokens), so
/// an attacker cannot fill the log; the line says how many were not logged since the last.
#[derive(Debug, Default)]
pub struct LogLimiter {
    last: std::sync::Mutex<Option<std::time::Instant>>,
    quiet: AtomicU64,
}

impl LogLimiter {
    /// The period between lines.
    pub const PERIOD: std::time::Duration = std::time::Duration::from_secs(10);

    /// `Some(n)` if a line may be written now (`n` events went unlogged since the last one).
    pub fn allow(&self) -> Option<u64> {
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        let now = std::time::Instant::now();
        if last.is_some_and(|t| now.duration_since(t) < Self::PERIOD) {
            self.quiet.fetch_add(1, Relaxed);
            return None;
        }
        *last = Some(now);
        Some(self.quiet.swap(0, Relaxed))
    }
}

impl Metrics {
    /// The `/metrics` document.
    pub fn to_json(&self) -> Value {
        let started = self.games_started.load(Relaxed);
        let ended = self.games_ended.load(Relaxed);
        json!({
            "games_active": started.saturating_sub(ended),
            "games_started": started,
            "games_ended": ended,
            "connections": self.connections.load(Relaxed),
            "robot_late": self.robot_late.load(Relaxed),
            "frames_dropped": self.frames_dropped.load(Relaxed),
            "bad_messages": self.bad_messages.load(Relaxed),
            "refused": self.refused.load(Relaxed),
            "rss_kb": rss_kb(),
            "open_fds": open_fds(),
            "tick_lateness": self.tick_lateness.to_json(),
        })
    }
}

/// This process's resident set size in KiB, from `/proc/self/status` (None off Linux).
pub fn rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
}

/// Files this process has open, from `/proc/self/fd` (None off Linux).
pub fn open_fds() -> Option<u64> {
    std::fs::read_dir("/proc/self/fd")
        .ok()
        .map(|d| d.count() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_cover_the_range_without_gaps() {
        for us in [0, 9, 10, 9_999, 10_000, 10_999, 11_000, 999_999, 5_000_000] {
            let i = bucket_of(us);
            assert!(us < upper_edge_us(i) || i == FINE + COARSE, "{us}");
            if i > 0 && i < FINE + COARSE {
                assert!(us >= upper_edge_us(i - 1), "{us}");
            }
        }
    }

    #[test]
    fn percentiles_come_from_the_samples() {
        let h = Histogram::default();
        for ms in 1..=100 {
            h.record(Duration::from_millis(ms));
        }
        let j = h.to_json();
        assert_eq!(j["count"], 100);
        assert_eq!(j["max_us"], 100_000);
        let p50 = j["p50_ms"].as_f64().unwrap();
        let p99 = j["p99_ms"].as_f64().unwrap();
        assert!((50.0..=51.0).contains(&p50), "{p50}");
        assert!((99.0..=100.0).contains(&p99), "{p99}");
    }
}
