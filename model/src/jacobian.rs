//! The Jacobians of the forward dynamics (docs/model.md §13) from the closed-form partial
//! derivatives of I and f = C rates + delta: with I^-1 once (by cofactors: I is a
//! well-conditioned SPD 3x3), `qdd = I^-1 (f + tau)`, `dqdd/dz = I^-1 (df/dz - (dI/dz) qdd)`
//! and `dqdd/dtau = I^-1`.

use nalgebra::{Matrix3, SMatrix, Vector3};

/// The forward dynamics and its Jacobians at one state (docs/model.md §13), n steering angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardJacobian<const N: usize> {
    /// qdd = I^-1 (C rates + tau + delta) (33).
    pub qdd: Vector3<f64>,
    /// dqdd/dpsi (3 x n).
    pub dqdd_dpsi: SMatrix<f64, 3, N>,
    /// dqdd/drates (3 x 3).
    pub dqdd_drates: Matrix3<f64>,
    /// dqdd/dtau = I^-1 (3 x 3).
    pub dqdd_dtau: Matrix3<f64>,
}

/// The closed-form terms the Jacobians are built from (docs/model.md §13).
#[derive(Debug, Clone, Copy)]
pub struct JacobianInputs<'a, const N: usize> {
    /// I (28).
    pub inertia: &'a Matrix3<f64>,
    /// f = C rates + delta (28, 32).
    pub force: &'a Vector3<f64>,
    /// Column k: dI/dpsi_k as its upper entries 00, 01, 02, 11, 12, 22.
    pub inertia_d_psi: &'a SMatrix<f64, 6, N>,
    /// df/dpsi.
    pub force_d_psi: &'a SMatrix<f64, 3, N>,
    /// df/drates.
    pub force_d_rates: &'a Matrix3<f64>,
}

/// qdd and its Jacobians from the closed-form terms and tau (docs/model.md §13); `None`
/// where I is not positive definite or a result is not finite.
pub fn forward_jacobian<const N: usize>(
    terms: &JacobianInputs<'_, N>,
    tau: &[f64; 3],
) -> Option<ForwardJacobian<N>> {
    let inv = spd_inverse(terms.inertia)?;
    let qdd = inv * (terms.force + Vector3::from(*tau));
    let mut dqdd_dpsi = SMatrix::<f64, 3, N>::zeros();
    for k in 0..N {
        let d = terms.inertia_d_psi.column(k);
        // (dI/dpsi_k) qdd from the six upper entries of the symmetric derivative.
        let di_qdd = Vector3::new(
            d[0] * qdd[0] + d[1] * qdd[1] + d[2] * qdd[2],
            d[1] * qdd[0] + d[3] * qdd[1] + d[4] * qdd[2],
            d[2] * qdd[0] + d[4] * qdd[1] + d[5] * qdd[2],
        );
        dqdd_dpsi.set_column(k, &(inv * (terms.force_d_psi.column(k) - di_qdd)));
    }
    let dqdd_drates = inv * terms.force_d_rates;
    let out = ForwardJacobian {
        qdd,
        dqdd_dpsi,
        dqdd_drates,
        dqdd_dtau: inv,
    };
    let finite = out.qdd.iter().all(|x| x.is_finite())
        && out.dqdd_dpsi.iter().all(|x| x.is_finite())
        && out.dqdd_drates.iter().all(|x| x.is_finite());
    finite.then_some(out)
}

/// P_a and its derivatives at one state (docs/model.md §13): the chain rule from platform
/// to joint coordinates, theta_dot_a = P_a t_a.
#[derive(Debug, Clone, Copy)]
pub struct JointMapInputs<'a, const N: usize> {
    /// Tp = P_a^-1 (13).
    pub tp: &'a Matrix3<f64>,
    /// t_a = Tp theta_dot_a.
    pub twist: &'a Vector3<f64>,
    /// P_a.
    pub pa: &'a Matrix3<f64>,
    /// Row r: d(P_a row r)/dpsi_u, u = `units[r]`.
    pub pa_d: &'a Matrix3<f64>,
    /// The unit of each independent joint.
    pub units: [usize; 3],
    /// h = P_a_dot t_a.
    pub turning: &'a Vector3<f64>,
    /// dh/dt_a.
    pub turning_d_rates: &'a Matrix3<f64>,
    /// dh/dpsi at fixed t_a.
    pub turning_d_psi: &'a SMatrix<f64, 3, N>,
}

