//! The load test's report and the server's `/metrics` snapshots it reads, as typed data.
//!
//! It exists so that what `coach loadtest` prints and what a reader (a test, a script, the closing
//! notes) parses back is one type, each field spelled once, instead of a `serde_json::Value` built
//! by hand. The JSON field names are the report's long-standing ones; a field that is not measured
//! in a run is `null` (a figure the run could not take) or, for the abuse block, absent.

use crate::abuse::Outcome;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One `coach loadtest` run's figures, as printed (one JSON line).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The server's address.
    pub addr: String,
    /// Concurrent games asked for.
    pub games: usize,
    /// Simulated people per game.
    pub humans_per_game: usize,
    /// Player sockets (games × people per game).
    pub sockets: usize,
    /// How long the run was.
    pub seconds: f64,
    /// Loopback source addresses the players used (0 = the system's choice).
    pub sources: usize,
    /// Players joined spread over this many milliseconds.
    pub ramp_ms: u64,
    /// Games played to their end.
    pub games_completed: u64,
    /// Player errors (failed requests, sockets closed early, `error` messages).
    pub errors: u64,
    /// The first error's text.
    pub first_error: Option<String>,
    /// State messages the players received.
    pub state_messages: u64,
    /// How late the server's ticks fired, from its own histogram (this run's ticks only).
    pub tick_lateness_ms: TickLateness,
    /// A state's arrival time minus the `server_time` stamped into it.
    pub state_latency_ms: Latency,
    /// The run's games active once everyone had joined.
    pub games_during: u64,
    /// The server's resident memory before the run, KiB.
    pub rss_kb_before: Option<u64>,
    /// ... with all games running.
    pub rss_kb_during: Option<u64>,
    /// ... after the run.
    pub rss_kb_after: Option<u64>,
    /// Memory growth per running game, KiB (one decimal).
    pub rss_kb_per_game: Option<f64>,
    /// Ticks at which a robot's action was not ready, during the run.
    pub robot_late: u64,
    /// State frames the server dropped for slow readers, during the run.
    pub frames_dropped: u64,
    /// The server's CPU time over the run, when its process id was given (`--pid`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub server_cpu: Option<ServerCpu>,
    /// What the abuse modes achieved (present only when one was asked for).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub abused: Option<Abused>,
}

/// Tick lateness quantiles from the server's histogram buckets (bucket upper edges, ms).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickLateness {
    /// Median.
    pub p50: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// 99.9th percentile.
    #[serde(default)]
    pub p999: Option<f64>,
    /// The highest non-empty bucket's upper edge.
    pub max: Option<f64>,
    /// Ticks counted.
    pub ticks: u64,
}

/// Latency quantiles in milliseconds (three decimals).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    /// Median.
    pub p50: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// Largest sample.
    pub max: Option<f64>,
}

/// The server process's CPU time between the snapshots before and after the run
/// (`/proc/PID/stat`, every thread).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServerCpu {
    /// User-mode CPU seconds.
    pub user_s: f64,
    /// Kernel-mode CPU seconds.
    pub system_s: f64,
    /// Wall seconds between the two snapshots.
    pub wall_s: f64,
}

/// The report's abuse block: each mode's outcome, the study participant, the server's open files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Abused {
    /// Each mode's outcome and the `/healthz` figures.
    pub abuse: AbuseOutcomes,
    /// Whether a new participant could enter and play (`null` unless asked for).
    pub participant: Option<Participant>,
    /// The server's open files before, during and after.
    pub open_fds: OpenFds,
}

/// Each abuse mode that ran, and `/healthz` under the abuse.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AbuseOutcomes {
    /// Anonymous session posts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sessions: Option<ModeOutcome>,
    /// Silent sockets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub idle: Option<ModeOutcome>,
    /// Slow-header sockets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slow: Option<ModeOutcome>,
    /// Fuzzed-message websockets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fuzzers: Option<ModeOutcome>,
    /// `/healthz` sampled every 100 ms (`null` if the sampler failed).
    pub healthz: Option<Health>,
}

/// One abuse mode's outcome, or why its task failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ModeOutcome {
    /// What it achieved.
    Done(Outcome),
    /// Its task panicked or was cancelled.
    Failed {
        /// The task's error.
        error: String,
    },
}

