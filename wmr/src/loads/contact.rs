//! Contact forces, normal loads and friction utilisation of every wheel (docs/model.md §12).
//!
//! Everything is in B components (the platform's axes), with inertial accelerations, from
//! the steering angles, the platform twist t_a and its B-component derivative: the same
//! motion in joint and in platform coordinates, so one computation serves both.

use std::fmt;

use nalgebra::{Matrix3, Vector3};
use wmr_derive::Vehicle;

use crate::manoeuvre::ground::Ground;
pub use crate::manoeuvre::ground::GRAVITY;

/// Smallest ratio of the extreme eigenvalues of `A A^T` (A: the 3 x n map of the normal
/// loads to the vertical force and the two horizontal moments) for which the wheel centres
/// count as not on one line; below it the normal loads are undetermined.
const COLLINEAR_RATIO: f64 = 1e-12;

/// Why a vehicle's contact forces cannot be analysed (docs/model.md §12).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ContactSetupError {
    /// The vehicle file lacks a key that the analysis needs.
    MissingKey {
        /// The vehicle's name.
        vehicle: String,
        /// The missing field, e.g. `platform.height`.
        key: String,
    },
    /// Fewer than 3 wheel units: the normal loads are undetermined.
    TooFewUnits {
        /// The vehicle's name.
        vehicle: String,
        /// Its units.
        units: usize,
    },
}

impl fmt::Display for ContactSetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ContactSetupError::MissingKey { vehicle, key } => write!(
                f,
                "traction analysis of vehicle `{vehicle}` needs the key `{key}` in its vehicle \
                 file (mass-centre heights and friction coefficients, docs/model.md §12)"
            ),
            ContactSetupError::TooFewUnits { vehicle, units } => write!(
                f,
                "traction analysis of vehicle `{vehicle}` needs at least 3 wheel units not on \
                 one line to determine the normal loads; it has {units}"
            ),
        }
    }
}

impl std::error::Error for ContactSetupError {}

/// The constants of one wheel unit that §12 uses.
#[derive(Debug, Clone)]
struct UnitConstants {
    axis: [f64; 2],
    trail: f64,
    radius: f64,
    axial: f64,
    /// I_link_zz + I_diam: the unit's rotational inertia about the vertical.
    vertical: f64,
    link_mass: f64,
    link_centre: [f64; 2],
    link_height: f64,
    wheel_mass: f64,
    mu: f64,
    damping: [f64; 2],
}

/// The contact model of a vehicle: the constants of docs/model.md §12.
#[derive(Debug, Clone)]
pub struct ContactModel {
    units: Vec<UnitConstants>,
    platform_mass: f64,
    platform_centre: [f64; 2],
    platform_height: f64,
}

/// One unit's state in a sample: its joint rates and the affine map from its own two
/// motor torques to its contact force (docs/model.md §12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitContact {
    /// theta_dot_i, psi_dot_i, rad/s.
    pub rates: [f64; 2],
    /// theta_ddot_i, psi_ddot_i, rad/s^2.
    pub accelerations: [f64; 2],
    /// `f_long_i = (x_drive_i - long_offset) / r_i`, N m: I_axial theta_ddot_i plus damping.
    pub long_offset: f64,
    /// `f_lat_i = (x_steer_i - lat_offset) / d_i`, N m: the vertical inertia terms about A_i plus damping.
    pub lat_offset: f64,
    /// r_i, m.
    pub radius: f64,
    /// d_i, m.
    pub trail: f64,
    /// The wheel centre O_i in B, m.
    pub centre: [f64; 2],
    /// Normal load N_i, N.
    pub normal: f64,
    /// Friction coefficient mu_i.
    pub mu: f64,
}

/// The contact force and utilisation of one wheel (docs/model.md §12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Longitudinal force along u_i, N.
    pub f_long: f64,
    /// Lateral force along e_i, N.
    pub f_lat: f64,
    /// Normal load, N.
    pub normal: f64,
    /// `|F_i| / (mu_i N_i)`; infinite where `N_i <= 0` (lift-off).
    pub util: f64,
}

impl UnitContact {
    /// The contact force and utilisation for this unit's motor torques `[x_drive, x_steer]` (§12).
    pub fn contact(&self, x: [f64; 2]) -> Contact {
        let f_long = (x[0] - self.long_offset) / self.radius;
        let f_lat = (x[1] - self.lat_offset) / self.trail;
        Contact {
            f_long,
            f_lat,
            normal: self.normal,
            util: utilisation(f_long.hypot(f_lat), self.mu, self.normal),
        }
    }
}

/// `|F| / (mu N)`, infinite where `N <= 0` (lift-off, docs/model.md §12).
pub fn utilisation(force: f64, mu: f64, normal: f64) -> f64 {
    if normal > 0.0 {
        force / (mu * normal)
    } else {
        f64::INFINITY
    }
}

