//! Sampled twists (docs/model.md §21): the platform twist `t_a = [w, v_Cx, v_Cy]` and its
//! rate given at times `0 = t_0 < t_1 < ... < t_m`, interpolated by cubic Hermite segments.
//!
//! On `[t_k, t_k+1]`, with `h = t_k+1 - t_k` and `s = (t - t_k) / h`, each component is
//! `h00(s) y_k + h10(s) h y'_k + h01(s) y_k+1 + h11(s) h y'_k+1` with the Hermite basis
//! `h00 = 2s^3 - 3s^2 + 1`, `h10 = s^3 - 2s^2 + s`, `h01 = -2s^3 + 3s^2`, `h11 = s^3 - s^2`:
//! the interpolant and its derivative take the samples' values exactly at the knots, so
//! the twist is C1. Before 0 and after the last sample the end segments are extended.

use std::fmt;

use crate::manoeuvre::bounds::{LARGEST, LARGEST_ACCELERATION, LARGEST_RATE};

/// The keys of a `[[sample]]` table, in the order of [`Sample::values`].
pub const KEYS: [&str; 7] = ["t", "w", "v_x", "v_y", "w_dot", "v_x_dot", "v_y_dot"];
/// The units of the three twist components.
const UNITS: [&str; 3] = ["rad/s", "m/s", "m/s"];

/// One sample of a twist history: the time, the twist and its time derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// s, from the start of the manoeuvre.
    pub t: f64,
    /// `[w (rad/s), v_Cx (m/s), v_Cy (m/s)]` in B components (13).
    pub twist: [f64; 3],
    /// Their time derivatives (16): rad/s^2, m/s^2, m/s^2.
    pub twist_dot: [f64; 3],
}

impl Sample {
    /// A sample at `t` of the twist `[w, v_x, v_y]` and its rate `[w_dot, v_x_dot, v_y_dot]`.
    pub fn new(t: f64, twist: [f64; 3], twist_dot: [f64; 3]) -> Self {
        Sample {
            t,
            twist,
            twist_dot,
        }
    }

    /// `[t, w, v_x, v_y, w_dot, v_x_dot, v_y_dot]`, the values of [`KEYS`].
    pub fn values(&self) -> [f64; 7] {
        let [w, vx, vy] = self.twist;
        let [wd, vxd, vyd] = self.twist_dot;
        [self.t, w, vx, vy, wd, vxd, vyd]
    }
}

/// A checked twist history of samples: at least two, the first at t = 0, strictly
/// increasing times, every number finite, and the interpolant within `LARGEST_RATE` and
/// its rate within `LARGEST_ACCELERATION` everywhere between the first and last sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    samples: Vec<Sample>,
}

/// Why samples cannot make a twist history: which sample and key, what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleError {
    /// The 0-based sample at fault; `None` when the samples as a whole (or the pose or
    /// steering given with them) are.
    pub sample: Option<usize>,
    /// One of [`KEYS`] for a sample; `sample`, `initial.pose` or `initial.steering` otherwise.
    pub key: &'static str,
    /// What is wrong.
    pub message: String,
}

impl SampleError {
    /// The field's path as in a manoeuvre file: `sample[3].t`, or `sample`.
    pub fn field(&self) -> String {
        match self.sample {
            Some(k) => format!("sample[{k}].{}", self.key),
            None => self.key.to_string(),
        }
    }

    fn at(sample: usize, key: &'static str, message: String) -> Self {
        SampleError {
            sample: Some(sample),
            key,
            message,
        }
    }
}

impl fmt::Display for SampleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "field `{}`: {}", self.field(), self.message)
    }
}

impl std::error::Error for SampleError {}

impl Samples {
    /// Checks samples and makes them a twist history.
    pub fn new(samples: Vec<Sample>) -> Result<Samples, SampleError> {
        if samples.len() < 2 {
            return Err(SampleError {
                sample: None,
                key: "sample",
                message: format!(
                    "{} sample{}; at least 2 are needed, the first at t = 0 and the last at \
                     the end of the manoeuvre",
                    samples.len(),
                    if samples.len() == 1 { "" } else { "s" }
                ),
            });
        }
        for (k, s) in samples.iter().enumerate() {
            check_sample(k, s)?;
            if k == 0 && s.t != 0.0 {
                return Err(SampleError::at(
                    0,
                    "t",
                    format!("the first sample must be at t = 0, got {} s", s.t),
                ));
            }
            if k > 0 && s.t <= samples[k - 1].t {
                return Err(SampleError::at(
                    k,
                    "t",
                    format!(
                        "t = {} s is not after sample[{}].t = {} s: the times must increase \
                         strictly",
                        s.t,
                        k - 1,
                        samples[k - 1].t
                    ),
                ));
            }
        }
        let samples = Samples { samples };
        for k in 0..samples.samples.len() - 1 {
            samples.check_segment(k)?;
        }
        Ok(samples)
    }

