//! The traction-aware load distribution (docs/model.md §12) solved by Clarabel, a general
//! sparse conic solver: the reference the allocation-free split of [`super::traction`] is
//! checked against. The same program: among all joint torques x with `Q^T x = tau_P` and
//! `|x_j| <= limit_j`, the one that minimises the largest friction utilisation, as a
//! second-order cone program over the null-space coordinates z of `x = x_mn + N z`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::DMatrix;

use crate::loads::contact::{contacts, peak_utilisation, UnitContact};
use crate::loads::distribute::null_space_of;
use crate::loads::traction::{infeasible_outcome, Outcome, TractionSplit};

/// Tolerances of the cone solver (gap and feasibility, absolute and relative): 1e-10.
const TOLERANCE: f64 = 1e-10;

/// A dense problem `A y + s = b`, s in the cones, kept with every entry stored so that
/// the next sample can overwrite its data in the same solver.
struct Problem {
    rows: Vec<Vec<f64>>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Problem {
    fn csc(&self, columns: usize) -> CscMatrix<f64> {
        let m = self.rows.len();
        let colptr = (0..=columns).map(|c| c * m).collect();
        let rowval = (0..columns).flat_map(|_| 0..m).collect();
        let nzval = (0..columns)
            .flat_map(|c| self.rows.iter().map(move |r| r[c]))
            .collect();
        CscMatrix::new(m, columns, colptr, rowval, nzval)
    }

    /// The box rows of `|x_mn_j + N_j z| <= limit_j (+ t)`, one nonnegative cone; t is the
    /// last variable when `t_column`, else that column is 0.
    fn limit_rows(&mut self, x_mn: &[f64], null: &DMatrix<f64>, limits: &[f64], t_column: bool) {
        let k = null.ncols();
        for (j, &limit) in limits.iter().enumerate() {
            if !limit.is_finite() {
                continue;
            }
            for sign in [1.0, -1.0] {
                let mut row = vec![0.0; k + 1];
                for c in 0..k {
                    row[c] = sign * null[(j, c)];
                }
                row[k] = if t_column { -1.0 } else { 0.0 };
                self.rows.push(row);
                self.b.push(limit - sign * x_mn[j]);
            }
        }
        let count = self.rows.len() - self.cones_rows();
        if count > 0 {
            self.cones.push(SupportedConeT::NonnegativeConeT(count));
        }
    }

    /// The rows the cones so far cover.
    fn cones_rows(&self) -> usize {
        self.cones
            .iter()
            .map(|c| match c {
                SupportedConeT::NonnegativeConeT(d) | SupportedConeT::SecondOrderConeT(d) => *d,
                _ => 0,
            })
            .sum()
    }
}

/// The traction split of one sample after another by Clarabel: a solver kept between samples
/// whose data are overwritten while the problem's shape stays (Clarabel updates data in
/// place, reusing its symbolic factorisation; an interior-point method has no primal-dual
/// warm start).
pub struct ClarabelTraction {
    limits: Vec<f64>,
    solver: Option<(Vec<bool>, DefaultSolver<f64>)>,
    /// Interior-point iterations of the current sample's solves.
    iterations: usize,
}

/// Clarabel's settings: tolerances 1e-10, data updates allowed (no presolve, explicit
/// zeros kept); iterative refinement of the KKT solves only when `refine` (it costs about a
/// third of the solve time, and the plain solves reach the tolerances at some 99 % of the
/// samples of the bundled manoeuvres).
fn settings(refine: bool) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .iterative_refinement_enable(refine)
        .tol_gap_abs(TOLERANCE)
        .tol_gap_rel(TOLERANCE)
        .tol_feas(TOLERANCE)
        .max_iter(100)
        .build()
        .expect("valid solver settings")
}

