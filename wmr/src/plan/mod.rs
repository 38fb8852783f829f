//! Time-optimal retiming of a path (docs/model.md §20): the fastest timing of a manoeuvre's
//! path, from rest to rest, that no wheel slips on and no motor or rate limit is exceeded,
//! with the full dynamics of section 10, the contact model of section 12 and the slope of
//! section 19. One second-order cone program over the whole path ([`socp`]).

mod error;
pub mod output;
pub mod path;
pub mod point_mass;
pub mod socp;

pub use error::PlanError;

use std::fmt;
use std::time::Instant;

use nalgebra::{DMatrix, Vector3};
use wmr_derive::Vehicle;
use wmr_model::{Model, PlatformTerms};

use crate::loads::contact::{utilisation, ContactModel};
use crate::loads::distribute::null_space_of;
use crate::manoeuvre::Manoeuvre;
use path::{path_grid, PathGrid};
use socp::{Affine, PointConstraints};

/// Grid intervals K by default (docs/model.md §20).
pub const DEFAULT_INTERVALS: usize = 400;

/// A constraint within this fraction of its bound at the solution binds there (§20).
pub const BINDING: f64 = 1e-6;

/// A constraint that binds at a grid point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binding {
    /// The friction cone of wheel i (0-based).
    Friction(usize),
    /// The torque limit of motor j (canonical order).
    Motor(usize),
    /// The rate limit of joint j (canonical order).
    Rate(usize),
}

impl fmt::Display for Binding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Binding::Friction(i) => write!(f, "friction_{}", i + 1),
            Binding::Motor(j) => write!(f, "motor_{}", crate::output::contact::motor_name(j)),
            Binding::Rate(j) => write!(f, "rate_{}", crate::output::contact::motor_name(j)),
        }
    }
}

/// One grid point of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanPoint {
    /// s, in the metric of docs/model.md §20.
    pub s: f64,
    /// Time along the plan, s.
    pub t: f64,
    /// sdot.
    pub sdot: f64,
    /// sddot (a_k; a_(K-1) at the last point).
    pub sddot: f64,
    /// Steering angles, rad.
    pub psi: Vec<f64>,
    /// Pose X, Y, beta.
    pub pose: [f64; 3],
    /// t_a = t_hat sdot.
    pub twist: [f64; 3],
    /// t_a_dot = t_hat' b + t_hat a.
    pub twist_dot: [f64; 3],
    /// Every joint rate, canonical order.
    pub joint_rates: Vec<f64>,
    /// Every motor torque, canonical order, N m.
    pub torques: Vec<f64>,
    /// Normal loads, N.
    pub normals: Vec<f64>,
    /// Friction utilisations (of the traction split in the full model, for a point-mass plan).
    pub util: Vec<f64>,
    /// A point-mass plan's utilisations in the full model with the minimum-norm split; empty
    /// for a full plan.
    pub util_minimum_norm: Vec<f64>,
    /// The constraints binding here.
    pub binding: Vec<Binding>,
}

/// A plan (docs/model.md §20).
#[derive(Debug, Clone)]
pub struct Plan {
    /// The optimal traversal time T, s.
    pub time: f64,
    /// The original duration S, s.
    pub duration: f64,
    /// The path length L.
    pub length: f64,
    /// rho, m.
    pub rho: f64,
    /// Grid intervals K.
    pub intervals: usize,
    /// The model the plan was made with.
    pub model: PlanModel,
    /// The solver's relative duality gap.
    pub gap: f64,
    /// The solver's status.
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Wall time of the path and the assembly, s.
    pub assembly_seconds: f64,
    /// Wall time of the solve, s.
    pub solve_seconds: f64,
    /// The grid points.
    pub points: Vec<PlanPoint>,
    /// Each grid point's constraints, for the limit curves.
    constraints: Vec<PointConstraints>,
}

