//! The linearised forward dynamics from the closed-form Jacobians (docs/model.md §13).
//!
//! The simulator's first-order system has the state `y = [X, Y, beta, theta_1..theta_n,
//! psi_1..psi_n, speeds]` (`StateLayout::forward`) and the 2n motor torques x as input:
//! `pose_dot = R(beta) [v_Cx, v_Cy], beta_dot = w` (17, 18), `q_dot = X speeds` (every joint
//! rate), `speeds_dot = qdd(psi, speeds, X^T x)` (33) with X = Q Tp (joint coordinates) or Q
//! (platform coordinates, docs/model.md §10): the generalized force of the motor torques is
//! X^T x, their power x . q_dot.
//!
//! The accelerations' derivatives are the model's Jacobians. The rest follows from Q
//! (docs/model.md §10): a unit's two rows depend on its own psi_i alone, and since
//! `u_i' = e_i`, `e_i' = -u_i`, `dQ_drive,i/dpsi_i = (d_i / r_i) (Q_steer,i + e_w)` and
//! `dQ_steer,i/dpsi_i = -(r_i / d_i) Q_drive,i` (e_w picks w: Omega_i = w + psi_dot_i). In
//! joint coordinates Tp = P_a^-1 moves too: `dTp/dpsi_k = -Tp (dP_a/dpsi_k) Tp`, the rows of
//! dP_a/dpsi_k those of dQ/dpsi_k for unit k's independent joints.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use wmr_model::{DynamicsJacobian, DynamicsTerms, Model, PlatformTerms};

use super::SimError;
use crate::sim::coordinates::Coordinates;
use crate::sim::state::StateLayout;

/// `d_i / r_i` of a unit from Q's rows (docs/model.md §10): the velocity columns of the drive
/// row are u_i / r_i, those of the Omega row (steer row plus w) e_i / d_i, so
/// `(k x drive_v) . omega_v / |omega_v|^2 = (e_i / r_i) . (e_i / d_i) d_i^2 = d_i / r_i`.
fn trail_over_radius(q: &DMatrix<f64>, unit: usize) -> f64 {
    let (drive, steer) = (2 * unit, 2 * unit + 1);
    let k_drive = [-q[(drive, 2)], q[(drive, 1)]];
    let omega = [q[(steer, 1)], q[(steer, 2)]];
    (k_drive[0] * omega[0] + k_drive[1] * omega[1]) / (omega[0] * omega[0] + omega[1] * omega[1])
}

/// The kinematic maps at one state and their derivatives in psi (docs/model.md §10, §13).
struct Maps {
    /// X: every joint rate (canonical order) from the speeds, 2n x 3.
    x: DMatrix<f64>,
    /// dX/dpsi_k, one per unit.
    x_d: Vec<DMatrix<f64>>,
    /// t_a from the speeds: Tp, or the identity.
    tp: Matrix3<f64>,
    /// dTp/dpsi_k, one per unit (zero in platform coordinates).
    tp_d: Vec<Matrix3<f64>>,
}

impl Maps {
    fn new(coordinates: Coordinates, model: &dyn Model, psi: &[f64]) -> Result<Maps, SimError> {
        let n = model.layout().n();
        let tp = match coordinates {
            Coordinates::Joints => {
                let mut terms = DynamicsTerms::new(n);
                model.dynamics(psi, &[0.0; 3], &mut terms)?;
                terms.tp
            }
            Coordinates::Platform => Matrix3::identity(),
        };
        let mut platform = PlatformTerms::new(n);
        model.platform_dynamics(psi, &[0.0; 3], &mut platform)?;
        let q = platform.q;
        // dQ/dpsi_k: only unit k's two rows.
        let q_d: Vec<DMatrix<f64>> = (0..n)
            .map(|k| {
                let ratio = trail_over_radius(&q, k);
                let mut d = DMatrix::zeros(2 * n, 3);
                let mut omega = q.row(2 * k + 1).into_owned();
                omega[0] += 1.0;
                d.row_mut(2 * k).copy_from(&(omega * ratio));
                d.row_mut(2 * k + 1)
                    .copy_from(&(q.row(2 * k) * (-1.0 / ratio)));
                d
            })
            .collect();
        let tp_d: Vec<Matrix3<f64>> = match (coordinates, model.layout().independent()) {
            (Coordinates::Joints, Some(set)) => q_d
                .iter()
                .map(|d| {
                    let pa_d = Matrix3::from_fn(|r, c| d[(set[r].canonical(), c)]);
                    -(tp * pa_d * tp)
                })
                .collect(),
            _ => vec![Matrix3::zeros(); n],
        };
        let tp_dyn = DMatrix::from_column_slice(3, 3, tp.as_slice());
        let x = &q * &tp_dyn;
        let x_d = q_d
            .iter()
            .zip(&tp_d)
            .map(|(d, t)| d * &tp_dyn + &q * DMatrix::from_column_slice(3, 3, t.as_slice()))
            .collect();
        Ok(Maps { x, x_d, tp, tp_d })
    }
}

