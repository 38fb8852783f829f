//! The time-optimal retiming as one second-order cone program (docs/model.md §20, after
//! Verscheure et al. 2009), assembled sparse and solved by Clarabel.
//!
//! Variables, in this order: b_k = sdot^2 (k = 0..K), c_k <= sqrt(b_k) (k = 0..K), d_k >=
//! 1 / (c_k + c_(k+1)) (k = 0..K-1), a_k = sddot (k = 0..K-1, with b_(k+1) - b_k = 2 a_k ds)
//! and the internal-force coordinates z_k (k = 0..K, 2n - 3 each); grid point K uses
//! a_(K-1). The
//! objective `sum 2 ds d_k` is the traversal time at the optimum, where every cone of the
//! time terms is tight.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::error::PlanError;

/// An affine expression `c + a * sddot + b * sdot^2 + z . zeta` of one grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct Affine {
    /// The constant part.
    pub c: f64,
    /// The coefficient of a = sddot.
    pub a: f64,
    /// The coefficient of b = sdot^2.
    pub b: f64,
    /// The coefficients of the point's internal-force coordinates.
    pub z: Vec<f64>,
}

impl Affine {
    /// The value at (a, b, z).
    pub fn at(&self, a: f64, b: f64, z: &[f64]) -> f64 {
        self.c + self.a * a + self.b * b + self.z.iter().zip(z).map(|(p, q)| p * q).sum::<f64>()
    }

    /// `k * self`.
    pub fn scaled(&self, k: f64) -> Affine {
        Affine {
            c: k * self.c,
            a: k * self.a,
            b: k * self.b,
            z: self.z.iter().map(|x| k * x).collect(),
        }
    }
}

/// The constraints of one grid point, each affine in (a, b, z) there.
#[derive(Debug, Clone, Default)]
pub struct PointConstraints {
    /// Per wheel on the ground: (mu_i N_i, f_long_i, f_lat_i), `|F_i| <= mu_i N_i`.
    pub friction: Vec<[Affine; 3]>,
    /// Per limited motor: (x_j, limit_j), `|x_j| <= limit_j`.
    pub motors: Vec<(Affine, f64)>,
    /// Per limited joint: (|r_hat_j|^2, limit_j^2), `|r_hat_j|^2 b <= limit_j^2`.
    pub rates: Vec<(f64, f64)>,
    /// Expressions held at zero (the point-mass model's equations of motion).
    pub equalities: Vec<Affine>,
}

/// The solved program: b and z per grid point, the solver's figures.
#[derive(Debug, Clone)]
pub struct Solution {
    /// b_k = sdot^2, k = 0..K (clamped at 0).
    pub b: Vec<f64>,
    /// z_k, k = 0..K.
    pub z: Vec<Vec<f64>>,
    /// `|p - d| / |p|`, p and d the primal and dual objectives.
    pub gap: f64,
    /// Clarabel's status, as text.
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time, s.
    pub solve_seconds: f64,
}

/// A sparse constraint system `A x + s = b`, s in the cones, built row by row.
#[derive(Default)]
struct Rows {
    triplets: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

/// Where the variables of the program sit.
struct Layout {
    points: usize,
    internal: usize,
}

impl Layout {
    fn b(&self, k: usize) -> usize {
        k
    }
    fn c(&self, k: usize) -> usize {
        self.points + k
    }
    fn d(&self, k: usize) -> usize {
        2 * self.points + k
    }
    fn a(&self, k: usize) -> usize {
        3 * self.points - 1 + k.min(self.points - 2)
    }
    fn z(&self, k: usize, j: usize) -> usize {
        4 * self.points - 2 + k * self.internal + j
    }
    fn columns(&self) -> usize {
        4 * self.points - 2 + self.points * self.internal
    }
}

impl Rows {
    /// One row `s = value(x)` with value `constant + sum coef * x_col`: A gets -coef.
    fn row(&mut self, constant: f64, terms: &[(usize, f64)]) {
        let r = self.b.len();
        for &(col, v) in terms {
            if v != 0.0 {
                self.triplets.push((r, col, -v));
            }
        }
        self.b.push(constant);
    }

    /// The row of an affine expression of grid point k.
    fn affine(&mut self, l: &Layout, k: usize, e: &Affine) {
        let mut terms = vec![(l.a(k), e.a), (l.b(k), e.b)];
        terms.extend(e.z.iter().enumerate().map(|(j, &v)| (l.z(k, j), v)));
        self.row(e.c, &terms);
    }

