//! Token buckets that refill over a minute, one per key: the budget of new participant ids per IP
//! address (`study.new_ids_per_ip_per_minute`), so a script cannot fill the participant list while
//! a lab with many participants behind one address still gets a minute's worth at once (returning
//! participants never spend from it); and each participant's joins and leaves of the waiting
//! room (`room`), so one client cannot grow its `lobby.jsonl` without end.

use std::collections::HashMap;
use std::hash::Hash;
use std::net::IpAddr;
use std::sync::Mutex;
use std::time::Instant;

/// Keys remembered at most; past this, full buckets are forgotten first.
const MAX_ADDRESSES: usize = 10_000;

/// Token buckets by key (an address by default).
pub struct Throttle<K = IpAddr> {
    per_minute: f64,
    buckets: Mutex<HashMap<K, (f64, Instant)>>,
}

impl<K: Hash + Eq + Clone> Throttle<K> {
    /// `n` per key per minute (burst `n`).
    pub fn per_minute(n: u32) -> Throttle<K> {
        Throttle {
            per_minute: f64::from(n.max(1)),
            buckets: Mutex::new(HashMap::new()),
        }
    }

    /// Whether `ip` (the key) may spend one at `now` (spending it if so).
    pub fn allow(&self, ip: K, now: Instant) -> bool {
        let cap = self.per_minute;
        let refill = |(tokens, at): (f64, Instant)| {
            let dt = now.saturating_duration_since(at).as_secs_f64();
            (tokens + dt * cap / 60.0).min(cap)
        };
        let mut b = self.buckets.lock().unwrap_or_else(|p| p.into_inner());
        if b.len() >= MAX_ADDRESSES && !b.contains_key(&ip) {
            b.retain(|_, v| refill(*v) < cap);
            if b.len() >= MAX_ADDRESSES {
                return false; // every remembered address is mid-flood: refuse newcomers too
            }
        }
        let tokens = b.get(&ip).map_or(cap, |v| refill(*v));
        if tokens >= 1.0 {
            b.insert(ip, (tokens - 1.0, now));
            true
        } else {
            b.insert(ip, (tokens, now));
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// How long until one more id is allowed after the budget is spent.
    fn refill_time(per_minute: u32) -> Duration {
        Duration::from_secs_f64(60.0 / f64::from(per_minute.max(1)))
    }

    #[test]
    fn a_spent_budget_refills_over_the_minute() {
        let t = Throttle::per_minute(3);
        let ip: IpAddr = "10.0.0.1".parse().unwrap();
        let other: IpAddr = "10.0.0.2".parse().unwrap();
        let t0 = Instant::now();
        assert!((0..3).all(|_| t.allow(ip, t0)));
        assert!(!t.allow(ip, t0));
        assert!(t.allow(other, t0), "budgets are per address");
        assert!(!t.allow(ip, t0 + Duration::from_secs(10)));
        assert!(t.allow(ip, t0 + refill_time(3) + Duration::from_millis(1)));
    }
}
