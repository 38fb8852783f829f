//! Linearised stability of the open-loop replay (33) along the inverse-kinematics path.
//!
//! With tau = tau_ID(t) held as a function of time, the forward dynamics in the
//! reduced state `z = (psi_1..psi_n, theta_dot_a)` (pose and wheel angles are cyclic:
//! they do not enter (33)) is linearised at a path point by the closed-form Jacobians
//! (docs/model.md §13, `linear::reduced_jacobian`); the largest real part of the
//! Jacobian's eigenvalues is the local growth rate. `numeric_jacobian` is the same by
//! central differences of z_dot, kept to check it.
//!
//! The motors' open loop holds the 2n motor torques x instead (docs/model.md §8): the
//! generalized force B(psi) x then moves with the steering, and its Jacobian gains the
//! derivative of B(psi) x (`linearise_motors`, `numeric_jacobian_motors`).

use nalgebra::{Complex, DMatrix, Vector3};
use wmr_model::{JointKind, Model};

use super::SimError;
use crate::loads::distribute::Distribution;
use crate::manoeuvre::Manoeuvre;
use crate::sim::coordinates::Coordinates;
use crate::sim::dynamics::{ForwardAccelerations, InverseDynamics, PathPoint};
use crate::sim::linear::{reduced_jacobian, reduced_jacobian_motors};

/// The most QR sweeps of the eigenvalue computation (nalgebra's Schur decomposition).
const SCHUR_ITERATIONS: usize = 10_000;

/// The linearisation at one time: eigenvalues of d z_dot / d z (33) and their largest real part.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    /// Time, s.
    pub t: f64,
    /// The eigenvalues, 1/s.
    pub eigenvalues: Vec<Complex<f64>>,
    /// Their largest real part, 1/s: the growth rate of small deviations.
    pub growth_rate: f64,
}

/// The path point (15, 16, 32) at time t with steering psi, which a linearisation is taken about.
fn path_point(
    coordinates: Coordinates,
    model: &dyn Model,
    damping: &[f64],
    manoeuvre: &Manoeuvre,
    t: f64,
    psi: &[f64],
) -> Result<PathPoint, SimError> {
    let mut inverse = InverseDynamics::in_coordinates(coordinates, model, damping);
    inverse.solve(&manoeuvre.twist(t), &manoeuvre.twist_dot(t), psi)
}

/// Linearises the open-loop forward dynamics (33) about the path point at time t with steering
/// psi, from the closed-form Jacobians (docs/model.md §13) with the model's own damping
/// (`damping`, the vehicle's, enters the inverse dynamics of the path point).
pub fn linearise(
    coordinates: Coordinates,
    model: &dyn Model,
    damping: &[f64],
    manoeuvre: &Manoeuvre,
    t: f64,
    psi: &[f64],
) -> Result<Linearisation, SimError> {
    let point = path_point(coordinates, model, damping, manoeuvre, t, psi)?;
    let jac = reduced_jacobian(coordinates, model, psi, &point.rates, &point.tau)?;
    growth(t, jac)
}

/// The motor torques x (canonical order) of the path point at time t with steering psi, split
/// as `distribution` says over the path's B, with the point.
fn path_torques(
    coordinates: Coordinates,
    model: &dyn Model,
    damping: &[f64],
    manoeuvre: &Manoeuvre,
    distribution: &Distribution,
    (t, psi): (f64, &[f64]),
) -> Result<(PathPoint, Vec<f64>), SimError> {
    let mut inverse = InverseDynamics::in_coordinates(coordinates, model, damping);
    let point = inverse.solve(&manoeuvre.twist(t), &manoeuvre.twist_dot(t), psi)?;
    let x = distribution.split(&inverse.b_matrix(), &Vector3::from(point.tau))?;
    Ok((point, x.iter().copied().collect()))
}

/// Linearises the motors' open loop (docs/model.md §8) about the path point at time t
/// with steering psi: the 2n motor torques of the split are held, so the generalized force
/// B(psi) x moves with the steering (`linear::reduced_jacobian_motors`).
pub fn linearise_motors(
    coordinates: Coordinates,
    model: &dyn Model,
    damping: &[f64],
    manoeuvre: &Manoeuvre,
    distribution: &Distribution,
    t: f64,
    psi: &[f64],
) -> Result<Linearisation, SimError> {
    let (point, x) = path_torques(
        coordinates,
        model,
        damping,
        manoeuvre,
        distribution,
        (t, psi),
    )?;
    let jac = reduced_jacobian_motors(coordinates, model, psi, &point.rates, &x)?;
    growth(t, jac)
}

