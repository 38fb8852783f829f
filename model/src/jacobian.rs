//! The Jacobians of the forward dynamics (docs/model.md §13) from the closed-form partial
//! derivatives of I and f = C rates + delta: with I^-1 once (by cofactors: I is a
//! well-conditioned SPD 3x3), `qdd = I^-1 (f + tau)`, `dqdd/dz = I^-1 (df/dz - (dI/dz) qdd)`
//! and `dqdd/dtau = I^-1`.

use nalgebra::{ArrayStorage, Matrix3, SMatrix, Vector3};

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

/// The closed-form terms of the platform forward-dynamics Jacobians at one state
/// (docs/model.md §13), n steering angles, scalar T: what `platform::jacobian_terms` returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformJacobianTerms<T, const N: usize> {
    /// I_P (28).
    pub inertia: Matrix3<T>,
    /// f = C_P t_a - Q^T D Q t_a (docs/model.md §10).
    pub force: Vector3<T>,
    /// Column k: dI_P/dpsi_k as its upper entries 00, 01, 02, 11, 12, 22.
    pub inertia_d_psi: SMatrix<T, 6, N>,
    /// df/dpsi.
    pub force_d_psi: SMatrix<T, 3, N>,
    /// df/dt_a.
    pub force_d_rates: Matrix3<T>,
}

/// qdd and its Jacobians from the closed-form terms and tau (docs/model.md §13); `None`
/// where I is not positive definite or a result is not finite.
#[inline]
pub fn forward_jacobian<const N: usize>(
    terms: &PlatformJacobianTerms<f64, N>,
    tau: &[f64; 3],
) -> Option<ForwardJacobian<N>> {
    let inv = spd_inverse(&terms.inertia)?;
    let f = &terms.force.data.0[0];
    let qdd = sym_mul(&inv, &[f[0] + tau[0], f[1] + tau[1], f[2] + tau[2]]);
    let mut dqdd_dpsi = [[0.0; 3]; N];
    let (d_i, d_f) = (&terms.inertia_d_psi.data.0, &terms.force_d_psi.data.0);
    for ((col, d), fk) in dqdd_dpsi.iter_mut().zip(d_i).zip(d_f) {
        *col = sym_mul(&inv, &sub3(fk, &sym_mul(d, &qdd)));
    }
    let fr = &terms.force_d_rates.data.0;
    let dqdd_drates = [
        sym_mul(&inv, &fr[0]),
        sym_mul(&inv, &fr[1]),
        sym_mul(&inv, &fr[2]),
    ];
    finished(qdd, dqdd_dpsi, dqdd_drates, sym_full(&inv))
}

/// The closed-form terms of the joint-coordinate forward-dynamics Jacobians at one state
/// (docs/model.md §13): the platform terms at t_a = Tp theta_dot_a and P_a with its
/// derivatives (theta_dot_a = P_a t_a), what a joint module's `jacobian_terms` returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointJacobianTerms<T, const N: usize> {
    /// I_P (28).
    pub platform_inertia: Matrix3<T>,
    /// f = C_P t_a - Q^T D Q t_a (docs/model.md §10).
    pub force: Vector3<T>,
    /// Column k: dI_P/dpsi_k as its upper entries 00, 01, 02, 11, 12, 22.
    pub inertia_d_psi: SMatrix<T, 6, N>,
    /// df/dpsi.
    pub force_d_psi: SMatrix<T, 3, N>,
    /// df/dt_a.
    pub force_d_rates: Matrix3<T>,
    /// Tp = P_a^-1 (13).
    pub tp: Matrix3<T>,
    /// t_a = Tp theta_dot_a.
    pub twist: Vector3<T>,
    /// P_a: theta_dot_a = P_a t_a.
    pub pa: Matrix3<T>,
    /// Row r: d(P_a row r)/dpsi of the unit of independent joint r.
    pub pa_d: Matrix3<T>,
    /// h = P_a_dot t_a.
    pub turning: Vector3<T>,
    /// dh/dt_a.
    pub turning_d_rates: Matrix3<T>,
    /// dh/dpsi at fixed t_a.
    pub turning_d_psi: SMatrix<T, 3, N>,
}

