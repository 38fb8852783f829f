//! The traction-aware load distribution (docs/model.md §12): among all joint torques x with
//! `Q^T x = tau_P` (the same set as `B x = tau`) and `|x_j| <= limit_j`, the one that
//! minimises the largest friction utilisation. The cone program is solved by
//! [`wmr_model::traction::solve_split_warm`], allocation-free: Newton's method from the
//! previous sample's tight constraints, and an interior-point method where they change;
//! [`super::traction_clarabel`] solves the same program with Clarabel, for reference.

use nalgebra::DMatrix;
use wmr_model::traction::{dense_len, solve_split_warm, SplitStatus, Wheel, WheelWork};

use crate::loads::contact::UnitContact;

/// What the traction split found at one sample (docs/model.md §12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The optimum lowers the peak utilisation below that of the minimum-norm split.
    Improved,
    /// The minimum-norm split is kept: the optimum does not beat it.
    MinimumNorm,
    /// No split meets the motor limits: this one exceeds them least.
    Infeasible {
        /// The motor exceeding its limit most, canonical joint index.
        motor: usize,
        /// By how much, N m.
        excess: f64,
    },
    /// The cone solver did not reach its tolerances: the minimum-norm split is kept.
    NotSolved,
}

/// One sample's traction split.
#[derive(Debug, Clone, PartialEq)]
pub struct TractionSplit {
    /// The joint torques, canonical order, N m.
    pub x: Vec<f64>,
    /// What was found.
    pub outcome: Outcome,
    /// The duality gap of the last cone program solved (0 when none was).
    pub gap: f64,
    /// The cone solver's iterations (0 when none ran).
    pub iterations: usize,
}

/// The traction split of one sample after another, its buffers kept between samples.
pub struct Traction {
    limits: Vec<f64>,
    wheels: Vec<Wheel<f64>>,
    work: Vec<WheelWork<f64>>,
    dense: Vec<f64>,
    /// Programs solved, and how many of them from the previous sample's tight set.
    solved: usize,
    warm: usize,
}

impl Traction {
    /// A traction split for motors with these limits (canonical order; `None` = unlimited).
    pub fn new(limits: &[Option<f64>]) -> Self {
        Traction {
            limits: limits.iter().map(|l| l.unwrap_or(f64::INFINITY)).collect(),
            wheels: Vec::new(),
            work: Vec::new(),
            dense: Vec::new(),
            solved: 0,
            warm: 0,
        }
    }

    /// The cone programs solved so far, and how many of them the previous sample's tight
    /// constraints solved without the interior-point method
    /// ([`solve_split_warm`]).
    pub fn solves(&self) -> (usize, usize) {
        (self.solved, self.warm)
    }

    /// The motor limits, N m (infinite where none).
    pub fn limits(&self) -> &[f64] {
        &self.limits
    }

    /// The traction split of one sample (docs/model.md §12): `units` from
    /// [`ContactModel::units`](crate::loads::contact::ContactModel::units), `q` the joint-rate map Q
    /// of docs/model.md §10 (B = Q^T) from the model, `x_mn` the minimum-norm split.
    pub fn split(
        &mut self,
        units: &[UnitContact],
        q: &DMatrix<f64>,
        x_mn: &[f64],
    ) -> TractionSplit {
        let limits = &self.limits;
        let not_solved = || TractionSplit {
            x: x_mn.to_vec(),
            outcome: if within(x_mn, limits) {
                Outcome::NotSolved
            } else {
                infeasible_outcome(limits, x_mn)
            },
            gap: 0.0,
            iterations: 0,
        };
        if q.nrows() != 2 * units.len() || x_mn.len() != q.nrows() || q.ncols() != 3 {
            return not_solved();
        }
        self.wheels.clear();
        for (i, u) in units.iter().enumerate() {
            let on_ground = u.normal > 0.0;
            let friction = if on_ground { u.mu * u.normal } else { 1.0 };
            let (d, s) = (2 * i, 2 * i + 1);
            self.wheels.push(Wheel {
                columns: [
                    [q[(d, 0)], q[(d, 1)], q[(d, 2)]],
                    [q[(s, 0)], q[(s, 1)], q[(s, 2)]],
                ],
                start: [x_mn[d], x_mn[s]],
                limits: [limits[d], limits[s]],
                scale: [1.0 / (u.radius * friction), 1.0 / (u.trail * friction)],
                offset: [u.long_offset, u.lat_offset],
                on_ground,
            });
        }
        self.work.resize(units.len(), WheelWork::default());
        self.dense.resize(dense_len(units.len()), 0.0);
        let solution = match solve_split_warm(&self.wheels, &mut self.work, &mut self.dense) {
            Ok(s) if s.status != SplitStatus::IterationLimit => s,
            _ => return not_solved(),
        };
        self.solved += 1;
        self.warm += usize::from(solution.warm);
        let mut x: Vec<f64> = self.work.iter().flat_map(|w| w.torques()).collect();
        let (gap, iterations) = (solution.gap, solution.iterations);
        if let SplitStatus::Infeasible { .. } = solution.status {
            let outcome = infeasible_outcome(limits, &x);
            return TractionSplit {
                x,
                outcome,
                gap,
                iterations,
            };
        }
        let mn_within = within(x_mn, limits);
        if mn_within && !within(&x, limits) {
            // The optimum touches a limit and round-off puts it a hair beyond: the segment
            // from x_mn (within the limits) keeps every motor within at this fraction.
            let fraction = x
                .iter()
                .zip(x_mn)
                .zip(limits)
                .filter(|((v, _), l)| v.abs() > **l)
                .map(|((v, m), l)| (l * v.signum() - m) / (v - m))
                .fold(1.0, f64::min)
                .clamp(0.0, 1.0);
            for (v, m) in x.iter_mut().zip(x_mn) {
                *v = m + fraction * (*v - m);
            }
        }
        if mn_within && peak(&self.wheels, &x) >= peak(&self.wheels, x_mn) {
            return TractionSplit {
                x: x_mn.to_vec(),
                outcome: Outcome::MinimumNorm,
                gap,
                iterations,
            };
        }
        TractionSplit {
            x,
            outcome: Outcome::Improved,
            gap,
            iterations,
        }
    }
}

/// The largest utilisation of the split x (docs/model.md §12), infinite where a wheel is off
/// the ground.
fn peak(wheels: &[Wheel<f64>], x: &[f64]) -> f64 {
    wheels
        .iter()
        .enumerate()
        .map(|(i, w)| {
            if !w.on_ground {
                return f64::INFINITY;
            }
            let a = w.scale[0] * (x[2 * i] - w.offset[0]);
            let b = w.scale[1] * (x[2 * i + 1] - w.offset[1]);
            a.hypot(b)
        })
        .fold(0.0, f64::max)
}

/// Whether every motor of x is within its limit.
fn within(x: &[f64], limits: &[f64]) -> bool {
    x.iter().zip(limits).all(|(v, l)| v.abs() <= *l)
}

/// The motor of x exceeding its limit most, and by how much.
pub fn infeasible_outcome(limits: &[f64], x: &[f64]) -> Outcome {
    let (motor, excess) = x
        .iter()
        .zip(limits)
        .map(|(v, l)| v.abs() - l)
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |a, (j, e)| if e > a.1 { (j, e) } else { a },
        );
    Outcome::Infeasible { motor, excess }
}
