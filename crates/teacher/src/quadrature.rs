//! Gauss–Hermite quadrature, the reference against which the closed-form expectations are checked.
//!
//! Nodes are found by Newton's method on the orthonormal Hermite recurrence (the classic `gauher`
//! scheme), so no table or external crate is needed. The decision loop never calls this; it exists for
//! tests and for anyone who wants exact Gaussian expectations with a long horizon and a wide belief.

use std::f64::consts::PI;

/// Nodes x_j and weights w_j with ∫e^{−x²} f(x) dx ≈ Σ w_j f(x_j), ascending in x.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussHermite {
    /// Abscissae, ascending.
    pub nodes: Vec<f64>,
    /// Weights for the weight function e^{−x²}; they sum to √π.
    pub weights: Vec<f64>,
}

impl GaussHermite {
    /// The n-point rule (n ≥ 1); accurate to double precision for n up to a few hundred.
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        let pim4 = PI.powf(-0.25);
        let m = n.div_ceil(2);
        let mut z = 0.0f64;
        let nf = n as f64;
        for i in 0..m {
            // Initial guesses for the largest roots first (Numerical Recipes, 2nd ed., §4.5).
            z = match i {
                0 => (2.0 * nf + 1.0).sqrt() - 1.85575 * (2.0 * nf + 1.0).powf(-0.16667),
                1 => z - 1.14 * nf.powf(0.426) / z,
                2 => 1.86 * z - 0.86 * nodes[0],
                3 => 1.91 * z - 0.91 * nodes[1],
                _ => 2.0 * z - nodes[i - 2],
            };
            let mut pp = 0.0;
            for _ in 0..100 {
                // Orthonormal recurrence: p_j = z·√(2/j)·p_{j−1} − √((j−1)/j)·p_{j−2}.
                let mut p1 = pim4;
                let mut p2 = 0.0;
                for j in 1..=n {
                    let p3 = p2;
                    p2 = p1;
                    let jf = j as f64;
                    p1 = z * (2.0 / jf).sqrt() * p2 - ((jf - 1.0) / jf).sqrt() * p3;
                }
                pp = (2.0 * nf).sqrt() * p2;
                let dz = p1 / pp;
                z -= dz;
                if dz.abs() <= 1e-15 * z.abs().max(1.0) {
                    break;
                }
            }
            nodes[i] = z;
            nodes[n - 1 - i] = -z;
            weights[i] = 2.0 / (pp * pp);
            weights[n - 1 - i] = weights[i];
        }
        nodes.reverse();
        weights.reverse();
        GaussHermite { nodes, weights }
    }

    /// E[f(x)] for x ~ N(m, s2), as (1/√π)·Σ w_j f(m + √(2 s2)·x_j).
    pub fn expect<F: Fn(f64) -> f64>(&self, m: f64, s2: f64, f: F) -> f64 {
        let scale = (2.0 * s2.max(0.0)).sqrt();
        let total: f64 = self
            .nodes
            .iter()
            .zip(&self.weights)
            .map(|(&x, &w)| w * f(m + scale * x))
            .sum();
        total / PI.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_gaussian_moments_exactly() {
        for n in [1usize, 2, 5, 20, 40] {
            let gh = GaussHermite::new(n);
            let sum: f64 = gh.weights.iter().sum();
            assert!((sum - PI.sqrt()).abs() < 1e-12, "n={n}: weights sum {sum}");
            assert!(
                gh.nodes.windows(2).all(|w| w[0] < w[1]),
                "n={n}: nodes not ascending"
            );
            if n >= 3 {
                // E[x²] = m² + s², E[x⁴] = 3 s⁴ for m = 0: exact for n ≥ 3.
                let m2 = gh.expect(0.7, 2.0, |x| x * x);
                assert!((m2 - (0.49 + 2.0)).abs() < 1e-10, "n={n}: {m2}");
                let m4 = gh.expect(0.0, 2.0, |x| x.powi(4));
                assert!((m4 - 12.0).abs() < 1e-9, "n={n}: {m4}");
            }
        }
    }
}
