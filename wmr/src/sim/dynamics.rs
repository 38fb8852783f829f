//! Inverse dynamics (16, 32) and forward dynamics (33), open and closed loop.

use nalgebra::{DMatrix, Vector3};
use wmr_model::{
    cofactor_solve3, AccelerationTerms, DynamicsTerms, Layout, Model, PathTerms, PlatformTerms,
};

use super::SimError;
use crate::loads::distribute::Distribution;
use crate::manoeuvre::ground::platform_weight;
use crate::manoeuvre::Manoeuvre;
use crate::sim::coordinates::Coordinates;
use crate::sim::damping::{platform_force, Damping};
use crate::sim::integrate::System;
use crate::sim::state::StateLayout;
use crate::sim::tracked::{TrackedPath, TrackedPoint};
use crate::sim::twist::{platform_joint_rates, pose_rates_at, solve_tp};

/// One point of the inverse-kinematics path: speeds (15), their rates (16) and the
/// generalized forces (32); in platform coordinates t_a, t_a_dot and tau_P.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// theta_dot_a (15), or t_a.
    pub rates: [f64; 3],
    /// theta_ddot_a (16), or t_a_dot.
    pub accelerations: [f64; 3],
    /// tau (32), or tau_P.
    pub tau: [f64; 3],
}

/// Inverse kinematics of rates and accelerations (15, 16) and inverse dynamics (32)
/// at a state, with buffers sized once; in platform coordinates the speeds are t_a
/// itself and tau is the platform generalized force (docs/model.md §10).
pub struct InverseDynamics<'a> {
    model: &'a dyn Model,
    coordinates: Coordinates,
    damping: Damping,
    terms: DynamicsTerms,
    path: PathTerms,
    platform: PlatformTerms,
    joint_rates: Vec<f64>,
}

impl<'a> InverseDynamics<'a> {
    /// Inverse dynamics in joint coordinates with per-joint viscous damping (canonical order).
    pub fn new(model: &'a dyn Model, damping: &[f64]) -> Self {
        Self::in_coordinates(Coordinates::Joints, model, damping)
    }

    /// Inverse dynamics in the given coordinates.
    pub fn in_coordinates(coordinates: Coordinates, model: &'a dyn Model, damping: &[f64]) -> Self {
        let layout = model.layout();
        InverseDynamics {
            model,
            coordinates,
            damping: Damping::new(layout, damping),
            terms: DynamicsTerms::new(layout.n()),
            path: PathTerms::new(layout.n()),
            platform: PlatformTerms::new(layout.n()),
            joint_rates: vec![0.0; layout.joints()],
        }
    }

    /// The speeds, their rates and the generalized forces at a path point with steering psi:
    /// in joint coordinates theta_dot_a = Tp^-1 t_a (15), theta_ddot_a = Tp^-1 (t_a_dot -
    /// Tp_dot theta_dot_a) (16), tau = I theta_ddot_a - C theta_dot_a - delta (32); in
    /// platform coordinates tau_P = I_P t_a_dot - C_P t_a + Q^T D Q t_a.
    pub fn solve(
        &mut self,
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
        psi: &[f64],
    ) -> Result<PathPoint, SimError> {
        self.solve_on_slope(twist, twist_dot, psi, &[0.0; 2])
    }