    /// The samples, in time order.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The time of the last sample, s: the manoeuvre's duration.
    pub fn duration(&self) -> f64 {
        self.samples[self.samples.len() - 1].t
    }

    /// The segments `[t_k, t_k+1]`, in time order.
    pub fn segments(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.samples.windows(2).map(|w| (w[0].t, w[1].t))
    }

    /// The segment that holds t: the k with `t_k <= t < t_k+1`, the first before 0 and the
    /// last from its end on.
    pub fn segment(&self, t: f64) -> usize {
        let after = self.samples.partition_point(|s| s.t <= t);
        after.saturating_sub(1).min(self.samples.len() - 2)
    }

    /// The interpolated twist at t.
    pub fn value(&self, t: f64) -> [f64; 3] {
        let k = self.segment(t);
        let (a, b) = (&self.samples[k], &self.samples[k + 1]);
        let h = b.t - a.t;
        let s = (t - a.t) / h;
        [0, 1, 2].map(|j| {
            hermite(
                a.twist[j],
                h * a.twist_dot[j],
                b.twist[j],
                h * b.twist_dot[j],
                s,
            )
        })
    }

    /// The interpolant's time derivative at t.
    pub fn derivative(&self, t: f64) -> [f64; 3] {
        let k = self.segment(t);
        let (a, b) = (&self.samples[k], &self.samples[k + 1]);
        let h = b.t - a.t;
        let s = (t - a.t) / h;
        let s2 = s * s;
        let g0 = 6.0 * s2 - 6.0 * s;
        let g10 = 3.0 * s2 - 4.0 * s + 1.0;
        let g11 = 3.0 * s2 - 2.0 * s;
        [0, 1, 2].map(|j| {
            g0 * ((a.twist[j] - b.twist[j]) / h) + g10 * a.twist_dot[j] + g11 * b.twist_dot[j]
        })
    }

    /// The power coefficients of segment k in `tau = t - t_k`, lowest first, for each of
    /// the three components: `[y_k, y'_k, (3 D - 2 y'_k - y'_k+1) / h,
    /// (y'_k + y'_k+1 - 2 D) / h^2]` with `D = (y_k+1 - y_k) / h`.
    ///
    /// # Panics
    ///
    /// If k is not a segment: `k + 1` must be below the number of samples.
    pub fn taylor(&self, k: usize) -> [[f64; 4]; 3] {
        let (a, b) = (&self.samples[k], &self.samples[k + 1]);
        let h = b.t - a.t;
        [0, 1, 2].map(|j| {
            let (y0, y1, d0, d1) = (a.twist[j], b.twist[j], a.twist_dot[j], b.twist_dot[j]);
            let slope = (y1 - y0) / h;
            [
                y0,
                d0,
                (3.0 * slope - 2.0 * d0 - d1) / h,
                (d0 + d1 - 2.0 * slope) / (h * h),
            ]
        })
    }

    /// The direction of the twist as t -> 0+: the lowest Taylor order of the first
    /// segment at which some component is nonzero; `None` if the first segment's twist
    /// is zero throughout.
    pub fn initial_direction(&self) -> Option<[f64; 3]> {
        let c = self.taylor(0);
        (0..4).find_map(|k| {
            let d = [c[0][k], c[1][k], c[2][k]];
            (d != [0.0; 3]).then_some(d)
        })
    }

    /// Segment k's component j as `q(s) = b0 + b1 s + b2 s^2 + b3 s^3` on s in [0, 1]
    /// (t = t_k + s h): [b0, b1, b2, b3].
    fn unit_cubic(&self, k: usize, j: usize) -> [f64; 4] {
        let (a, b) = (&self.samples[k], &self.samples[k + 1]);
        let h = b.t - a.t;
        let (y0, y1, d0, d1) = (
            a.twist[j],
            b.twist[j],
            h * a.twist_dot[j],
            h * b.twist_dot[j],
        );
        [
            y0,
            d0,
            3.0 * (y1 - y0) - 2.0 * d0 - d1,
            2.0 * (y0 - y1) + d0 + d1,
        ]
    }

