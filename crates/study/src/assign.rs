//! Balanced assignment of conditions: the least-filled condition, ties broken at random.
//!
//! [`Assigner`] is pure: given the counts so far and the assignment's sequence number it returns
//! the same pick every time. The tie-break draw is seeded by (study seed, sequence number), so a
//! restarted server that re-reads the assignment log continues the same sequence; no RNG state
//! has to be persisted. Durability and concurrency are [`crate::store::StudyStore`]'s job.

use crate::request::mix;
use rand::{Rng as _, SeedableRng};

/// Seed stream of the tie-break draws.
const ASSIGN_STREAM: u64 = 0x6173_7369_676e_0000;

/// Picks conditions for a study with fixed condition names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Assigner {
    names: Vec<String>,
    seed: u64,
}

/// One pick: the condition index and the recorded reason.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pick {
    /// Index into the study's conditions.
    pub index: usize,
    /// Why, e.g. `least filled: counts [3,3,2]`.
    pub reason: String,
}

impl Assigner {
    /// An assigner over `names` (the study file's condition order) with the study seed.
    pub fn new(names: Vec<String>, seed: u64) -> Assigner {
        Assigner { names, seed }
    }

    /// The condition names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The pick for the assignment number `sequence` (0-based) given `counts` per condition.
    /// `counts` shorter than the names counts the missing ones as 0.
    pub fn pick(&self, counts: &[u32], sequence: u64) -> Pick {
        let count = |i: usize| counts.get(i).copied().unwrap_or(0);
        let n = self.names.len().max(1);
        let least = (0..n).map(count).min().unwrap_or(0);
        let tied: Vec<usize> = (0..n).filter(|&i| count(i) == least).collect();
        let shown: Vec<String> = (0..n).map(|i| count(i).to_string()).collect();
        let shown = format!("[{}]", shown.join(","));
        if tied.len() == 1 {
            return Pick {
                index: tied[0],
                reason: format!("least filled: counts {shown}"),
            };
        }
        let mut rng =
            rand_chacha::ChaCha8Rng::seed_from_u64(mix(self.seed ^ ASSIGN_STREAM, sequence));
        let index = tied[rng.gen_range(0..tied.len())];
        let among: Vec<&str> = tied
            .iter()
            .filter_map(|&i| self.names.get(i).map(String::as_str))
            .collect();
        Pick {
            index,
            reason: format!(
                "least filled: counts {shown}; tie among {} broken at random",
                among.join(", ")
            ),
        }
    }
}