    /// [`solve`](Self::solve) on a slope whose in-plane gravity in platform axes is `g_body`
    /// (docs/model.md §19): the forces less gamma = Tp^T Gamma_P g_B, or less gamma_P.
    pub fn solve_on_slope(
        &mut self,
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<PathPoint, SimError> {
        match self.coordinates {
            Coordinates::Joints => self.solve_joints(twist, twist_dot, psi, g_body),
            Coordinates::Platform => self.solve_platform(twist, twist_dot, psi, g_body),
        }
    }

    fn solve_joints(
        &mut self,
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<PathPoint, SimError> {
        let tp = self.model.tp(psi, &mut self.terms)?;
        let r = solve_tp(&tp, &Vector3::from(*twist))?;
        let rates = [r[0], r[1], r[2]];
        self.model.path_terms(psi, &rates, &mut self.path)?;
        let p = &self.path;
        let a = solve_tp(&p.tp, &(Vector3::from(*twist_dot) - p.tp_dot * r))?;
        let layout = self.model.layout();
        layout.joint_rates(&p.g, &rates, &mut self.joint_rates);
        let mut tau =
            p.inertia * a - p.c_rates - self.damping.joints(layout, &p.g, &self.joint_rates);
        if let Some(gamma) = platform_weight(self.model, psi, g_body)? {
            tau -= p.tp.transpose() * gamma;
        }
        Ok(PathPoint {
            rates,
            accelerations: [a[0], a[1], a[2]],
            tau: [tau[0], tau[1], tau[2]],
        })
    }

    fn solve_platform(
        &mut self,
        twist: &[f64; 3],
        twist_dot: &[f64; 3],
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<PathPoint, SimError> {
        let tau = platform_force(
            self.model,
            &self.damping,
            (&mut self.platform, &mut self.joint_rates),
            (twist, twist_dot),
            psi,
            g_body,
        )?;
        Ok(PathPoint {
            rates: *twist,
            accelerations: *twist_dot,
            tau: [tau[0], tau[1], tau[2]],
        })
    }

    /// B of the last [`solve`](Self::solve), 3 x 2n: `B x = tau` for the joint torques x
    /// (canonical order): E^T from G (37) in joint coordinates, Q^T in platform coordinates.
    pub fn b_matrix(&self) -> DMatrix<f64> {
        match self.coordinates {
            Coordinates::Joints => self.model.layout().e_matrix(&self.path.g).transpose(),
            Coordinates::Platform => self.platform.q.transpose(),
        }
    }

    /// All joint rates of the last [`solve`](Self::solve), canonical order.
    pub fn joint_rates(&self) -> &[f64] {
        &self.joint_rates
    }

    /// G, Tp, Tp_dot, I and C theta_dot_a (11, 13, 14, 28) of the last joint-coordinate solve.
    pub fn terms(&self) -> &PathTerms {
        &self.path
    }

    /// The joint layout, which maps theta_dot_a and G to all joint rates (E).
    pub fn layout(&self) -> &Layout {
        self.model.layout()
    }

    /// The coordinates in use.
    pub fn coordinates(&self) -> Coordinates {
        self.coordinates
    }
}

/// Forward dynamics at a state (33): theta_ddot_a = I^-1 (C theta_dot_a + tau + delta), or in
/// platform coordinates t_a_dot = I_P^-1 (C_P t_a + tau_P + delta_P) (docs/model.md §10). Both
/// go through the platform terms: in joint coordinates t_a = Tp theta_dot_a, the platform
/// accelerations with tau_P = P_a^T tau, and theta_ddot_a = P_a t_a_dot + P_a_dot t_a, so I is never
/// formed (`wmr_model::joint_accelerations`, docs/model.md §16).
pub struct ForwardAccelerations<'a> {
    model: &'a dyn Model,
    coordinates: Coordinates,
    damping: Damping,
    terms: AccelerationTerms,
    platform: PlatformTerms,
    joint_rates: Vec<f64>,
}

impl<'a> ForwardAccelerations<'a> {
    /// Forward dynamics in joint coordinates with per-joint viscous damping (canonical order).
    pub fn new(model: &'a dyn Model, damping: &[f64]) -> Self {
        Self::in_coordinates(Coordinates::Joints, model, damping)
    }

    /// Forward dynamics in the given coordinates.
    pub fn in_coordinates(coordinates: Coordinates, model: &'a dyn Model, damping: &[f64]) -> Self {
        let layout = model.layout();
        ForwardAccelerations {
            model,
            coordinates,
            damping: Damping::new(layout, damping),
            terms: AccelerationTerms::new(layout.n()),
            platform: PlatformTerms::new(layout.n()),
            joint_rates: vec![0.0; layout.joints()],
        }
    }

    /// Evaluates the model at (psi, speeds): t_a = Tp theta_dot_a, Q, I_P, C_P t_a, P_a and
    /// P_a_dot t_a with every joint rate, or in platform coordinates Q, I_P, C_P t_a and Q t_a.
    pub fn evaluate(&mut self, psi: &[f64], speeds: &[f64; 3]) -> Result<(), SimError> {
        match self.coordinates {
            Coordinates::Joints => {
                self.model
                    .acceleration_terms(psi, speeds, &mut self.terms)?;
                self.joint_rates.copy_from_slice(&self.terms.joint_rates);
            }
            Coordinates::Platform => {
                self.model
                    .platform_dynamics(psi, speeds, &mut self.platform)?;
                platform_joint_rates(&self.platform.q, speeds, &mut self.joint_rates);
            }
        }
        Ok(())
    }

    /// The generalized accelerations (33) at the last evaluated state for generalized forces tau.
    pub fn accelerations(&self, tau: &Vector3<f64>) -> Result<Vector3<f64>, SimError> {
        self.accelerations_with(tau, None)
    }

    /// The same with the platform force of the weight, gamma_P (docs/model.md §19), where given.
    fn accelerations_with(
        &self,
        tau: &Vector3<f64>,
        weight: Option<Vector3<f64>>,
    ) -> Result<Vector3<f64>, SimError> {
        let not_spd = SimError::NotPositiveDefinite { what: "I_P (28)" };
        let tau3 = [tau[0], tau[1], tau[2]];
        match (self.coordinates, weight) {
            (Coordinates::Joints, None) => self
                .terms
                .accelerations(self.damping.coefficients(), &tau3)
                .ok_or(not_spd),
            (Coordinates::Joints, Some(gamma)) => self
                .terms
                .accelerations_on_slope(self.damping.coefficients(), &tau3, &gamma)
                .ok_or(not_spd),
            (Coordinates::Platform, weight) => {
                let p = &self.platform;
                let delta = self.damping.platform(&p.q, &self.joint_rates);
                let mut force = p.c_rates + tau + delta;
                if let Some(gamma) = weight {
                    force += gamma;
                }
                cofactor_solve3(&p.inertia, &force).ok_or(not_spd)
            }
        }
    }

    /// [`evaluate`](Self::evaluate) and [`accelerations`](Self::accelerations) in one: in joint
    /// coordinates one `Model::accelerations` call, which keeps the terms it solves with out of memory.
    pub fn accelerations_at(
        &mut self,
        psi: &[f64],
        speeds: &[f64; 3],
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>, SimError> {
        self.accelerations_on_slope(psi, speeds, tau, &[0.0; 2])
    }

    /// [`accelerations_at`](Self::accelerations_at) on a slope whose in-plane gravity in platform axes is `g_body`
    /// (docs/model.md §19): gamma_P = Gamma_P g_B joins C_P t_a.
    pub fn accelerations_on_slope(
        &mut self,
        psi: &[f64],
        speeds: &[f64; 3],
        tau: &Vector3<f64>,
        g_body: &[f64; 2],
    ) -> Result<Vector3<f64>, SimError> {
        if let Some(gamma) = platform_weight(self.model, psi, g_body)? {
            self.evaluate(psi, speeds)?;
            return self.accelerations_with(tau, Some(gamma));
        }
        match self.coordinates {
            Coordinates::Joints => {
                let tau = [tau[0], tau[1], tau[2]];
                let damping = self.damping.coefficients();
                let a = self
                    .model
                    .accelerations(psi, speeds, &tau, damping, &mut self.terms)?;
                self.joint_rates.copy_from_slice(&self.terms.joint_rates);
                Ok(a)
            }
            Coordinates::Platform => {
                self.evaluate(psi, speeds)?;
                self.accelerations(tau)
            }
        }
    }

    /// The generalized force of the motor torques x (canonical order) at the last evaluated
    /// state: in platform coordinates `Q^T x`, in joint coordinates `E^T x` (B = E^T, 37),
    /// computed as `P_a^-T Q^T x` since E = Q Tp and Tp = P_a^-1 (docs/model.md §6, §10).
    pub fn motor_force(&self, torques: &[f64]) -> Result<Vector3<f64>, SimError> {
        let q = match self.coordinates {
            Coordinates::Joints => &self.terms.q,
            Coordinates::Platform => &self.platform.q,
        };
        let mut tau_p = Vector3::zeros();
        for (j, x) in torques.iter().enumerate() {
            for k in 0..3 {
                tau_p[k] += q[(j, k)] * x;
            }
        }
        match self.coordinates {
            Coordinates::Joints => Ok(solve_tp(&self.terms.pa.transpose(), &tau_p)?),
            Coordinates::Platform => Ok(tau_p),
        }
    }

    /// [`accelerations_on_slope`](Self::accelerations_on_slope) driven by the 2n motor torques x (canonical
    /// order) rather than by generalized forces: the force is [`motor_force`](Self::motor_force)
    /// at this state.
    pub fn motor_accelerations_on_slope(
        &mut self,
        psi: &[f64],
        speeds: &[f64; 3],
        torques: &[f64],
        g_body: &[f64; 2],
    ) -> Result<Vector3<f64>, SimError> {
        self.evaluate(psi, speeds)?;
        let tau = self.motor_force(torques)?;
        let weight = platform_weight(self.model, psi, g_body)?;
        self.accelerations_with(&tau, weight)
    }

    /// The platform twist t_a at the last evaluated state: Tp theta_dot_a (13), or the speeds.
    pub fn twist(&self, speeds: &[f64; 3]) -> [f64; 3] {
        match self.coordinates {
            Coordinates::Joints => {
                let t = &self.terms.twist;
                [t[0], t[1], t[2]]
            }
            Coordinates::Platform => *speeds,
        }
    }

    /// All joint rates at the last evaluated state, canonical order.
    pub fn joint_rates(&self) -> &[f64] {
        &self.joint_rates
    }

    /// The joint layout.
    pub fn layout(&self) -> &Layout {
        self.model.layout()
    }

    /// The coordinates in use.
    pub fn coordinates(&self) -> Coordinates {
        self.coordinates
    }
}

/// How forward dynamics is driven (docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// tau = tau_ID(t): the generalized forces held as functions of time.
    OpenLoop,
    /// The 2n motor torques x(t) of the split held as functions of time; the generalized
    /// force on the run is `B(psi) x(t)` at the run's own steering psi: `E(psi)^T x(t)`, or
    /// `Q(psi)^T x(t)` in platform coordinates (docs/model.md §8).
    OpenLoopMotors,
    /// tau = tau_ID(t) + I(psi) (Kp (theta_a_ref - theta_a) + Kd (theta_dot_a_ref - theta_dot_a));
    /// in platform coordinates the error is the pose's, in B components (docs/model.md §10).
    ComputedTorque {
        /// Kp, s^-2.
        kp: f64,
        /// Kd, s^-1.
        kd: f64,
    },
}

/// Forward dynamics (33) driven by inverse-dynamics torques (32), integrated together with
/// the inverse-kinematics path (15, 17, 18) so that the reference is exact at every stage time;
/// the path's forces come through the platform terms ([`TrackedPath`]).
///
/// State: a forward state `[X, Y, beta, theta_1..n, psi_1..n, theta_dot_a (3)]`, then a path
/// state `[X, Y, beta, theta_1..n, psi_1..n]` of the reference ([`StateLayout`]).
pub struct ForwardDynamics<'a> {
    manoeuvre: &'a Manoeuvre,
    drive: Drive,
    distribution: Distribution,
    tracked: TrackedPath<'a>,
    forward: ForwardAccelerations<'a>,
    run: StateLayout,
    path: StateLayout,
}

impl<'a> ForwardDynamics<'a> {
    /// The augmented system of a manoeuvre on a model, in joint coordinates.
    pub fn new(
        model: &'a dyn Model,
        damping: &[f64],
        manoeuvre: &'a Manoeuvre,
        drive: Drive,
    ) -> Self {
        Self::in_coordinates(Coordinates::Joints, model, damping, manoeuvre, drive)
    }