/// The inertial acceleration, B components, of a point at `a + rho` from C, where `a` is
/// fixed in B and `rho` turns with angular velocity `omega` k (acceleration `omega_dot`):
/// `a_C + w_dot k x a - w^2 a + omega_dot k x rho - omega^2 rho`.
fn point_acceleration(
    a_c: [f64; 2],
    twist: &[f64; 3],
    twist_dot: &[f64; 3],
    a: [f64; 2],
    rho: [f64; 2],
    omega: f64,
    omega_dot: f64,
) -> [f64; 2] {
    let (w, w_dot) = (twist[0], twist_dot[0]);
    [0, 1].map(|k| {
        let ka = if k == 0 { -a[1] } else { a[0] };
        let krho = if k == 0 { -rho[1] } else { rho[0] };
        a_c[k] + w_dot * ka - w * w * a[k] + omega_dot * krho - omega * omega * rho[k]
    })
}

/// `[p x q]_z` of two planar vectors.
fn cross(p: [f64; 2], q: [f64; 2]) -> f64 {
    p[0] * q[1] - p[1] * q[0]
}

impl ContactModel {
    /// The contact model of a vehicle; an error names the first key it lacks (docs/model.md §12).
    pub fn new(vehicle: &Vehicle) -> Result<Self, ContactSetupError> {
        if let Some(key) = vehicle.missing_traction_key() {
            return Err(ContactSetupError::MissingKey {
                vehicle: vehicle.name.clone(),
                key,
            });
        }
        if vehicle.n() < 3 {
            return Err(ContactSetupError::TooFewUnits {
                vehicle: vehicle.name.clone(),
                units: vehicle.n(),
            });
        }
        let units = vehicle
            .units
            .iter()
            .map(|u| UnitConstants {
                axis: u.axis,
                trail: u.trail,
                radius: u.radius,
                axial: u.wheel.axial_inertia,
                vertical: u.link.inertia[2][2] + u.wheel.diametral_inertia,
                link_mass: u.link.mass,
                link_centre: u.link.mass_centre,
                link_height: u.link.height.unwrap_or_default(),
                wheel_mass: u.wheel.mass,
                mu: u.friction.unwrap_or_default(),
                damping: [u.drive_damping, u.steer_damping],
            })
            .collect();
        Ok(ContactModel {
            units,
            platform_mass: vehicle.platform.mass,
            platform_centre: vehicle.platform.mass_centre,
            platform_height: vehicle.platform.height.unwrap_or_default(),
        })
    }

    /// Number of wheel units n.
    pub fn n(&self) -> usize {
        self.units.len()
    }

    /// Every unit's contact map and normal load at steering angles psi, twist t_a and its
    /// B-component derivative on level ground (docs/model.md §11, §12); `None` where the wheel
    /// centres are on one line (normal loads undetermined).
    pub fn units(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
    ) -> Option<Vec<UnitContact>> {
        self.units_on_slope(psi, twist, twist_dot, &Ground::LEVEL, 0.0)
    }

