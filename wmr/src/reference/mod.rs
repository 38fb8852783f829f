//! The numeric reference path: docs/model.md §4 and §5 with nalgebra, LU and dual numbers.
//!
//! It shares nothing with the symbolic engine beyond the parsed `wmr_derive::Vehicle`:
//! J_a, J_b (10) and Sa, Sb (29) are assembled from their definitions, J_b is
//! factored with LU, and the derivatives along the motion (14, 31) come from
//! forward-mode automatic differentiation (`num_dual::Dual64`), with each
//! psi_j carrying psi_dot_j and the heading carrying w, so that the derivatives
//! of the N-component Sa and Sb include the rotation of the frame.
//!
//! Modules: `rates` (the full rate vector q and its split), `geometry` (u_i,
//! e_i, a_i at a heading), `kinematics` ((V_i), J_a, J_b, cond_2), `twists`
//! (Sa, Sb), `inertia` (M, W), `state` (the assembly of every matrix).

pub mod geometry;
pub mod gravity;
pub mod inertia;
pub mod jacobian;
pub mod kinematics;
pub mod platform;
pub mod rates;
pub mod state;
pub mod twists;

use nalgebra::DMatrix;
use wmr_derive::Vehicle;
use wmr_model::__private::check_state;
use wmr_model::{
    AccelerationTerms, DynamicsJacobian, DynamicsTerms, Evaluation, Layout, Model, ModelError,
    PathTerms, PlatformEvaluation, PlatformTerms,
};

pub use rates::Split;
pub use state::{State, COND_LIMIT};

/// The numeric reference model of one vehicle, built from its parsed description.
pub struct Reference {
    name: String,
    layout: Layout,
    vehicle: Vehicle,
    split: Split,
}

impl Reference {
    /// A reference model of a parsed vehicle.
    pub fn new(vehicle: &Vehicle) -> Self {
        let layout = vehicle.layout();
        Reference {
            name: vehicle.name.clone(),
            split: Split::new(&layout),
            layout,
            vehicle: vehicle.clone(),
        }
    }

    /// The vehicle this model was built from.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Where theta_dot_a and theta_dot_b sit in the full rate vector q (docs/model.md §3).
    pub fn split(&self) -> &Split {
        &self.split
    }

    /// Every matrix at a state, twists in N components at beta = 0 (10-31).
    pub fn state(&self, psi: &[f64], rates: &[f64; 3]) -> Result<State, ModelError> {
        self.state_at_heading(0.0, psi, rates)
    }

    /// Every platform-coordinate matrix (docs/model.md §10) at steering angles psi and twist t_a.
    pub fn platform_state(
        &self,
        psi: &[f64],
        t_a: &[f64; 3],
    ) -> Result<platform::PlatformState, ModelError> {
        check_state(&self.layout, psi, t_a)?;
        platform::assemble(&self.vehicle, &self.split, psi, t_a)
    }

    /// Every matrix at a state with T, T_dot, Sa, Sb, M and W in N components at heading beta (10-31).
    pub fn state_at_heading(
        &self,
        beta: f64,
        psi: &[f64],
        rates: &[f64; 3],
    ) -> Result<State, ModelError> {
        check_state(&self.layout, psi, rates)?;
        if self.layout.independent().is_none() {
            return Err(ModelError::NoIndependentSet);
        }
        if !beta.is_finite() {
            return Err(ModelError::NonFinite {
                what: "beta",
                index: 0,
            });
        }
        state::assemble(&self.vehicle, &self.split, beta, psi, rates)
    }

    /// J_a and J_b (10) at psi, unchecked (they exist at every configuration, singular or not).
    pub fn jacobians(&self, psi: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        kinematics::jacobians::<f64>(&self.vehicle, &self.split, psi)
    }

    /// The 2-norm condition number of J_b (10) at psi, from its SVD; infinite when singular.
    pub fn cond_jb(&self, psi: &[f64]) -> f64 {
        kinematics::condition_number(&self.jacobians(psi).1)
    }

    /// Sa and Sb (29) at heading beta and steering angles psi, N components.
    pub fn sa_sb(&self, beta: f64, psi: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let s = twists::twist_map(&self.vehicle, &self.split, beta, psi);
        (self.split.columns_a(&s), self.split.columns_b(&s))
    }

    /// M (20) at heading beta and steering angles psi, N components.
    pub fn mass_matrix(&self, beta: f64, psi: &[f64]) -> DMatrix<f64> {
        inertia::mass_matrix(&self.vehicle, beta, psi)
    }

    /// W (22) of a stacked twist t.
    pub fn angular_velocity_matrix(&self, twist: &nalgebra::DVector<f64>) -> DMatrix<f64> {
        inertia::angular_velocity_matrix(twist)
    }
}

impl Model for Reference {
    fn name(&self) -> &str {
        &self.name
    }

    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn evaluate(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut Evaluation,
    ) -> Result<(), ModelError> {
        let s = self.state(psi, rates)?;
        out.j_a = s.j_a;
        out.j_b = s.j_b;
        out.g = s.g;
        out.h = s.h;
        out.tp = s.tp;
        out.tp_dot = s.tp_dot;
        out.t = s.t;
        out.t_dot = s.t_dot;
        out.inertia = s.inertia;
        out.c = s.c;
        out.c_rates = s.c_rates;
        Ok(())
    }

    fn dynamics(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut DynamicsTerms,
    ) -> Result<(), ModelError> {
        let s = self.state(psi, rates)?;
        out.g = s.g;
        out.tp = s.tp;
        out.inertia = s.inertia;
        out.c_rates = s.c_rates;
        Ok(())
    }

