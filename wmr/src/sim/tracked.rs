//! The inverse dynamics of the path a forward run tracks (15, 32), through the platform terms
//! (docs/model.md §10): Q t_a gives every joint rate without inverting Tp, tau_P follows
//! without Tp_dot, and in joint coordinates tau = Tp^T tau_P is one 3x3 solve with P_a^T
//! (P_a = Tp^-1 holds the rows of Q of the independent joints). The same forces as
//! [`InverseDynamics`](crate::sim::dynamics::InverseDynamics), at a third of its operations.

use nalgebra::{DVector, Matrix3, Vector3};
use wmr_model::{Model, ModelError, PlatformTerms};

use super::SimError;
use crate::loads::distribute::Distribution;
use crate::sim::coordinates::Coordinates;
use crate::sim::damping::{platform_force, Damping};
use crate::sim::twist::solve_tp;

/// The speeds and the generalized forces of one path point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedPoint {
    /// theta_dot_a = P_a t_a (15), or t_a.
    pub rates: [f64; 3],
    /// tau = Tp^T tau_P (32), or tau_P.
    pub tau: [f64; 3],
}

/// Inverse dynamics along the tracked path, with buffers sized once.
pub struct TrackedPath<'a> {
    model: &'a dyn Model,
    coordinates: Coordinates,
    damping: Damping,
    platform: PlatformTerms,
    joint_rates: Vec<f64>,
    /// tau_P of the last solve.
    tau_p: Vector3<f64>,
    /// The canonical indices of the independent joints, in their order.
    independent: Option<[usize; 3]>,
}

impl<'a> TrackedPath<'a> {
    /// The tracked path's inverse dynamics in the given coordinates, with per-joint viscous
    /// damping (canonical order).
    pub fn new(coordinates: Coordinates, model: &'a dyn Model, damping: &[f64]) -> Self {
        let layout = model.layout();
        TrackedPath {
            model,
            coordinates,
            damping: Damping::new(layout, damping),
            platform: PlatformTerms::new(layout.n()),
            joint_rates: vec![0.0; layout.joints()],
            tau_p: Vector3::zeros(),
            independent: layout.independent().map(|set| set.map(|j| j.canonical())),
        }
    }

    /// The speeds and generalized forces at a path point with steering psi, twist t_a and
    /// its rate on level ground: tau_P = I_P t_a_dot - C_P t_a + Q^T D Q t_a, then in joint
    /// coordinates theta_dot_a = P_a t_a and tau = Tp^T tau_P.
    pub fn solve(
        &mut self,
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
        psi: &[f64],
    ) -> Result<TrackedPoint, SimError> {
        self.solve_on_slope(twist, twist_dot, psi, &[0.0; 2])
    }

    /// [`solve`](Self::solve) on a slope whose in-plane gravity in platform axes is `g_body`
    /// (docs/model.md §19): tau_P less gamma_P = Gamma_P g_B.
    pub fn solve_on_slope(
        &mut self,
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<TrackedPoint, SimError> {
        let tau_p = platform_force(
            self.model,
            &self.damping,
            (&mut self.platform, &mut self.joint_rates),
            (twist, twist_dot),
            psi,
            g_body,
        )?;
        self.tau_p = tau_p;
        match self.coordinates {
            Coordinates::Platform => Ok(TrackedPoint {
                rates: *twist,
                tau: [tau_p[0], tau_p[1], tau_p[2]],
            }),
            Coordinates::Joints => {
                let ix = self.independent.ok_or(ModelError::NoIndependentSet)?;
                // P_a^T: column r is row ix[r] of Q.
                let q = &self.platform.q;
                let pa_t = Matrix3::from_fn(|i, r| q[(ix[r], i)]);
                let tau = solve_tp(&pa_t, &tau_p)?;
                Ok(TrackedPoint {
                    rates: ix.map(|c| self.joint_rates[c]),
                    tau: [tau[0], tau[1], tau[2]],
                })
            }
        }
    }

    /// All joint rates of the last [`solve`](Self::solve), canonical order.
    pub fn joint_rates(&self) -> &[f64] {
        &self.joint_rates
    }

    /// The 2n motor torques x (canonical order) of the last [`solve`](Self::solve), split as
    /// `distribution` says (docs/model.md §6, §10): `Q^T x = tau_P` at the path's steering.
    ///
    /// In joint coordinates this is the split of tau over B = E^T, since `E^T = P_a^-T Q^T`
    /// and `tau = P_a^-T tau_P`: both constraints hold for the same x, and the minimum-norm
    /// and weighted splits depend on that set alone. The traction split of a run's samples
    /// is an optimisation along the path; here it is its starting point, the minimum-norm
    /// split.
    pub fn torques(&self, distribution: &Distribution) -> Result<DVector<f64>, SimError> {
        Ok(distribution.split(&self.platform.q.transpose(), &self.tau_p)?)
    }
}
