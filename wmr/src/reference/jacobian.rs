//! The forward dynamics and its Jacobians (docs/model.md §13) by dual numbers, from the
//! definitions alone: in platform coordinates `t_a_dot = I_P^-1 (C_P t_a + tau_P + delta)`
//! with I_P = T^T M T and C_P t_a = -T^T (M T_dot t_a + W M T t_a) (28), T = S E_P (29, 30),
//! E_P from each unit's own 2x2 solve, T_dot from an inner dual number along the motion.
//! Joint coordinates go through these platform terms (docs/model.md §16): t_a from
//! P_a t_a = theta_dot_a and theta_ddot_a = P_a t_a_dot + P_a_dot t_a, never forming
//! I = Tp^T I_P Tp. The outer dual numbers carry twelve input directions at a time.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use num_dual::{Dual, DualNum, DualSVec64};
use wmr_derive::Vehicle;
use wmr_model::{DynamicsJacobian, ModelError};

use super::platform::expansion;
use super::rates::Split;
use super::twists::twist_map;

/// Directions per pass of the outer dual numbers: every input of a vehicle of up to six
/// units in one pass.
const LANES: usize = 12;

type Lane = DualSVec64<LANES>;

/// x = A^-1 b by Gaussian elimination with partial pivoting on the real parts; `None` at a
/// zero pivot.
pub(super) fn solve<D: DualNum<f64> + Copy>(a: &DMatrix<D>, b: &DMatrix<D>) -> Option<DMatrix<D>> {
    let n = a.nrows();
    let (mut a, mut x) = (a.clone(), b.clone());
    for col in 0..n {
        let pivot =
            (col..n).max_by(|&i, &j| a[(i, col)].re().abs().total_cmp(&a[(j, col)].re().abs()))?;
        if a[(pivot, col)].re() == 0.0 {
            return None;
        }
        a.swap_rows(col, pivot);
        x.swap_rows(col, pivot);
        for row in col + 1..n {
            let f = a[(row, col)] / a[(col, col)];
            for k in col..n {
                let v = a[(col, k)];
                a[(row, k)] -= f * v;
            }
            for k in 0..x.ncols() {
                let v = x[(col, k)];
                x[(row, k)] -= f * v;
            }
        }
    }
    for col in (0..n).rev() {
        for k in 0..x.ncols() {
            let mut v = x[(col, k)];
            for j in col + 1..n {
                v -= a[(col, j)] * x[(j, k)];
            }
            x[(col, k)] = v / a[(col, col)];
        }
    }
    Some(x)
}

/// R_z(angle) J R_z(angle)^T for a constant inertia J given in the rotated axes (docs/model.md §5).
fn rotated<D: DualNum<f64> + Copy>(angle: D, j: &[[f64; 3]; 3]) -> [[D; 3]; 3] {
    let (s, c) = angle.sin_cos();
    let r = [
        [c, -s, D::zero()],
        [s, c, D::zero()],
        [D::zero(), D::zero(), D::one()],
    ];
    let mut out = [[D::zero(); 3]; 3];
    for (a, row) in out.iter_mut().enumerate() {
        for (b, x) in row.iter_mut().enumerate() {
            for k in 0..3 {
                for l in 0..3 {
                    *x += r[a][k] * r[b][l] * j[k][l];
                }
            }
        }
    }
    out
}

/// Mass and N-axis inertia of every body at beta = 0, in body order (docs/model.md §5).
fn body_masses<D: DualNum<f64> + Copy>(vehicle: &Vehicle, psi: &[D]) -> Vec<(f64, [[D; 3]; 3])> {
    let p = &vehicle.platform;
    let mut out = vec![(p.mass, rotated(D::zero(), &p.inertia))];
    for (u, &a) in vehicle.units.iter().zip(psi) {
        out.push((u.link.mass, rotated(a, &u.link.inertia)));
        let (dm, ax) = (u.wheel.diametral_inertia, u.wheel.axial_inertia);
        let wheel = [[dm, 0.0, 0.0], [0.0, ax, 0.0], [0.0, 0.0, dm]];
        out.push((u.wheel.mass, rotated(a, &wheel)));
    }
    out
}

