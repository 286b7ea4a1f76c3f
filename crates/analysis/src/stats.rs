//! The statistics of a two-condition comparison, as scipy computes them: a sample's mean, sd and
//! Student-t CI, the one-sided Welch t-test, the one-sided Mann-Whitney U test (scipy's `auto`
//! method: exact without ties when a sample has at most 8 values, else the normal approximation
//! with tie and continuity corrections), Hedges' g and the sample size for a wanted power.
//!
//! The t, normal and chi-square distributions are `statrs`'; everything else is written out here
//! with the formula it implements, and `tests/scipy.rs` holds every figure against scipy's.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, Continuous, ContinuousCDF, Normal, StudentsT};

/// Mean, sample sd and the 95% Student-t confidence interval of the mean.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Describe {
    /// Values.
    pub n: usize,
    /// Mean (0 for no values).
    pub mean: f64,
    /// Sample standard deviation (n − 1); `None` below two values.
    pub sd: Option<f64>,
    /// mean ± t(0.975, n − 1)·sd/√n; `None` below two values.
    pub ci95: Option<[f64; 2]>,
}

/// The sample mean, or 0 for none.
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        0.0
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// The sample variance (n − 1), `None` below two values.
pub fn variance(xs: &[f64]) -> Option<f64> {
    if xs.len() < 2 {
        return None;
    }
    let m = mean(xs);
    Some(xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (xs.len() - 1) as f64)
}

/// Quantile `p` of Student's t with `df` degrees of freedom.
fn t_quantile(p: f64, df: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, df) {
        Ok(t) => t.inverse_cdf(p),
        Err(_) => f64::NAN,
    }
}

/// Survival function P(T > x) of Student's t with `df` degrees of freedom.
fn t_sf(x: f64, df: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, df) {
        Ok(t) => t.sf(x),
        Err(_) => f64::NAN,
    }
}

fn standard_normal() -> Normal {
    Normal::standard()
}

/// Mean, sd and 95% CI of `xs`.
pub fn describe(xs: &[f64]) -> Describe {
    let n = xs.len();
    let m = mean(xs);
    let sd = variance(xs).map(f64::sqrt);
    let ci95 = sd.map(|s| {
        let half = t_quantile(0.975, (n - 1) as f64) * s / (n as f64).sqrt();
        [m - half, m + half]
    });
    Describe {
        n,
        mean: m,
        sd,
        ci95,
    }
}

/// A one-sided Welch t-test of "mean of a > mean of b".
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Welch {
    /// t = (mean a − mean b) / √(var a/na + var b/nb).
    pub statistic: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// P(T > t) with `df` degrees of freedom.
    pub p: f64,
}

/// Welch's t-test, alternative "a > b" (scipy `ttest_ind(a, b, equal_var=False,
/// alternative="greater")`). `None` when a sample has fewer than two values or both have no spread.
pub fn welch_greater(a: &[f64], b: &[f64]) -> Option<Welch> {
    let (va, vb) = (variance(a)?, variance(b)?);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (qa, qb) = (va / na, vb / nb);
    let se2 = qa + qb;
    if se2 <= 0.0 {
        return None;
    }
    let statistic = (mean(a) - mean(b)) / se2.sqrt();
    let df = se2 * se2 / (qa * qa / (na - 1.0) + qb * qb / (nb - 1.0));
    Some(Welch {
        statistic,
        df,
        p: t_sf(statistic, df),
    })
}

/// How a Mann-Whitney p-value was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MwuMethod {
    /// The exact null distribution of U (no ties, a sample of at most 8).
    Exact,
    /// The normal approximation with tie and continuity corrections.
    Asymptotic,
}

/// A one-sided Mann-Whitney U test of "a tends to be greater than b".
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MannWhitney {
    /// U of sample a: its rank sum minus na(na + 1)/2 (ties get mean ranks).
    pub statistic: f64,
    /// P(U ≥ observed) under the null.
    pub p: f64,
    /// Exact or asymptotic (scipy's `auto` rule).
    pub method: MwuMethod,
}

/// Mean ranks (1-based) of `xs`, and Σ(t³ − t) over the tie groups.
fn ranks(xs: &[f64]) -> (Vec<f64>, f64) {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&i, &j| xs[i].total_cmp(&xs[j]));
    let mut r = vec![0.0; xs.len()];
    let mut ties = 0.0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && xs[order[j + 1]] == xs[order[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = rank;
        }
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        i = j + 1;
    }
    (r, ties)
}

/// Number of arrangements of `m` and `n` values giving each U = 0..=mn (the coefficients of the
/// Gaussian binomial [m+n choose m]_q, built as ∏ₖ (1 − q^(n+k)) / (1 − q^k)).
fn u_counts(m: usize, n: usize) -> Vec<i128> {
    let len = m * n + 1;
    let mut c = vec![0i128; len];
    c[0] = 1;
    for k in 1..=m {
        let up = n + k;
        for u in (up..len).rev() {
            c[u] -= c[u - up];
        }
        for u in k..len {
            c[u] += c[u - k];
        }
    }
    c
}