/// What a linearisation holds fixed: the generalized forces or the motor torques.
enum Held {
    Forces(Vector3<f64>),
    Motors(Vec<f64>),
}

/// d z_dot / d z at the path point by central differences, steps `1e-6 max(1, |z_j|)`:
/// truncation error O(h^2) ~ 1e-12 relative, round-off ~ 1e-16 / 1e-6 = 1e-10 relative.
pub fn numeric_jacobian(
    coordinates: Coordinates,
    model: &dyn Model,
    damping: &[f64],
    manoeuvre: &Manoeuvre,
    t: f64,
    psi: &[f64],
) -> Result<DMatrix<f64>, SimError> {
    let point = path_point(coordinates, model, damping, manoeuvre, t, psi)?;
    let held = Held::Forces(Vector3::from(point.tau));
    differences(coordinates, model, damping, &point, held, psi)
}

/// [`numeric_jacobian`] of the motors' open loop: the motor torques of the split held, the
/// generalized force B(psi) x re-formed at every perturbed state.
pub fn numeric_jacobian_motors(
    coordinates: Coordinates,
    model: &dyn Model,
    damping: &[f64],
    manoeuvre: &Manoeuvre,
    distribution: &Distribution,
    t: f64,
    psi: &[f64],
) -> Result<DMatrix<f64>, SimError> {
    let (point, x) = path_torques(
        coordinates,
        model,
        damping,
        manoeuvre,
        distribution,
        (t, psi),
    )?;
    differences(coordinates, model, damping, &point, Held::Motors(x), psi)
}

/// Central differences of z_dot about (psi, the point's speeds) with `held` fixed.
fn differences(
    coordinates: Coordinates,
    model: &dyn Model,
    damping: &[f64],
    point: &PathPoint,
    held: Held,
    psi: &[f64],
) -> Result<DMatrix<f64>, SimError> {
    let n = psi.len();
    let mut forward = ForwardAccelerations::in_coordinates(coordinates, model, damping);
    let steer: Vec<usize> = (0..2 * n)
        .filter(|c| wmr_model::Joint::from_canonical(*c).kind == JointKind::Steer)
        .collect();
    let dim = n + 3;
    let mut z0 = psi.to_vec();
    z0.extend_from_slice(&point.rates);
    let mut f = |z: &[f64], out: &mut [f64]| -> Result<(), SimError> {
        let rates = [z[n], z[n + 1], z[n + 2]];
        forward.evaluate(&z[..n], &rates)?;
        for (i, c) in steer.iter().enumerate() {
            out[i] = forward.joint_rates()[*c];
        }
        let tau = match &held {
            Held::Forces(tau) => *tau,
            Held::Motors(x) => forward.motor_force(x)?,
        };
        let a = forward.accelerations(&tau)?;
        out[n..].copy_from_slice(a.as_slice());
        Ok(())
    };
    let mut jac = DMatrix::zeros(dim, dim);
    let (mut plus, mut minus) = (vec![0.0; dim], vec![0.0; dim]);
    let mut z = z0.clone();
    for j in 0..dim {
        let h = 1e-6 * z0[j].abs().max(1.0);
        z[j] = z0[j] + h;
        f(&z, &mut plus)?;
        z[j] = z0[j] - h;
        f(&z, &mut minus)?;
        z[j] = z0[j];
        for i in 0..dim {
            jac[(i, j)] = (plus[i] - minus[i]) / (2.0 * h);
        }
    }
    Ok(jac)
}

/// The eigenvalues of a linearisation at time t and their largest real part.
pub fn growth(t: f64, jac: DMatrix<f64>) -> Result<Linearisation, SimError> {
    // A bounded Schur iteration: a Jacobian far outside the model's range (or not finite)
    // is an error value, not an endless loop.
    if jac.iter().any(|x| !x.is_finite()) {
        return Err(SimError::Linearisation { t });
    }
    let schur = jac
        .try_schur(f64::EPSILON, SCHUR_ITERATIONS)
        .ok_or(SimError::Linearisation { t })?;
    let eigenvalues: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    let growth_rate = eigenvalues
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(Linearisation {
        t,
        eigenvalues,
        growth_rate,
    })
}
