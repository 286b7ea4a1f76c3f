//! Balanced assignment of conditions: the least-filled condition, ties broken at random; with a
//! target per condition, the least filled of those still below it ([`Assigner::pick_toward`]).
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
        let n = self.names.len().max(1);
        self.pick_among(counts, sequence, (0..n).collect(), String::new())
    }

    /// The pick toward `target` participants per condition: the least filled of the conditions
    /// still below it (all of them without a target); `None` when every condition has reached it.
    pub fn pick_toward(&self, counts: &[u32], sequence: u64, target: Option<u32>) -> Option<Pick> {
        let Some(target) = target else {
            return Some(self.pick(counts, sequence));
        };
        let count = |i: usize| counts.get(i).copied().unwrap_or(0);
        let open: Vec<usize> = (0..self.names.len())
            .filter(|&i| count(i) < target)
            .collect();
        if open.is_empty() {
            return None;
        }
        Some(self.pick_among(counts, sequence, open, format!(" toward {target} each")))
    }

    /// Whether every condition has `target` participants (never without a target).
    pub fn full(&self, counts: &[u32], target: Option<u32>) -> bool {
        target.is_some_and(|t| {
            (0..self.names.len()).all(|i| counts.get(i).copied().unwrap_or(0) >= t)
        })
    }

    fn pick_among(&self, counts: &[u32], sequence: u64, open: Vec<usize>, toward: String) -> Pick {
        let count = |i: usize| counts.get(i).copied().unwrap_or(0);
        let n = self.names.len().max(1);
        let least = open.iter().map(|&i| count(i)).min().unwrap_or(0);
        let tied: Vec<usize> = open.into_iter().filter(|&i| count(i) == least).collect();
        let shown: Vec<String> = (0..n).map(|i| count(i).to_string()).collect();
        let shown = format!("[{}]", shown.join(","));
        if tied.len() == 1 {
            return Pick {
                index: tied[0],
                reason: format!("least filled{toward}: counts {shown}"),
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
                "least filled{toward}: counts {shown}; tie among {} broken at random",
                among.join(", ")
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn three() -> Assigner {
        Assigner::new(vec!["a".into(), "b".into(), "c".into()], 5)
    }

    #[test]
    fn toward_a_target_only_open_conditions_are_picked() {
        let a = three();
        // c is the least filled but a and c... only b is below the target of 3.
        let p = a.pick_toward(&[3, 1, 3], 0, Some(3)).unwrap();
        assert_eq!(p.index, 1);
        assert!(p.reason.contains("toward 3 each"), "{}", p.reason);
        // Unequal counts: the least filled of those below the target.
        let p = a.pick_toward(&[0, 2, 1], 4, Some(3)).unwrap();
        assert_eq!(p.index, 0);
        assert_eq!(a.pick_toward(&[3, 3, 4], 9, Some(3)), None);
        assert!(a.full(&[3, 3, 4], Some(3)));
        assert!(!a.full(&[3, 3, 2], Some(3)));
        assert!(!a.full(&[30, 30, 30], None));
        // Without a target: the plain pick.
        assert_eq!(
            a.pick_toward(&[1, 0, 1], 2, None),
            Some(a.pick(&[1, 0, 1], 2))
        );
    }

    #[test]
    fn filling_toward_a_target_gives_every_condition_exactly_the_target() {
        let a = three();
        let mut counts = vec![0u32; 3];
        let mut seq = 0;
        while let Some(p) = a.pick_toward(&counts, seq, Some(12)) {
            counts[p.index] += 1;
            seq += 1;
        }
        assert_eq!(counts, vec![12, 12, 12]);
        assert_eq!(seq, 36);
    }
}