    /// The augmented system of a manoeuvre on a model, in the given coordinates.
    pub fn in_coordinates(
        coordinates: Coordinates,
        model: &'a dyn Model,
        damping: &[f64],
        manoeuvre: &'a Manoeuvre,
        drive: Drive,
    ) -> Self {
        let n = model.layout().n();
        ForwardDynamics {
            manoeuvre,
            drive,
            distribution: Distribution::MinimumNorm,
            tracked: TrackedPath::new(coordinates, model, damping),
            forward: ForwardAccelerations::in_coordinates(coordinates, model, damping),
            run: StateLayout::forward(n),
            path: StateLayout::path(n),
        }
    }

    /// The split that gives the motor torques of [`Drive::OpenLoopMotors`] (default the
    /// minimum-norm split, 38).
    pub fn with_distribution(mut self, distribution: Distribution) -> Self {
        self.distribution = distribution;
        self
    }

    /// The computed-torque correction u (docs/model.md §8): I^-1 (tau_ID + I u + ...) =
    /// I^-1 (tau_ID + ...) + u. Joint coordinates: the independent joints' angle and rate
    /// errors; platform coordinates: the pose error in B components and the twist error.
    fn correction(
        &self,
        fd: &[f64],
        ik: &[f64],
        speeds: &[f64; 3],
        point: &TrackedPoint,
    ) -> [f64; 3] {
        let Drive::ComputedTorque { kp, kd } = self.drive else {
            return [0.0; 3];
        };
        let error = match self.forward.coordinates() {
            Coordinates::Joints => {
                // Joint coordinates exist only with an independent set: without one the
                // inverse dynamics has already failed with `NoIndependentSet`.
                let Some(joints) = self.forward.layout().independent() else {
                    return [0.0; 3];
                };
                joints.map(|j| self.path.angle(ik, j) - self.run.angle(fd, j))
            }
            Coordinates::Platform => {
                let (p, r) = (self.run.pose(fd), self.path.pose(ik));
                let (s, c) = p[2].sin_cos();
                let (dx, dy) = (r[0] - p[0], r[1] - p[1]);
                [r[2] - p[2], c * dx + s * dy, -s * dx + c * dy]
            }
        };
        [0, 1, 2].map(|k| kp * error[k] + kd * (point.rates[k] - speeds[k]))
    }

