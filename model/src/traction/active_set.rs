//! The traction split from the previous sample's tight constraints (docs/model.md §12).
//!
//! Along a run the optimum moves little from one sample to the next, and so does the set of
//! constraints it meets with equality: the wheels at the peak utilisation and the motors at a
//! limit. With that set fixed, the optimum of the cone program solves the square system of its
//! optimality conditions in the internal forces z (`x = x_mn + N z`), a multiplier lambda_i per
//! tight wheel and mu_j per motor at its limit (sigma_j = +-1), with the peak `s = r_1(z)` of the
//! first tight wheel and `lambda_1 = 1 - sum_(i > 1) lambda_i` (stationarity in s) eliminated:
//!
//! ```text
//! sum_i lambda_i grad r_i + sum_j mu_j sigma_j N_j^T = 0      (stationarity in z)
//! r_i(z) - r_1(z)                                   = 0      (each other tight wheel)
//! sigma_j x_j(z) - limit_j                          = 0      (each motor at a limit)
//! ```
//!
//! with `r_i = |u_i|`, `u_i = S_i (x_i - o_i)` the wheel's utilisation vector and
//! `grad r_i = N_i^T S_i u_i / r_i`. Newton's method from the previous optimum (its x projected
//! onto this sample's `B x = tau`, its multipliers) converges in a few steps. The result is the
//! program's optimum exactly when the multipliers are non-negative and every other wheel and
//! motor is within the peak and its limit (the program is convex): that is checked, and a
//! violation changes the set by one constraint (the most negative multiplier leaves, or the
//! worst violation joins) and Newton's method runs again, a few times at most before the
//! interior-point method takes over.

use super::program::{peak, Dense, SplitSolution, SplitStatus, Wheel, WheelWork, SOL};
use super::real::{Order, SplitReal};
use super::warm::{Past, Warm};

/// Newton steps of one tight set at most.
const NEWTON_STEPS: usize = 8;

/// Changes of the tight set at most before the interior-point method takes over.
const SET_CHANGES: usize = 3;

/// A constraint counts as tight at a recorded optimum within this fraction of the peak (a
/// wheel) or of `1 + limit` (a motor).
const TIGHT: f64 = 1e-6;

/// Records the tight constraints of the interior-point method's result and their multipliers
/// (the duals of the cones' first components and of the limit rows), or none where `optimal`
/// is false.
pub(super) fn record<T: SplitReal>(
    wheels: &[Wheel<T>],
    work: &mut [WheelWork<T>],
    util: T,
    optimal: bool,
) {
    let tight = T::of(TIGHT);
    for (w, wk) in wheels.iter().zip(work.iter_mut()) {
        let mut warm = Warm::default();
        if optimal {
            if w.on_ground && wk.active[0] {
                let u = utilisation(w, &wk.x);
                let r = (u[0] * u[0] + u[1] * u[1]).root();
                if r >= util * (T::ONE - tight) {
                    warm.tight = true;
                    warm.lambda = wk.z[0];
                }
            }
            for c in 0..2 {
                let limit = w.limits[c];
                if !limit.finite() || limit - wk.x[c].magnitude() > tight * (T::ONE + limit) {
                    continue;
                }
                let upper = wk.x[c] >= T::ZERO;
                warm.bound[c] = if upper { 1 } else { -1 };
                // Rows 3, 4 are the drive's upper and lower limit, 5, 6 the steer's.
                let row = 3 + 2 * c + usize::from(!upper);
                warm.mu[c] = if wk.active[row] { wk.z[row] } else { T::ZERO };
            }
        }
        wk.warm = warm;
    }
}

/// `u = S (x - o)`: a wheel's utilisation vector at its torques x.
fn utilisation<T: SplitReal>(w: &Wheel<T>, x: &[T; 2]) -> [T; 2] {
    [
        w.scale[0] * (x[0] - w.offset[0]),
        w.scale[1] * (x[1] - w.offset[1]),
    ]
}

/// The tight set's Newton system, its unknowns `(z, lambda, mu)` in this order: the
/// multipliers wheel by wheel (lambda_i but the first tight wheel's, then mu of the drive,
/// then of the steer).
struct System<'a, T> {
    wheels: &'a [Wheel<T>],
    work: &'a mut [WheelWork<T>],
    dense: &'a mut [T],
    lay: Dense,
    /// s, the peak utilisation: the first tight wheel's at the last assembly.
    s: T,
    /// The number of unknowns.
    p: usize,
    /// The first tight wheel.
    first: usize,
}

