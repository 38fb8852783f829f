//! Load distribution (35-38, docs/model.md §6): the generalized torque tau is `B x`,
//! `B = [1_3 | G_j^T]` with columns in canonical joint order, x the 2n joint torques.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use wmr_model::{Layout, RateSource};

use crate::loads::DistributionError;

/// How the generalized forces are split over the 2n motors (docs/model.md §6).
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// x = B^+ tau (38), as the paper.
    MinimumNorm,
    /// x = W B^T (B W B^T)^-1 tau with one weight per motor, canonical order (see [`weighted`]).
    Weighted(Vec<f64>),
    /// The split that minimises the largest friction utilisation within the motor limits
    /// (docs/model.md §12); [`split`](Self::split) gives its starting point, the minimum-norm
    /// split, and the contact pass along the path (`loads::path`) replaces it.
    Traction,
}

impl Distribution {
    /// The joint torques x (canonical order) that produce tau: `B x = tau`.
    pub fn split(
        &self,
        b: &DMatrix<f64>,
        tau: &Vector3<f64>,
    ) -> Result<DVector<f64>, DistributionError> {
        match self {
            Distribution::MinimumNorm | Distribution::Traction => minimum_norm(b, tau),
            Distribution::Weighted(w) => weighted(b, w, tau),
        }
    }
}

/// B (37), 3 x 2n: column c is e_k for the k-th independent joint and row r of G for a dependent one.
///
/// B = E^T, so the actuators' power `x . (E theta_dot_a)` equals `tau . theta_dot_a`.
/// G's last row (w) is not an actuator and does not appear.
pub fn b_matrix(layout: &Layout, g: &DMatrix<f64>) -> DMatrix<f64> {
    layout.e_matrix(g).transpose()
}

/// The minimum-norm split x = B^+ tau = B^T (B B^T)^-1 tau (38), canonical order.
pub fn minimum_norm(
    b: &DMatrix<f64>,
    tau: &Vector3<f64>,
) -> Result<DVector<f64>, DistributionError> {
    weighted(b, &vec![1.0; b.ncols()], tau)
}

/// The weighted split: minimises `sum_k x_k^2 / w_k` subject to `B x = tau` (38 with a metric),
/// x = W B^T (B W B^T)^-1 tau with W = diag(w); a larger weight gives an actuator a larger share,
/// a weight of 0 leaves it unloaded. All weights equal gives (38).
pub fn weighted(
    b: &DMatrix<f64>,
    weights: &[f64],
    tau: &Vector3<f64>,
) -> Result<DVector<f64>, DistributionError> {
    if weights.len() != b.ncols() {
        return Err(DistributionError::WeightCount {
            got: weights.len(),
            expected: b.ncols(),
        });
    }
    if let Some((actuator, &weight)) = weights
        .iter()
        .enumerate()
        .find(|(_, w)| !(w.is_finite() && **w >= 0.0))
    {
        return Err(DistributionError::BadWeight { actuator, weight });
    }
    if b.nrows() != 3 {
        return Err(DistributionError::Rows { got: b.nrows() });
    }
    // B W B^T is 3 x 3 whatever the number of actuators: formed and factored on the stack.
    let mut m = Matrix3::zeros();
    for (c, w) in weights.iter().enumerate() {
        let col = b.fixed_view::<3, 1>(0, c);
        m += (col * col.transpose()) * *w;
    }
    let chol = m.cholesky().ok_or(DistributionError::Unreachable)?;
    let y = chol.solve(tau);
    Ok(DVector::from_iterator(
        b.ncols(),
        weights
            .iter()
            .enumerate()
            .map(|(c, w)| w * b.fixed_view::<3, 1>(0, c).dot(&y)),
    ))
}

/// An orthonormal basis of the internal forces, the null space of B (38): 2n x (2n-3).
///
/// Built from one vector per dependent joint (its own torque 1, the independent joints
/// `-G_r`), orthonormalised by QR; `B N = 0`, and `x + N eps` produces the same tau.
pub fn null_space(layout: &Layout, g: &DMatrix<f64>) -> DMatrix<f64> {
    let sources = layout.sources();
    let dependent: Vec<(usize, usize)> = sources
        .iter()
        .enumerate()
        .filter_map(|(c, s)| match *s {
            RateSource::Dependent(r) => Some((c, r)),
            RateSource::Independent(_) => None,
        })
        .collect();
    let mut v = DMatrix::zeros(layout.joints(), dependent.len());
    for (col, &(c, r)) in dependent.iter().enumerate() {
        v[(c, col)] = 1.0;
        for (ci, s) in sources.iter().enumerate() {
            if let RateSource::Independent(k) = *s {
                v[(ci, col)] = -g[(r, k)];
            }
        }
    }
    v.qr().q()
}

/// An orthonormal basis of the null space of any full-row-rank B (3 x 2n): 2n x (2n-3);
/// for platform coordinates B = Q^T (docs/model.md §10). The projector `1 - B^+ B` is
/// factored by QR with column pivoting and its first 2n - 3 columns of Q kept.
pub fn null_space_of(b: &DMatrix<f64>) -> Result<DMatrix<f64>, DistributionError> {
    let joints = b.ncols();
    let m = b * b.transpose();
    let chol = m.cholesky().ok_or(DistributionError::Unreachable)?;
    let projector = DMatrix::identity(joints, joints) - b.transpose() * chol.solve(b);
    let q = projector.col_piv_qr().q();
    Ok(q.columns(0, joints.saturating_sub(b.nrows())).into_owned())
}

/// The projection `(1 - B^+ B) eps` of any joint torques onto the internal forces (38).
pub fn internal_part(
    b: &DMatrix<f64>,
    eps: &DVector<f64>,
) -> Result<DVector<f64>, DistributionError> {
    let tau = b * eps;
    let x = minimum_norm(b, &Vector3::new(tau[0], tau[1], tau[2]))?;
    Ok(eps - x)
}
