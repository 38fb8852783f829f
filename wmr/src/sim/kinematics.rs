//! Inverse kinematics (15-18): joint rates from the platform twist, and the ODE in
//! pose and joint angles that integrates them.

use nalgebra::Vector3;
use wmr_model::{DynamicsTerms, Model, PlatformTerms};

use super::SimError;
use crate::manoeuvre::Manoeuvre;
use crate::sim::coordinates::Coordinates;
use crate::sim::integrate::System;
use crate::sim::state::StateLayout;
use crate::sim::twist::platform_joint_rates;

pub use crate::sim::twist::{pose_rates, pose_rates_at, solve_tp};

/// The inverse-kinematics ODE (15, 17, 18) in `[X, Y, beta, theta_1..theta_n, psi_1..psi_n]`:
/// in joint coordinates theta_dot_a = Tp^-1 t_a and the other joint rates from G; in
/// platform coordinates every joint rate from Q t_a (docs/model.md §10); the pose from the twist.
pub struct InverseKinematics<'a> {
    model: &'a dyn Model,
    manoeuvre: &'a Manoeuvre,
    coordinates: Coordinates,
    state: StateLayout,
    terms: DynamicsTerms,
    platform: PlatformTerms,
    joint_rates: Vec<f64>,
}

impl<'a> InverseKinematics<'a> {
    /// The ODE of a manoeuvre on a model, in joint coordinates.
    pub fn new(model: &'a dyn Model, manoeuvre: &'a Manoeuvre) -> Self {
        Self::in_coordinates(Coordinates::Joints, model, manoeuvre)
    }

    /// The ODE of a manoeuvre on a model, in the given coordinates.
    pub fn in_coordinates(
        coordinates: Coordinates,
        model: &'a dyn Model,
        manoeuvre: &'a Manoeuvre,
    ) -> Self {
        let layout = model.layout();
        InverseKinematics {
            model,
            manoeuvre,
            coordinates,
            state: StateLayout::path(layout.n()),
            terms: DynamicsTerms::new(layout.n()),
            platform: PlatformTerms::new(layout.n()),
            joint_rates: vec![0.0; layout.joints()],
        }
    }

    /// All joint rates for the twist at steering psi, canonical order, into the buffer.
    fn update_joint_rates(&mut self, twist: &[f64; 3], psi: &[f64]) -> Result<(), SimError> {
        match self.coordinates {
            Coordinates::Joints => {
                let rates = self.independent_rates(twist, psi)?;
                self.model
                    .layout()
                    .joint_rates(&self.terms.g, &rates, &mut self.joint_rates);
            }
            Coordinates::Platform => {
                self.model
                    .platform_dynamics(psi, twist, &mut self.platform)?;
                platform_joint_rates(&self.platform.q, twist, &mut self.joint_rates);
            }
        }
        Ok(())
    }

    /// theta_dot_a = Tp(psi)^-1 t_a (15); leaves G in the buffers.
    pub fn independent_rates(
        &mut self,
        twist: &[f64; 3],
        psi: &[f64],
    ) -> Result<[f64; 3], SimError> {
        self.model.dynamics(psi, &[0.0; 3], &mut self.terms)?;
        let r = solve_tp(&self.terms.tp, &Vector3::from(*twist))?;
        Ok([r[0], r[1], r[2]])
    }
}

impl System for InverseKinematics<'_> {
    type Error = SimError;

    fn dim(&self) -> usize {
        self.state.len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimError> {
        let twist = self.manoeuvre.twist(t);
        self.update_joint_rates(&twist, self.state.psi(y))?;
        self.state
            .pose_mut(dy)
            .copy_from_slice(&pose_rates(&twist, self.state.pose(y)[2]));
        self.state.set_joint_rates(dy, &self.joint_rates);
        Ok(())
    }
}
