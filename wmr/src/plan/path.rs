//! The path of a manoeuvre by arc length (docs/model.md §20): the original run's pose and
//! steering integrated in time together with `s`, `ds/dt = |t_a|_rho`, then read off at the
//! grid `s_k = k L / K` by cubic Hermite interpolation of the integrated states; `t_hat`, the
//! twist per unit s, and its derivative `t_hat'` there.

use wmr_model::{Model, PlatformTerms};

use super::error::PlanError;
use crate::manoeuvre::sampled::hermite;
use crate::manoeuvre::Manoeuvre;
use crate::sim::integrate::{dopri5, Flow, System, Tolerances};

/// Integrated states per grid interval: the Hermite interpolation between them is then
/// accurate to far below the planner's tolerances.
const OUTPUTS_PER_INTERVAL: usize = 16;

pub use super::error::STOP_FRACTION;

/// The path at the grid points.
#[derive(Debug, Clone)]
pub struct PathGrid {
    /// rho, m: the largest distance of a steering axis from C (the metric's length).
    pub rho: f64,
    /// L, the path length in the metric `ds^2 = dx^2 + dy^2 + (rho dbeta)^2`.
    pub length: f64,
    /// The original run's duration S, s.
    pub duration: f64,
    /// s_k, k = 0..K.
    pub s: Vec<f64>,
    /// The original run's time at s_k.
    pub t_original: Vec<f64>,
    /// Pose [X, Y, beta] at s_k.
    pub pose: Vec<[f64; 3]>,
    /// psi at s_k.
    pub psi: Vec<Vec<f64>>,
    /// t_hat(s_k): the twist per unit s (rho-norm 1).
    pub t_hat: Vec<[f64; 3]>,
    /// t_hat'(s_k) = d t_hat / ds (0 at the ends, where it is multiplied by b = 0).
    pub t_hat_prime: Vec<[f64; 3]>,
}

/// The original run in time: `[X, Y, beta, psi_1..psi_n, s]`.
struct Original<'a> {
    model: &'a dyn Model,
    manoeuvre: &'a Manoeuvre,
    terms: PlatformTerms,
    rho: f64,
}

/// The rho-norm of a twist: `sqrt(v_x^2 + v_y^2 + (rho w)^2)`.
fn norm(t: &[f64; 3], rho: f64) -> f64 {
    (t[1] * t[1] + t[2] * t[2] + rho * rho * t[0] * t[0]).sqrt()
}

impl System for Original<'_> {
    type Error = PlanError;

    fn dim(&self) -> usize {
        4 + self.model.layout().n()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), PlanError> {
        let n = self.model.layout().n();
        let twist = self.manoeuvre.twist(t);
        let psi = &y[3..3 + n];
        self.model
            .platform_dynamics(psi, &twist, &mut self.terms)
            .map_err(|e| PlanError::Model(e.to_string()))?;
        let (s, c) = y[2].sin_cos();
        dy[0] = twist[1] * c - twist[2] * s;
        dy[1] = twist[1] * s + twist[2] * c;
        dy[2] = twist[0];
        for i in 0..n {
            let q = &self.terms.q;
            dy[3 + i] = (0..3).map(|k| q[(2 * i + 1, k)] * twist[k]).sum();
        }
        dy[3 + n] = norm(&twist, self.rho);
        Ok(())
    }
}

/// The integrated run: times, states and their rates.
struct Samples {
    t: Vec<f64>,
    y: Vec<Vec<f64>>,
    dy: Vec<Vec<f64>>,
}