/// The joint-coordinate forward dynamics and its Jacobians from the platform terms
/// (docs/model.md §13), `units` the unit of each independent joint. With
/// t_a_dot = I_P^-1 (f + P_a^T tau), theta_ddot_a = P_a t_a_dot + h, and the rows
/// M = P_a I_P^-1 (I_P^-1 by cofactors, I_P being a well-conditioned SPD 3x3):
///
/// - d/dtau = M P_a^T (= I^-1, symmetric),
/// - d/dtheta_dot_a = A Tp with A = M df/dt_a + dh/dt_a,
/// - d/dpsi_k = M (df/dpsi_k - (dI_P/dpsi_k) t_a_dot + (dP_a/dpsi_k)^T tau)
///   + (dP_a/dpsi_k) t_a_dot + dh/dpsi_k + A dt_a/dpsi_k, dt_a/dpsi_k = -Tp (dP_a/dpsi_k) t_a.
///
/// Only row r of dP_a/dpsi_k is non-zero, for the independent joints r of unit k; and
/// A Tp e_r is column r of d/dtheta_dot_a. One product by M per unit: the (dP_a/dpsi_k)^T tau
/// terms join the unit's right-hand side before it. `None` where I_P is not positive
/// definite, a result is not finite or a unit is not below n.
#[inline]
pub fn joint_jacobian<const N: usize>(
    terms: &JointJacobianTerms<f64, N>,
    units: [usize; 3],
    tau: &[f64; 3],
) -> Option<ForwardJacobian<N>> {
    if units.iter().any(|&k| k >= N) {
        return None;
    }
    let inv = spd_inverse(&terms.platform_inertia)?;
    // Column-major storage: p[c][r] = P_a[(r, c)].
    let p = &terms.pa.data.0;
    let f = &terms.force.data.0[0];
    let u = add3(f, &[dot3(&p[0], tau), dot3(&p[1], tau), dot3(&p[2], tau)]);
    let t_dot = sym_mul(&inv, &u);
    // M = P_a I_P^-1 as columns: m[c] = P_a (column c of I_P^-1).
    let m = [
        mat_mul(p, &sym_col(&inv, 0)),
        mat_mul(p, &sym_col(&inv, 1)),
        mat_mul(p, &sym_col(&inv, 2)),
    ];
    let mut dqdd_dtau = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in i..3 {
            let v = m[0][i] * p[0][j] + m[1][i] * p[1][j] + m[2][i] * p[2][j];
            dqdd_dtau[j][i] = v;
            dqdd_dtau[i][j] = v;
        }
    }
    let h = &terms.turning.data.0[0];
    let qdd = add3(&mat_mul(p, &t_dot), h);
    let (fr, hr) = (&terms.force_d_rates.data.0, &terms.turning_d_rates.data.0);
    let a = [
        add3(&mat_mul(&m, &fr[0]), &hr[0]),
        add3(&mat_mul(&m, &fr[1]), &hr[1]),
        add3(&mat_mul(&m, &fr[2]), &hr[2]),
    ];
    let tp = &terms.tp.data.0;
    let dqdd_drates = [
        mat_mul(&a, &tp[0]),
        mat_mul(&a, &tp[1]),
        mat_mul(&a, &tp[2]),
    ];
    let (d_i, d_f) = (&terms.inertia_d_psi.data.0, &terms.force_d_psi.data.0);
    let mut rhs = [[0.0; 3]; N];
    for ((g, d), fk) in rhs.iter_mut().zip(d_i).zip(d_f) {
        *g = sub3(fk, &sym_mul(d, &t_dot));
    }
    let pd = &terms.pa_d.data.0;
    let pd_row = |r: usize| [pd[0][r], pd[1][r], pd[2][r]];
    for (r, &k) in units.iter().enumerate() {
        let row = pd_row(r);
        let g = &mut rhs[k];
        for c in 0..3 {
            g[c] += row[c] * tau[r];
        }
    }
    let hp = &terms.turning_d_psi.data.0;
    let mut dqdd_dpsi = [[0.0; 3]; N];
    for ((col, g), hk) in dqdd_dpsi.iter_mut().zip(&rhs).zip(hp) {
        *col = add3(&mat_mul(&m, g), hk);
    }
    let t_a = &terms.twist.data.0[0];
    for (r, &k) in units.iter().enumerate() {
        let row = pd_row(r);
        let along = dot3(&row, t_a);
        let col = &mut dqdd_dpsi[k];
        for c in 0..3 {
            col[c] -= dqdd_drates[r][c] * along;
        }
        col[r] += dot3(&row, &t_dot);
    }
    finished(qdd, dqdd_dpsi, dqdd_drates, dqdd_dtau)
}

/// The Jacobian from its blocks as columns; `None` unless every entry is finite (a
/// branch-free test over all entries).
#[inline]
fn finished<const N: usize>(
    qdd: [f64; 3],
    dqdd_dpsi: [[f64; 3]; N],
    dqdd_drates: [[f64; 3]; 3],
    dqdd_dtau: [[f64; 3]; 3],
) -> Option<ForwardJacobian<N>> {
    let finite = |cols: &[[f64; 3]]| {
        cols.iter()
            .flatten()
            .fold(true, |all, x| all & x.is_finite())
    };
    let all = finite(&[qdd]) & finite(&dqdd_dpsi) & finite(&dqdd_drates) & finite(&dqdd_dtau);
    if !all {
        return None;
    }
    Some(ForwardJacobian {
        qdd: Vector3::from(qdd),
        dqdd_dpsi: SMatrix::from_data(ArrayStorage(dqdd_dpsi)),
        dqdd_drates: SMatrix::from_data(ArrayStorage(dqdd_drates)),
        dqdd_dtau: SMatrix::from_data(ArrayStorage(dqdd_dtau)),
    })
}

