//! The traction split's cone program (docs/model.md §12), without `std` or a heap: among the joint torques x with `B x = tau`, the one that
//! minimises the largest friction utilisation `max_i |F_i(x)| / (mu_i N_i)` with every
//! motor within its limit, `|x_j| <= limit_j`.
//!
//! Wheel i's force comes from its own two motors, `F_i = ((x_drive - o_drive) / r_i,
//! (x_steer - o_steer) / d_i)`, so the utilisation's components are `sigma_c (x_c - o_c)`
//! with `sigma = 1 / (r_i mu_i N_i)` and `1 / (d_i mu_i N_i)`. Over `x = x_mn + N z`, N an
//! orthonormal basis of the internal forces (null space of B, from a Householder QR of
//! B^T), the program in (z, s) is `min s` subject to a second-order cone
//! `(s, sigma_drive (x_drive - o_drive), sigma_steer (x_steer - o_steer))` per wheel on the
//! ground and a nonnegative slack per finite limit (two per motor). Every constraint
//! involves one wheel, so the Newton matrix is a sum of one small term per wheel,
//! `N_i^T D_i N_i`, dense in the k + 1 = 2n - 2 unknowns and factored by Cholesky: the
//! null-space form stays well conditioned where wheels far from their friction limit make
//! D_i vanish (every optimum has such wheels).
//!
//! From nothing ([`solve_split`], `interior`) the method is a primal-dual interior-point
//! method: Mehrotra's predictor-corrector with Nesterov-Todd scaling, from the minimum-norm
//! split. Where that start breaks a limit, a linear program first finds the least excess t
//! with `|x_j| <= limit_j + t`: t > 0 means no split meets the limits, and the utilisation is
//! then minimised within the limits widened by t. From the previous sample
//! ([`solve_split_warm`], `active_set`), Newton's method solves the optimality conditions of
//! the last optimum's tight constraints (`warm` keeps them) and checks the result.
//!
//! The files: `real` the scalars, `program` a sample's data, results and workspaces,
//! `interior` and `active_set` the two methods, `warm` what the warm start keeps.

mod active_set;
mod interior;
mod program;
mod real;
mod warm;

use interior::{cold, null_space};
use program::Dense;
pub use program::{dense_len, SplitError, SplitSolution, SplitStatus, Wheel, WheelWork};
pub use real::SplitReal;

/// Solves one sample's cone program (docs/model.md §12); the split is then each wheel's
/// [`WheelWork::torques`]. `work` holds one entry per wheel and `dense` at least
/// [`dense_len`]`(n)` values (their contents on entry do not matter). Allocation-free; an
/// iteration costs O(n k^2), at most 2 [`SplitReal::MAX_ITERATIONS`] of them.
pub fn solve_split<T: SplitReal>(
    wheels: &[Wheel<T>],
    work: &mut [WheelWork<T>],
    dense: &mut [T],
) -> Result<SplitSolution<T>, SplitError> {
    let lay = prepare(wheels, work, dense)?;
    cold(wheels, work, dense, lay)
}

/// As [`solve_split`], from the previous solve in `work` (the last sample's, of the same
/// vehicle): Newton's method on the optimality conditions of the constraints that were tight
/// there (docs/model.md §12), which along a run solves a sample in a few steps, and the
/// interior-point method where those conditions do not hold at the result (a wheel or a
/// motor joins or leaves the tight set) or `work` holds no optimum.
pub fn solve_split_warm<T: SplitReal>(
    wheels: &[Wheel<T>],
    work: &mut [WheelWork<T>],
    dense: &mut [T],
) -> Result<SplitSolution<T>, SplitError> {
    let lay = prepare(wheels, work, dense)?;
    if let Some(solution) = active_set::solve(wheels, work, dense, lay) {
        return Ok(solution);
    }
    cold(wheels, work, dense, lay)
}

/// A traction split kept from sample to sample for a vehicle of `N` wheels: the workspaces
/// of [`solve_split_warm`] in fixed-size arrays (`D` at least [`dense_len`]`(N)`, checked when
/// compiled), so that a controller holds one without a heap. Each generated vehicle module
/// names its own as `TractionSplitter` (docs/model.md §12).
#[derive(Debug, Clone)]
pub struct Splitter<T, const N: usize, const D: usize> {
    work: [WheelWork<T>; N],
    dense: [T; D],
}

impl<T: SplitReal, const N: usize, const D: usize> Splitter<T, N, D> {
    const FITS: () = assert!(D >= dense_len(N), "D must be at least dense_len(N)");