/// Solves; where the plain solve stops short of the tolerances (and the program is not
/// infeasible), solves again with iterative refinement.
fn solve_refined(solver: &mut DefaultSolver<f64>) -> usize {
    solver.solve();
    let mut iterations = solver.solution.iterations as usize;
    let status = solver.solution.status;
    if status != SolverStatus::Solved && status != SolverStatus::PrimalInfeasible {
        if solver.update_settings(settings(true)).is_ok() {
            solver.solve();
            iterations += solver.solution.iterations as usize;
        }
        // Refinement is a mutable setting: switching it back cannot fail.
        let _ = solver.update_settings(settings(false));
    }
    iterations
}

/// A fresh solver of `min t` (the last variable) subject to the problem.
fn new_solver(p: &Problem, columns: usize) -> Option<DefaultSolver<f64>> {
    let mut q = vec![0.0; columns];
    q[columns - 1] = 1.0;
    let zero = CscMatrix::zeros((columns, columns));
    DefaultSolver::new(&zero, &q, &p.csc(columns), &p.b, &p.cones, settings(false)).ok()
}

/// z and the duality gap of a solved program, `None` where it was not solved to tolerance.
fn solution(solver: &DefaultSolver<f64>) -> (Option<Vec<f64>>, SolverStatus, f64) {
    let s = &solver.solution;
    let gap = s.obj_val - s.obj_val_dual;
    let z = (s.status == SolverStatus::Solved).then(|| s.x.clone());
    (z, s.status, gap)
}

impl ClarabelTraction {
    /// A traction split for motors with these limits (canonical order; `None` = unlimited).
    pub fn new(limits: &[Option<f64>]) -> Self {
        ClarabelTraction {
            limits: limits.iter().map(|l| l.unwrap_or(f64::INFINITY)).collect(),
            iterations: 0,
            solver: None,
        }
    }

    /// The motor limits, N m (infinite where none).
    pub fn limits(&self) -> &[f64] {
        &self.limits
    }

    /// The utilisation problem: `min s` with `|F_i(x)| / (mu_i N_i) <= s` for each wheel on
    /// the ground and the box rows; variables (z, s).
    fn utilisation_problem(
        units: &[UnitContact],
        x_mn: &[f64],
        null: &DMatrix<f64>,
        limits: &[f64],
    ) -> Problem {
        let k = null.ncols();
        let mut p = Problem {
            rows: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
        };
        let base = contacts(units, x_mn);
        for (i, (u, c)) in units.iter().zip(&base).enumerate() {
            if u.normal <= 0.0 {
                continue;
            }
            let scale = 1.0 / (u.mu * u.normal);
            let mut s_row = vec![0.0; k + 1];
            s_row[k] = -1.0;
            p.rows.push(s_row);
            p.b.push(0.0);
            for (joint, gain, f0) in [
                (2 * i, 1.0 / u.radius, c.f_long),
                (2 * i + 1, 1.0 / u.trail, c.f_lat),
            ] {
                let mut row = vec![0.0; k + 1];
                for col in 0..k {
                    row[col] = -scale * gain * null[(joint, col)];
                }
                p.rows.push(row);
                p.b.push(scale * f0);
            }
            p.cones.push(SupportedConeT::SecondOrderConeT(3));
        }
        p.limit_rows(x_mn, null, limits, false);
        p
    }

    /// Solves a utilisation problem, in the kept solver where its shape allows.
    fn solve_utilisation(
        &mut self,
        units: &[UnitContact],
        x_mn: &[f64],
        null: &DMatrix<f64>,
        limits: &[f64],
        keep: bool,
    ) -> (Option<Vec<f64>>, SolverStatus, f64) {
        let p = Self::utilisation_problem(units, x_mn, null, limits);
        let columns = null.ncols() + 1;
        let shape: Vec<bool> = units.iter().map(|u| u.normal > 0.0).collect();
        if keep {
            if let Some((kept, solver)) = &mut self.solver {
                if *kept == shape
                    && solver.update_A(&p.csc(columns)).is_ok()
                    && solver.update_b(&p.b).is_ok()
                {
                    self.iterations += solve_refined(solver);
                    return solution(solver);
                }
            }
        }
        let Some(mut solver) = new_solver(&p, columns) else {
            return (None, SolverStatus::Unsolved, 0.0);
        };
        self.iterations += solve_refined(&mut solver);
        let out = solution(&solver);
        if keep {
            self.solver = Some((shape, solver));
        }
        out
    }

