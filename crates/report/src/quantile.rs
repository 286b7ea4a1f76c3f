//! The nearest-rank quantile: the `p` quantile of n samples is the sample of rank ceil(p n).
//!
//! One rule for every figure coach prints (benchmarks, the load test, teach-sim's decision times, the
//! server's tick-lateness histogram), so that a p99 means the same thing everywhere. The rank rule is
//! [`nearest_rank`]; [`quantile`] applies it to raw samples and [`weighted_quantile`] to counted values
//! such as histogram buckets.

/// The 1-based rank of the `p` quantile (0 to 1) among `n` samples: ceil(p n), clamped to 1..=n.
///
/// `n` must be at least 1.
pub fn nearest_rank(p: f64, n: u64) -> u64 {
    ((p * n as f64).ceil() as u64).clamp(1, n)
}

/// The `p` quantile (0 to 1) of `samples` by the nearest-rank rule; sorts `samples` in place.
///
/// `None` for an empty slice.
pub fn quantile(samples: &mut [f64], p: f64) -> Option<f64> {
    if samples.is_empty() {
        return None;
    }
    samples.sort_by(f64::total_cmp);
    let rank = nearest_rank(p, samples.len() as u64);
    Some(samples[rank as usize - 1])
}

/// The `p` quantile (0 to 1) of `(value, count)` pairs sorted by value (a histogram's buckets), by the
/// nearest-rank rule over all counted samples; `None` when nothing was counted.
pub fn weighted_quantile(counted: &[(f64, u64)], p: f64) -> Option<f64> {
    let total: u64 = counted.iter().map(|&(_, c)| c).sum();
    if total == 0 {
        return None;
    }
    let rank = nearest_rank(p, total);
    let mut seen = 0;
    for &(value, count) in counted {
        seen += count;
        if seen >= rank {
            return Some(value);
        }
    }
    None
}

/// The `q` quantile (0 to 1) in ms of `[upper_edge_us, count]` buckets sorted by edge, the histogram
/// `/metrics` serves (its writer, the server, and its reader, the load test, both quote it so); `None`
/// when empty.
pub fn buckets_quantile_ms(buckets: &[[u64; 2]], q: f64) -> Option<f64> {
    let counted: Vec<(f64, u64)> = buckets
        .iter()
        .map(|&[edge_us, count]| (edge_us as f64 / 1000.0, count))
        .collect();
    weighted_quantile(&counted, q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_takes_the_sample_of_rank_ceil_p_n() {
        // Ten samples 10, 20, ..., 100, shuffled.
        let mut xs: Vec<f64> = [70, 10, 100, 40, 20, 90, 30, 60, 50, 80]
            .iter()
            .map(|&x| x as f64)
            .collect();
        // ceil(0.5 * 10) = 5 -> 50, not the interpolated 55 nor the upper median 60 (xs[len/2]).
        assert_eq!(quantile(&mut xs, 0.5), Some(50.0));
        // ceil(0.91 * 10) = 10 -> 100; ceil(0.9 * 10) = 9 -> 90.
        assert_eq!(quantile(&mut xs, 0.91), Some(100.0));
        assert_eq!(quantile(&mut xs, 0.9), Some(90.0));
        // p = 0 is the minimum (rank clamped to 1), p = 1 the maximum.
        assert_eq!(quantile(&mut xs, 0.0), Some(10.0));
        assert_eq!(quantile(&mut xs, 1.0), Some(100.0));
        assert_eq!(quantile(&mut [], 0.5), None);
        // Four samples: the median is the second, 2.0 (the lower one).
        assert_eq!(quantile(&mut [4.0, 1.0, 3.0, 2.0], 0.5), Some(2.0));
    }

    #[test]
    fn counted_values_give_the_same_quantile_as_the_samples_spelled_out() {
        let counted = [(1.0, 3), (2.0, 0), (5.0, 4), (9.0, 3)];
        let mut spelled: Vec<f64> = counted
            .iter()
            .flat_map(|&(v, c)| std::iter::repeat_n(v, c as usize))
            .collect();
        for p in [0.0, 0.1, 0.25, 0.3, 0.31, 0.5, 0.7, 0.71, 0.99, 1.0] {
            assert_eq!(
                weighted_quantile(&counted, p),
                quantile(&mut spelled, p),
                "p = {p}"
            );
        }
        assert_eq!(weighted_quantile(&[(1.0, 0)], 0.5), None);
        assert_eq!(weighted_quantile(&[], 0.5), None);
    }
}
