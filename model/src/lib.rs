//! Runtime types shared by every wmr model: the [`Model`] trait that generated
//! vehicles and the numeric reference both implement, the joint layout, the
//! [`Singular`] error and the buffers a model fills.
//!
//! Conventions follow the project's model contract: canonical joint order
//! `theta_1, psi_1, ..., theta_n, psi_n`; `theta_dot_a` the three independent
//! rates in the order the vehicle file lists them; `theta_dot_b` the other
//! joint rates in canonical order, then the platform's yaw rate `w`.

//!
//! Without the default feature `std` the crate is `#![no_std]` and needs no allocator: the
//! joints, the errors, `SINGULAR_RATIO`, the SPD solve and the trigonometry that
//! generated code uses remain; the `Model` trait, `Layout` and the buffers (which hold
//! dynamically sized matrices) need `std`.

#![warn(missing_docs)]
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "std")]
mod buffers;
#[cfg(feature = "std")]
mod closed_form;
mod damping;
mod error;
mod jacobian;
mod joint;
#[cfg(feature = "std")]
mod layout;
mod pairs;
mod solve;
mod sqrt;
pub mod traction;
mod trig;
mod trig_f32;

#[cfg(feature = "std")]
pub use buffers::{
    damped_force, gravity_force, AccelerationTerms, DynamicsJacobian, DynamicsTerms, Evaluation,
    PathTerms, PlatformEvaluation, PlatformTerms,
};
#[cfg(feature = "std")]
pub use closed_form::{ClosedForm, Expressions};
pub use damping::{joint_damping_force, platform_accelerations};
pub use error::{ModelError, Singular, SINGULAR_RATIO, SINGULAR_RATIO_F32};
pub use jacobian::{
    forward_jacobian, joint_jacobian, ForwardJacobian, JointJacobianTerms, PlatformJacobianTerms,
};
pub use joint::{Joint, JointKind};
#[cfg(feature = "std")]
pub use layout::{Layout, RateSource};
pub use nalgebra;
pub use solve::{
    cofactor_solve3, cofactor_solve_lanes, joint_accelerations, joint_accelerations_lanes,
    joint_accelerations_terms, ldlt_solve3, Lane, Real,
};
pub use trig::{sin_cos, sin_cos_array};

#[cfg(feature = "std")]
/// A kinematic and dynamic model of one vehicle (eq. 10-32), evaluated at a state.
///
/// `psi` holds the n steering angles in unit order, `rates` the independent
/// joint rates `theta_dot_a`. Implementations check lengths and finiteness and
/// return [`ModelError`] rather than NaN for singular or ill-conditioned states.
/// A model is read-only while it evaluates, so one model serves several threads (`Sync`).
pub trait Model: Sync {
    /// The vehicle's name (the vehicle file's stem).
    fn name(&self) -> &str;

    /// Units, joint names and the independent and dependent sets (docs/model.md §3).
    fn layout(&self) -> &Layout;

    /// Every matrix of the model at a state: J_a, J_b, G, H, Tp, Tp_dot, T, T_dot, I, C (10-31).
    fn evaluate(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut Evaluation,
    ) -> Result<(), ModelError>;

    /// What one forward-dynamics step needs: G (11), Tp (13), I and C theta_dot_a (28).
    fn dynamics(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut DynamicsTerms,
    ) -> Result<(), ModelError>;

    /// Tp (13) alone, as [`dynamics`](Self::dynamics) gives it: models without a cheaper path
    /// evaluate `dynamics` at zero rates into `scratch`, generated models ignore it.
    fn tp(
        &self,
        psi: &[f64],
        scratch: &mut DynamicsTerms,
    ) -> Result<nalgebra::Matrix3<f64>, ModelError> {
        self.dynamics(psi, &[0.0; 3], scratch)?;
        Ok(scratch.tp)
    }

    /// What inverse dynamics (16, 32) needs at a path point: G, Tp, Tp_dot, I, C theta_dot_a.
    fn path_terms(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut PathTerms,
    ) -> Result<(), ModelError>;

    /// Every platform-coordinate matrix at a state (docs/model.md §10): Q, T_P, T_P_dot,
    /// I_P, C_P, C_P t_a, with `twist` = t_a = [w, v_Cx, v_Cy]. Fails only on bad input.
    fn platform_evaluate(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        out: &mut PlatformEvaluation,
    ) -> Result<(), ModelError>;