    /// The largest |component j| over segment k, and where (value, t): the ends and the
    /// interior zeros of its derivative (a quadratic) are the candidates.
    pub fn segment_peak(&self, k: usize, j: usize) -> (f64, f64) {
        let [_, b1, b2, b3] = self.unit_cubic(k, j);
        let mut candidates = vec![0.0, 1.0];
        candidates.extend(quadratic_roots(3.0 * b3, 2.0 * b2, b1));
        self.largest(k, &candidates, |t| self.value(t)[j])
    }

    /// The largest |d component j / dt| over segment k, and where (value, t): the ends
    /// and the vertex of the quadratic.
    pub fn segment_rate_peak(&self, k: usize, j: usize) -> (f64, f64) {
        let [_, _, b2, b3] = self.unit_cubic(k, j);
        let mut candidates = vec![0.0, 1.0];
        if b3 != 0.0 {
            candidates.push(-b2 / (3.0 * b3));
        }
        self.largest(k, &candidates, |t| self.derivative(t)[j])
    }

    /// max |f| over the candidate points s of segment k that lie in [0, 1].
    fn largest(&self, k: usize, candidates: &[f64], f: impl Fn(f64) -> f64) -> (f64, f64) {
        let (t0, t1) = (self.samples[k].t, self.samples[k + 1].t);
        candidates
            .iter()
            .filter(|s| (0.0..=1.0).contains(*s))
            .map(|&s| {
                // The end exactly: the next segment takes the same value and rate there (C1).
                let t = if s == 1.0 { t1 } else { t0 + s * (t1 - t0) };
                (f(t).abs(), t)
            })
            .fold((0.0, t0), |m, c| if c.0 > m.0 { c } else { m })
    }

    fn check_segment(&self, k: usize) -> Result<(), SampleError> {
        let (t0, t1) = (self.samples[k].t, self.samples[k + 1].t);
        for j in 0..3 {
            let unit = UNITS[j];
            let (value, t) = self.segment_peak(k, j);
            if value > LARGEST_RATE {
                return Err(SampleError::at(
                    k,
                    KEYS[1 + j],
                    format!(
                        "between t = {t0} s and sample[{}] at t = {t1} s the interpolated {} \
                         reaches {value:.3e} {unit} at t = {t:.4} s; at most {LARGEST_RATE} \
                         {unit}: add samples or make the rates agree with the values",
                        k + 1,
                        KEYS[1 + j]
                    ),
                ));
            }
            let (rate, t) = self.segment_rate_peak(k, j);
            if rate > LARGEST_ACCELERATION {
                return Err(SampleError::at(
                    k,
                    KEYS[4 + j],
                    format!(
                        "between t = {t0} s and sample[{}] at t = {t1} s the rate of change of \
                         the interpolated {} reaches {rate:.3e} {unit}/s at t = {t:.4} s; at \
                         most {LARGEST_ACCELERATION} {unit}/s",
                        k + 1,
                        KEYS[1 + j]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The cubic Hermite interpolant on s in [0, 1] of the values y0, y1 and the derivatives
/// (with respect to s, i.e. times the step) m0, m1: `h00 y0 + h10 m0 + h01 y1 + h11 m1`.
pub fn hermite(y0: f64, m0: f64, y1: f64, m1: f64, s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    h00 * y0 + h10 * m0 + h01 * y1 + h11 * m1
}

/// The real roots of `a s^2 + b s + c` (a linear or constant one when a = 0).
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a == 0.0 {
        return if b != 0.0 { vec![-c / b] } else { vec![] };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return vec![];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}

/// Every number of one sample finite and within its bound.
fn check_sample(k: usize, s: &Sample) -> Result<(), SampleError> {
    for (i, (key, v)) in KEYS.iter().zip(s.values()).enumerate() {
        if !v.is_finite() {
            return Err(SampleError::at(
                k,
                key,
                format!("must be a finite number, got {v}"),
            ));
        }
        let (bound, unit) = match i {
            0 => (LARGEST, "s"),
            1..=3 => (LARGEST_RATE, UNITS[i - 1]),
            _ => (LARGEST_ACCELERATION, UNITS[i - 4]),
        };
        let per_s = if i >= 4 { "/s" } else { "" };
        if v.abs() > bound {
            let message = if i == 0 {
                format!("{v:e} s is later than any manoeuvre; at most {bound:e} s")
            } else {
                format!("{v:e} {unit}{per_s} is beyond the bound of {bound} {unit}{per_s}")
            };
            return Err(SampleError::at(k, key, message));
        }
    }
    Ok(())
}
