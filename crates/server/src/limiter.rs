//! The one rate limiter: token buckets by client address, in a table of bounded size.
//!
//! Every per-address budget of the server is one of these: the accept loop's requests
//! (`net.requests_per_ip_per_s`, `net.request_burst`), the study's new ids
//! (`study.new_ids_per_ip_per_minute`), the admin's failed logins and its purge button, and (keyed by
//! participant) the waiting room's joins and leaves. One module,
//! so the rule ("a bucket of `burst` tokens refilling at `rate` a second; a request spends one") and
//! the memory bound are written once.
//!
//! Memory is bounded under address rotation: the table holds at most `capacity` addresses, kept
//! in two generations. New addresses go into the current one; when it holds `capacity / 2`, it
//! becomes the previous one and the old previous one is dropped, whole. An address seen again is
//! moved into the current generation, so a client that keeps coming back keeps its bucket; one that
//! was not seen for half a table's worth of newcomers is forgotten, which gives it a full bucket,
//! the same as any new address. An attacker rotating addresses therefore gains nothing it did not
//! already have (a fresh bucket per address), and cannot grow the table. IPv6 addresses are keyed
//! by their /64 prefix, the block one host is usually given, so rotating within it does not give
//! new buckets at all. Nothing scans the table: each call is O(1).

use std::collections::HashMap;
use std::hash::Hash;
use std::net::IpAddr;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Addresses a limiter remembers by default (both generations together).
pub const DEFAULT_CAPACITY: usize = 65_536;

/// The key of an address: IPv4 whole, IPv6 by its /64 prefix (an IPv4-mapped IPv6 address is
/// its IPv4 address).
pub fn key_of(ip: IpAddr) -> IpAddr {
    match ip {
        IpAddr::V4(_) => ip,
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => IpAddr::V4(v4),
            None => {
                let s = v6.segments();
                IpAddr::V6(std::net::Ipv6Addr::new(s[0], s[1], s[2], s[3], 0, 0, 0, 0))
            }
        },
    }
}

/// What a limiter keeps buckets by: a client address (IPv6 by its /64, [`key_of`]) or another
/// key, such as a participant id for the waiting room's joins and leaves.
pub trait LimitKey: Hash + Eq + Clone {
    /// The key whose bucket this one spends from.
    fn bucket_key(self) -> Self {
        self
    }
}

impl LimitKey for IpAddr {
    fn bucket_key(self) -> Self {
        key_of(self)
    }
}

impl LimitKey for study::ParticipantId {}

/// One token bucket (the limiter's entry; also a websocket's own message budget).
#[derive(Clone, Copy, Debug)]
pub struct Bucket {
    tokens: f64,
    at: Instant,
}

impl Bucket {
    /// A full bucket of `burst` tokens at `now`.
    pub fn full(burst: f64, now: Instant) -> Bucket {
        Bucket {
            tokens: burst,
            at: now,
        }
    }

    /// Refills at `rate` a second up to `burst`, then spends one token at `now`; if there is
    /// none, how long until there is one (nothing is spent).
    pub fn take(&mut self, rate: f64, burst: f64, now: Instant) -> Result<(), Duration> {
        let dt = now.saturating_duration_since(self.at).as_secs_f64();
        self.tokens = (self.tokens + dt * rate).min(burst);
        self.at = now.max(self.at);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            Ok(())
        } else {
            Err(Duration::from_secs_f64((1.0 - self.tokens) / rate))
        }
    }
}

#[derive(Debug)]
struct Table<K> {
    current: HashMap<K, Bucket>,
    previous: HashMap<K, Bucket>,
}

impl<K> Default for Table<K> {
    fn default() -> Self {
        Table {
            current: HashMap::new(),
            previous: HashMap::new(),
        }
    }
}

/// Token buckets by key (a client address unless said otherwise): `burst` tokens, refilled at
/// `rate` a second.
#[derive(Debug)]
pub struct Limiter<K = IpAddr> {
    rate: f64,
    burst: f64,
    capacity: usize,
    table: Mutex<Table<K>>,
}

impl<K: LimitKey> Limiter<K> {
    /// `rate` tokens a second, at most `burst` at once, [`DEFAULT_CAPACITY`] addresses.
    pub fn new(rate: f64, burst: f64) -> Limiter<K> {
        Limiter::with_capacity(rate, burst, DEFAULT_CAPACITY)
    }

    /// `n` a minute, all of them at once if unused (the study's budgets).
    pub fn per_minute(n: u32) -> Limiter<K> {
        let n = f64::from(n.max(1));
        Limiter::new(n / 60.0, n)
    }

    /// As [`Limiter::new`], remembering at most `capacity` addresses (at least 2).
    pub fn with_capacity(rate: f64, burst: f64, capacity: usize) -> Limiter<K> {
        Limiter {
            rate: rate.max(f64::MIN_POSITIVE),
            burst: burst.max(1.0),
            capacity: capacity.max(2),
            table: Mutex::new(Table::default()),
        }
    }

    /// Spends one of `ip`'s tokens at `now`; if it has none, how long until it has one (nothing
    /// is spent then).
    pub fn check(&self, ip: K, now: Instant) -> Result<(), Duration> {
        let key = ip.bucket_key();
        let mut t = self.table.lock().unwrap_or_else(|p| p.into_inner());
        let old = match t.current.get(&key) {
            Some(b) => Some(*b),
            None => t.previous.remove(&key),
        };
        let mut b = old.unwrap_or(Bucket::full(self.burst, now));
        let verdict = b.take(self.rate, self.burst, now);
        if !t.current.contains_key(&key) && t.current.len() >= self.capacity / 2 {
            // A new generation; the one before the last is forgotten whole.
            t.previous = std::mem::take(&mut t.current);
        }
        t.current.insert(key, b);
        verdict
    }