/// theta_ddot_a at (psi, theta_dot_a, tau) through the platform terms (docs/model.md §10,
/// §13): t_a from P_a t_a = theta_dot_a (P_a the rows of the independent joints in E_P),
/// t_a_dot from the platform equations with the generalized forces P_a^T tau, and
/// theta_ddot_a = P_a t_a_dot + P_a_dot t_a, P_a_dot from an inner dual number along the
/// motion. Its error grows like cond(Tp) eps, where solving the joint-coordinate equations
/// with I = Tp^T I_P Tp loses cond(Tp)^2 eps.
fn forward_joints<D: DualNum<f64> + Copy>(
    vehicle: &Vehicle,
    split: &Split,
    psi: &[D],
    rates: &[D; 3],
    tau: &[D; 3],
) -> Option<Vector3<D>> {
    let rows = &split.independent;
    let e = expansion(vehicle, split, psi);
    let pa = DMatrix::from_fn(3, 3, |r, k| e[(rows[r], k)]);
    let t_a = solve(&pa, &DMatrix::from_column_slice(3, 1, rates))?;
    let t_a = [t_a[0], t_a[1], t_a[2]];
    let tau_p: [D; 3] =
        std::array::from_fn(|k| (0..3).fold(D::zero(), |acc, r| acc + pa[(r, k)] * tau[r]));
    let t_a_dot = forward(vehicle, split, psi, &t_a, &tau_p)?;
    // The inner dual numbers run along the motion: psi_j carries psi_dot_j = (E_P t_a)_j.
    let psi_dot = |j: usize| (0..3).fold(D::zero(), |acc, k| acc + e[(split.steer(j), k)] * t_a[k]);
    let psi_e: Vec<Dual<D, f64>> = (0..split.units)
        .map(|j| Dual::new(psi[j], psi_dot(j)))
        .collect();
    let e_dot = expansion(vehicle, split, &psi_e).map(|v| v.eps);
    Some(Vector3::from_fn(|r, _| {
        (0..3).fold(D::zero(), |acc, k| {
            acc + pa[(r, k)] * t_a_dot[k] + e_dot[(rows[r], k)] * t_a[k]
        })
    }))
}

/// t_a_dot at (psi, t_a, tau_P) from the definitions (docs/model.md §5, §10, §13), damping
/// included; X = E_P maps the platform twist to every rate.
fn forward<D: DualNum<f64> + Copy>(
    vehicle: &Vehicle,
    split: &Split,
    psi: &[D],
    rates: &[D; 3],
    tau: &[D; 3],
) -> Option<Vector3<D>> {
    let n = split.units;
    let x = expansion(vehicle, split, psi);
    let speeds = DVector::from_column_slice(rates);
    let q = &x * &speeds;
    // The inner dual numbers run along the motion: psi_j carries psi_dot_j, beta carries w.
    let psi_e: Vec<Dual<D, f64>> = (0..n)
        .map(|j| Dual::new(psi[j], q[split.steer(j)]))
        .collect();
    let beta_e = Dual::new(D::zero(), q[split.yaw()]);
    let s = twist_map(vehicle, split, beta_e, &psi_e);
    let x_e = expansion(vehicle, split, &psi_e);
    let t_e = &s * &x_e;
    let t = t_e.map(|v| v.re);
    let t_dot = t_e.map(|v| v.eps);
    let twist = &t * &speeds;
    let twist_dot = &t_dot * &speeds;
    let mut inertia = Matrix3::from_element(D::zero());
    let mut force = Vector3::from_element(D::zero());
    for (b, (mass, j)) in body_masses(vehicle, psi).iter().enumerate() {
        // M_b (T_dot rates) + W_b M_b t_b with M_b = diag(J, m 1), W_b = diag([omega]x, 0).
        let tb = |m: &DMatrix<D>, r: usize, k: usize| m[(6 * b + r, k)];
        let omega = [twist[6 * b], twist[6 * b + 1], twist[6 * b + 2]];
        let mut m_t = [[D::zero(); 3]; 6];
        let mut push = [D::zero(); 6];
        for r in 0..3 {
            for k in 0..3 {
                for l in 0..3 {
                    m_t[r][k] += t[(6 * b + l, k)] * j[r][l];
                }
                m_t[r + 3][k] = t[(6 * b + r + 3, k)] * *mass;
            }
            for l in 0..3 {
                push[r] += twist_dot[6 * b + l] * j[r][l];
            }
            push[r + 3] = twist_dot[6 * b + r + 3] * *mass;
        }
        let h = [
            (0..3).fold(D::zero(), |acc, l| acc + twist[6 * b + l] * j[0][l]),
            (0..3).fold(D::zero(), |acc, l| acc + twist[6 * b + l] * j[1][l]),
            (0..3).fold(D::zero(), |acc, l| acc + twist[6 * b + l] * j[2][l]),
        ];
        // omega x (J omega): the angular rows of W_b M_b t_b.
        push[0] += omega[1] * h[2] - omega[2] * h[1];
        push[1] += omega[2] * h[0] - omega[0] * h[2];
        push[2] += omega[0] * h[1] - omega[1] * h[0];
        for a in 0..3 {
            for r in 0..6 {
                let ta = tb(&t, r, a);
                for k in 0..3 {
                    inertia[(a, k)] += ta * m_t[r][k];
                }
                force[a] -= ta * push[r];
            }
        }
    }
    // delta = -X_j^T D X_j rates over the 2n joints (docs/model.md §5).
    for (c, d) in vehicle
        .units
        .iter()
        .flat_map(|u| [u.drive_damping, u.steer_damping])
        .enumerate()
    {
        for a in 0..3 {
            force[a] -= x[(c, a)] * q[c] * d;
        }
    }
    let rhs = DMatrix::from_fn(3, 1, |a, _| force[a] + tau[a]);
    let inertia = DMatrix::from_fn(3, 3, |a, k| inertia[(a, k)]);
    let qdd = solve(&inertia, &rhs)?;
    Some(Vector3::new(qdd[0], qdd[1], qdd[2]))
}