/// Why a tight set's result is not the optimum, and the change that may make it one.
enum Verdict {
    /// The optimality conditions hold: the result is the optimum.
    Optimal,
    /// Wheel i leaves (`Some(None)`) or motor c of wheel i leaves (`Some(Some(c))`) the set.
    Leave(usize, Option<usize>),
    /// Wheel i joins, or motor c of wheel i joins at the limit of its sign.
    Join(usize, Option<usize>),
}

impl<T: SplitReal> System<'_, T> {
    /// z, at the start of the vectors.
    fn z(&self) -> usize {
        self.lay.vector(SOL)
    }

    /// x_j = start_j + N_j z of every motor into each wheel's `x`.
    fn torques(&mut self) {
        let (k, z) = (self.lay.k, self.z());
        for (i, wk) in self.work.iter_mut().enumerate() {
            for c in 0..2 {
                let row = &self.dense[(2 * i + c) * k..(2 * i + c + 1) * k];
                let mut x = self.wheels[i].start[c];
                for (a, b) in row.iter().zip(&self.dense[z..z + k]) {
                    x += *a * *b;
                }
                wk.x[c] = x;
            }
        }
    }

    /// Counts the unknowns and finds the first tight wheel; `false` where no wheel is tight or
    /// the set names a wheel off the ground or a motor without a limit.
    fn count(&mut self) -> bool {
        let mut p = self.lay.k;
        let mut first = None;
        for (i, (w, wk)) in self.wheels.iter().zip(self.work.iter()).enumerate() {
            if wk.warm.tight {
                if !w.on_ground {
                    return false;
                }
                if first.is_none() {
                    first = Some(i);
                } else {
                    p += 1;
                }
            }
            for c in 0..2 {
                if wk.warm.bound[c] != 0 {
                    if !w.limits[c].finite() {
                        return false;
                    }
                    p += 1;
                }
            }
        }
        self.p = p;
        match first {
            Some(i) => {
                self.first = i;
                true
            }
            None => false,
        }
    }

    /// The residual F of the optimality conditions into the augmented column of the system
    /// (negated: the Newton step solves `J d = -F`), with the Jacobian J when `jacobian` is
    /// set; the residual's size relative to its terms. Sets s and lambda_1.
    fn assemble(&mut self, jacobian: bool) -> T {
        let (k, p) = (self.lay.k, self.p);
        let (zero, one) = (T::ZERO, T::ONE);
        let (at, stride) = (self.lay.kkt(), p + 1);
        let (basis, rest) = self.dense.split_at_mut(self.lay.h());
        let a = &mut rest[at - self.lay.h()..at - self.lay.h() + p * stride];
        if jacobian {
            a.fill(zero);
        } else {
            a.chunks_exact_mut(stride).for_each(|row| row[p] = zero);
        }
        let rows = |i: usize| basis[2 * i * k..(2 * i + 2) * k].split_at(k);
        // The first tight wheel: its utilisation is s, its gradient N_1^T g_1.
        let first = self.first;
        let (w1, wk1) = (&self.wheels[first], &self.work[first]);
        let u1 = utilisation(w1, &wk1.x);
        let r1 = (u1[0] * u1[0] + u1[1] * u1[1]).root();
        if r1 <= zero || !r1.finite() {
            return T::INFINITY;
        }
        self.s = r1;
        let g1 = [w1.scale[0] * u1[0] / r1, w1.scale[1] * u1[1] / r1];
        let reference = (rows(first), g1);
        let mut lambda_1 = one;
        for wk in self.work.iter() {
            if wk.warm.tight {
                lambda_1 = lambda_1 - wk.warm.lambda;
            }
        }
        // lambda of the first wheel is 1 - the others': the value, not the iterate's.
        lambda_1 += self.work[first].warm.lambda;
        self.work[first].warm.lambda = lambda_1;
        let mut col = k;
        let (mut worst, mut scale) = (zero, one);
        for (i, (w, wk)) in self.wheels.iter().zip(self.work.iter()).enumerate() {
            let (na, nb) = rows(i);
            if wk.warm.tight {
                let u = utilisation(w, &wk.x);
                let r = (u[0] * u[0] + u[1] * u[1]).root();
                if r <= zero || !r.finite() {
                    return T::INFINITY;
                }
                let lambda = wk.warm.lambda;
                let (s0, s1) = (w.scale[0], w.scale[1]);
                let g = [s0 * u[0] / r, s1 * u[1] / r];
                // -lambda_i N_i^T g_i joins -F_z.
                for (row, (&ae, &be)) in a.chunks_exact_mut(stride).zip(na.iter().zip(nb)) {
                    let term = lambda * (ae * g[0] + be * g[1]);
                    row[p] = row[p] - term;
                    scale = scale.max_of(term.magnitude());
                }
                if jacobian {
                    // lambda times the Hessian of r: N_i^T S (I / r - u u^T / r^3) S N_i.
                    let r3 = r * r * r;
                    let m00 = lambda * s0 * s0 * (one / r - u[0] * u[0] / r3);
                    let m01 = -lambda * s0 * s1 * u[0] * u[1] / r3;
                    let m11 = lambda * s1 * s1 * (one / r - u[1] * u[1] / r3);
                    for (row, (&ae, &be)) in a.chunks_exact_mut(stride).zip(na.iter().zip(nb)) {
                        let (pe, qe) = (m00 * ae + m01 * be, m01 * ae + m11 * be);
                        for (h, (&af, &bf)) in row[..k].iter_mut().zip(na.iter().zip(nb)) {
                            *h += pe * af + qe * bf;
                        }
                    }
                }
                if i != first {
                    let f_c = r - r1;
                    a[col * stride + p] = -f_c;
                    worst = worst.max_of(f_c.magnitude() / (one + r1));
                    if jacobian {
                        constraint(a, stride, col, ((na, nb), g), Some(reference));
                    }
                    col += 1;
                }
            }
            for c in 0..2 {
                let bound = wk.warm.bound[c];
                if bound == 0 {
                    continue;
                }
                let sigma = if bound > 0 { one } else { -one };
                let limit = w.limits[c];
                let f_l = sigma * wk.x[c] - limit;
                a[col * stride + p] = -f_l;
                worst = worst.max_of(f_l.magnitude() / (one + limit));
                let row = if c == 0 { na } else { nb };
                let mu = wk.warm.mu[c];
                for (x, &n) in a.chunks_exact_mut(stride).zip(row) {
                    let term = mu * sigma * n;
                    x[p] = x[p] - term;
                    scale = scale.max_of(term.magnitude());
                }
                if jacobian {
                    let g = if c == 0 { [sigma, zero] } else { [zero, sigma] };
                    constraint(a, stride, col, ((na, nb), g), None);
                }
                col += 1;
            }
        }
        // Stationarity relative to its largest term (and 1, the objective's).
        for row in a.chunks_exact(stride).take(k) {
            worst = worst.max_of(row[p].magnitude() / scale);
        }
        worst
    }

    /// Solves the assembled system by Gaussian elimination with partial pivoting, the
    /// solution into the augmented column; `false` where a pivot vanishes. A nearly singular
    /// system (a degenerate tight set) gives a wild step instead, which the residual and the
    /// check of the result reject: no result is taken that does not meet the optimality
    /// conditions.
    fn eliminate(&mut self) -> bool {
        let p = self.p;
        let stride = p + 1;
        let at = self.lay.kkt();
        let a = &mut self.dense[at..at + p * stride];
        for c in 0..p {
            let (mut pivot, mut size) = (c, a[c * stride + c].magnitude());
            for r in c + 1..p {
                let e = a[r * stride + c].magnitude();
                if e > size {
                    (pivot, size) = (r, e);
                }
            }
            if size <= T::ZERO || !size.finite() {
                return false;
            }
            let (head, tail) = a.split_at_mut((c + 1) * stride);
            let row = &mut head[c * stride + c..];
            if pivot != c {
                let other = &mut tail[(pivot - c - 1) * stride + c..(pivot - c) * stride];
                row.swap_with_slice(other);
            }
            let (d, rest) = row.split_first().expect("the pivot row");
            for target in tail.chunks_exact_mut(stride) {
                let (lead, target) = target[c..].split_first_mut().expect("a row");
                let f = *lead / *d;
                if f != T::ZERO {
                    for (t, r) in target.iter_mut().zip(rest.iter()) {
                        *t = *t - f * *r;
                    }
                }
            }
        }
        for r in (0..p).rev() {
            let (head, tail) = a.split_at_mut((r + 1) * stride);
            let row = &mut head[r * stride..];
            let mut e = row[p];
            for (c, coefficient) in row[r + 1..p].iter().enumerate() {
                e = e - *coefficient * tail[c * stride + p];
            }
            row[p] = e / row[r];
        }
        true
    }

    /// Takes the Newton step in the augmented column (lambda_1 follows at the next assembly).
    fn update(&mut self) {
        let (k, p) = (self.lay.k, self.p);
        let (z, at) = (self.z(), self.lay.kkt());
        let step = |dense: &[T], r: usize| dense[at + r * (p + 1) + p];
        for e in 0..k {
            let d = step(self.dense, e);
            self.dense[z + e] += d;
        }
        let mut col = k;
        for (i, wk) in self.work.iter_mut().enumerate() {
            if wk.warm.tight && i != self.first {
                wk.warm.lambda += step(self.dense, col);
                col += 1;
            }
            for c in 0..2 {
                if wk.warm.bound[c] != 0 {
                    wk.warm.mu[c] += step(self.dense, col);
                    col += 1;
                }
            }
        }
    }

    /// Newton's method on the set's conditions from the iterate; `Some(steps)` where the
    /// residual reached the tolerance.
    fn newton(&mut self) -> Option<usize> {
        for steps in 0..=NEWTON_STEPS {
            self.torques();
            // A guess from the last sample is never the optimum to the tolerance: its first
            // assembly forms the Jacobian at once; later ones only where the residual says
            // that another step is needed.
            let residual = self.assemble(steps == 0);
            if !residual.finite() {
                return None;
            }
            if residual <= T::TOLERANCE {
                return Some(steps);
            }
            if steps == NEWTON_STEPS {
                return None;
            }
            if steps > 0 {
                self.assemble(true);
            }
            if !self.eliminate() {
                return None;
            }
            self.update();
        }
        None
    }

    /// Whether the converged result is the optimum, else the change of the set to try.
    fn verdict(&self) -> Verdict {
        let tol = T::TOLERANCE;
        let mut leave = (T::ZERO, None);
        let mut join = (T::ZERO, None);
        for (i, (w, wk)) in self.wheels.iter().zip(self.work.iter()).enumerate() {
            if wk.warm.tight {
                if wk.warm.lambda < leave.0 {
                    leave = (wk.warm.lambda, Some((i, None)));
                }
            } else if w.on_ground {
                let u = utilisation(w, &wk.x);
                let r = (u[0] * u[0] + u[1] * u[1]).root();
                let over = (r - self.s) / (T::ONE + self.s);
                if over > join.0 {
                    join = (over, Some((i, None)));
                }
            }
            for c in 0..2 {
                let limit = w.limits[c];
                if wk.warm.bound[c] != 0 {
                    // mu is in units of lambda |grad r| = |S| (one per N m).
                    let unit = w.scale[0].magnitude().max_of(w.scale[1].magnitude());
                    let mu = wk.warm.mu[c] / unit;
                    if mu < leave.0 {
                        leave = (mu, Some((i, Some(c))));
                    }
                } else if limit.finite() {
                    let over = (wk.x[c].magnitude() - limit) / (T::ONE + limit);
                    if over > join.0 {
                        join = (over, Some((i, Some(c))));
                    }
                }
            }
        }
        match (leave, join) {
            ((l, Some((i, c))), _) if l < -tol => Verdict::Leave(i, c),
            (_, (j, Some((i, c)))) if j > T::ZERO && (c.is_some() || j > tol) => {
                Verdict::Join(i, c)
            }
            _ => Verdict::Optimal,
        }
    }
}