    /// The layout of the forward part of the state: pose, 2n angles, 3 rates.
    pub fn forward_state(&self) -> StateLayout {
        self.run
    }

    /// The initial state: both parts at the path's start, theta_dot_a from (15).
    pub fn initial_state(&mut self, pose: [f64; 3], psi0: &[f64]) -> Result<Vec<f64>, SimError> {
        let p = self.tracked.solve_on_slope(
            &self.manoeuvre.twist(0.0),
            &self.manoeuvre.twist_dot(0.0),
            psi0,
            &self.manoeuvre.ground.g_body(pose[2]),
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
        // Both headings' sines and cosines first, in one call: their latency overlaps the rest.
        let (s, c) = wmr_model::sin_cos_array([self.path.pose(ik)[2], self.run.pose(fd)[2]]);
        // The reference path.
        let twist = self.manoeuvre.twist(t);
        let ground = &self.manoeuvre.ground;
        let point = self.tracked.solve_on_slope(
            &twist,
            &self.manoeuvre.twist_dot(t),
            self.path.psi(ik),
            &ground.g_body(self.path.pose(ik)[2]),
        )?;
        self.path.set_joint_rates(dik, self.tracked.joint_rates());
        // The forward run.
        let rates = self.run.speeds(fd);
        let g_run = ground.g_body(self.run.pose(fd)[2]);
        let acc = if self.drive == Drive::OpenLoopMotors {
            let torques = self.tracked.torques(&self.distribution)?;
            self.forward.motor_accelerations_on_slope(
                self.run.psi(fd),
                &rates,
                torques.as_slice(),
                &g_run,
            )?
        } else {
            self.forward.accelerations_on_slope(
                self.run.psi(fd),
                &rates,
                &Vector3::from(point.tau),
                &g_run,
            )? + Vector3::from(self.correction(fd, ik, &rates, &point))
        };
        let ta = self.forward.twist(&rates);
        // Both poses' rates (17, 18).
        self.path
            .pose_mut(dik)
            .copy_from_slice(&pose_rates_at(&twist, (s[0], c[0])));
        self.run
            .pose_mut(dfd)
            .copy_from_slice(&pose_rates_at(&ta, (s[1], c[1])));
        self.run.set_joint_rates(dfd, self.forward.joint_rates());
        self.run.speeds_mut(dfd).copy_from_slice(acc.as_slice());
        Ok(())
    }
}
