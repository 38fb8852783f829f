//! The 3x3 symmetric positive definite solve of a forward-dynamics step (33), by LDL^T:
//! no square root, so it needs nothing beyond `core`.

use nalgebra::{Matrix3, Vector3};

/// An LDL^T factorisation of a symmetric positive definite 3x3 matrix, solved many times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ldlt3 {
    l10: f64,
    l20: f64,
    l21: f64,
    inv_d: [f64; 3],
}

impl Ldlt3 {
    /// Factorises A (only the lower triangle is read); `None` where a pivot is not positive
    /// and finite, i.e. A is not SPD.
    pub fn new(a: &Matrix3<f64>) -> Option<Ldlt3> {
        let ok = |d: f64| d > 0.0 && d.is_finite();
        let d0 = a[(0, 0)];
        if !ok(d0) {
            return None;
        }
        let l10 = a[(1, 0)] / d0;
        let l20 = a[(2, 0)] / d0;
        let d1 = a[(1, 1)] - l10 * l10 * d0;
        if !ok(d1) {
            return None;
        }
        let l21 = (a[(2, 1)] - l20 * l10 * d0) / d1;
        let d2 = a[(2, 2)] - l20 * l20 * d0 - l21 * l21 * d1;
        if !ok(d2) {
            return None;
        }
        Some(Ldlt3 {
            l10,
            l20,
            l21,
            inv_d: [1.0 / d0, 1.0 / d1, 1.0 / d2],
        })
    }

    /// x = A^-1 b: L y = b, D z = y, L^T x = z.
    #[inline]
    pub fn solve(&self, b: &Vector3<f64>) -> Vector3<f64> {
        let y0 = b[0];
        let y1 = b[1] - self.l10 * y0;
        let y2 = b[2] - self.l20 * y0 - self.l21 * y1;
        let x2 = y2 * self.inv_d[2];
        let x1 = y1 * self.inv_d[1] - self.l21 * x2;
        let x0 = y0 * self.inv_d[0] - self.l10 * x1 - self.l20 * x2;
        Vector3::new(x0, x1, x2)
    }

    /// A^-1, symmetric: the three solves of the unit vectors share their structure.
    pub fn inverse(&self) -> Matrix3<f64> {
        let mut inv = Matrix3::zeros();
        for k in 0..3 {
            let col = self.solve(&Vector3::ith(k, 1.0));
            inv.set_column(k, &col);
        }
        inv
    }
}

/// Solves `A x = b` for a symmetric positive definite A by LDL^T (only the lower triangle
/// is read); `None` where a pivot is not positive and finite, i.e. A is not SPD.
pub fn ldlt_solve3(a: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    let x = Ldlt3::new(a)?.solve(b);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_factorisation_solves_and_inverts_spd_matrices_and_refuses_others() {
        let a = Matrix3::new(4.0, 1.0, -0.5, 1.0, 3.0, 0.2, -0.5, 0.2, 2.0);
        let f = Ldlt3::new(&a).unwrap();
        let b = Vector3::new(1.0, -2.0, 0.5);
        // A few roundings of O(cond(A) eps) for a well-conditioned A.
        assert!((a * f.solve(&b) - b).amax() < 1e-15);
        assert!((a * f.inverse() - Matrix3::identity()).amax() < 1e-15);
        let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(Ldlt3::new(&indefinite).is_none());
    }

    #[test]
    fn solves_spd_systems_and_refuses_others() {
        let a = Matrix3::new(4.0, 1.0, -0.5, 1.0, 3.0, 0.2, -0.5, 0.2, 2.0);
        let b = Vector3::new(1.0, -2.0, 0.5);
        let x = ldlt_solve3(&a, &b).unwrap();
        assert!((a * x - b).amax() < 1e-15);
        let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(ldlt_solve3(&indefinite, &b).is_none());
        assert!(ldlt_solve3(&Matrix3::zeros(), &b).is_none());
    }
}

#[cfg(test)]
mod sqrt_tests {
    #[test]
    fn the_core_square_root_matches_the_library() {
        let mut worst: f64 = 0.0;
        for k in -300..300 {
            for m in [1.0, 1.37, 2.0, 3.9, 7.77] {
                let x = m * 10f64.powi(k);
                let a = crate::__private::sqrt(x);
                worst = worst.max(((a - x.sqrt()) / x.sqrt()).abs());
            }
        }
        // Newton from a first guess within a factor of 2: converged to the last bit or so.
        assert!(worst <= 2.0 * f64::EPSILON, "{worst:e}");
        assert_eq!(crate::__private::sqrt(0.0), 0.0);
    }
}