/// A wheel's rows of N and the 2-vector g of a constraint's gradient `N_i^T g` in z.
type Gradient<'a, T> = ((&'a [T], &'a [T]), [T; 2]);

/// Fills row and column `col` of the Newton matrix with a constraint's gradient in z,
/// `N_i^T g` less the first tight wheel's `N_1^T g_1` where given.
fn constraint<T: SplitReal>(
    a: &mut [T],
    stride: usize,
    col: usize,
    ((na, nb), g): Gradient<'_, T>,
    less: Option<Gradient<'_, T>>,
) {
    let k = na.len();
    let (head, tail) = a.split_at_mut(col * stride);
    let row = &mut tail[..k];
    for (x, (&ae, &be)) in row.iter_mut().zip(na.iter().zip(nb)) {
        *x = ae * g[0] + be * g[1];
    }
    if let Some(((ra, rb), h)) = less {
        for (x, (&ae, &be)) in row.iter_mut().zip(ra.iter().zip(rb)) {
            *x = *x - (ae * h[0] + be * h[1]);
        }
    }
    for (e, x) in row.iter().enumerate() {
        head[e * stride + col] = *x;
    }
}

/// The optimum from the tight set recorded in `work`, or `None` where there is none or it
/// does not lead to the optimum within [`SET_CHANGES`] changes. The null-space basis is in
/// `dense`.
pub(super) fn solve<T: SplitReal>(
    wheels: &[Wheel<T>],
    work: &mut [WheelWork<T>],
    dense: &mut [T],
    lay: Dense,
) -> Option<SplitSolution<T>> {
    let k = lay.k;
    let mut system = System {
        wheels,
        work,
        dense,
        lay,
        s: T::ZERO,
        p: 0,
        first: 0,
    };
    if !system.count() {
        return None;
    }
    // The guess: the last optimum extrapolated through the ones before where they are known
    // (by a parabola through three, a line through two: samples evenly spaced in time gain an
    // order of accuracy each), its torques projected onto this sample's `B x = tau`
    // (z = N^T (x - x_mn), N orthonormal).
    for wk in system.work.iter_mut() {
        let warm = &mut wk.warm;
        let now = Past {
            x: wk.x,
            lambda: warm.lambda,
            mu: warm.mu,
        };
        let guess = match warm.depth {
            0 => now,
            1 => now.line(&warm.past[0]),
            _ => now.parabola(&warm.past[0], &warm.past[1]),
        };
        (wk.x, warm.lambda, warm.mu) = (guess.x, guess.lambda, guess.mu);
        warm.past = [now, warm.past[0]];
        warm.depth = warm.depth.min(1) + 1;
    }
    let z = system.z();
    for e in 0..k {
        let mut d = T::ZERO;
        for (i, (w, wk)) in wheels.iter().zip(system.work.iter()).enumerate() {
            for c in 0..2 {
                d += system.dense[(2 * i + c) * k + e] * (wk.x[c] - w.start[c]);
            }
        }
        system.dense[z + e] = d;
    }
    let mut iterations = 0;
    for _ in 0..=SET_CHANGES {
        iterations += system.newton()?;
        match system.verdict() {
            Verdict::Optimal => {
                let mut gap = T::ZERO;
                for (w, wk) in wheels.iter().zip(system.work.iter()) {
                    let u = utilisation(w, &wk.x);
                    if wk.warm.tight {
                        let r = (u[0] * u[0] + u[1] * u[1]).root();
                        gap += (wk.warm.lambda * (system.s - r)).magnitude();
                    }
                }
                for (w, wk) in wheels.iter().zip(system.work.iter_mut()) {
                    // A motor at its limit meets it to the tolerance; exactly, once set there.
                    for c in 0..2 {
                        match wk.warm.bound[c] {
                            1 => wk.x[c] = w.limits[c],
                            -1 => wk.x[c] = -w.limits[c],
                            _ => {}
                        }
                    }
                }
                return Some(SplitSolution {
                    status: SplitStatus::Optimal,
                    util: peak(wheels, system.work),
                    iterations,
                    gap,
                    warm: true,
                });
            }
            Verdict::Leave(i, None) => system.work[i].warm.tight = false,
            Verdict::Leave(i, Some(c)) => system.work[i].warm.bound[c] = 0,
            Verdict::Join(i, None) => {
                let warm = &mut system.work[i].warm;
                warm.tight = true;
                warm.lambda = T::ZERO;
                warm.past.iter_mut().for_each(|p| p.lambda = T::ZERO);
            }
            Verdict::Join(i, Some(c)) => {
                let wk = &mut system.work[i];
                wk.warm.bound[c] = if wk.x[c] >= T::ZERO { 1 } else { -1 };
                wk.warm.mu[c] = T::ZERO;
                wk.warm.past.iter_mut().for_each(|p| p.mu[c] = T::ZERO);
            }
        }
        if !system.count() {
            return None;
        }
    }
    None
}
