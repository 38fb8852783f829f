//! Inverse dynamics (16, 32) and forward dynamics (33), open and closed loop.

use nalgebra::{Matrix3, Vector3};
use wmr_model::{DynamicsTerms, Layout, Model, PathTerms};

use super::integrate::System;
use super::kinematics::{pose_rates, solve_tp};
use super::manoeuvre::Manoeuvre;
use super::state::StateLayout;
use super::SimError;

/// One point of the inverse-kinematics path: rates (15), accelerations (16), torques (32).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// theta_dot_a (15).
    pub rates: [f64; 3],
    /// theta_ddot_a (16).
    pub accelerations: [f64; 3],
    /// tau (32).
    pub tau: [f64; 3],
}

/// The damping coefficients of every joint (canonical order, docs/model.md §5), one per joint.
fn per_joint(layout: &Layout, damping: &[f64]) -> Vec<f64> {
    assert_eq!(
        damping.len(),
        layout.joints(),
        "one damping coefficient per joint"
    );
    damping.to_vec()
}

/// Inverse kinematics of rates and accelerations (15, 16) and inverse dynamics (32)
/// at a state, with buffers sized once.
pub struct InverseDynamics<'a> {
    model: &'a dyn Model,
    damping: Vec<f64>,
    terms: DynamicsTerms,
    path: PathTerms,
    joint_rates: Vec<f64>,
}

impl<'a> InverseDynamics<'a> {
    /// Inverse dynamics on a model with per-joint viscous damping (canonical order, docs/model.md §5).
    pub fn new(model: &'a dyn Model, damping: &[f64]) -> Self {
        let layout = model.layout();
        InverseDynamics {
            model,
            damping: per_joint(layout, damping),
            terms: DynamicsTerms::new(layout.units()),
            path: PathTerms::new(layout.units()),
            joint_rates: vec![0.0; layout.joints()],
        }
    }

    /// theta_dot_a = Tp^-1 t_a (15), theta_ddot_a = Tp^-1 (t_a_dot - Tp_dot theta_dot_a) (16),
    /// tau = I theta_ddot_a - C theta_dot_a - delta (32) at steering angles psi.
    pub fn solve(
        &mut self,
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
        psi: &[f64],
    ) -> Result<PathPoint, SimError> {
        self.model.dynamics(psi, &[0.0; 3], &mut self.terms)?;
        let r = solve_tp(&self.terms.tp, &Vector3::from(*twist))?;
        let rates = [r[0], r[1], r[2]];
        self.model.path_terms(psi, &rates, &mut self.path)?;
        let p = &self.path;
        let a = solve_tp(&p.tp, &(Vector3::from(*twist_dot) - p.tp_dot * r))?;
        let layout = self.model.layout();
        layout.joint_rates(&p.g, &rates, &mut self.joint_rates);
        let delta = layout.dissipation(&p.g, &self.damping, &self.joint_rates);
        let tau = p.inertia * a - p.c_rates - delta;
        Ok(PathPoint {
            rates,
            accelerations: [a[0], a[1], a[2]],
            tau: [tau[0], tau[1], tau[2]],
        })
    }

    /// All joint rates E theta_dot_a of the last [`solve`](Self::solve), canonical order.
    pub fn joint_rates(&self) -> &[f64] {
        &self.joint_rates
    }

    /// G, Tp, Tp_dot, I and C theta_dot_a (11, 13, 14, 28) of the last [`solve`](Self::solve).
    pub fn terms(&self) -> &PathTerms {
        &self.path
    }

    /// The joint layout, which maps theta_dot_a and G to all joint rates (E).
    pub fn layout(&self) -> &Layout {
        self.model.layout()
    }
}

/// Forward dynamics at a state (33): theta_ddot_a = I^-1 (C theta_dot_a + tau + delta).
pub struct ForwardStep<'a> {
    model: &'a dyn Model,
    damping: Vec<f64>,
    terms: DynamicsTerms,
    joint_rates: Vec<f64>,
}

impl<'a> ForwardStep<'a> {
    /// Forward dynamics on a model with per-joint viscous damping (canonical order).
    pub fn new(model: &'a dyn Model, damping: &[f64]) -> Self {
        let layout = model.layout();
        ForwardStep {
            model,
            damping: per_joint(layout, damping),
            terms: DynamicsTerms::new(layout.units()),
            joint_rates: vec![0.0; layout.joints()],
        }
    }

    /// Evaluates the model at (psi, theta_dot_a): G, Tp, I, C theta_dot_a (11, 13, 28) and E theta_dot_a.
    pub fn evaluate(&mut self, psi: &[f64], rates: &[f64; 3]) -> Result<(), SimError> {
        self.model.dynamics(psi, rates, &mut self.terms)?;
        self.model
            .layout()
            .joint_rates(&self.terms.g, rates, &mut self.joint_rates);
        Ok(())
    }

    /// I^-1 (C theta_dot_a + tau + delta) (33) at the last evaluated state.
    pub fn accelerations(&self, tau: &Vector3<f64>) -> Result<Vector3<f64>, SimError> {
        let delta =
            self.model
                .layout()
                .dissipation(&self.terms.g, &self.damping, &self.joint_rates);
        let chol = self
            .terms
            .inertia
            .cholesky()
            .ok_or(SimError::NotPositiveDefinite { what: "I (28)" })?;
        Ok(chol.solve(&(self.terms.c_rates + tau + delta)))
    }