/// `/healthz` latency and failures during the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Health {
    /// Answers received.
    pub ok: usize,
    /// Requests that failed or took over 5 s.
    pub failed: u64,
    /// Median latency.
    pub p50_ms: Option<f64>,
    /// 99th percentile.
    pub p99_ms: Option<f64>,
    /// Slowest answer.
    pub max_ms: Option<f64>,
}

/// Whether a new study participant entered and got a game.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Participant {
    /// The game's websocket said `welcome`.
    pub plays: bool,
    /// The game they got.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub game_id: Option<String>,
    /// What went wrong.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub why: Option<String>,
}

/// The server's open files at three moments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpenFds {
    /// Before the run.
    pub before: Option<u64>,
    /// With everything running.
    pub during: Option<u64>,
    /// After the run, once the server had 2 s to close what was left.
    pub after: Option<u64>,
}

/// The parts of the server's `GET /metrics` the load test reads (unknown keys are ignored).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct MetricsSnapshot {
    /// Games started and not ended.
    #[serde(default)]
    pub games_active: u64,
    /// Robot actions not ready at their tick, since start.
    #[serde(default)]
    pub robot_late: u64,
    /// State frames dropped for slow readers, since start.
    #[serde(default)]
    pub frames_dropped: u64,
    /// Resident memory, KiB.
    #[serde(default)]
    pub rss_kb: Option<u64>,
    /// Open files.
    #[serde(default)]
    pub open_fds: Option<u64>,
    /// The tick-lateness histogram.
    #[serde(default)]
    pub tick_lateness: Buckets,
}

/// A histogram's non-empty buckets as `[upper_edge_us, count]`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct Buckets {
    /// The buckets, by upper edge.
    #[serde(default)]
    pub buckets: Vec<[u64; 2]>,
}

impl MetricsSnapshot {
    /// The buckets recorded between `before` and `self`, as `[upper_us, count]`, empty ones left out.
    pub fn buckets_since(&self, before: &MetricsSnapshot) -> Vec<[u64; 2]> {
        let b: BTreeMap<u64, u64> = before
            .tick_lateness
            .buckets
            .iter()
            .map(|&[e, n]| (e, n))
            .collect();
        let after: BTreeMap<u64, u64> = self
            .tick_lateness
            .buckets
            .iter()
            .map(|&[e, n]| (e, n))
            .collect();
        after
            .into_iter()
            .map(|(edge, n)| [edge, n.saturating_sub(b.get(&edge).copied().unwrap_or(0))])
            .filter(|b| b[1] > 0)
            .collect()
    }
}

/// A process's CPU time so far, from `/proc/PID/stat` (utime and stime, every thread).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CpuTimes {
    /// User-mode seconds.
    pub user_s: f64,
    /// Kernel-mode seconds.
    pub system_s: f64,
}

/// Clock ticks per second of `/proc/PID/stat`'s times: Linux fixes USER_HZ at 100 for user space.
const USER_HZ: f64 = 100.0;

impl CpuTimes {
    /// Reads process `pid`'s times; `None` off Linux or when it is gone.
    pub fn of(pid: u32) -> Option<CpuTimes> {
        Self::parse(&std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?)
    }

