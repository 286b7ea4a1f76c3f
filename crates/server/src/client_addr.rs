//! Who the client is: the TCP peer, or, behind a trusted reverse proxy, the address the proxy
//! says it forwarded for (`net.trusted_proxies`, docs/server-config.md "Behind a reverse proxy").
//!
//! The accept loop resolves every request's address once, here, and puts it into the request as
//! a [`ClientAddr`] extension. Everything that limits or records "per address" reads that
//! extension (the connection and request limits, the study's new-id budget, the admin's
//! failed-login delay, the logs, the device-refusal records), never `ConnectInfo` or a header:
//!
//! ```
//! async fn handler(client: axum::Extension<server::ClientAddr>) -> String {
//!     client.0 .0.to_string()
//! }
//! ```
//!
//! The rule: if the TCP peer is not in `trusted_proxies`, the client is the peer and the
//! forwarding headers are ignored (anyone can send them). If it is, the client is the rightmost
//! address of `X-Forwarded-For` (all its lines, in order; or, without it, the `for=` of
//! `Forwarded`) that is not itself a trusted proxy: each proxy appends the address it got the
//! request from, so the entries right of the first untrusted one were written by proxies we trust,
//! and everything left of it may be forged. With no such header, or only trusted entries, the
//! client is the leftmost trusted hop (the proxy itself, e.g. its health check). An entry that is
//! not an address where one is needed, a chain of more than [`MAX_HOPS`] trusted hops, or a
//! header that is not visible ASCII is a 400 that names the header.

use axum::http::HeaderMap;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr};

/// The address a request is counted and recorded under (a request extension).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ClientAddr(pub IpAddr);

/// Trusted hops walked through at most before the chain is refused.
pub const MAX_HOPS: usize = 16;

/// An address range, `10.0.0.0/8` or `::1/128` (a bare address is its own /32 or /128).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cidr {
    net: IpAddr,
    bits: u8,
}

impl Cidr {
    /// Parses `ADDR` or `ADDR/BITS`; the error says what is wrong.
    pub fn parse(s: &str) -> Result<Cidr, String> {
        let (addr, bits) = match s.split_once('/') {
            Some((a, b)) => (a, Some(b)),
            None => (s, None),
        };
        let ip: IpAddr = addr
            .trim()
            .parse()
            .map_err(|_| format!("{s:?} is not an IP address or CIDR range"))?;
        let max = if ip.is_ipv4() { 32 } else { 128 };
        let bits = match bits {
            None => max,
            Some(b) => b
                .trim()
                .parse::<u8>()
                .ok()
                .filter(|b| *b <= max)
                .ok_or_else(|| format!("{s:?}: the prefix length must be 0..={max}"))?,
        };
        Ok(Cidr {
            net: mask(unmap(ip), bits),
            bits,
        })
    }

    /// Whether `ip` is in the range.
    pub fn contains(&self, ip: IpAddr) -> bool {
        let ip = unmap(ip);
        ip.is_ipv4() == self.net.is_ipv4() && mask(ip, self.bits) == self.net
    }
}

/// An IPv4-mapped IPv6 address (`::ffff:1.2.3.4`, what a dual-stack socket reports) as IPv4.
fn unmap(ip: IpAddr) -> IpAddr {
    match ip {
        IpAddr::V6(v6) => v6.to_ipv4_mapped().map_or(ip, IpAddr::V4),
        v4 => v4,
    }
}

fn mask(ip: IpAddr, bits: u8) -> IpAddr {
    match ip {
        IpAddr::V4(a) => {
            let m = u32::MAX.checked_shl(32 - u32::from(bits)).unwrap_or(0);
            IpAddr::V4(Ipv4Addr::from(u32::from(a) & m))
        }
        IpAddr::V6(a) => {
            let m = u128::MAX.checked_shl(128 - u32::from(bits)).unwrap_or(0);
            IpAddr::V6(Ipv6Addr::from(u128::from(a) & m))
        }
    }
}

/// The proxies whose forwarding headers are believed (`net.trusted_proxies`; empty: none).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TrustedProxies(Vec<Cidr>);

/// Why a request's forwarding header was refused (a 400 naming the header).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{header}: {reason}")]
pub struct BadForwarded {
    /// `X-Forwarded-For` or `Forwarded`.
    pub header: &'static str,
    /// What is wrong with it.
    pub reason: String,
}

impl TrustedProxies {
    /// Parses the config's list; the error names the entry.
    pub fn parse(entries: &[String]) -> Result<TrustedProxies, String> {
        entries
            .iter()
            .map(|e| Cidr::parse(e))
            .collect::<Result<Vec<_>, _>>()
            .map(TrustedProxies)
    }

    /// Whether no proxy is trusted.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether `ip` is a trusted proxy.
    pub fn trusts(&self, ip: IpAddr) -> bool {
        self.0.iter().any(|c| c.contains(ip))
    }