/// The Mann-Whitney U test, alternative "a > b" (scipy `mannwhitneyu(a, b,
/// alternative="greater")`, method `auto`). `None` when a sample is empty or every value is equal.
pub fn mann_whitney_greater(a: &[f64], b: &[f64]) -> Option<MannWhitney> {
    let (na, nb) = (a.len(), b.len());
    if na == 0 || nb == 0 {
        return None;
    }
    let all: Vec<f64> = a.iter().chain(b).copied().collect();
    let (r, ties) = ranks(&all);
    let ra: f64 = r[..na].iter().sum();
    let u1 = ra - (na * (na + 1)) as f64 / 2.0;
    let exact = (na <= 8 || nb <= 8) && ties == 0.0;
    if exact {
        let counts = u_counts(na.min(nb), na.max(nb));
        let total: i128 = counts.iter().sum();
        let k = u1.round() as usize;
        let tail: i128 = counts.iter().skip(k).sum();
        let p = (tail as f64 / total as f64).clamp(0.0, 1.0);
        return Some(MannWhitney {
            statistic: u1,
            p,
            method: MwuMethod::Exact,
        });
    }
    let n = (na + nb) as f64;
    let (fa, fb) = (na as f64, nb as f64);
    let mu = fa * fb / 2.0;
    let s2 = fa * fb / 12.0 * ((n + 1.0) - ties / (n * (n - 1.0)));
    if s2 <= 0.0 {
        return None;
    }
    let z = (u1 - mu - 0.5) / s2.sqrt();
    let p = standard_normal().sf(z).clamp(0.0, 1.0);
    Some(MannWhitney {
        statistic: u1,
        p,
        method: MwuMethod::Asymptotic,
    })
}

/// Hedges' g of a over b: Cohen's d with the pooled sd, times J = 1 − 3/(4(na + nb) − 9).
/// `None` when a sample has fewer than two values or the pooled sd is 0.
pub fn hedges_g(a: &[f64], b: &[f64]) -> Option<f64> {
    let (va, vb) = (variance(a)?, variance(b)?);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let pooled = (((na - 1.0) * va + (nb - 1.0) * vb) / (na + nb - 2.0)).sqrt();
    if pooled <= 0.0 {
        return None;
    }
    let d = (mean(a) - mean(b)) / pooled;
    Some(d * (1.0 - 3.0 / (4.0 * (na + nb) - 9.0)))
}

/// Power of the one-sided two-sample t-test with `n` per group at standardized effect `d` and
/// level `alpha`: P(T' > t(1 − α, 2n − 2)) for T' noncentral t with noncentrality d·√(n/2)
/// (scipy `nct.sf(t.ppf(1 - alpha, df), df, nc)`), by integrating Φ(nc − t·√(V/df)) over
/// V ~ χ²(df) with Simpson's rule.
pub fn t_power(d: f64, n: u64, alpha: f64) -> f64 {
    if n < 2 {
        return f64::NAN;
    }
    let df = (2 * n - 2) as f64;
    let nc = d * (n as f64 / 2.0).sqrt();
    let tc = t_quantile(1.0 - alpha, df);
    let Ok(chi) = ChiSquared::new(df) else {
        return f64::NAN;
    };
    let norm = standard_normal();
    let sd = (2.0 * df).sqrt();
    let lo = (df - 14.0 * sd).max(0.0);
    let hi = df + 14.0 * sd + 30.0;
    let steps = 4000usize;
    let h = (hi - lo) / steps as f64;
    let f = |v: f64| {
        let dens = if v <= 0.0 {
            if df == 2.0 {
                0.5
            } else {
                0.0
            }
        } else {
            // In logs: v^(df/2 - 1) alone overflows for df above about 220.
            chi.ln_pdf(v).exp()
        };
        dens * norm.cdf(nc - tc * (v / df).sqrt())
    };
    let mut sum = f(lo) + f(hi);
    for i in 1..steps {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += w * f(lo + i as f64 * h);
    }
    (sum * h / 3.0).clamp(0.0, 1.0)
}

/// The smallest n per group at which [`t_power`] reaches `power`; `None` when `d` is not a
/// positive effect (no n can show it) or n would pass ten million.
pub fn n_for_power(d: f64, alpha: f64, power: f64) -> Option<u64> {
    if d.is_nan() || d <= 0.0 {
        return None;
    }
    const MAX: u64 = 10_000_000;
    let mut hi = 2u64;
    while t_power(d, hi, alpha) < power {
        hi *= 2;
        if hi > MAX {
            return None;
        }
    }
    let mut lo = hi / 2;
    if lo < 2 {
        return Some(2);
    }
    // t_power(lo) < power <= t_power(hi)
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if t_power(d, mid, alpha) >= power {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u_counts_sum_to_the_binomial_and_are_symmetric() {
        let c = u_counts(3, 4);
        assert_eq!(c.iter().sum::<i128>(), 35);
        let rev: Vec<i128> = c.iter().rev().copied().collect();
        assert_eq!(c, rev);
        assert!(c.iter().all(|&x| x >= 0));
    }

    #[test]
    fn ties_get_mean_ranks() {
        let (r, t) = ranks(&[3.0, 1.0, 3.0, 2.0]);
        assert_eq!(r, vec![3.5, 1.0, 3.5, 2.0]);
        assert_eq!(t, 6.0);
    }

    #[test]
    fn power_grows_with_n_and_n_for_power_is_the_first_to_reach_it() {
        let d = 0.5;
        assert!(t_power(d, 10, 0.05) < t_power(d, 40, 0.05));
        let n = n_for_power(d, 0.05, 0.8).unwrap();
        assert!(t_power(d, n, 0.05) >= 0.8);
        assert!(t_power(d, n - 1, 0.05) < 0.8);
        assert_eq!(n_for_power(-0.3, 0.05, 0.8), None);
    }

    #[test]
    fn too_few_values_give_none_not_nan() {
        assert_eq!(welch_greater(&[1.0], &[1.0, 2.0]), None);
        assert_eq!(hedges_g(&[1.0, 1.0], &[1.0, 1.0]), None);
        assert_eq!(mann_whitney_greater(&[], &[1.0]), None);
        let d = describe(&[4.0]);
        assert_eq!((d.sd, d.ci95), (None, None));
    }
}