impl Plan {
    /// The largest sdot each family of constraints allows on its own at every grid point
    /// (friction, motors, rates; a and the internal forces free; infinite where a family does
    /// not bound it): the limit curves the plan's sdot runs under (docs/model.md §20).
    pub fn limit_curves(&self) -> [Vec<f64>; 3] {
        let friction = self
            .constraints
            .iter()
            .map(|c| socp::largest_b(c, 0).sqrt())
            .collect();
        let motors = self
            .constraints
            .iter()
            .map(|c| socp::largest_b(c, 1).sqrt())
            .collect();
        let rates = self
            .constraints
            .iter()
            .map(|c| {
                c.rates
                    .iter()
                    .filter(|r| r.0 > 0.0)
                    .map(|&(r2, l2)| (l2 / r2).sqrt())
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        [friction, motors, rates]
    }

    /// Grid points at which some friction, motor or rate constraint binds, per family.
    pub fn bound_counts(&self) -> [usize; 3] {
        let mut c = [0; 3];
        for p in &self.points {
            if p.binding.iter().any(|b| matches!(b, Binding::Friction(_))) {
                c[0] += 1;
            }
            if p.binding.iter().any(|b| matches!(b, Binding::Motor(_))) {
                c[1] += 1;
            }
            if p.binding.iter().any(|b| matches!(b, Binding::Rate(_))) {
                c[2] += 1;
            }
        }
        c
    }
}

/// The checks of a vehicle for planning: friction, heights, every torque limit, no damping.
fn check_vehicle(v: &Vehicle) -> Result<ContactModel, PlanError> {
    let fail = |what: String| PlanError::Vehicle {
        vehicle: v.name.clone(),
        what,
    };
    let contact = ContactModel::new(v).map_err(|e| fail(e.to_string()))?;
    for (i, u) in v.units.iter().enumerate() {
        for (key, limit) in [
            ("drive_torque_limit", u.drive_torque_limit),
            ("steer_torque_limit", u.steer_torque_limit),
        ] {
            if limit.is_none() {
                return Err(fail(format!(
                    "unit[{i}].{key} is missing: the planner needs every motor's torque limit"
                )));
            }
        }
        for (key, d) in [
            ("drive_damping", u.drive_damping),
            ("steer_damping", u.steer_damping),
        ] {
            if d != 0.0 {
                return Err(fail(format!(
                    "unit[{i}].{key} = {d}: joint damping adds a term in sdot = sqrt(b), which is not convex (docs/model.md §20)"
                )));
            }
        }
    }
    Ok(contact)
}

/// rho: the largest distance of a steering axis from C, m.
pub fn rho(v: &Vehicle) -> f64 {
    v.units
        .iter()
        .map(|u| u.axis[0].hypot(u.axis[1]))
        .fold(0.0, f64::max)
}

/// What one grid point contributes: its constraints and the maps its outputs need.
struct Point {
    constraints: PointConstraints,
    torques: Vec<Affine>,
    normals: Vec<Affine>,
    forces: Vec<[Affine; 2]>,
    mu: Vec<f64>,
    joint_rates: Vec<f64>,
}

/// The affine maps of grid point k (docs/model.md §20): tau_P, the motor torques
/// x = Q (Q^T Q)^-1 tau_P + N z, and each wheel's contact force and normal load, from the
/// section 10 and 12 functions evaluated at (a, b) = (0, 0), (1, 0) and (0, 1).
fn point(
    model: &dyn Model,
    vehicle: &Vehicle,
    contact: &ContactModel,
    manoeuvre: &Manoeuvre,
    grid: &PathGrid,
    k: usize,
    terms: &mut PlatformTerms,
) -> Result<Point, PlanError> {
    let n = vehicle.n();
    let (psi, th, thp, beta) = (
        &grid.psi[k],
        grid.t_hat[k],
        grid.t_hat_prime[k],
        grid.pose[k][2],
    );
    let model_error = |e: wmr_model::ModelError| PlanError::Model(e.to_string());
    model
        .platform_dynamics(psi, &th, terms)
        .map_err(model_error)?;
    let ground = &manoeuvre.ground;
    let gamma = match crate::manoeuvre::ground::platform_weight(model, psi, &ground.g_body(beta))
        .map_err(model_error)?
    {
        Some(g) => g,
        None => Vector3::zeros(),
    };
    let (inertia, q) = (terms.inertia, terms.q.clone());
    let tau_a = inertia * Vector3::from(th);
    let tau_b = inertia * Vector3::from(thp) - terms.c_rates;
    let tau_c = -gamma;
    let qt = q.transpose();
    let qtq = &qt * &q;
    let inverse = qtq
        .try_inverse()
        .ok_or_else(|| PlanError::Model("Q^T Q is singular".into()))?;
    let split: DMatrix<f64> = &q * inverse;
    let null = null_space_of(&qt).map_err(|e| PlanError::Model(e.to_string()))?;
    let torques: Vec<Affine> = (0..2 * n)
        .map(|j| {
            let row = split.row(j);
            let dot = |v: &Vector3<f64>| (0..3).map(|c| row[c] * v[c]).sum::<f64>();
            Affine {
                c: dot(&tau_c),
                a: dot(&tau_a),
                b: dot(&tau_b),
                z: null.row(j).iter().copied().collect(),
            }
        })
        .collect();
    let units = |twist: [f64; 3], twist_dot: [f64; 3]| {
        contact
            .units_on_slope(psi, &twist, &twist_dot, ground, beta)
            .ok_or_else(|| PlanError::Model("the wheel centres are on one line".into()))
    };
    let (u0, ua, ub) = (
        units([0.0; 3], [0.0; 3])?,
        units([0.0; 3], th)?,
        units(th, thp)?,
    );
    let affine = |v0: f64, va: f64, vb: f64| Affine {
        c: v0,
        a: va - v0,
        b: vb - v0,
        z: vec![0.0; 2 * n - 3],
    };
    let mut constraints = PointConstraints::default();
    let (mut normals, mut forces, mut mu) = (vec![], vec![], vec![]);
    for i in 0..n {
        let normal = affine(u0[i].normal, ua[i].normal, ub[i].normal);
        let long_offset = affine(u0[i].long_offset, ua[i].long_offset, ub[i].long_offset);
        let lat_offset = affine(u0[i].lat_offset, ua[i].lat_offset, ub[i].lat_offset);
        let force = |x: &Affine, offset: &Affine, arm: f64| Affine {
            c: (x.c - offset.c) / arm,
            a: (x.a - offset.a) / arm,
            b: (x.b - offset.b) / arm,
            z: x.z.iter().map(|v| v / arm).collect(),
        };
        let f_long = force(&torques[2 * i], &long_offset, u0[i].radius);
        let f_lat = force(&torques[2 * i + 1], &lat_offset, u0[i].trail);
        constraints
            .friction
            .push([normal.scaled(u0[i].mu), f_long.clone(), f_lat.clone()]);
        normals.push(normal);
        forces.push([f_long, f_lat]);
        mu.push(u0[i].mu);
    }
    for (j, limit) in vehicle.torque_limits().iter().enumerate() {
        if let Some(limit) = limit {
            constraints.motors.push((torques[j].clone(), *limit));
        }
    }
    let joint_rates: Vec<f64> = (0..2 * n)
        .map(|j| (0..3).map(|c| q[(j, c)] * th[c]).sum())
        .collect();
    for (j, limit) in vehicle.rate_limits().into_iter().enumerate() {
        if let Some(limit) = limit {
            constraints
                .rates
                .push((joint_rates[j] * joint_rates[j], limit * limit));
        }
    }
    Ok(Point {
        constraints,
        torques,
        normals,
        forces,
        mu,
        joint_rates,
    })
}

/// Which model a plan is made with (docs/model.md §20).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanModel {
    /// Sections 10, 12 and 19: the full dynamics, the contact model, the internal forces.
    Full,
    /// The common planner's model ([`point_mass`]); its plan is then evaluated in the full model.
    PointMass,
}

/// The fastest rest-to-rest timing of a manoeuvre's path (docs/model.md §20) on K intervals.
pub fn plan(
    model: &dyn Model,
    vehicle: &Vehicle,
    manoeuvre: &Manoeuvre,
    intervals: usize,
) -> Result<Plan, PlanError> {
    plan_with(model, vehicle, manoeuvre, intervals, PlanModel::Full)
}

/// [`plan`] with the chosen model. With [`PlanModel::PointMass`] the plan's torques, normal
/// loads and utilisations are those of its motion in the full model with the traction split
/// (and `util_minimum_norm` with the minimum-norm split); no constraint is marked binding.
pub fn plan_with(
    model: &dyn Model,
    vehicle: &Vehicle,
    manoeuvre: &Manoeuvre,
    intervals: usize,
    which: PlanModel,
) -> Result<Plan, PlanError> {
    let start = Instant::now();
    if intervals < 2 {
        return Err(PlanError::Intervals(intervals));
    }
    let contact = check_vehicle(vehicle)?;
    let psi0 = manoeuvre
        .initial_steering(vehicle)
        .map_err(|e| PlanError::Path(e.to_string()))?;
    let rho = rho(vehicle);
    let grid = path_grid(model, manoeuvre, &psi0, intervals, rho)?;
    if grid.length.is_nan() || grid.length <= 0.0 {
        return Err(PlanError::EmptyPath);
    }
    let ds = grid.length / intervals as f64;
    let mut terms = PlatformTerms::new(vehicle.n());
    let points: Vec<Point> = (0..=intervals)
        .map(|k| point(model, vehicle, &contact, manoeuvre, &grid, k, &mut terms))
        .collect::<Result<_, _>>()?;
    let (constraints, internal): (Vec<PointConstraints>, usize) = match which {
        PlanModel::Full => (
            points.iter().map(|p| p.constraints.clone()).collect(),
            2 * vehicle.n() - 3,
        ),
        PlanModel::PointMass => (
            (0..=intervals)
                .map(|k| point_mass::constraints(vehicle, manoeuvre, &grid, k))
                .collect(),
            2 * vehicle.n(),
        ),
    };
    let assembly_seconds = start.elapsed().as_secs_f64();
    let solution = socp::solve(&constraints, internal, ds)?;
    let mut full = point_mass::FullModel::new(model, vehicle, contact.clone());
    let b = &solution.b;
    let a_at = |k: usize| {
        let j = k.min(intervals - 1);
        (b[j + 1] - b[j]) / (2.0 * ds)
    };
    let mut t = 0.0;
    let mut out = Vec::with_capacity(points.len());
    for (k, p) in points.iter().enumerate() {
        if k > 0 {
            t += 2.0 * ds / (b[k - 1].sqrt() + b[k].sqrt());
        }
        let (a, bk, z) = (a_at(k), b[k], &solution.z[k]);
        let sdot = bk.sqrt();
        let (th, thp) = (grid.t_hat[k], grid.t_hat_prime[k]);
        let twist = th.map(|x| x * sdot);
        let twist_dot = [0, 1, 2].map(|c| thp[c] * bk + th[c] * a);
        let mut binding = vec![];
        let (torques, normals, util, util_minimum_norm) = if which == PlanModel::PointMass {
            let f = point_mass::in_full_model(
                &mut full,
                manoeuvre,
                (&grid.psi[k], grid.pose[k][2]),
                (twist, twist_dot),
            )?;
            (f.torques, f.normals, f.util, f.util_minimum_norm)
        } else {
            let (torques, normals, util) = full_model_loads(p, vehicle, (a, bk, z), &mut binding);
            (torques, normals, util, vec![])
        };
        let joint_rates: Vec<f64> = p.joint_rates.iter().map(|r| r * sdot).collect();
        for (j, limit) in vehicle.rate_limits().into_iter().enumerate() {
            if which == PlanModel::Full
                && limit.is_some_and(|l| joint_rates[j].abs() >= (1.0 - BINDING) * l)
            {
                binding.push(Binding::Rate(j));
            }
        }
        out.push(PlanPoint {
            s: grid.s[k],
            t,
            sdot,
            sddot: a,
            psi: grid.psi[k].clone(),
            pose: grid.pose[k],
            twist,
            twist_dot,
            joint_rates,
            torques,
            normals,
            util,
            util_minimum_norm,
            binding,
        });
    }
    Ok(Plan {
        time: t,
        duration: grid.duration,
        length: grid.length,
        rho,
        intervals,
        model: which,
        gap: solution.gap,
        status: solution.status,
        iterations: solution.iterations,
        assembly_seconds,
        solve_seconds: solution.solve_seconds,
        points: out,
        constraints,
    })
}

/// A grid point's torques, normal loads and utilisations in the full model at the solution
/// (a, b, z) (docs/model.md §20), with the friction and motor constraints that bind there.
fn full_model_loads(
    p: &Point,
    vehicle: &Vehicle,
    (a, bk, z): (f64, f64, &[f64]),
    binding: &mut Vec<Binding>,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let torques: Vec<f64> = p.torques.iter().map(|e| e.at(a, bk, z)).collect();
    let normals: Vec<f64> = p.normals.iter().map(|e| e.at(a, bk, z)).collect();
    let mut util = vec![];
    for (i, f) in p.forces.iter().enumerate() {
        let force = f[0].at(a, bk, z).hypot(f[1].at(a, bk, z));
        util.push(utilisation(force, p.mu[i], normals[i]));
        if force >= (1.0 - BINDING) * p.mu[i] * normals[i] && normals[i] > 0.0 {
            binding.push(Binding::Friction(i));
        }
    }
    for (j, limit) in vehicle.torque_limits().iter().enumerate() {
        if limit.is_some_and(|l| torques[j].abs() >= (1.0 - BINDING) * l) {
            binding.push(Binding::Motor(j));
        }
    }
    (torques, normals, util)
}

impl Plan {
    /// The retimed run as a sampled manoeuvre (docs/model.md §21): the plan's twist at every
    /// grid point, from the original's initial pose and steering, on its ground. The plan's
    /// sddot is constant on each interval and jumps at the grid points (where a bound
    /// switches, from the largest acceleration to the largest deceleration); a C1 Hermite run
    /// takes at each interior grid point the mean of the two intervals' twist rates, so that
    /// its cubics pass between them rather than overshoot.
    pub fn manoeuvre(&self, original: &Manoeuvre) -> Result<Manoeuvre, PlanError> {
        let last = self.points.len() - 1;
        let samples = self
            .points
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let rate = if k == 0 || k == last {
                    p.twist_dot
                } else {
                    let before = &self.points[k - 1];
                    // The previous interval's sddot at this point: t_hat' b_k + t_hat a_(k-1).
                    let th = p.twist.map(|x| x / p.sdot.max(f64::MIN_POSITIVE));
                    [0, 1, 2].map(|c| p.twist_dot[c] + 0.5 * th[c] * (before.sddot - p.sddot))
                };
                crate::manoeuvre::Sample::new(p.t, p.twist, rate)
            })
            .collect();
        let first = self.points.first().ok_or(PlanError::EmptyPath)?;
        let description = format!(
            "the path of {} retimed by wmr plan: {:.4} s instead of {} s, K = {}",
            original.name, self.time, self.duration, self.intervals
        );
        let mut m = Manoeuvre::sampled(
            &format!("{}_planned", original.name),
            &description,
            samples,
            original.pose,
            crate::manoeuvre::InitialSteering::Given(first.psi.clone()),
        )
        .map_err(|e| PlanError::Path(format!("the planned run is no manoeuvre: {e}")))?;
        m.ground = original.ground;
        Ok(m)
    }
}