/// d z_dot / d z of the reduced forward dynamics, `z = (psi_1..psi_n, speeds)`,
/// `z_dot = (psi_dot, qdd)`, at (psi, speeds) under generalized forces tau, (n + 3) x (n + 3).
pub fn reduced_jacobian(
    coordinates: Coordinates,
    model: &dyn Model,
    psi: &[f64],
    speeds: &[f64; 3],
    tau: &[f64; 3],
) -> Result<DMatrix<f64>, SimError> {
    let n = model.layout().n();
    let maps = Maps::new(coordinates, model, psi)?;
    let j = accelerations(coordinates, model, psi, speeds, tau)?;
    let s = DVector::from_column_slice(speeds);
    let mut out = DMatrix::zeros(n + 3, n + 3);
    for i in 0..n {
        let steer = 2 * i + 1;
        for k in 0..n {
            out[(i, k)] = (maps.x_d[k].row(steer) * &s)[0];
        }
        for c in 0..3 {
            out[(i, n + c)] = maps.x[(steer, c)];
        }
    }
    out.view_mut((n, 0), (3, n)).copy_from(&j.dqdd_dpsi);
    out.view_mut((n, n), (3, 3)).copy_from(&j.dqdd_drates);
    Ok(out)
}

/// d z_dot / d z of the reduced forward dynamics under motor torques x held (canonical order):
/// the generalized force `X(psi)^T x` moves with psi, so column k of the accelerations' rows
/// gains `dqdd/dtau (dX/dpsi_k)^T x` (docs/model.md §8), X = Q Tp = E (joint
/// coordinates) or Q (platform coordinates), dX/dpsi_k in closed form (the module's dQ/dpsi).
pub fn reduced_jacobian_motors(
    coordinates: Coordinates,
    model: &dyn Model,
    psi: &[f64],
    speeds: &[f64; 3],
    torques: &[f64],
) -> Result<DMatrix<f64>, SimError> {
    let n = model.layout().n();
    let maps = Maps::new(coordinates, model, psi)?;
    let x = DVector::from_column_slice(torques);
    let tau = maps.x.transpose() * &x;
    let tau = [tau[0], tau[1], tau[2]];
    let mut out = reduced_jacobian(coordinates, model, psi, speeds, &tau)?;
    let j = accelerations(coordinates, model, psi, speeds, &tau)?;
    for k in 0..n {
        let dtau = maps.x_d[k].transpose() * &x;
        let col = j.dqdd_dtau * Vector3::new(dtau[0], dtau[1], dtau[2]);
        for r in 0..3 {
            out[(n + r, k)] += col[r];
        }
    }
    Ok(out)
}

/// The model's Jacobians in the given coordinates (docs/model.md §13).
fn accelerations(
    coordinates: Coordinates,
    model: &dyn Model,
    psi: &[f64],
    speeds: &[f64; 3],
    tau: &[f64; 3],
) -> Result<DynamicsJacobian, SimError> {
    let mut j = DynamicsJacobian::new(model.layout().n());
    match coordinates {
        Coordinates::Joints => model.dynamics_jacobian(psi, speeds, tau, &mut j)?,
        Coordinates::Platform => model.platform_dynamics_jacobian(psi, speeds, tau, &mut j)?,
    }
    Ok(j)
}

