//! The common planner's model (docs/model.md §20, `--model point-mass`): the whole mass at C,
//! the platform's own yaw inertia about C, massless wheels whose forces act at the wheel
//! centres, each `|F_i| <= mu_i m g cos alpha / n`, the drive limit as
//! `|u_i . F_i| <= drive_limit_i / r_i`; no steer and no rate limits. And what such a plan
//! does in the full model: the traction and minimum-norm splits of its motion (section 12).

use nalgebra::Vector3;
use wmr_derive::Vehicle;
use wmr_model::Model;

use super::error::PlanError;
use super::path::PathGrid;
use super::socp::{Affine, PointConstraints};
use crate::loads::contact::{contacts, ContactModel};
use crate::loads::distribute::minimum_norm;
use crate::loads::traction::Traction;
use crate::manoeuvre::Manoeuvre;
use crate::sim::coordinates::Coordinates;
use crate::sim::dynamics::InverseDynamics;

/// The point-mass constraints of grid point k; the unknowns z are the wheel forces
/// (F_1x, F_1y, ..., F_nx, F_ny) in B.
pub fn constraints(
    v: &Vehicle,
    manoeuvre: &Manoeuvre,
    grid: &PathGrid,
    k: usize,
) -> PointConstraints {
    let n = v.n();
    let mass = v.platform.mass
        + v.units
            .iter()
            .map(|u| u.link.mass + u.wheel.mass)
            .sum::<f64>();
    let [cx, cy] = v.platform.mass_centre;
    let yaw = v.platform.inertia[2][2] + v.platform.mass * (cx * cx + cy * cy);
    let (th, thp, psi) = (grid.t_hat[k], grid.t_hat_prime[k], &grid.psi[k]);
    let ground = &manoeuvre.ground;
    let g_body = ground.g_body(grid.pose[k][2]);
    let unit = |j: usize| {
        let mut z = vec![0.0; 2 * n];
        z[j] = 1.0;
        z
    };
    let mut out = PointConstraints::default();
    // sum F = m (acc_C - g_B), acc_C = v_dot + w k x v in B components.
    let sum = |c: usize| {
        let mut z = vec![0.0; 2 * n];
        for i in 0..n {
            z[2 * i + c] = 1.0;
        }
        z
    };
    let (along_x, along_y) = (thp[1] - th[0] * th[2], thp[2] + th[0] * th[1]);
    out.equalities.push(Affine {
        c: mass * g_body[0],
        a: -mass * th[1],
        b: -mass * along_x,
        z: sum(0),
    });
    out.equalities.push(Affine {
        c: mass * g_body[1],
        a: -mass * th[2],
        b: -mass * along_y,
        z: sum(1),
    });
    // sum (O_i x F_i)_z = I_z w_dot; the weight acts at C.
    let mut moment = vec![0.0; 2 * n];
    for (i, (u, &p)) in v.units.iter().zip(psi).enumerate() {
        let (s, c) = p.sin_cos();
        let centre = [u.axis[0] - u.trail * c, u.axis[1] - u.trail * s];
        moment[2 * i] = -centre[1];
        moment[2 * i + 1] = centre[0];
        let cap = u.friction.unwrap_or_default() * mass * ground.normal_gravity() / n as f64;
        out.friction.push([
            Affine {
                c: cap,
                a: 0.0,
                b: 0.0,
                z: vec![0.0; 2 * n],
            },
            Affine {
                c: 0.0,
                a: 0.0,
                b: 0.0,
                z: unit(2 * i),
            },
            Affine {
                c: 0.0,
                a: 0.0,
                b: 0.0,
                z: unit(2 * i + 1),
            },
        ]);
        if let Some(limit) = u.drive_torque_limit {
            let mut z = vec![0.0; 2 * n];
            z[2 * i] = c;
            z[2 * i + 1] = s;
            out.motors.push((
                Affine {
                    c: 0.0,
                    a: 0.0,
                    b: 0.0,
                    z,
                },
                limit / u.radius,
            ));
        }
    }
    out.equalities.push(Affine {
        c: 0.0,
        a: -yaw * th[0],
        b: -yaw * thp[0],
        z: moment,
    });
    out
}

/// What a motion does in the full model at one grid point: the traction split's torques and
/// every wheel's normal load and utilisation, and the minimum-norm split's utilisations.
pub struct FullModelPoint {
    /// The traction split, canonical order, N m.
    pub torques: Vec<f64>,
    /// Normal loads, N.
    pub normals: Vec<f64>,
    /// util_i of the traction split.
    pub util: Vec<f64>,
    /// util_i of the minimum-norm split.
    pub util_minimum_norm: Vec<f64>,
}

/// The full model of a vehicle as a point-mass plan is evaluated in, with its buffers: the
/// platform-coordinate inverse dynamics and the traction split.
pub struct FullModel<'a> {
    inverse: InverseDynamics<'a>,
    traction: Traction,
    contact: ContactModel,
}

impl<'a> FullModel<'a> {
    /// The full model of an undamped vehicle (the planner refuses damping).
    pub fn new(model: &'a dyn Model, vehicle: &Vehicle, contact: ContactModel) -> Self {
        let damping = vec![0.0; 2 * vehicle.n()];
        FullModel {
            inverse: InverseDynamics::in_coordinates(Coordinates::Platform, model, &damping),
            traction: Traction::new(&vehicle.torque_limits()),
            contact,
        }
    }
}

/// The full model's forces for the twist and its rate at a grid point (sections 10, 12, 19).
pub fn in_full_model(
    full: &mut FullModel,
    manoeuvre: &Manoeuvre,
    (psi, beta): (&[f64], f64),
    (twist, twist_dot): ([f64; 3], [f64; 3]),
) -> Result<FullModelPoint, PlanError> {
    let fail = |e: String| PlanError::Model(e);
    let (inverse, traction, contact) = (&mut full.inverse, &mut full.traction, &full.contact);
    let ground = &manoeuvre.ground;
    let tau = inverse
        .solve_on_slope(&twist, &twist_dot, psi, &ground.g_body(beta))
        .map_err(|e| fail(e.to_string()))?;
    let b = inverse.b_matrix();
    let x_mn = minimum_norm(&b, &Vector3::from(tau.tau)).map_err(|e| fail(e.to_string()))?;
    let units = contact
        .units_on_slope(psi, &twist, &twist_dot, ground, beta)
        .ok_or_else(|| fail("the wheel centres are on one line".into()))?;
    let split = traction.split(&units, &b.transpose(), x_mn.as_slice());
    let c = contacts(&units, &split.x);
    let mn = contacts(&units, x_mn.as_slice());
    Ok(FullModelPoint {
        normals: c.iter().map(|c| c.normal).collect(),
        util: c.iter().map(|c| c.util).collect(),
        util_minimum_norm: mn.iter().map(|c| c.util).collect(),
        torques: split.x,
    })
}