    /// The client's address for a request from `peer` with `headers` (see the module doc).
    pub fn client(&self, peer: IpAddr, headers: &HeaderMap) -> Result<IpAddr, BadForwarded> {
        let peer = unmap(peer);
        if !self.trusts(peer) {
            return Ok(peer);
        }
        let (header, values) = if headers.contains_key("x-forwarded-for") {
            ("X-Forwarded-For", headers.get_all("x-forwarded-for"))
        } else if headers.contains_key(axum::http::header::FORWARDED) {
            ("Forwarded", headers.get_all(axum::http::header::FORWARDED))
        } else {
            return Ok(peer);
        };
        let bad = |reason: String| BadForwarded { header, reason };
        let lines: Vec<&str> = values
            .iter()
            .map(|v| v.to_str())
            .collect::<Result<_, _>>()
            .map_err(|_| bad("not visible ASCII".into()))?;
        let mut client = peer;
        let mut hops = 0;
        for line in lines.iter().rev() {
            for element in line.rsplit(',') {
                let element = element.trim();
                if element.is_empty() {
                    continue;
                }
                let text = if header == "Forwarded" {
                    forwarded_for(element)
                        .ok_or_else(|| bad(format!("no for= in {:?}", cut(element))))?
                } else {
                    element
                };
                let ip = node_address(text)
                    .ok_or_else(|| bad(format!("{:?} is not an IP address", cut(text))))?;
                if !self.trusts(ip) {
                    return Ok(ip);
                }
                client = ip;
                hops += 1;
                if hops > MAX_HOPS {
                    return Err(bad(format!(
                        "more than {MAX_HOPS} trusted proxies in a row"
                    )));
                }
            }
        }
        Ok(client)
    }
}

/// At most 40 characters of a header element, for an error message.
fn cut(s: &str) -> String {
    s.chars().take(40).collect()
}

/// The `for=` value of one `Forwarded` element (`for=192.0.2.1;proto=https`), unquoted.
fn forwarded_for(element: &str) -> Option<&str> {
    element.split(';').find_map(|pair| {
        let (k, v) = pair.trim().split_once('=')?;
        k.trim()
            .eq_ignore_ascii_case("for")
            .then(|| v.trim().trim_matches('"'))
    })
}

/// A node as proxies write it: `1.2.3.4`, `1.2.3.4:5678`, `2001:db8::1`, `[2001:db8::1]:5678`.
fn node_address(s: &str) -> Option<IpAddr> {
    if let Ok(ip) = s.parse::<IpAddr>() {
        return Some(unmap(ip));
    }
    if let Some(rest) = s.strip_prefix('[') {
        let (v6, after) = rest.split_once(']')?;
        if !(after.is_empty() || after.strip_prefix(':').is_some_and(is_port)) {
            return None;
        }
        return v6.parse::<Ipv6Addr>().ok().map(|a| unmap(IpAddr::V6(a)));
    }
    let (v4, port) = s.rsplit_once(':')?;
    if !is_port(port) {
        return None;
    }
    v4.parse::<Ipv4Addr>().ok().map(IpAddr::V4)
}

