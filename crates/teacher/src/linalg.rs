//! Dense 3×3 symmetric algebra (Cholesky solve and inverse) for the MAP fit, on nalgebra's
//! fixed-size `Matrix3` and `Cholesky` (stack only, no heap). The MAP code keeps plain arrays;
//! this module is the one place they meet nalgebra.

use nalgebra::{Cholesky, Matrix3, Vector3, U3};

/// A 3×3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// The Cholesky factorisation of a symmetric positive-definite 3×3 matrix.
pub type Chol3 = Cholesky<f64, U3>;

fn to_matrix(a: &Mat3) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}

/// Cholesky factorisation of a symmetric matrix (its lower triangle is read), or None if it is not
/// positive definite (a pivot that is not a positive finite number).
pub fn cholesky3(a: &Mat3) -> Option<Chol3> {
    let chol = Cholesky::new(to_matrix(a))?;
    let l = chol.l_dirty();
    (0..3)
        .all(|i| l[(i, i)] > 0.0 && l[(i, i)].is_finite())
        .then_some(chol)
}

/// Solves L Lᵀ x = b given the Cholesky factorisation.
pub fn chol_solve3(l: &Chol3, b: &[f64; 3]) -> [f64; 3] {
    let x = l.solve(&Vector3::new(b[0], b[1], b[2]));
    [x[0], x[1], x[2]]
}

/// Inverse of a symmetric positive-definite matrix, or None if it is not positive definite.
pub fn spd_inverse3(a: &Mat3) -> Option<Mat3> {
    let inv = cholesky3(a)?.inverse();
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| inv[(i, j)])
    }))
}

#[cfg(test)]
mod tests {
    // Index loops mirror the textbook formula of a matrix product.
    #![allow(clippy::needless_range_loop)]
    use super::*;

    #[test]
    fn solve_recovers_the_right_hand_side_and_bad_pivots_are_rejected() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let x = chol_solve3(&cholesky3(&a).expect("SPD"), &[1.0, -2.0, 0.5]);
        for i in 0..3 {
            let b: f64 = (0..3).map(|k| a[i][k] * x[k]).sum();
            assert!((b - [1.0, -2.0, 0.5][i]).abs() < 1e-12);
        }
        let singular = [[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(cholesky3(&singular).is_none(), "zero pivot");
        let infinite = [[f64::INFINITY, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(cholesky3(&infinite).is_none(), "infinite pivot");
        let nan = [[1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0], [0.0, 0.0, 1.0]];
        assert!(cholesky3(&nan).is_none(), "NaN pivot");
    }

    #[test]
    fn inverse_of_spd_matrix_is_exact_and_indefinite_is_rejected() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let inv = spd_inverse3(&a).expect("SPD");
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| a[i][k] * inv[k][j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((p - want).abs() < 1e-12, "({i},{j}) = {p}");
            }
        }
        assert!(cholesky3(&[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_none());
    }
}