    /// [`units`](Self::units) on `ground` at heading beta (docs/model.md §19): every mass
    /// centre's acceleration less g_B, and g cos alpha for g.
    pub fn units_on_slope(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
        ground: &Ground,
        beta: f64,
    ) -> Option<Vec<UnitContact>> {
        let [w, vx, vy] = *twist;
        let [w_dot, vx_dot, vy_dot] = *twist_dot;
        let (g_n, g_b) = (ground.normal_gravity(), ground.g_body(beta));
        // Inertial acceleration of C in B components, v_dot + w k x v, less g_B: the in-plane
        // weight acts like a d'Alembert force (on level ground g_B = 0 changes nothing).
        let a_c = [vx_dot - w * vy - g_b[0], vy_dot + w * vx - g_b[1]];
        let mut out = Vec::with_capacity(self.units.len());
        // Right-hand side of the normal-load balance (§12): weight and the two moments.
        let mut rhs = Vector3::zeros();
        let mut body = |mass: f64, centre: [f64; 2], height: f64, acc: [f64; 2]| {
            rhs[0] += mass * g_n;
            rhs[1] += mass * (g_n * centre[0] - height * acc[0]);
            rhs[2] += mass * (g_n * centre[1] - height * acc[1]);
        };
        let c0 = self.platform_centre;
        let a0 = point_acceleration(a_c, twist, twist_dot, c0, [0.0; 2], w, w_dot);
        body(self.platform_mass, c0, self.platform_height, a0);
        for (u, &psi) in self.units.iter().zip(psi) {
            let (s, c) = psi.sin_cos();
            let (ru, re) = ([c, s], [-s, c]);
            let a = u.axis;
            // Velocity of A_i and its B-component derivative (§11).
            let v_a = [vx - w * a[1], vy + w * a[0]];
            let acc_a = [vx_dot - w_dot * a[1], vy_dot + w_dot * a[0]];
            let dot = |p: [f64; 2], q: [f64; 2]| p[0] * q[0] + p[1] * q[1];
            let theta_dot = dot(ru, v_a) / u.radius;
            let psi_dot = dot(re, v_a) / u.trail - w;
            let theta_ddot = (psi_dot * dot(re, v_a) + dot(ru, acc_a)) / u.radius;
            let psi_ddot = (-psi_dot * dot(ru, v_a) + dot(re, acc_a)) / u.trail - w_dot;
            let (omega, omega_dot) = (w + psi_dot, w_dot + psi_ddot);
            let [su, se] = u.link_centre;
            let rho_link = [su * ru[0] + se * re[0], su * ru[1] + se * re[1]];
            let rho_wheel = [-u.trail * ru[0], -u.trail * ru[1]];
            let acc = |rho| point_acceleration(a_c, twist, twist_dot, a, rho, omega, omega_dot);
            let (acc_link, acc_wheel) = (acc(rho_link), acc(rho_wheel));
            let lat_offset = u.vertical * omega_dot
                + u.link_mass * cross(rho_link, acc_link)
                + u.wheel_mass * cross(rho_wheel, acc_wheel)
                + u.damping[1] * psi_dot;
            let centre = [a[0] + rho_wheel[0], a[1] + rho_wheel[1]];
            let link_centre = [a[0] + rho_link[0], a[1] + rho_link[1]];
            body(u.link_mass, link_centre, u.link_height, acc_link);
            body(u.wheel_mass, centre, u.radius, acc_wheel);
            out.push(UnitContact {
                rates: [theta_dot, psi_dot],
                accelerations: [theta_ddot, psi_ddot],
                long_offset: u.axial * theta_ddot + u.damping[0] * theta_dot,
                lat_offset,
                radius: u.radius,
                trail: u.trail,
                centre,
                normal: 0.0,
                mu: u.mu,
            });
        }
        // Minimum-norm normal loads of A N = rhs, A = [1; x_i; y_i] (§12).
        let mut aat = Matrix3::zeros();
        for o in &out {
            let col = Vector3::new(1.0, o.centre[0], o.centre[1]);
            aat += col * col.transpose();
        }
        if !spread(&aat) {
            return None;
        }
        let y = aat.cholesky()?.solve(&rhs);
        for o in &mut out {
            o.normal = y[0] + y[1] * o.centre[0] + y[2] * o.centre[1];
        }
        Some(out)
    }
}

/// Whether the wheel centres are not on one line: the extreme eigenvalues of `A A^T`
/// (symmetric positive semidefinite) in a ratio above [`COLLINEAR_RATIO`]. Since
/// `det <= lambda_min lambda_max^2` and `lambda_max <= trace`, `det / trace^3` bounds the
/// ratio from below: well above the limit (1000 times, beyond any round-off of det) that
/// settles it without the eigenvalues, which are computed only for nearly collinear
/// centres.
fn spread(aat: &Matrix3<f64>) -> bool {
    let trace = aat.trace();
    if aat.determinant() > 1e3 * COLLINEAR_RATIO * trace * trace * trace {
        return true;
    }
    let eig = aat.symmetric_eigenvalues();
    eig.min() > COLLINEAR_RATIO * eig.max()
}

/// Every unit's contact force for the joint torques x (canonical order: drive, steer, unit by unit).
pub fn contacts(units: &[UnitContact], x: &[f64]) -> Vec<Contact> {
    units
        .iter()
        .enumerate()
        .map(|(i, u)| u.contact([x[2 * i], x[2 * i + 1]]))
        .collect()
}

/// The largest utilisation over the wheels (docs/model.md §12).
pub fn peak_utilisation(contacts: &[Contact]) -> f64 {
    contacts.iter().map(|c| c.util).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The determinant's shortcut decides as the eigenvalues do, on the normal matrices
    /// `A A^T` of random layouts of four wheel centres, from well spread to on one line
    /// within 1e-9 (beyond the collinearity ratio), and both sides of the limit occur.
    #[test]
    fn the_spread_test_decides_as_the_eigenvalues() {
        let mut state = 0x5eedu64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let (mut spread_out, mut collinear) = (0, 0);
        for case in 0..4000 {
            let off_line = 10f64.powf(-9.0 * (case % 20) as f64 / 19.0);
            let mut m = Matrix3::zeros();
            for _ in 0..4 {
                let t = next();
                let col = Vector3::new(1.0, 2.0 * t + 0.1, t + off_line * next());
                m += col * col.transpose();
            }
            let eig = m.symmetric_eigenvalues();
            let expected = eig.min() > COLLINEAR_RATIO * eig.max();
            assert_eq!(spread(&m), expected, "{m}");
            if expected {
                spread_out += 1;
            } else {
                collinear += 1;
            }
        }
        assert!(
            spread_out > 1000 && collinear > 100,
            "{spread_out} {collinear}"
        );
    }
}
