//! Load distribution (35-38, MODEL section 6): the generalized torque tau is `B x`,
//! `B = [1_3 | G_j^T]` with columns in canonical joint order, x the 2n joint torques.

use nalgebra::{DMatrix, DVector, Vector3};

use super::kinematics::{RateMap, Source};
use super::SimError;

/// B (37), 3 x 2n: column c is e_k for the k-th independent joint and row r of G for a dependent one.
///
/// B = E^T, so the actuators' power `x . (E theta_dot_a)` equals `tau . theta_dot_a`.
/// G's last row (w) is not an actuator and does not appear.
pub fn b_matrix(map: &RateMap, g: &DMatrix<f64>) -> DMatrix<f64> {
    map.matrix(g).transpose()
}

/// The minimum-norm split x = B^+ tau = B^T (B B^T)^-1 tau (38), canonical order.
pub fn minimum_norm(b: &DMatrix<f64>, tau: &Vector3<f64>) -> Result<DVector<f64>, SimError> {
    weighted(b, &vec![1.0; b.ncols()], tau)
}

/// The weighted split: minimises `sum_k x_k^2 / w_k` subject to `B x = tau` (38 with a metric),
/// x = W B^T (B W B^T)^-1 tau with W = diag(w); a larger weight gives an actuator a larger share,
/// a weight of 0 leaves it unloaded. All weights equal gives (38).
pub fn weighted(
    b: &DMatrix<f64>,
    weights: &[f64],
    tau: &Vector3<f64>,
) -> Result<DVector<f64>, SimError> {
    assert_eq!(weights.len(), b.ncols(), "one weight per actuator");
    if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
        return Err(SimError::Distribution(
            "actuator weights must be finite and not negative".into(),
        ));
    }
    let mut bw = b.clone();
    for (c, w) in weights.iter().enumerate() {
        bw.column_mut(c).scale_mut(*w);
    }
    let m = &bw * b.transpose();
    let chol = m.cholesky().ok_or_else(|| {
        SimError::Distribution(
            "B W B^T is singular: the weighted actuators cannot produce every tau".into(),
        )
    })?;
    let tau = DVector::from_column_slice(tau.as_slice());
    Ok(bw.transpose() * chol.solve(&tau))
}

/// An orthonormal basis of the internal forces, the null space of B (38): 2n x (2n-3).
///
/// Built from one vector per dependent joint (its own torque 1, the independent joints
/// `-G_r`), orthonormalised by QR; `B N = 0`, and `x + N eps` produces the same tau.
pub fn null_space(map: &RateMap, g: &DMatrix<f64>) -> DMatrix<f64> {
    let dependent: Vec<(usize, usize)> = map
        .sources()
        .iter()
        .enumerate()
        .filter_map(|(c, s)| match *s {
            Source::Dependent(r) => Some((c, r)),
            Source::Independent(_) => None,
        })
        .collect();
    let joints = map.sources().len();
    let mut v = DMatrix::zeros(joints, dependent.len());
    for (col, &(c, r)) in dependent.iter().enumerate() {
        v[(c, col)] = 1.0;
        for (ci, s) in map.sources().iter().enumerate() {
            if let Source::Independent(k) = *s {
                v[(ci, col)] = -g[(r, k)];
            }
        }
    }
    v.qr().q()
}

/// The projection `(1 - B^+ B) eps` of any joint torques onto the internal forces (38).
pub fn internal_part(b: &DMatrix<f64>, eps: &DVector<f64>) -> Result<DVector<f64>, SimError> {
    let tau = b * eps;
    let x = minimum_norm(b, &Vector3::new(tau[0], tau[1], tau[2]))?;
    Ok(eps - x)
}