/// The joint-coordinate forward dynamics and its Jacobians from the platform terms
/// (docs/model.md §13), `terms` taken at (psi, t_a = Tp theta_dot_a). With
/// t_a_dot = I_P^-1 (f + P_a^T tau), theta_ddot_a = P_a t_a_dot + h, and the rows
/// M = P_a I_P^-1 (I_P^-1 by cofactors, I_P being a well-conditioned SPD 3x3):
///
/// - d/dtau = P_a I_P^-1 P_a^T (= I^-1),
/// - d/dtheta_dot_a = A Tp with A = P_a I_P^-1 df/dt_a + dh/dt_a,
/// - d/dpsi_k = P_a I_P^-1 (df/dpsi_k - (dI_P/dpsi_k) t_a_dot + (dP_a/dpsi_k)^T tau)
///   + (dP_a/dpsi_k) t_a_dot + dh/dpsi_k + A dt_a/dpsi_k, dt_a/dpsi_k = -Tp (dP_a/dpsi_k) t_a.
///
/// Only row r of dP_a/dpsi_k is non-zero, for the independent joints r of unit k; and
/// A Tp e_r is column r of d/dtheta_dot_a.
pub fn joint_jacobian<const N: usize>(
    terms: &JacobianInputs<'_, N>,
    map: &JointMapInputs<'_, N>,
    tau: &[f64; 3],
) -> Option<ForwardJacobian<N>> {
    let inv = spd_inverse(terms.inertia)?;
    let pa = map.pa;
    let tau = Vector3::from(*tau);
    let t_dot = inv * (terms.force + pa.tr_mul(&tau));
    // M = P_a I_P^-1: the rows x_r^T; P_a I_P^-1 v = M v.
    let m = pa * inv;
    let back = |v: &Vector3<f64>| m * v;
    let mut dqdd_dtau = Matrix3::zeros();
    for i in 0..3 {
        for j in i..3 {
            let v = m.row(i).dot(&pa.row(j));
            dqdd_dtau[(i, j)] = v;
            dqdd_dtau[(j, i)] = v;
        }
    }
    let qdd = pa * t_dot + map.turning;
    let mut a = Matrix3::zeros();
    for k in 0..3 {
        let col = back(&terms.force_d_rates.column(k).into_owned()) + map.turning_d_rates.column(k);
        a.set_column(k, &col);
    }
    let dqdd_drates = a * map.tp;
    let mut dqdd_dpsi = SMatrix::<f64, 3, N>::zeros();
    for k in 0..N {
        let d = terms.inertia_d_psi.column(k);
        // (dI_P/dpsi_k) t_a_dot from the six upper entries of the symmetric derivative.
        let di = Vector3::new(
            d[0] * t_dot[0] + d[1] * t_dot[1] + d[2] * t_dot[2],
            d[1] * t_dot[0] + d[3] * t_dot[1] + d[4] * t_dot[2],
            d[2] * t_dot[0] + d[4] * t_dot[1] + d[5] * t_dot[2],
        );
        let rhs = terms.force_d_psi.column(k) - di;
        let col = back(&rhs) + map.turning_d_psi.column(k);
        dqdd_dpsi.set_column(k, &col);
    }
    for (r, &k) in map.units.iter().enumerate() {
        let row = map.pa_d.row(r).transpose();
        let mut col = back(&(row * tau[r])) - dqdd_drates.column(r) * row.dot(map.twist);
        col[r] += row.dot(&t_dot);
        let sum = dqdd_dpsi.column(k) + col;
        dqdd_dpsi.set_column(k, &sum);
    }
    let out = ForwardJacobian {
        qdd,
        dqdd_dpsi,
        dqdd_drates,
        dqdd_dtau,
    };
    let finite = out.qdd.iter().all(|x| x.is_finite())
        && out.dqdd_dpsi.iter().all(|x| x.is_finite())
        && out.dqdd_drates.iter().all(|x| x.is_finite())
        && out.dqdd_dtau.iter().all(|x| x.is_finite());
    finite.then_some(out)
}