    /// I (28) at the last evaluated state.
    pub fn inertia(&self) -> &Matrix3<f64> {
        &self.terms.inertia
    }

    /// Tp (13) at the last evaluated state.
    pub fn tp(&self) -> &Matrix3<f64> {
        &self.terms.tp
    }

    /// E theta_dot_a at the last evaluated state, canonical order.
    pub fn joint_rates(&self) -> &[f64] {
        &self.joint_rates
    }

    /// The joint layout.
    pub fn layout(&self) -> &Layout {
        self.model.layout()
    }
}

/// How forward dynamics is driven (docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// tau = tau_ID(t).
    OpenLoop,
    /// tau = tau_ID(t) + I(psi) (Kp (theta_a_ref - theta_a) + Kd (theta_dot_a_ref - theta_dot_a)).
    ComputedTorque {
        /// Kp, s^-2.
        kp: f64,
        /// Kd, s^-1.
        kd: f64,
    },
}

/// Forward dynamics (33) driven by inverse-dynamics torques (32), integrated together with
/// the inverse-kinematics path (15, 17, 18) so that the reference is exact at every stage time.
///
/// State: a forward state `[X, Y, beta, theta_1..n, psi_1..n, theta_dot_a (3)]`, then a path
/// state `[X, Y, beta, theta_1..n, psi_1..n]` of the reference ([`StateLayout`]).
pub struct ForwardDynamics<'a> {
    manoeuvre: &'a Manoeuvre,
    drive: Drive,
    inverse: InverseDynamics<'a>,
    forward: ForwardStep<'a>,
    run: StateLayout,
    path: StateLayout,
}

impl<'a> ForwardDynamics<'a> {
    /// The augmented system of a manoeuvre on a model.
    pub fn new(
        model: &'a dyn Model,
        damping: &[f64],
        manoeuvre: &'a Manoeuvre,
        drive: Drive,
    ) -> Self {
        let n = model.layout().units();
        ForwardDynamics {
            manoeuvre,
            drive,
            inverse: InverseDynamics::new(model, damping),
            forward: ForwardStep::new(model, damping),
            run: StateLayout::forward(n),
            path: StateLayout::path(n),
        }
    }

    /// The layout of the forward part of the state: pose, 2n angles, 3 rates.
    pub fn forward_state(&self) -> StateLayout {
        self.run
    }

    /// The initial state: both parts at the path's start, theta_dot_a from (15).
    pub fn initial_state(&mut self, pose: [f64; 3], psi0: &[f64]) -> Result<Vec<f64>, SimError> {
        let p = self.inverse.solve(
            &self.manoeuvre.twist(0.0),
            &self.manoeuvre.twist_dot(0.0),
            psi0,
        )?;
        let mut y = vec![0.0; self.dim()];
        let (run, path) = y.split_at_mut(self.run.len());
        for (layout, part) in [(self.run, run), (self.path, path)] {
            layout.pose_mut(part).copy_from_slice(&pose);
            layout.psi_mut(part).copy_from_slice(psi0);
        }
        self.run.speeds_mut(&mut y).copy_from_slice(&p.rates);
        Ok(y)
    }
}

impl System for ForwardDynamics<'_> {
    type Error = SimError;

    fn dim(&self) -> usize {
        self.run.len() + self.path.len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimError> {
        let (fd, ik) = y.split_at(self.run.len());
        let (dfd, dik) = dy.split_at_mut(self.run.len());
        // The reference path.
        let twist = self.manoeuvre.twist(t);
        let point = self
            .inverse
            .solve(&twist, &self.manoeuvre.twist_dot(t), self.path.psi(ik))?;
        self.path
            .pose_mut(dik)
            .copy_from_slice(&pose_rates(&twist, self.path.pose(ik)[2]));
        self.path.set_joint_rates(dik, self.inverse.joint_rates());
        // The forward run.
        let rates = self.run.speeds(fd);
        self.forward.evaluate(self.run.psi(fd), &rates)?;
        let mut acc = self.forward.accelerations(&Vector3::from(point.tau))?;
        if let Drive::ComputedTorque { kp, kd } = self.drive {
            // I^-1 (tau_ID + I u + ...) = I^-1 (tau_ID + ...) + u.
            for (k, j) in self.forward.layout().independent().iter().enumerate() {
                let error = self.path.angle(ik, *j) - self.run.angle(fd, *j);
                acc[k] += kp * error + kd * (point.rates[k] - rates[k]);
            }
        }
        let ta = self.forward.tp() * Vector3::from(rates);
        self.run
            .pose_mut(dfd)
            .copy_from_slice(&pose_rates(&[ta[0], ta[1], ta[2]], self.run.pose(fd)[2]));
        self.run.set_joint_rates(dfd, self.forward.joint_rates());
        self.run.speeds_mut(dfd).copy_from_slice(acc.as_slice());
        Ok(())
    }
}