    /// Whether `ip` may go ahead at `now` (spending a token if so).
    pub fn allow(&self, ip: K, now: Instant) -> bool {
        self.check(ip, now).is_ok()
    }

    /// Addresses remembered now (both generations).
    pub fn entries(&self) -> usize {
        let t = self.table.lock().unwrap_or_else(|p| p.into_inner());
        t.current.len() + t.previous.len()
    }

    /// The table's heap size in bytes: its allocated slots times a slot's size (key, bucket and
    /// the hash table's control byte).
    pub fn table_bytes(&self) -> usize {
        let t = self.table.lock().unwrap_or_else(|p| p.into_inner());
        let slot = std::mem::size_of::<(K, Bucket)>() + 1;
        (t.current.capacity() + t.previous.capacity()) * slot
    }

    /// The most addresses remembered at once.
    pub fn capacity(&self) -> usize {
        self.capacity
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burst_then_the_rate_per_address() {
        let l = Limiter::<IpAddr>::new(1.0, 3.0);
        let a: IpAddr = "10.0.0.1".parse().unwrap();
        let t0 = Instant::now();
        assert!((0..3).all(|_| l.allow(a, t0)));
        let wait = l.check(a, t0).expect_err("spent");
        assert!((wait.as_secs_f64() - 1.0).abs() < 1e-6, "{wait:?}");
        assert!(l.allow("10.0.0.2".parse().unwrap(), t0), "per address");
        assert!(!l.allow(a, t0 + Duration::from_millis(500)));
        assert!(l.allow(a, t0 + Duration::from_millis(1600)));
    }

    #[test]
    fn per_minute_refills_over_the_minute() {
        let l = Limiter::<IpAddr>::per_minute(3);
        let a: IpAddr = "10.0.0.1".parse().unwrap();
        let t0 = Instant::now();
        assert!((0..3).all(|_| l.allow(a, t0)));
        assert!(!l.allow(a, t0 + Duration::from_secs(10)));
        assert!(l.allow(a, t0 + Duration::from_secs(20) + Duration::from_millis(5)));
    }

    #[test]
    fn ipv6_is_keyed_by_its_64_prefix() {
        let l = Limiter::<IpAddr>::new(1.0, 2.0);
        let t0 = Instant::now();
        assert!(l.allow("2001:db8:1:2::1".parse().unwrap(), t0));
        assert!(l.allow("2001:db8:1:2:ffff::9".parse().unwrap(), t0));
        assert!(
            !l.allow("2001:db8:1:2:dead:beef:0:1".parse().unwrap(), t0),
            "the same /64"
        );
        assert!(
            l.allow("2001:db8:1:3::1".parse().unwrap(), t0),
            "another /64"
        );
        assert_eq!(
            key_of("::ffff:10.1.2.3".parse().unwrap()),
            "10.1.2.3".parse::<IpAddr>().unwrap()
        );
    }

    /// A client seen again survives any number of newcomers; a spent bucket stays spent.
    #[test]
    fn a_returning_address_keeps_its_bucket_under_rotation() {
        let l = Limiter::<IpAddr>::with_capacity(0.001, 2.0, 100);
        let t0 = Instant::now();
        let me: IpAddr = "192.0.2.1".parse().unwrap();
        assert!(l.allow(me, t0) && l.allow(me, t0));
        for i in 0..10_000u32 {
            let other = IpAddr::V4(std::net::Ipv4Addr::from(0x0a00_0000 + i));
            l.allow(other, t0);
            if i % 40 == 0 {
                assert!(!l.allow(me, t0), "still spent after {i} newcomers");
            }
            assert!(l.entries() <= 100);
        }
    }

    /// Issue 25: a million distinct addresses (IPv4, then IPv6 /64s), each spending a token, and
    /// the table stays within its capacity; the figure is printed. (The old request bucket kept
    /// every address that was not full again: a million entries.)
    #[test]
    fn a_million_addresses_keep_the_table_bounded() {
        let l = Limiter::<IpAddr>::new(50.0, 200.0);
        let t0 = Instant::now();
        let mut most = 0;
        let mut most_bytes = 0;
        for i in 0..1_000_000u32 {
            let ip = if i % 2 == 0 {
                IpAddr::V4(std::net::Ipv4Addr::from(0x0b00_0000 + i))
            } else {
                let hi = u128::from(i) << 64 | 0x2001_0db8 << 96;
                IpAddr::V6(std::net::Ipv6Addr::from(hi | 1))
            };
            assert!(l.allow(ip, t0), "a new address has its whole burst");
            if i % 1000 == 0 {
                most = most.max(l.entries());
                most_bytes = most_bytes.max(l.table_bytes());
            }
        }
        most = most.max(l.entries());
        most_bytes = most_bytes.max(l.table_bytes());
        println!(
            "limiter: 1,000,000 distinct addresses -> at most {most} entries, {most_bytes} bytes of table \
             (capacity {}; {} bytes a slot)",
            l.capacity(),
            std::mem::size_of::<(IpAddr, Bucket)>() + 1
        );
        assert!(most <= l.capacity(), "{most} entries");
        // Two hash tables of at most capacity/2 entries each, with the table's load factor.
        let slot = std::mem::size_of::<(IpAddr, Bucket)>() + 1;
        assert!(
            most_bytes <= 2 * 2 * l.capacity() * slot,
            "{most_bytes} bytes"
        );
    }
}