/// A symmetric 3x3 matrix by its upper entries 00, 01, 02, 11, 12, 22.
type Sym3 = [f64; 6];

/// S v for a symmetric S given by its upper entries.
#[inline(always)]
fn sym_mul(s: &Sym3, v: &[f64; 3]) -> [f64; 3] {
    [
        s[0] * v[0] + s[1] * v[1] + s[2] * v[2],
        s[1] * v[0] + s[3] * v[1] + s[4] * v[2],
        s[2] * v[0] + s[4] * v[1] + s[5] * v[2],
    ]
}

/// Column c of a symmetric S.
#[inline(always)]
fn sym_col(s: &Sym3, c: usize) -> [f64; 3] {
    match c {
        0 => [s[0], s[1], s[2]],
        1 => [s[1], s[3], s[4]],
        _ => [s[2], s[4], s[5]],
    }
}

/// The full column-major array of a symmetric S.
#[inline(always)]
fn sym_full(s: &Sym3) -> [[f64; 3]; 3] {
    [sym_col(s, 0), sym_col(s, 1), sym_col(s, 2)]
}

/// A v for A given by its columns.
#[inline(always)]
fn mat_mul(a: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    let row = |r: usize| a[0][r] * v[0] + a[1][r] * v[1] + a[2][r] * v[2];
    [row(0), row(1), row(2)]
}

/// a + b.
#[inline(always)]
fn add3(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a - b.
#[inline(always)]
fn sub3(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a . b.
#[inline(always)]
fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The inverse of a symmetric 3x3 matrix by cofactors, as its upper entries; `None` unless it
/// is positive definite (Sylvester: the leading minors a00, a00 a11 - a01^2 and det positive)
/// and the inverse finite.
#[inline]
fn spd_inverse(a: &Matrix3<f64>) -> Option<Sym3> {
    let (c, det) = crate::solve::spd_cofactors(a)?;
    let r = 1.0 / det;
    let inv = c.map(|x| x * r);
    inv.iter()
        .fold(true, |all, x| all & x.is_finite())
        .then_some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cofactor_inverse_inverts_spd_matrices_and_refuses_others() {
        let a = Matrix3::new(4.0, 1.0, -0.5, 1.0, 3.0, 0.2, -0.5, 0.2, 2.0);
        // A few roundings of O(cond(A) eps) for a well-conditioned A.
        let inv = Matrix3::from_data(ArrayStorage(sym_full(&spd_inverse(&a).unwrap())));
        assert!((a * inv - Matrix3::identity()).amax() < 1e-15);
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
        let terms = PlatformJacobianTerms {
            inertia,
            force,
            inertia_d_psi: SMatrix::<f64, 6, 2>::zeros(),
            force_d_psi: f_psi,
            force_d_rates: f_rates,
        };
        let j = forward_jacobian(&terms, &[1.0, 0.0, -1.0]).unwrap();
        let inv = inertia.try_inverse().unwrap();
        assert!((j.qdd - inv * (force + Vector3::new(1.0, 0.0, -1.0))).amax() < 1e-14);
        assert!((j.dqdd_dpsi - inv * f_psi).amax() < 1e-14);
        assert!((j.dqdd_drates - inv * f_rates).amax() < 1e-14);
        assert!((j.dqdd_dtau - inv).amax() < 1e-14);
    }

    #[test]
    fn a_unit_beyond_n_is_refused_not_a_panic() {
        let identity = Matrix3::identity();
        let terms = JointJacobianTerms::<f64, 2> {
            platform_inertia: identity,
            force: Vector3::new(0.5, -1.0, 2.0),
            inertia_d_psi: SMatrix::zeros(),
            force_d_psi: SMatrix::zeros(),
            force_d_rates: Matrix3::zeros(),
            tp: identity,
            twist: Vector3::new(0.1, 0.2, 0.0),
            pa: identity,
            pa_d: Matrix3::zeros(),
            turning: Vector3::zeros(),
            turning_d_rates: Matrix3::zeros(),
            turning_d_psi: SMatrix::zeros(),
        };
        let tau = [1.0, 0.0, -1.0];
        // I_P = P_a = Tp = 1 and no derivatives: qdd = f + tau, d/dtau = 1.
        let j = joint_jacobian(&terms, [0, 1, 1], &tau).unwrap();
        assert_eq!(j.qdd, Vector3::new(1.5, -1.0, 1.0));
        assert_eq!(j.dqdd_dtau, identity);
        assert!(joint_jacobian(&terms, [0, 1, 2], &tau).is_none());
    }
}