/// qdd and its Jacobians at a state (docs/model.md §13), in joint (`joints`) or platform
/// coordinates, by passes of twelve dual directions over (psi, rates, tau).
pub fn dynamics_jacobian(
    vehicle: &Vehicle,
    split: &Split,
    psi: &[f64],
    rates: &[f64; 3],
    tau: &[f64; 3],
    joints: bool,
    out: &mut DynamicsJacobian,
) -> Result<(), ModelError> {
    let n = split.units;
    let inputs: Vec<f64> = psi.iter().chain(rates).chain(tau).copied().collect();
    let singular = ModelError::IllConditioned {
        cond: f64::INFINITY,
        limit: super::state::COND_LIMIT,
    };
    let mut jac = DMatrix::zeros(3, n + 6);
    for first in (0..inputs.len()).step_by(LANES) {
        let z: Vec<Lane> = inputs
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let mut d = Lane::from_re(v);
                if (first..first + LANES).contains(&i) {
                    d.eps = num_dual::Derivative::derivative_generic(
                        nalgebra::Const::<LANES>,
                        nalgebra::Const::<1>,
                        i - first,
                    );
                }
                d
            })
            .collect();
        let rates_d = [z[n], z[n + 1], z[n + 2]];
        let tau_d = [z[n + 3], z[n + 4], z[n + 5]];
        let qdd = if joints {
            forward_joints(vehicle, split, &z[..n], &rates_d, &tau_d)
        } else {
            forward(vehicle, split, &z[..n], &rates_d, &tau_d)
        }
        .ok_or(singular.clone())?;
        for (a, v) in qdd.iter().enumerate() {
            out.qdd[a] = v.re;
            let eps = v
                .eps
                .unwrap_generic(nalgebra::Const::<LANES>, nalgebra::Const::<1>);
            for l in 0..LANES.min(inputs.len() - first) {
                jac[(a, first + l)] = eps[l];
            }
        }
    }
    out.dqdd_dpsi.copy_from(&jac.columns(0, n));
    out.dqdd_drates.copy_from(&jac.columns(n, 3));
    out.dqdd_dtau.copy_from(&jac.columns(n + 3, 3));
    let all = [
        out.qdd.as_slice(),
        out.dqdd_dpsi.as_slice(),
        out.dqdd_drates.as_slice(),
        out.dqdd_dtau.as_slice(),
    ];
    super::state::check_finite(&all)
}