    /// The times in a `/proc/PID/stat` line (fields 14 and 15; the command name in parentheses
    /// may hold spaces, so fields are counted after its closing one).
    pub fn parse(stat: &str) -> Option<CpuTimes> {
        let rest = &stat[stat.rfind(')')? + 1..];
        // After ")": field 3 (state) is the first, so utime (14) is the 12th, stime (15) the 13th.
        let mut f = rest.split_whitespace().skip(11);
        let utime: u64 = f.next()?.parse().ok()?;
        let stime: u64 = f.next()?.parse().ok()?;
        Some(CpuTimes {
            user_s: utime as f64 / USER_HZ,
            system_s: stime as f64 / USER_HZ,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_times_come_from_fields_14_and_15_even_when_the_name_has_spaces_and_parens() {
        let stat = "4242 (coach (x) y) S 1 4242 4242 0 -1 4194560 900 0 0 0 1234 567 0 0 20 0 5 0";
        let t = CpuTimes::parse(stat).unwrap();
        assert_eq!(
            t,
            CpuTimes {
                user_s: 12.34,
                system_s: 5.67
            }
        );
        assert_eq!(CpuTimes::parse("4242 (coach) S 1 2"), None);
        assert_eq!(CpuTimes::parse("no parens at all"), None);
        let me = CpuTimes::of(std::process::id()).expect("this process's times on Linux");
        assert!(me.user_s >= 0.0 && me.system_s >= 0.0);
    }

    #[test]
    fn buckets_since_count_only_the_runs_samples() {
        let before = MetricsSnapshot {
            tick_lateness: Buckets {
                buckets: vec![[10, 5], [20, 1]],
            },
            ..MetricsSnapshot::default()
        };
        let after = MetricsSnapshot {
            tick_lateness: Buckets {
                buckets: vec![[10, 7], [20, 1], [2000, 3]],
            },
            ..MetricsSnapshot::default()
        };
        assert_eq!(after.buckets_since(&before), vec![[10, 2], [2000, 3]]);
    }

    #[test]
    fn a_metrics_document_with_other_keys_and_nulls_reads() {
        let m: MetricsSnapshot = serde_json::from_str(
            r#"{"games_active":3,"connections":9,"rss_kb":null,"open_fds":12,
                "tick_lateness":{"count":2,"max_us":30,"buckets":[[10,1],[30,1]]}}"#,
        )
        .unwrap();
        assert_eq!(m.games_active, 3);
        assert_eq!(m.rss_kb, None);
        assert_eq!(m.open_fds, Some(12));
        assert_eq!(m.tick_lateness.buckets, vec![[10, 1], [30, 1]]);
    }

    /// A report `coach loadtest` printed before it was typed (last session's 2,000-game run).
    const PRINTED_BEFORE: &str = r#"{"addr":"127.0.0.1:18080","games":2000,"humans_per_game":1,"sockets":2000,"seconds":20.0,"sources":64,"ramp_ms":3000,"games_completed":0,"errors":0,"first_error":null,"state_messages":245698,"tick_lateness_ms":{"p50":1.05,"p99":2.11,"max":16.0,"ticks":245802},"state_latency_ms":{"p50":0.165,"p99":0.605,"max":25.218},"games_during":2000,"rss_kb_before":12888,"rss_kb_during":81284,"rss_kb_after":85500,"rss_kb_per_game":34.2,"robot_late":0,"frames_dropped":0}"#;

    #[test]
    fn a_report_printed_before_the_type_reads_and_writes_back_the_same_json() {
        let r: Report = serde_json::from_str(PRINTED_BEFORE).unwrap();
        assert_eq!(r.games, 2000);
        assert_eq!(r.tick_lateness_ms.p99, Some(2.11));
        assert_eq!(r.tick_lateness_ms.p999, None);
        assert_eq!(r.rss_kb_per_game, Some(34.2));
        assert!(r.abused.is_none() && r.server_cpu.is_none());
        let mut again = serde_json::to_value(&r).unwrap();
        // The one field added since: null when the report had none.
        assert_eq!(again["tick_lateness_ms"]["p999"], serde_json::Value::Null);
        again["tick_lateness_ms"]
            .as_object_mut()
            .unwrap()
            .remove("p999");
        let before: serde_json::Value = serde_json::from_str(PRINTED_BEFORE).unwrap();
        assert_eq!(again, before);
    }

    #[test]
    fn the_abuse_block_is_top_level_keys_and_a_missing_participant_is_null() {
        let mut r: Report = serde_json::from_str(PRINTED_BEFORE).unwrap();
        r.server_cpu = Some(ServerCpu {
            user_s: 1.5,
            system_s: 0.25,
            wall_s: 20.0,
        });
        r.abused = Some(Abused {
            abuse: AbuseOutcomes {
                sessions: Some(ModeOutcome::Done(Outcome {
                    tried: 3,
                    accepted: 2,
                    closed_by_server: 0,
                })),
                idle: Some(ModeOutcome::Failed {
                    error: "task panicked".into(),
                }),
                healthz: None,
                ..AbuseOutcomes::default()
            },
            participant: None,
            open_fds: OpenFds {
                before: Some(10),
                during: None,
                after: Some(11),
            },
        });
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(v["abuse"]["sessions"]["accepted"], 2);
        assert_eq!(v["abuse"]["idle"]["error"], "task panicked");
        assert!(v["abuse"].get("slow").is_none());
        assert!(v["abuse"]["healthz"].is_null() && v["abuse"].get("healthz").is_some());
        assert!(v.get("participant").is_some_and(|p| p.is_null()));
        assert_eq!(v["open_fds"]["after"], 11);
        assert_eq!(v["server_cpu"]["user_s"], 1.5);
        let back: Report = serde_json::from_value(v).unwrap();
        assert_eq!(back, r);
    }
}
