//! The linearised forward dynamics from the closed-form Jacobians (docs/model.md §13).
//!
//! In the reduced state `z = (psi_1..psi_n, speeds)` (pose and wheel angles are cyclic:
//! they do not enter (33)), `z_dot = (psi_dot, qdd)`. The accelerations' rows are the
//! model's Jacobians. The steering rates are rows of `q_dot = Q t_a` (docs/model.md §10);
//! at fixed t_a a unit's two rates depend on its own psi_i alone, through
//! `u_i' = e_i`, `e_i' = -u_i`: `d theta_dot_i / d psi_i = (d_i / r_i) Omega_i` and
//! `d Omega_i / d psi_i = -(r_i / d_i) theta_dot_i`, Omega_i = w + psi_dot_i. In joint
//! coordinates t_a = Tp theta_dot_a moves with psi as well: `dt_a/dpsi_k = -Tp (dP_a/dpsi_k) t_a`,
//! where `(dP_a/dpsi_k) t_a` holds those same unit derivatives in the rows of unit k's
//! independent joints.

use nalgebra::{DMatrix, Vector3};
use wmr_model::{DynamicsJacobian, DynamicsTerms, JointKind, Model, PlatformTerms};

use super::coordinates::Coordinates;
use super::SimError;

/// `d_i / r_i` of every unit from Q's rows (docs/model.md §10): the velocity columns of the
/// drive row are u_i / r_i, those of the Omega row (steer row plus w) e_i / d_i, so
/// `(k x drive_v) . omega_v / |omega_v|^2 = (e_i / r_i) . (e_i / d_i) d_i^2 = d_i / r_i`.
fn trail_over_radius(q: &DMatrix<f64>, unit: usize) -> f64 {
    let (drive, steer) = (2 * unit, 2 * unit + 1);
    let k_drive = [-q[(drive, 2)], q[(drive, 1)]];
    let omega = [q[(steer, 1)], q[(steer, 2)]];
    (k_drive[0] * omega[0] + k_drive[1] * omega[1]) / (omega[0] * omega[0] + omega[1] * omega[1])
}

/// d z_dot / d z of the reduced forward dynamics at (psi, speeds) under generalized forces tau
/// (docs/model.md §13), (n + 3) x (n + 3), in the given coordinates.
pub fn reduced_jacobian(
    coordinates: Coordinates,
    model: &dyn Model,
    psi: &[f64],
    speeds: &[f64; 3],
    tau: &[f64; 3],
) -> Result<DMatrix<f64>, SimError> {
    let n = model.layout().units();
    let mut jacobian = DynamicsJacobian::new(n);
    let mut platform = PlatformTerms::new(n);
    // t_a and, in joint coordinates, Tp (13).
    let (twist, tp) = match coordinates {
        Coordinates::Joints => {
            model.dynamics_jacobian(psi, speeds, tau, &mut jacobian)?;
            let mut terms = DynamicsTerms::new(n);
            model.dynamics(psi, speeds, &mut terms)?;
            (terms.tp * Vector3::from(*speeds), Some(terms.tp))
        }
        Coordinates::Platform => {
            model.platform_dynamics_jacobian(psi, speeds, tau, &mut jacobian)?;
            (Vector3::from(*speeds), None)
        }
    };
    let t = [twist[0], twist[1], twist[2]];
    model.platform_dynamics(psi, &t, &mut platform)?;
    let q = &platform.q;
    let rates = q * twist;
    // Per unit, at fixed t_a: d theta_dot_i / d psi_i and d psi_dot_i / d psi_i.
    let unit_derivative: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let ratio = trail_over_radius(q, i);
            let omega = rates[2 * i + 1] + twist[0];
            [ratio * omega, -rates[2 * i] / ratio]
        })
        .collect();
    let mut out = DMatrix::zeros(n + 3, n + 3);
    for i in 0..n {
        out[(i, i)] = unit_derivative[i][1];
    }
    let steer_rows = q.select_rows((0..n).map(|i| 2 * i + 1).collect::<Vec<_>>().iter());
    match tp {
        None => out.view_mut((0, n), (n, 3)).copy_from(&steer_rows),
        Some(tp) => {
            let set = model
                .layout()
                .independent()
                .expect("joint coordinates have an independent set");
            for k in 0..n {
                let mut p = Vector3::zeros();
                for (r, j) in set.iter().enumerate() {
                    if j.unit == k {
                        p[r] = unit_derivative[k][usize::from(j.kind == JointKind::Steer)];
                    }
                }
                let dt = -(tp * p);
                let col = &steer_rows * dt;
                for i in 0..n {
                    out[(i, k)] += col[i];
                }
            }
            out.view_mut((0, n), (n, 3)).copy_from(&(&steer_rows * tp));
        }
    }
    out.view_mut((n, 0), (3, n)).copy_from(&jacobian.dqdd_dpsi);
    out.view_mut((n, n), (3, 3))
        .copy_from(&jacobian.dqdd_drates);
    Ok(out)
}