    /// Gamma_P (docs/model.md §19), 3 x 2: the platform generalized force of the in-plane
    /// weight on a slope, gamma_P = Gamma_P g_B. Fails only on bad input.
    fn platform_gravity(&self, psi: &[f64]) -> Result<nalgebra::Matrix3x2<f64>, ModelError>;

    /// Gamma = Tp^T Gamma_P (docs/model.md §19), 3 x 2: the same in joint coordinates,
    /// gamma = Gamma g_B; `Singular` where J_b is, `NoIndependentSet` without an independent set.
    fn gravity(&self, psi: &[f64]) -> Result<nalgebra::Matrix3x2<f64>, ModelError>;

    /// gamma = Gamma g_B (3) and its derivative with respect to psi at fixed g_B (3 x n):
    /// what the Jacobians of docs/model.md §13 add on a slope (§19), joint coordinates.
    fn gravity_jacobian(
        &self,
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<(nalgebra::Vector3<f64>, nalgebra::DMatrix<f64>), ModelError>;

    /// The same in platform coordinates: gamma_P = Gamma_P g_B and d gamma_P / d psi.
    fn platform_gravity_jacobian(
        &self,
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<(nalgebra::Vector3<f64>, nalgebra::DMatrix<f64>), ModelError>;

    /// What a forward-dynamics step in platform coordinates needs (docs/model.md §10): Q,
    /// I_P and C_P t_a. Fails only on bad input.
    fn platform_dynamics(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        out: &mut PlatformTerms,
    ) -> Result<(), ModelError>;

    /// The forward dynamics theta_ddot_a = I^-1 (C theta_dot_a + tau + delta) (33) with the
    /// vehicle's damping, and its Jacobians with respect to psi, theta_dot_a and tau
    /// (docs/model.md §13).
    fn dynamics_jacobian(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        tau: &[f64; 3],
        out: &mut DynamicsJacobian,
    ) -> Result<(), ModelError>;

    /// What the forward dynamics in joint coordinates needs through the platform terms
    /// (docs/model.md §16): t_a = Tp theta_dot_a, every joint rate, Q, I_P, C_P t_a, P_a and
    /// h = P_a_dot t_a; `joint_accelerations` combines them with tau and the damping.
    fn acceleration_terms(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut AccelerationTerms,
    ) -> Result<(), ModelError>;

    /// The forward dynamics in joint coordinates (33) through the platform terms
    /// (docs/model.md §16) with per-joint damping (canonical order; empty for none):
    /// theta_ddot_a, the terms left in `out` (`AccelerationTerms::accelerations` of `acceleration_terms`).
    fn accelerations(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        tau: &[f64; 3],
        damping: &[f64],
        out: &mut AccelerationTerms,
    ) -> Result<nalgebra::Vector3<f64>, ModelError> {
        if !damping.is_empty() && damping.len() != self.layout().joints() {
            return Err(ModelError::Length {
                what: "damping",
                expected: self.layout().joints(),
                got: damping.len(),
            });
        }
        self.acceleration_terms(psi, rates, out)?;
        out.accelerations(damping, tau)
            .ok_or(ModelError::NonFinite {
                what: "result",
                index: 0,
            })
    }

    /// The same in platform coordinates (docs/model.md §10, §13): t_a_dot and its
    /// Jacobians with respect to psi, t_a and tau_P. Fails only on bad input.
    fn platform_dynamics_jacobian(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        tau: &[f64; 3],
        out: &mut DynamicsJacobian,
    ) -> Result<(), ModelError>;
}

/// Helpers of the generated code; not part of the public API.
#[doc(hidden)]
pub mod __private {
    #[cfg(feature = "std")]
    use crate::{Layout, ModelError};

    pub use crate::pairs::{into_lanes, lane, lane_accelerations, lanes_or_scalar};
    pub use crate::solve::regular_accelerations;
    pub use crate::sqrt::sqrt;
    pub use crate::trig::{sin_cos, sin_cos_array, sin_cos_x2};
    pub use crate::trig_f32::sin_cos_f32;
    pub use wide::{f64x2, CmpGt};

    #[cfg(feature = "std")]
    /// Checks a state's steering angles and rates: length n and every number finite.
    pub fn check_state(layout: &Layout, psi: &[f64], rates: &[f64; 3]) -> Result<(), ModelError> {
        if psi.len() != layout.n() {
            return Err(ModelError::Length {
                what: "psi",
                expected: layout.n(),
                got: psi.len(),
            });
        }
        if let Some(i) = psi.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "psi",
                index: i,
            });
        }
        if let Some(i) = rates.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "rates",
                index: i,
            });
        }
        Ok(())
    }
}