    fn csc(&self, columns: usize) -> CscMatrix<f64> {
        let m = self.b.len();
        let mut sorted = self.triplets.clone();
        sorted.sort_by_key(|&(r, c, _)| (c, r));
        let mut colptr = vec![0usize; columns + 1];
        let (mut rowval, mut nzval) = (
            Vec::with_capacity(sorted.len()),
            Vec::with_capacity(sorted.len()),
        );
        for &(r, c, v) in &sorted {
            colptr[c + 1] += 1;
            rowval.push(r);
            nzval.push(v);
        }
        for c in 0..columns {
            colptr[c + 1] += colptr[c];
        }
        CscMatrix::new(m, columns, colptr, rowval, nzval)
    }
}

/// Assembles and solves the program of K = `points - 1` intervals of length ds, internal
/// coordinates per point `internal`.
pub fn solve(points: &[PointConstraints], internal: usize, ds: f64) -> Result<Solution, PlanError> {
    let l = Layout {
        points: points.len(),
        internal,
    };
    let last = points.len() - 1;
    let mut rows = Rows::default();
    // Rest to rest.
    rows.row(0.0, &[(l.b(0), 1.0)]);
    rows.row(0.0, &[(l.b(last), 1.0)]);
    // b_(k+1) - b_k = 2 a_k ds.
    for k in 0..last {
        rows.row(
            0.0,
            &[(l.b(k + 1), 1.0), (l.b(k), -1.0), (l.a(k), -2.0 * ds)],
        );
    }
    let mut zero = 2 + last;
    for (k, p) in points.iter().enumerate() {
        for e in &p.equalities {
            rows.affine(&l, k, e);
            zero += 1;
        }
    }
    rows.cones.push(SupportedConeT::ZeroConeT(zero));
    // Linear inequalities, each row >= 0.
    let start = rows.b.len();
    for k in 1..last {
        rows.row(0.0, &[(l.b(k), 1.0)]);
    }
    for (k, p) in points.iter().enumerate() {
        for (x, limit) in &p.motors {
            for sign in [1.0, -1.0] {
                // limit - sign x >= 0.
                let mut e = x.scaled(-sign);
                e.c += limit;
                rows.affine(&l, k, &e);
            }
        }
        for &(r2, limit2) in &p.rates {
            rows.row(limit2, &[(l.b(k), -r2)]);
        }
    }
    rows.cones
        .push(SupportedConeT::NonnegativeConeT(rows.b.len() - start));
    // Friction cones.
    for (k, p) in points.iter().enumerate() {
        for cone in &p.friction {
            for e in cone {
                rows.affine(&l, k, e);
            }
            rows.cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
    // c_k^2 <= b_k: (b_k + 1, 2 c_k, b_k - 1) in the cone.
    for k in 0..=last {
        rows.row(1.0, &[(l.b(k), 1.0)]);
        rows.row(0.0, &[(l.c(k), 2.0)]);
        rows.row(-1.0, &[(l.b(k), 1.0)]);
        rows.cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    // d_k (c_k + c_(k+1)) >= 1: (d_k + e_k, 2, d_k - e_k) in the cone.
    for k in 0..last {
        let (c0, c1, d) = (l.c(k), l.c(k + 1), l.d(k));
        rows.row(0.0, &[(d, 1.0), (c0, 1.0), (c1, 1.0)]);
        rows.row(2.0, &[]);
        rows.row(0.0, &[(d, 1.0), (c0, -1.0), (c1, -1.0)]);
        rows.cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    let columns = l.columns();
    let mut q = vec![0.0; columns];
    for k in 0..last {
        q[l.d(k)] = 2.0 * ds;
    }
    // Gap 1e-8 and feasibility 1e-9 are what the interior point reaches on these programs
    // before its last steps lose accuracy. The static regularisation of the KKT systems
    // decides how far it gets: Clarabel's default 1e-8 leaves T reproducible only to 4e-6
    // between equivalent programs (the same path at another speed), 1e-11 to 2.3e-7; at
    // 1e-13 and below the factorisations fail on the bundled manoeuvres.
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-8)
        .tol_gap_rel(1e-8)
        .tol_feas(1e-9)
        .max_iter(200)
        .static_regularization_constant(1e-11)
        .build()
        .expect("valid solver settings");
    let p = CscMatrix::zeros((columns, columns));
    let a = rows.csc(columns);
    let mut solver = DefaultSolver::new(&p, &q, &a, &rows.b, &rows.cones, settings)
        .map_err(|e| PlanError::Solver(format!("{e:?}")))?;
    solver.solve();
    let s = &solver.solution;
    match s.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(PlanError::Infeasible)
        }
        other => return Err(PlanError::Solver(format!("{other:?}"))),
    }
    let b = (0..=last).map(|k| s.x[l.b(k)].max(0.0)).collect();
    let z = (0..=last)
        .map(|k| (0..internal).map(|j| s.x[l.z(k, j)]).collect())
        .collect();
    Ok(Solution {
        b,
        z,
        gap: (s.obj_val - s.obj_val_dual).abs() / s.obj_val.abs().max(f64::MIN_POSITIVE),
        status: format!("{:?}", s.status),
        iterations: s.iterations,
        solve_seconds: s.solve_time,
    })
}

/// The largest b = sdot^2 that one grid point's friction cones (`family` 0) or motor limits
/// (`family` 1) allow on their own, a and z free; infinite where they do not bound it.
pub fn largest_b(point: &PointConstraints, family: usize) -> f64 {
    let internal = point
        .friction
        .first()
        .map(|c| c[0].z.len())
        .or_else(|| point.motors.first().map(|m| m.0.z.len()))
        .unwrap_or(0);
    let columns = 2 + internal;
    let mut rows = Rows::default();
    let affine = |rows: &mut Rows, e: &Affine| {
        let mut terms = vec![(0, e.a), (1, e.b)];
        terms.extend(e.z.iter().enumerate().map(|(j, &v)| (2 + j, v)));
        rows.row(e.c, &terms);
    };
    rows.row(0.0, &[(1, 1.0)]);
    if family == 1 {
        for (x, limit) in &point.motors {
            for sign in [1.0, -1.0] {
                let mut e = x.scaled(-sign);
                e.c += limit;
                affine(&mut rows, &e);
            }
        }
    }
    rows.cones
        .push(SupportedConeT::NonnegativeConeT(rows.b.len()));
    if family == 0 {
        for cone in &point.friction {
            for e in cone {
                affine(&mut rows, e);
            }
            rows.cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
    let mut q = vec![0.0; columns];
    q[1] = -1.0;
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .expect("valid solver settings");
    let p = CscMatrix::zeros((columns, columns));
    let Ok(mut solver) =
        DefaultSolver::new(&p, &q, &rows.csc(columns), &rows.b, &rows.cones, settings)
    else {
        return f64::NAN;
    };
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => solver.solution.x[1].max(0.0),
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => f64::INFINITY,
        _ => f64::NAN,
    }
}