/// The first-order system at a state: y_dot and its Jacobians with respect to y and x.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemLinearisation {
    /// y_dot (17, 18, 33).
    pub y_dot: DVector<f64>,
    /// d y_dot / d y, (2n + 6) x (2n + 6).
    pub a: DMatrix<f64>,
    /// d y_dot / d x, (2n + 6) x 2n: the motor torques in canonical order.
    pub b: DMatrix<f64>,
}

/// The simulator's first-order system (pose, joint angles, speeds) at state y under motor
/// torques x (canonical order), with its Jacobians: what a discrete-time MPC linearises.
pub fn system_jacobian(
    coordinates: Coordinates,
    model: &dyn Model,
    y: &[f64],
    torques: &[f64],
) -> Result<SystemLinearisation, SimError> {
    let n = model.layout().n();
    let layout = StateLayout::forward(n);
    let (psi, speeds, beta) = (layout.psi(y), layout.speeds(y), y[2]);
    let maps = Maps::new(coordinates, model, psi)?;
    let s = Vector3::from(speeds);
    let x = DVector::from_column_slice(torques);
    let tau = maps.x.transpose() * &x;
    let j = accelerations(coordinates, model, psi, &speeds, &[tau[0], tau[1], tau[2]])?;
    let dim = layout.len();
    let (mut a, mut b) = (DMatrix::zeros(dim, dim), DMatrix::zeros(dim, 2 * n));
    let mut y_dot = DVector::zeros(dim);
    let speed = 3 + 2 * n;
    let psi_at = |k: usize| 3 + n + k;
    // Pose (17, 18): [X_dot, Y_dot] = R(beta) [v_x, v_y], beta_dot = w, t_a = Tp speeds.
    let (sb, cb) = beta.sin_cos();
    let rot = Matrix3::new(0.0, cb, -sb, 0.0, sb, cb, 1.0, 0.0, 0.0);
    let rot_d = Matrix3::new(0.0, -sb, -cb, 0.0, cb, -sb, 0.0, 0.0, 0.0);
    let t = maps.tp * s;
    y_dot.rows_mut(0, 3).copy_from(&(rot * t));
    a.view_mut((0, 2), (3, 1)).copy_from(&(rot_d * t));
    for k in 0..n {
        a.view_mut((0, psi_at(k)), (3, 1))
            .copy_from(&(rot * maps.tp_d[k] * s));
    }
    a.view_mut((0, speed), (3, 3)).copy_from(&(rot * maps.tp));
    // Joint angles: q_dot = X speeds, each into its angle slot.
    let sd = DVector::from_column_slice(&speeds);
    let q_dot = &maps.x * &sd;
    for c in 0..2 * n {
        let row = 3 + wmr_model::Joint::from_canonical(c).angle_index(n);
        y_dot[row] = q_dot[c];
        for k in 0..n {
            a[(row, psi_at(k))] = (maps.x_d[k].row(c) * &sd)[0];
        }
        for m in 0..3 {
            a[(row, speed + m)] = maps.x[(c, m)];
        }
    }
    // Speeds (33): qdd(psi, speeds, X^T x); dtau/dpsi_k = (dX/dpsi_k)^T x.
    y_dot.rows_mut(speed, 3).copy_from(&j.qdd);
    for k in 0..n {
        let dtau = maps.x_d[k].transpose() * &x;
        let col = j.dqdd_dpsi.column(k) + j.dqdd_dtau * Vector3::new(dtau[0], dtau[1], dtau[2]);
        a.view_mut((speed, psi_at(k)), (3, 1)).copy_from(&col);
    }
    a.view_mut((speed, speed), (3, 3)).copy_from(&j.dqdd_drates);
    let dtau_dx = DMatrix::from_column_slice(3, 3, j.dqdd_dtau.as_slice()) * maps.x.transpose();
    b.view_mut((speed, 0), (3, 2 * n)).copy_from(&dtau_dx);
    Ok(SystemLinearisation { y_dot, a, b })
}
