//! Inverse dynamics (16, 32) and forward dynamics (33), open and closed loop.

use nalgebra::{Matrix3, Vector3};
use wmr_model::{DynamicsTerms, Evaluation, Model};

use super::integrate::System;
use super::kinematics::{pose_rates, solve_tp, RateMap, Source};
use super::manoeuvre::Manoeuvre;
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

/// The damping coefficients of every joint (canonical order, section 5), one per joint.
fn per_joint(layout: &wmr_model::Layout, damping: &[f64]) -> Vec<f64> {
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
    map: RateMap,
    damping: Vec<f64>,
    terms: DynamicsTerms,
    eval: Evaluation,
    joint_rates: Vec<f64>,
}

impl<'a> InverseDynamics<'a> {
    /// Inverse dynamics on a model with per-joint viscous damping (canonical order, section 5).
    pub fn new(model: &'a dyn Model, damping: &[f64]) -> Self {
        let layout = model.layout();
        InverseDynamics {
            model,
            map: RateMap::new(layout),
            damping: per_joint(layout, damping),
            terms: DynamicsTerms::new(layout.units()),
            eval: Evaluation::new(layout.units()),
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
        self.model.evaluate(psi, &rates, &mut self.eval)?;
        let a = solve_tp(
            &self.eval.tp,
            &(Vector3::from(*twist_dot) - self.eval.tp_dot * r),
        )?;
        self.map
            .joint_rates(&self.eval.g, &rates, &mut self.joint_rates);
        let delta = self
            .map
            .dissipation(&self.eval.g, &self.damping, &self.joint_rates);
        let tau = self.eval.inertia * a - self.eval.c_rates - delta;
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

    /// The full evaluation (10-31) of the last [`solve`](Self::solve).
    pub fn evaluation(&self) -> &Evaluation {
        &self.eval
    }

    /// The rate map E.
    pub fn rate_map(&self) -> &RateMap {
        &self.map
    }
}

/// Forward dynamics at a state (33): theta_ddot_a = I^-1 (C theta_dot_a + tau + delta).
pub struct ForwardStep<'a> {
    model: &'a dyn Model,
    map: RateMap,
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
            map: RateMap::new(layout),
            damping: per_joint(layout, damping),
            terms: DynamicsTerms::new(layout.units()),
            joint_rates: vec![0.0; layout.joints()],
        }
    }

    /// Evaluates the model at (psi, theta_dot_a): G, Tp, I, C theta_dot_a (11, 13, 28) and E theta_dot_a.
    pub fn evaluate(&mut self, psi: &[f64], rates: &[f64; 3]) -> Result<(), SimError> {
        self.model.dynamics(psi, rates, &mut self.terms)?;
        self.map
            .joint_rates(&self.terms.g, rates, &mut self.joint_rates);
        Ok(())
    }

    /// I^-1 (C theta_dot_a + tau + delta) (33) at the last evaluated state.
    pub fn accelerations(&self, tau: &Vector3<f64>) -> Result<Vector3<f64>, SimError> {
        let delta = self
            .map
            .dissipation(&self.terms.g, &self.damping, &self.joint_rates);
        let chol = self
            .terms
            .inertia
            .cholesky()
            .ok_or(SimError::NotPositiveDefinite)?;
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

    /// The rate map E.
    pub fn rate_map(&self) -> &RateMap {
        &self.map
    }
}

/// How forward dynamics is driven (section 8).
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
/// State: `[X, Y, beta, theta_1..n, psi_1..n, theta_dot_a (3)]` of the forward run, then
/// `[X, Y, beta, theta_1..n, psi_1..n]` of the reference path.
pub struct ForwardDynamics<'a> {
    manoeuvre: &'a Manoeuvre,
    drive: Drive,
    inverse: InverseDynamics<'a>,
    forward: ForwardStep<'a>,
    independent_angles: [usize; 3],
}

impl<'a> ForwardDynamics<'a> {
    /// The augmented system of a manoeuvre on a model.
    pub fn new(
        model: &'a dyn Model,
        damping: &[f64],
        manoeuvre: &'a Manoeuvre,
        drive: Drive,
    ) -> Self {
        let map = RateMap::new(model.layout());
        let mut independent_angles = [0; 3];
        for (c, s) in map.sources().iter().enumerate() {
            if let Source::Independent(k) = *s {
                independent_angles[k] = map.angle_index(c);
            }
        }
        ForwardDynamics {
            manoeuvre,
            drive,
            inverse: InverseDynamics::new(model, damping),
            forward: ForwardStep::new(model, damping),
            independent_angles,
        }
    }

    /// Length of the forward part of the state: pose, 2n angles, 3 rates.
    pub fn forward_dim(&self) -> usize {
        6 + 2 * self.forward.rate_map().units()
    }

    /// The initial state: both parts at the path's start, theta_dot_a from (15).
    pub fn initial_state(&mut self, pose: [f64; 3], psi0: &[f64]) -> Result<Vec<f64>, SimError> {
        let n = psi0.len();
        let p = self.inverse.solve(
            &self.manoeuvre.twist(0.0),
            &self.manoeuvre.twist_dot(0.0),
            psi0,
        )?;
        let mut y = vec![0.0; self.dim()];
        let mut angles = vec![0.0; 2 * n];
        angles[n..].copy_from_slice(psi0);
        for part in [0, self.forward_dim()] {
            y[part..part + 3].copy_from_slice(&pose);
            y[part + 3..part + 3 + 2 * n].copy_from_slice(&angles);
        }
        y[3 + 2 * n..6 + 2 * n].copy_from_slice(&p.rates);
        Ok(y)
    }
}

impl System for ForwardDynamics<'_> {
    type Error = SimError;

    fn dim(&self) -> usize {
        self.forward_dim() + 3 + 2 * self.forward.rate_map().units()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimError> {
        let n = self.forward.rate_map().units();
        let f = self.forward_dim();
        let (fd, ik) = y.split_at(f);
        let (dfd, dik) = dy.split_at_mut(f);
        // The reference path.
        let twist = self.manoeuvre.twist(t);
        let point =
            self.inverse
                .solve(&twist, &self.manoeuvre.twist_dot(t), &ik[3 + n..3 + 2 * n])?;
        dik[..3].copy_from_slice(&pose_rates(&twist, ik[2]));
        let map = self.inverse.rate_map();
        for c in 0..2 * n {
            dik[3 + map.angle_index(c)] = self.inverse.joint_rates()[c];
        }
        // The forward run.
        let rates = [fd[3 + 2 * n], fd[4 + 2 * n], fd[5 + 2 * n]];
        self.forward.evaluate(&fd[3 + n..3 + 2 * n], &rates)?;
        let mut acc = self.forward.accelerations(&Vector3::from(point.tau))?;
        if let Drive::ComputedTorque { kp, kd } = self.drive {
            // I^-1 (tau_ID + I u + ...) = I^-1 (tau_ID + ...) + u.
            for k in 0..3 {
                let a = self.independent_angles[k];
                acc[k] += kp * (ik[3 + a] - fd[3 + a]) + kd * (point.rates[k] - rates[k]);
            }
        }
        let tp = self.forward.tp();
        let ta = tp * Vector3::from(rates);
        dfd[..3].copy_from_slice(&pose_rates(&[ta[0], ta[1], ta[2]], fd[2]));
        let map = self.forward.rate_map();
        for c in 0..2 * n {
            dfd[3 + map.angle_index(c)] = self.forward.joint_rates()[c];
        }
        dfd[3 + 2 * n..6 + 2 * n].copy_from_slice(acc.as_slice());
        Ok(())
    }
}