/// The inverse of a symmetric 3x3 matrix by cofactors; `None` unless it is positive definite
/// (Sylvester: the leading minors a00, a00 a11 - a01^2 and det positive) and the inverse finite.
fn spd_inverse(a: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let c00 = a[(1, 1)] * a[(2, 2)] - a[(1, 2)] * a[(1, 2)];
    let c01 = a[(0, 2)] * a[(1, 2)] - a[(0, 1)] * a[(2, 2)];
    let c02 = a[(0, 1)] * a[(1, 2)] - a[(0, 2)] * a[(1, 1)];
    let c11 = a[(0, 0)] * a[(2, 2)] - a[(0, 2)] * a[(0, 2)];
    let c12 = a[(0, 1)] * a[(0, 2)] - a[(0, 0)] * a[(1, 2)];
    let c22 = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(0, 1)];
    let det = a[(0, 0)] * c00 + a[(0, 1)] * c01 + a[(0, 2)] * c02;
    let positive = a[(0, 0)] > 0.0 && c22 > 0.0 && det > 0.0 && det.is_finite();
    if !positive {
        return None;
    }
    let r = 1.0 / det;
    let inv = Matrix3::new(
        c00 * r,
        c01 * r,
        c02 * r,
        c01 * r,
        c11 * r,
        c12 * r,
        c02 * r,
        c12 * r,
        c22 * r,
    );
    inv.iter().all(|x| x.is_finite()).then_some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cofactor_inverse_inverts_spd_matrices_and_refuses_others() {
        let a = Matrix3::new(4.0, 1.0, -0.5, 1.0, 3.0, 0.2, -0.5, 0.2, 2.0);
        // A few roundings of O(cond(A) eps) for a well-conditioned A.
        assert!((a * spd_inverse(&a).unwrap() - Matrix3::identity()).amax() < 1e-15);
        let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(spd_inverse(&indefinite).is_none());
        assert!(spd_inverse(&Matrix3::zeros()).is_none());
    }

    #[test]
    fn a_constant_inertia_gives_the_solved_force_derivatives() {
        // I constant (dI/dpsi = 0) and f = F psi + R rates: dqdd/dpsi = I^-1 F, dqdd/drates = I^-1 R.
        let inertia = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.5, -0.2, 0.1, -0.2, 1.0);
        let force = Vector3::new(0.5, -1.0, 2.0);
        let f_psi = SMatrix::<f64, 3, 2>::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        let f_rates = Matrix3::new(1.0, 0.0, 2.0, 0.0, 3.0, 0.0, 1.0, 1.0, 1.0);
        let zero = SMatrix::<f64, 6, 2>::zeros();
        let terms = JacobianInputs {
            inertia: &inertia,
            force: &force,
            inertia_d_psi: &zero,
            force_d_psi: &f_psi,
            force_d_rates: &f_rates,
        };
        let j = forward_jacobian(&terms, &[1.0, 0.0, -1.0]).unwrap();
        let inv = inertia.try_inverse().unwrap();
        assert!((j.qdd - inv * (force + Vector3::new(1.0, 0.0, -1.0))).amax() < 1e-14);
        assert!((j.dqdd_dpsi - inv * f_psi).amax() < 1e-14);
        assert!((j.dqdd_drates - inv * f_rates).amax() < 1e-14);
        assert!((j.dqdd_dtau - inv).amax() < 1e-14);
    }
}
