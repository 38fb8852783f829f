//! The 3x3 symmetric positive definite solve of a forward-dynamics step (33), by LDL^T:
//! no square root, so it needs nothing beyond `core`.

use nalgebra::{Matrix3, Vector3};

/// Solves `A x = b` for a symmetric positive definite A by LDL^T (only the lower triangle
/// is read); `None` where a pivot is not positive and finite, i.e. A is not SPD.
pub fn ldlt_solve3(a: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    let d0 = a[(0, 0)];
    let ok = |d: f64| d > 0.0 && d.is_finite();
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
    // L y = b, D z = y, L^T x = z.
    let y0 = b[0];
    let y1 = b[1] - l10 * y0;
    let y2 = b[2] - l20 * y0 - l21 * y1;
    let x2 = y2 / d2;
    let x1 = y1 / d1 - l21 * x2;
    let x0 = y0 / d0 - l10 * x1 - l20 * x2;
    let x = Vector3::new(x0, x1, x2);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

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
