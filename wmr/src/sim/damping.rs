//! Joint damping: the dissipation in joint and platform coordinates, and the platform
//! generalized force that includes it (docs/model.md §5, §10).

use nalgebra::{DMatrix, Vector3};
use wmr_model::{damped_force, Layout, Model, PlatformTerms};

use super::SimError;
use crate::manoeuvre::ground::platform_weight;
use crate::sim::twist::platform_joint_rates;

/// The viscous damping of every joint (canonical order, docs/model.md §5), and whether any
/// is non-zero: an undamped vehicle skips the dissipation terms, which are then exactly zero.
pub(super) struct Damping {
    per_joint: Vec<f64>,
    any: bool,
}

impl Damping {
    /// One coefficient per joint.
    pub(super) fn new(layout: &Layout, damping: &[f64]) -> Self {
        assert_eq!(
            damping.len(),
            layout.joints(),
            "one damping coefficient per joint"
        );
        Damping {
            per_joint: damping.to_vec(),
            any: damping.iter().any(|&d| d != 0.0),
        }
    }

    /// The coefficients, or none (empty) where every one is zero.
    pub(super) fn coefficients(&self) -> &[f64] {
        if self.any {
            &self.per_joint
        } else {
            &[]
        }
    }

    /// delta = -E^T D E theta_dot_a (32, 33) from G and the joint rates E theta_dot_a.
    pub(super) fn joints(
        &self,
        layout: &Layout,
        g: &DMatrix<f64>,
        joint_rates: &[f64],
    ) -> Vector3<f64> {
        if !self.any {
            return Vector3::zeros();
        }
        layout.dissipation(g, &self.per_joint, joint_rates)
    }

    /// delta_P = -Q^T D Q t_a (docs/model.md §10) from Q and the joint rates Q t_a.
    pub(super) fn platform(&self, q: &DMatrix<f64>, joint_rates: &[f64]) -> Vector3<f64> {
        if !self.any {
            return Vector3::zeros();
        }
        platform_dissipation(q, &self.per_joint, joint_rates)
    }
}

/// -Q^T D Q t_a (docs/model.md §10): the dissipation in platform coordinates, with
/// `joint_rates` = Q t_a (`wmr_model::damped_force` joined to zero).
fn platform_dissipation(q: &DMatrix<f64>, damping: &[f64], joint_rates: &[f64]) -> Vector3<f64> {
    Vector3::from(damped_force([0.0; 3], damping, joint_rates, |j, k| {
        q[(j, k)]
    }))
}

/// tau_P = I_P t_a_dot - C_P t_a + Q^T D Q t_a - gamma_P (docs/model.md §10, §19) at steering
/// psi and twist t_a with rate t_a_dot on ground whose in-plane gravity in platform axes is
/// `g_body`, the platform terms and the joint rates Q t_a left in the buffers.
pub(super) fn platform_force(
    model: &dyn Model,
    damping: &Damping,
    (platform, joint_rates): (&mut PlatformTerms, &mut [f64]),
    (twist, twist_dot): (&[f64; 3], &[f64; 3]),
    psi: &[f64],
    g_body: &[f64; 2],
) -> Result<Vector3<f64>, SimError> {
    model.platform_dynamics(psi, twist, platform)?;
    platform_joint_rates(&platform.q, twist, joint_rates);
    let delta = damping.platform(&platform.q, joint_rates);
    let tau = platform.inertia * Vector3::from(*twist_dot) - platform.c_rates - delta;
    Ok(match platform_weight(model, psi, g_body)? {
        Some(gamma) => tau - gamma,
        None => tau,
    })
}