    /// A splitter with no sample solved yet: its first program runs the interior-point
    /// method.
    pub fn new() -> Self {
        let () = Self::FITS;
        Splitter {
            work: [WheelWork::default(); N],
            dense: [T::ZERO; D],
        }
    }

    /// This sample's program (docs/model.md §12), from the last one's optimum
    /// ([`solve_split_warm`]); the split is then [`torques`](Self::torques).
    pub fn split(&mut self, wheels: &[Wheel<T>; N]) -> Result<SplitSolution<T>, SplitError> {
        solve_split_warm(wheels, &mut self.work, &mut self.dense)
    }

    /// Each wheel's two torques (drive, steer) of the last split, N m.
    pub fn torques(&self) -> [[T; 2]; N] {
        self.work.map(|w| w.torques())
    }

    /// Forgets the last optimum (after a jump in the samples): the next program runs the
    /// interior-point method.
    pub fn reset(&mut self) {
        self.work = [WheelWork::default(); N];
    }
}

impl<T: SplitReal, const N: usize, const D: usize> Default for Splitter<T, N, D> {
    fn default() -> Self {
        Self::new()
    }
}

/// Checks a program's data and workspaces and forms the null-space basis N in `dense`.
fn prepare<T: SplitReal>(
    wheels: &[Wheel<T>],
    work: &[WheelWork<T>],
    dense: &mut [T],
) -> Result<Dense, SplitError> {
    let n = wheels.len();
    if work.len() != n || n < 2 || dense.len() < dense_len(n) {
        return Err(SplitError::Shape);
    }
    let lay = Dense {
        m: 2 * n,
        k: 2 * n - 3,
    };
    let finite = |w: &Wheel<T>| {
        w.columns.iter().flatten().all(|e| e.finite())
            && w.start.iter().chain(&w.offset).all(|e| e.finite())
            && (!w.on_ground || w.scale.iter().all(|e| e.finite()))
            && w.limits.iter().all(|l| *l >= T::ZERO)
    };
    if !wheels.iter().all(finite) {
        return Err(SplitError::NonFinite);
    }
    if !wheels.iter().any(|w| w.on_ground) {
        return Err(SplitError::NoContact);
    }
    if !null_space(wheels, dense, lay) {
        return Err(SplitError::Singular);
    }
    Ok(lay)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small linear congruential generator (Knuth's MMIX constants): uniform in [-1, 1).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// det of the 3 x 3 matrix whose columns are a, b, c.
    fn det3(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
        a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1])
            + c[0] * (a[1] * b[2] - a[2] * b[1])
    }

    /// A random two-wheel program (k = 1), its null vector by cofactors (independent of the
    /// solver's QR), and the map z -> x.
    fn program(rng: &mut Lcg, limit: f64) -> ([Wheel<f64>; 2], [f64; 4]) {
        let mut col = || [rng.next(), rng.next(), rng.next()];
        let cols = [col(), col(), col(), col()];
        let mut wheels = [Wheel {
            columns: [[0.0; 3]; 2],
            start: [0.0; 2],
            limits: [limit; 2],
            scale: [0.0; 2],
            offset: [0.0; 2],
            on_ground: true,
        }; 2];
        // The null vector of B = [c0 c1 c2 c3]: n_j = (-1)^j det(B without column j).
        let null = [
            det3(cols[1], cols[2], cols[3]),
            -det3(cols[0], cols[2], cols[3]),
            det3(cols[0], cols[1], cols[3]),
            -det3(cols[0], cols[1], cols[2]),
        ];
        for (i, w) in wheels.iter_mut().enumerate() {
            w.columns = [cols[2 * i], cols[2 * i + 1]];
            w.start = [0.5 * rng.next(), 0.5 * rng.next()];
            w.scale = [1.0 + 0.5 * rng.next(), 1.0 + 0.5 * rng.next()];
            w.offset = [0.2 * rng.next(), 0.2 * rng.next()];
        }
        (wheels, null)
    }

    /// The interval of z in which every motor is within `limit`.
    fn within_limits(wheels: &[Wheel<f64>; 2], null: &[f64; 4], limit: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (j, &nj) in null.iter().enumerate() {
            let x0 = wheels[j / 2].start[j % 2];
            let (a, b) = ((-limit - x0) / nj, (limit - x0) / nj);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
        (lo, hi)
    }

    /// A program's data rounded to f32.
    fn narrow(w: Wheel<f64>) -> Wheel<f32> {
        Wheel {
            columns: w.columns.map(|c| c.map(|e| e as f32)),
            start: w.start.map(|e| e as f32),
            limits: w.limits.map(|e| e as f32),
            scale: w.scale.map(|e| e as f32),
            offset: w.offset.map(|e| e as f32),
            on_ground: w.on_ground,
        }
    }

    /// x at z, motor j.
    fn x_at(wheels: &[Wheel<f64>; 2], null: &[f64; 4], z: f64, j: usize) -> f64 {
        wheels[j / 2].start[j % 2] + null[j] * z
    }

    /// The peak utilisation at z.
    fn util_at(wheels: &[Wheel<f64>; 2], null: &[f64; 4], z: f64) -> f64 {
        (0..2)
            .map(|i| {
                let w = &wheels[i];
                let a = w.scale[0] * (x_at(wheels, null, z, 2 * i) - w.offset[0]);
                let b = w.scale[1] * (x_at(wheels, null, z, 2 * i + 1) - w.offset[1]);
                (a * a + b * b).sqrt()
            })
            .fold(0.0, f64::max)
    }

    /// The minimum of a convex function on [lo, hi] by golden-section search to round-off.
    fn golden(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
        let r = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..200 {
            let (a, b) = (hi - r * (hi - lo), lo + r * (hi - lo));
            if f(a) < f(b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        f(0.5 * (lo + hi))
    }

    #[test]
    fn two_wheel_programs_match_a_line_search() {
        let mut rng = Lcg(27);
        let (mut feasible, mut infeasible) = (0, 0);
        for _ in 0..2000 {
            let limit = 0.3 + 0.5 * (rng.next() + 1.0);
            let (wheels, null) = program(&mut rng, limit);
            let scale = null.iter().fold(0.0f64, |a, e| a.max(e.abs()));
            if scale < 1e-3 {
                continue;
            }
            // The interval of z within the limits.
            let (lo, hi) = within_limits(&wheels, &null, limit);
            let mut work = [WheelWork::default(); 2];
            let mut dense = [0.0; dense_len(2)];
            let s = solve_split(&wheels, &mut work, &mut dense).unwrap();
            if lo < hi - 1e-9 {
                feasible += 1;
                let best = golden(|z| util_at(&wheels, &null, z), lo, hi);
                assert_eq!(s.status, SplitStatus::Optimal, "{wheels:?}");
                // Tolerance 1e-10 on the gap relative to (1 + util): 1e-8 leaves room.
                assert!(
                    (s.util - best).abs() <= 1e-8 * (1.0 + best),
                    "{} {best}",
                    s.util
                );
                // B x = tau still holds: x - x_mn is along the null vector.
                let dx: [f64; 4] = core::array::from_fn(|j| {
                    work[j / 2].torques()[j % 2] - wheels[j / 2].start[j % 2]
                });
                let along = dx.iter().zip(&null).map(|(a, b)| a * b).sum::<f64>()
                    / null.iter().map(|b| b * b).sum::<f64>();
                for j in 0..4 {
                    assert!((dx[j] - along * null[j]).abs() <= 1e-12, "{dx:?}");
                }
            } else if lo > hi + 1e-6 {
                infeasible += 1;
                // The least excess: min over z of max_j |x_j(z)| - limit.
                let excess = |z: f64| {
                    (0..4)
                        .map(|j| x_at(&wheels, &null, z, j).abs() - limit)
                        .fold(f64::NEG_INFINITY, f64::max)
                };
                let best = golden(excess, -1e3 / scale, 1e3 / scale);
                let SplitStatus::Infeasible { excess: t } = s.status else {
                    panic!("{s:?}: least excess {best}");
                };
                assert!((t - best).abs() <= 1e-8 * (1.0 + best), "{t} {best}");
            }
        }
        assert!(
            feasible > 500 && infeasible > 100,
            "{feasible} {infeasible}"
        );
    }

    /// Sequences of slowly changing two-wheel programs (torques and friction drifting, as
    /// along a run), each solved from the last one's tight set: every optimum matches the
    /// line search, and most come from the warm start.
    #[test]
    fn warm_solves_along_a_drift_match_a_line_search() {
        let mut rng = Lcg(30);
        let (mut warm, mut narrow_warm, mut total) = (0, 0, 0);
        for _ in 0..100 {
            let limit = 0.6 + 0.5 * (rng.next() + 1.0);
            let (mut wheels, null) = program(&mut rng, limit);
            let drift: [[f64; 2]; 2] = core::array::from_fn(|_| [rng.next(), rng.next()]);
            let mut splitter = Splitter::<f64, 2, { dense_len(2) }>::new();
            let mut narrow_work = [WheelWork::<f32>::default(); 2];
            let mut narrow_dense = [0.0f32; dense_len(2)];
            for _ in 0..50 {
                for (w, d) in wheels.iter_mut().zip(&drift) {
                    w.start = [w.start[0] + 0.002 * d[0], w.start[1] + 0.002 * d[1]];
                    w.scale = [w.scale[0] * (1.0 + 0.001 * d[1]), w.scale[1]];
                }
                let (lo, hi) = within_limits(&wheels, &null, limit);
                let s = splitter.split(&wheels).unwrap();
                let narrow = wheels.map(narrow);
                let t = solve_split_warm(&narrow, &mut narrow_work, &mut narrow_dense).unwrap();
                if lo >= hi - 1e-6 {
                    continue;
                }
                total += 1;
                warm += usize::from(s.warm);
                narrow_warm += usize::from(t.warm);
                // As in the cold f32 test below: 1e-4 of (1 + util).
                assert!(
                    (t.util as f64 - s.util).abs() <= 1e-4 * (1.0 + s.util),
                    "{} {}",
                    t.util,
                    s.util
                );
                let best = golden(|z| util_at(&wheels, &null, z), lo, hi);
                assert_eq!(s.status, SplitStatus::Optimal, "{wheels:?}");
                assert!(
                    (s.util - best).abs() <= 1e-8 * (1.0 + best),
                    "{} {best} (warm {})",
                    s.util,
                    s.warm
                );
                for (j, x) in splitter.torques().into_iter().flatten().enumerate() {
                    assert!(x.abs() <= limit, "motor {j}: {x} beyond {limit}");
                }
            }
        }
        assert!(
            total > 2000 && 2 * warm > total && 2 * narrow_warm > total,
            "{warm} and {narrow_warm} (f32) of {total}"
        );
    }

    #[test]
    fn the_f32_solve_is_within_its_tolerance_of_the_f64_one() {
        let mut rng = Lcg(28);
        let mut compared = 0;
        for _ in 0..500 {
            let (wheels, _) = program(&mut rng, f64::INFINITY);
            let mut work = [WheelWork::default(); 2];
            let mut dense = [0.0; dense_len(2)];
            let Ok(s) = solve_split(&wheels, &mut work, &mut dense) else {
                continue;
            };
            let narrow = wheels.map(narrow);
            let mut work = [WheelWork::<f32>::default(); 2];
            let mut dense = [0.0f32; dense_len(2)];
            let t = solve_split(&narrow, &mut work, &mut dense).unwrap();
            assert_eq!(t.status, SplitStatus::Optimal);
            // f32's tolerance is 1e-5 of (1 + util); data rounded to f32 move the optimum by
            // some 1e-7 relative, B's null vector by its condition times that: 1e-4.
            assert!(
                (t.util as f64 - s.util).abs() <= 1e-4 * (1.0 + s.util),
                "{} {}",
                t.util,
                s.util
            );
            compared += 1;
        }
        assert!(compared > 400, "{compared}");
    }

    #[test]
    fn bad_programs_are_errors() {
        let mut rng = Lcg(29);
        let (mut wheels, _) = program(&mut rng, 1.0);
        let mut work = [WheelWork::default(); 2];
        let mut dense = [0.0; dense_len(2)];
        assert_eq!(
            solve_split(&wheels, &mut work[..1], &mut dense),
            Err(SplitError::Shape)
        );
        assert_eq!(
            solve_split(&wheels, &mut work, &mut dense[..3]),
            Err(SplitError::Shape)
        );
        wheels[0].start[1] = f64::NAN;
        assert_eq!(
            solve_split(&wheels, &mut work, &mut dense),
            Err(SplitError::NonFinite)
        );
        wheels[0].start[1] = 0.0;
        wheels[1].limits[0] = -1.0;
        assert_eq!(
            solve_split(&wheels, &mut work, &mut dense),
            Err(SplitError::NonFinite)
        );
        wheels[1].limits[0] = 1.0;
        wheels.iter_mut().for_each(|w| w.on_ground = false);
        assert_eq!(
            solve_split(&wheels, &mut work, &mut dense),
            Err(SplitError::NoContact)
        );
        wheels.iter_mut().for_each(|w| w.on_ground = true);
        // B of rank 2: the third row a multiple of the first.
        for w in wheels.iter_mut() {
            for c in w.columns.iter_mut() {
                c[2] = 2.0 * c[0];
            }
        }
        assert_eq!(
            solve_split(&wheels, &mut work, &mut dense),
            Err(SplitError::Singular)
        );
    }
}