fn is_port(p: &str) -> bool {
    !p.is_empty() && p.len() <= 5 && p.bytes().all(|b| b.is_ascii_digit())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trusted(list: &[&str]) -> TrustedProxies {
        TrustedProxies::parse(&list.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
    }

    fn headers(pairs: &[(&str, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.append(
                axum::http::HeaderName::from_bytes(k.as_bytes()).unwrap(),
                v.parse().unwrap(),
            );
        }
        h
    }

    fn ip(s: &str) -> IpAddr {
        s.parse().unwrap()
    }

    #[test]
    fn ranges_parse_and_match() {
        let t = trusted(&["10.0.0.0/8", "::1", "fd00::/8", "192.168.1.7"]);
        assert!(t.trusts(ip("10.200.3.4")));
        assert!(!t.trusts(ip("11.0.0.1")));
        assert!(t.trusts(ip("::1")));
        assert!(t.trusts(ip("fd12::5")));
        assert!(!t.trusts(ip("fe80::1")));
        assert!(t.trusts(ip("192.168.1.7")) && !t.trusts(ip("192.168.1.8")));
        assert!(t.trusts(ip("::ffff:10.1.1.1")), "IPv4-mapped");
        assert!(trusted(&["0.0.0.0/0"]).trusts(ip("8.8.8.8")));
        for bad in ["10.0.0.0/33", "::/129", "nonsense", "10.0.0.0/x", ""] {
            let e = TrustedProxies::parse(&[bad.to_string()]).expect_err(bad);
            assert!(e.contains(bad), "{e}");
        }
    }

    #[test]
    fn an_untrusted_peer_gets_nothing_from_the_headers() {
        let t = trusted(&["127.0.0.1"]);
        let h = headers(&[("x-forwarded-for", "1.2.3.4"), ("forwarded", "for=5.6.7.8")]);
        assert_eq!(t.client(ip("127.0.0.2"), &h), Ok(ip("127.0.0.2")));
        assert_eq!(
            TrustedProxies::default().client(ip("127.0.0.1"), &h),
            Ok(ip("127.0.0.1"))
        );
        // Even garbage is ignored from an untrusted peer.
        let g = headers(&[("x-forwarded-for", "<script>")]);
        assert_eq!(t.client(ip("127.0.0.2"), &g), Ok(ip("127.0.0.2")));
    }

    #[test]
    fn the_rightmost_untrusted_address_of_a_chain_is_the_client() {
        let t = trusted(&["127.0.0.1", "10.0.0.0/8"]);
        let peer = ip("127.0.0.1");
        // The client forged "6.6.6.6"; the outer proxy 10.0.0.5 saw 203.0.113.9.
        let h = headers(&[("x-forwarded-for", "6.6.6.6, 203.0.113.9, 10.0.0.5")]);
        assert_eq!(t.client(peer, &h), Ok(ip("203.0.113.9")));
        // Several header lines are one list, in order.
        let h = headers(&[
            ("x-forwarded-for", "6.6.6.6"),
            ("x-forwarded-for", "203.0.113.9, 10.1.1.1"),
            ("x-forwarded-for", "10.0.0.5"),
        ]);
        assert_eq!(t.client(peer, &h), Ok(ip("203.0.113.9")));
        // Only trusted hops: the leftmost one.
        let h = headers(&[("x-forwarded-for", "10.0.0.9, 10.0.0.5")]);
        assert_eq!(t.client(peer, &h), Ok(ip("10.0.0.9")));
        // No header: the proxy itself.
        assert_eq!(t.client(peer, &HeaderMap::new()), Ok(peer));
        // Ports are allowed (some proxies add them).
        let h = headers(&[("x-forwarded-for", "203.0.113.9:4711")]);
        assert_eq!(t.client(peer, &h), Ok(ip("203.0.113.9")));
    }

    #[test]
    fn ipv6_peers_and_clients() {
        let t = trusted(&["::1/128", "fd00::/8"]);
        let h = headers(&[("x-forwarded-for", "2001:db8::7, fd00::2")]);
        assert_eq!(t.client(ip("::1"), &h), Ok(ip("2001:db8::7")));
        let h = headers(&[("x-forwarded-for", "[2001:db8::7]:443")]);
        assert_eq!(t.client(ip("::1"), &h), Ok(ip("2001:db8::7")));
        let h = headers(&[(
            "forwarded",
            "for=\"[2001:db8::8]:1234\";proto=https, for=fd00::3",
        )]);
        assert_eq!(t.client(ip("::1"), &h), Ok(ip("2001:db8::8")));
        // A v4 client behind a v6 proxy.
        let h = headers(&[("x-forwarded-for", "198.51.100.4")]);
        assert_eq!(t.client(ip("::1"), &h), Ok(ip("198.51.100.4")));
    }

    #[test]
    fn forwarded_is_read_without_x_forwarded_for() {
        let t = trusted(&["127.0.0.1"]);
        let h = headers(&[("forwarded", "for=192.0.2.60;proto=http;by=203.0.113.43")]);
        assert_eq!(t.client(ip("127.0.0.1"), &h), Ok(ip("192.0.2.60")));
        let h = headers(&[
            ("forwarded", "for=192.0.2.60"),
            ("x-forwarded-for", "192.0.2.61"),
        ]);
        assert_eq!(
            t.client(ip("127.0.0.1"), &h),
            Ok(ip("192.0.2.61")),
            "X-Forwarded-For first"
        );
    }

    #[test]
    fn malformed_and_oversized_headers_are_refused_by_name() {
        let t = trusted(&["127.0.0.1", "10.0.0.0/8"]);
        let peer = ip("127.0.0.1");
        for (k, v) in [
            ("x-forwarded-for", "not-an-address"),
            ("x-forwarded-for", "1.2.3.4:99999999"),
            ("x-forwarded-for", "[::1"),
            ("x-forwarded-for", "1.2.3.4.5"),
            ("forwarded", "proto=https"),
            ("forwarded", "for=unknown"),
        ] {
            let e = t.client(peer, &headers(&[(k, v)])).expect_err(v);
            assert!(
                e.header.eq_ignore_ascii_case(k),
                "{v}: {e} names {}",
                e.header
            );
        }
        let long = vec!["10.0.0.1"; MAX_HOPS + 5].join(", ");
        let e = t
            .client(peer, &headers(&[("x-forwarded-for", &long)]))
            .expect_err("too many hops");
        assert!(e.reason.contains("trusted proxies"), "{e}");
        // A huge forged prefix left of the real client is never read.
        let huge = format!("{}203.0.113.9", "junk, ".repeat(50_000));
        assert_eq!(
            t.client(peer, &headers(&[("x-forwarded-for", &huge)])),
            Ok(ip("203.0.113.9"))
        );
        let mut h = HeaderMap::new();
        h.insert(
            "x-forwarded-for",
            axum::http::HeaderValue::from_bytes(b"1.2.3.4\xff").unwrap(),
        );
        assert!(t.client(peer, &h).is_err());
    }
}