    /// The smallest t such that some x has `|x_j| <= limit_j + t` (a linear program).
    fn least_excess(&mut self, x_mn: &[f64], null: &DMatrix<f64>, limits: &[f64]) -> Option<f64> {
        let mut p = Problem {
            rows: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
        };
        p.limit_rows(x_mn, null, limits, true);
        let columns = null.ncols() + 1;
        let mut solver = new_solver(&p, columns)?;
        self.iterations += solve_refined(&mut solver);
        let (y, _, _) = solution(&solver);
        y.map(|y| y[columns - 1])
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
        self.iterations = 0;
        let null = match null_space_of(&q.transpose()) {
            Ok(n) => n,
            Err(_) => {
                return TractionSplit {
                    x: x_mn.to_vec(),
                    outcome: Outcome::NotSolved,
                    gap: 0.0,
                    iterations: 0,
                }
            }
        };
        let limits = self.limits.clone();
        let within = |x: &[f64]| x.iter().zip(&limits).all(|(v, l)| v.abs() <= *l);
        let mn_within = within(x_mn);
        let (z, status, gap) = self.solve_utilisation(units, x_mn, &null, &limits, true);
        let compose = |z: &[f64], scale: f64| -> Vec<f64> {
            let zv = nalgebra::DVector::from_column_slice(&z[..null.ncols()]) * scale;
            let nz = &null * zv;
            x_mn.iter().zip(nz.iter()).map(|(a, b)| a + b).collect()
        };
        match z {
            Some(z) => {
                let mut x = compose(&z, 1.0);
                if mn_within && !within(&x) {
                    // The segment from x_mn (within limits) to the optimum is: step back
                    // to the largest fraction of z that keeps every motor within its limit.
                    let fraction = x
                        .iter()
                        .zip(x_mn)
                        .zip(&limits)
                        .filter(|((v, _), l)| v.abs() > **l)
                        .map(|((v, m), l)| (l * v.signum() - m) / (v - m))
                        .fold(1.0, f64::min);
                    x = compose(&z, fraction.clamp(0.0, 1.0));
                }
                let better = peak_utilisation(&contacts(units, &x))
                    < peak_utilisation(&contacts(units, x_mn));
                if mn_within && !better {
                    return TractionSplit {
                        x: x_mn.to_vec(),
                        outcome: Outcome::MinimumNorm,
                        gap,
                        iterations: self.iterations,
                    };
                }
                let outcome = if mn_within || within(&x) {
                    Outcome::Improved
                } else {
                    infeasible_outcome(&self.limits, &x)
                };
                TractionSplit {
                    x,
                    outcome,
                    gap,
                    iterations: self.iterations,
                }
            }
            None if status == SolverStatus::PrimalInfeasible => {
                // No split meets the limits: the least excess t, then the best utilisation
                // within limits widened by t (and by the solver's tolerance).
                let x = self
                    .least_excess(x_mn, &null, &limits)
                    .and_then(|t| {
                        let wider: Vec<f64> = limits
                            .iter()
                            .map(|l| l + t.max(0.0) * (1.0 + 1e-6) + 1e-9)
                            .collect();
                        let (z, _, _) = self.solve_utilisation(units, x_mn, &null, &wider, false);
                        z.map(|z| compose(&z, 1.0))
                    })
                    .unwrap_or_else(|| x_mn.to_vec());
                let outcome = infeasible_outcome(&self.limits, &x);
                TractionSplit {
                    x,
                    outcome,
                    gap,
                    iterations: self.iterations,
                }
            }
            None => TractionSplit {
                x: x_mn.to_vec(),
                outcome: if mn_within {
                    Outcome::NotSolved
                } else {
                    infeasible_outcome(&self.limits, x_mn)
                },
                gap,
                iterations: self.iterations,
            },
        }
    }
}