impl Samples {
    /// The state at the time where s (the last component) reaches `target`, by bisection on
    /// the Hermite interpolant of s in its interval; and that time.
    fn at_s(&self, target: f64) -> (f64, Vec<f64>) {
        let last = self.y[0].len() - 1;
        let j = self
            .y
            .partition_point(|y| y[last] < target)
            .clamp(1, self.t.len() - 1)
            - 1;
        let h = self.t[j + 1] - self.t[j];
        let (a, b) = (&self.y[j], &self.y[j + 1]);
        let (da, db) = (&self.dy[j], &self.dy[j + 1]);
        let s_at = |u: f64| hermite(a[last], h * da[last], b[last], h * db[last], u);
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if s_at(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let u = 0.5 * (lo + hi);
        let y = (0..=last)
            .map(|c| hermite(a[c], h * da[c], b[c], h * db[c], u))
            .collect();
        (self.t[j] + u * h, y)
    }
}

/// t_hat of a twist: the twist over its rho-norm.
fn unit(t: &[f64; 3], rho: f64) -> [f64; 3] {
    let n = norm(t, rho);
    t.map(|x| x / n)
}

/// t_hat' = (t_a_dot - t_hat <t_hat, t_a_dot>_rho) / |t_a|_rho^2 at time t.
fn unit_rate(m: &Manoeuvre, t: f64, rho: f64) -> [f64; 3] {
    let (ta, td) = (m.twist(t), m.twist_dot(t));
    let n = norm(&ta, rho);
    let u = ta.map(|x| x / n);
    let along = rho * rho * u[0] * td[0] + u[1] * td[1] + u[2] * td[2];
    [0, 1, 2].map(|k| (td[k] - u[k] * along) / (n * n))
}

/// The path of a manoeuvre at K + 1 points uniform in arc length (docs/model.md §20).
pub fn path_grid(
    model: &dyn Model,
    manoeuvre: &Manoeuvre,
    psi0: &[f64],
    intervals: usize,
    rho: f64,
) -> Result<PathGrid, PlanError> {
    let n = psi0.len();
    let duration = manoeuvre.duration;
    let count = OUTPUTS_PER_INTERVAL * intervals.max(64);
    let times: Vec<f64> = (0..=count)
        .map(|j| duration * j as f64 / count as f64)
        .collect();
    let mut sys = Original {
        model,
        manoeuvre,
        terms: PlatformTerms::new(n),
        rho,
    };
    let mut y0 = manoeuvre.pose.to_vec();
    y0.extend_from_slice(psi0);
    y0.push(0.0);
    let tolerances = Tolerances {
        rtol: 1e-12,
        atol: 1e-13,
        h_max: duration / 16.0,
        h_min: 1e-12 * duration,
        max_steps: 1_000_000,
    };
    let mut samples = Samples {
        t: Vec::with_capacity(times.len()),
        y: Vec::with_capacity(times.len()),
        dy: Vec::with_capacity(times.len()),
    };
    let outcome = dopri5(&mut sys, 0.0, &y0, &times, tolerances, &mut |_, t, y| {
        samples.t.push(t);
        samples.y.push(y.to_vec());
        Flow::Continue
    });
    if let Some(halt) = outcome.halt {
        return Err(PlanError::Path(format!(
            "the original run's path could not be integrated: {halt:?}"
        )));
    }
    for (t, y) in samples.t.iter().zip(&samples.y) {
        let mut dy = vec![0.0; y.len()];
        sys.rhs(*t, y, &mut dy)?;
        samples.dy.push(dy);
    }
    // A stop strictly inside: a local minimum of |t_a|_rho below STOP_FRACTION of its peak.
    let norms: Vec<f64> = samples.dy.iter().map(|d| d[3 + n]).collect();
    let peak = norms.iter().copied().fold(0.0, f64::max);
    if peak.is_nan() || peak <= 0.0 {
        return Err(PlanError::EmptyPath);
    }
    for j in 1..norms.len() - 1 {
        if norms[j] < STOP_FRACTION * peak && norms[j] <= norms[j - 1] && norms[j] <= norms[j + 1] {
            return Err(PlanError::Stop { t: samples.t[j] });
        }
    }
    let length = samples.y.last().map_or(0.0, |y| y[3 + n]);
    let ds = length / intervals as f64;
    let mut grid = PathGrid {
        rho,
        length,
        duration,
        s: Vec::with_capacity(intervals + 1),
        t_original: Vec::with_capacity(intervals + 1),
        pose: Vec::with_capacity(intervals + 1),
        psi: Vec::with_capacity(intervals + 1),
        t_hat: Vec::with_capacity(intervals + 1),
        t_hat_prime: Vec::with_capacity(intervals + 1),
    };
    for k in 0..=intervals {
        let s = ds * k as f64;
        let (t, y) = match k {
            0 => (0.0, samples.y[0].clone()),
            _ if k == intervals => (duration, samples.y.last().cloned().unwrap_or_default()),
            _ => samples.at_s(s),
        };
        // At an end where the run is at rest, t_hat is its limit: the direction a hair inside.
        let inside = match k {
            0 => samples.at_s(1e-9 * length).0,
            _ if k == intervals => samples.at_s(length * (1.0 - 1e-9)).0,
            _ => t,
        };
        let twist = manoeuvre.twist(inside);
        if norm(&twist, rho).is_nan() || norm(&twist, rho) <= 0.0 {
            return Err(PlanError::Stop { t: inside });
        }
        grid.t_hat.push(unit(&twist, rho));
        let prime = if k == 0 || k == intervals {
            [0.0; 3]
        } else {
            unit_rate(manoeuvre, t, rho)
        };
        grid.t_hat_prime.push(prime);
        grid.s.push(s);
        grid.t_original.push(t);
        grid.pose.push([y[0], y[1], y[2]]);
        grid.psi.push(y[3..3 + n].to_vec());
    }
    check_limit(&grid, &samples, manoeuvre, rho, ds)?;
    Ok(grid)
}

/// t_hat' must have a finite limit at both ends (docs/model.md §20): compared between the
/// first interior grid point and a point 64 times nearer the end, it may not grow by more than
/// a factor of 4 (a divergence like s^-q, q >= 1/3, grows by 64^q >= 4 there; a finite limit
/// by a factor near 1).
fn check_limit(
    grid: &PathGrid,
    samples: &Samples,
    manoeuvre: &Manoeuvre,
    rho: f64,
    ds: f64,
) -> Result<(), PlanError> {
    let k = grid.s.len() - 1;
    if k < 2 {
        return Ok(());
    }
    let size = |v: [f64; 3]| (rho * rho * v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let scale = grid
        .t_hat_prime
        .iter()
        .map(|&v| size(v))
        .fold(0.0, f64::max)
        .max(1.0 / grid.length);
    for (end, near, at) in [
        ("start", grid.t_hat_prime[1], ds / 64.0),
        ("end", grid.t_hat_prime[k - 1], grid.length - ds / 64.0),
    ] {
        let t = samples.at_s(at).0;
        let closer = size(unit_rate(manoeuvre, t, rho));
        if !closer.is_finite() || closer > 4.0 * size(near).max(1e-3 * scale) {
            return Err(PlanError::NoLimit { end });
        }
    }
    Ok(())
}