    fn path_terms(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut PathTerms,
    ) -> Result<(), ModelError> {
        let s = self.state(psi, rates)?;
        out.g = s.g;
        out.tp = s.tp;
        out.tp_dot = s.tp_dot;
        out.inertia = s.inertia;
        out.c_rates = s.c_rates;
        Ok(())
    }

    fn platform_evaluate(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        out: &mut PlatformEvaluation,
    ) -> Result<(), ModelError> {
        let s = self.platform_state(psi, twist)?;
        out.q = s.q;
        out.t = s.t;
        out.t_dot = s.t_dot;
        out.inertia = s.inertia;
        out.c = s.c;
        out.c_rates = s.c_rates;
        Ok(())
    }

    fn platform_gravity(&self, psi: &[f64]) -> Result<nalgebra::Matrix3x2<f64>, ModelError> {
        let s = self.platform_state(psi, &[0.0; 3])?;
        Ok(inertia::gravity_map(&self.vehicle, &s.t))
    }

    fn gravity(&self, psi: &[f64]) -> Result<nalgebra::Matrix3x2<f64>, ModelError> {
        let s = self.state(psi, &[0.0; 3])?;
        Ok(inertia::gravity_map(&self.vehicle, &s.t))
    }

    fn gravity_jacobian(
        &self,
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<(nalgebra::Vector3<f64>, DMatrix<f64>), ModelError> {
        check_state(&self.layout, psi, &[0.0; 3])?;
        let rows = self
            .layout
            .independent()
            .ok_or(ModelError::NoIndependentSet)?
            .map(|j| j.canonical());
        state::check_conditioning(&self.jacobians(psi).1)?;
        gravity::gravity_jacobian(&self.vehicle, &self.split, psi, g_body, Some(rows))
    }

    fn platform_gravity_jacobian(
        &self,
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<(nalgebra::Vector3<f64>, DMatrix<f64>), ModelError> {
        check_state(&self.layout, psi, &[0.0; 3])?;
        gravity::gravity_jacobian(&self.vehicle, &self.split, psi, g_body, None)
    }

    fn platform_dynamics(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        out: &mut PlatformTerms,
    ) -> Result<(), ModelError> {
        let s = self.platform_state(psi, twist)?;
        out.q = s.q;
        out.inertia = s.inertia;
        out.c_rates = s.c_rates;
        Ok(())
    }

    /// P_a as the rows of the independent joints in Q = E_P (docs/model.md §10), t_a from
    /// P_a t_a = theta_dot_a by LU, the platform state at t_a and h = P_a_dot t_a from its
    /// Q_dot (dual numbers), after the conditioning check of every joint-coordinate result: an
    /// independent route to every term.
    fn acceleration_terms(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut AccelerationTerms,
    ) -> Result<(), ModelError> {
        check_state(&self.layout, psi, rates)?;
        let independent = self
            .layout
            .independent()
            .ok_or(ModelError::NoIndependentSet)?;
        if !out.fits(self.layout.n()) {
            return Err(ModelError::Length {
                what: "acceleration-terms buffer (units)",
                expected: self.layout.n(),
                got: out.n(),
            });
        }
        state::check_conditioning(&self.jacobians(psi).1)?;
        let rows = independent.map(|j| j.canonical());
        let q = platform::expansion::<f64>(&self.vehicle, &self.split, psi);
        let pa = nalgebra::Matrix3::from_fn(|r, k| q[(rows[r], k)]);
        let twist =
            pa.lu()
                .solve(&nalgebra::Vector3::from(*rates))
                .ok_or(ModelError::IllConditioned {
                    cond: f64::INFINITY,
                    limit: COND_LIMIT,
                })?;
        let p = self.platform_state(psi, &[twist[0], twist[1], twist[2]])?;
        let joint_rates = &p.q * twist;
        out.twist = twist;
        out.joint_rates.copy_from_slice(joint_rates.as_slice());
        out.q.copy_from(&p.q);
        out.platform_inertia = p.inertia;
        out.c_rates = p.c_rates;
        out.pa = pa;
        out.turning = nalgebra::Matrix3::from_fn(|r, k| p.q_dot[(rows[r], k)]) * twist;
        Ok(())
    }

    fn dynamics_jacobian(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        tau: &[f64; 3],
        out: &mut DynamicsJacobian,
    ) -> Result<(), ModelError> {
        self.jacobian_checks(psi, rates, tau, out)?;
        if self.layout.independent().is_none() {
            return Err(ModelError::NoIndependentSet);
        }
        // The same conditioning limit as every other joint-coordinate result of the reference.
        state::check_conditioning(&self.jacobians(psi).1)?;
        jacobian::dynamics_jacobian(&self.vehicle, &self.split, psi, rates, tau, true, out)
    }

    fn platform_dynamics_jacobian(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        tau: &[f64; 3],
        out: &mut DynamicsJacobian,
    ) -> Result<(), ModelError> {
        self.jacobian_checks(psi, twist, tau, out)?;
        jacobian::dynamics_jacobian(&self.vehicle, &self.split, psi, twist, tau, false, out)
    }
}

impl Reference {
    /// The input checks of the Jacobians (docs/model.md §13): lengths, finiteness, buffer shape.
    fn jacobian_checks(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        tau: &[f64; 3],
        out: &DynamicsJacobian,
    ) -> Result<(), ModelError> {
        check_state(&self.layout, psi, rates)?;
        if let Some(index) = tau.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite { what: "tau", index });
        }
        if !out.fits(self.layout.n()) {
            return Err(ModelError::Length {
                what: "dynamics Jacobian buffer (units)",
                expected: self.layout.n(),
                got: out.n(),
            });
        }
        Ok(())
    }
}
