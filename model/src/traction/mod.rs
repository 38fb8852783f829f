//! The traction split's cone program (docs/model.md §12) by a primal-dual interior-point
//! method, without `std` or a heap: among the joint torques x with `B x = tau`, the one that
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
//! The method is Mehrotra's predictor-corrector with Nesterov-Todd scaling, from the
//! minimum-norm split. Where that start breaks a limit, a linear program first finds the
//! least excess t with `|x_j| <= limit_j + t`: t > 0 means no split meets the limits, and
//! the utilisation is then minimised within the limits widened by t.

// Rows, motors and cone components index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use core::ops::{AddAssign, Neg};

use crate::solve::Real;

mod active_set;

use active_set::Warm;

/// The scalars the split is solved in: f64, or f32 on a controller without a double unit.
pub trait SplitReal: Real + Neg<Output = Self> + AddAssign + core::fmt::Debug {
    /// The value nearest x.
    fn of(x: f64) -> Self;
    /// The square root of a non-negative number.
    fn root(self) -> Self;
    /// |self|.
    fn magnitude(self) -> Self;
    /// Positive infinity.
    const INFINITY: Self;
    /// Feasibility and gap tolerance of a solve (relative, and absolute below 1).
    const TOLERANCE: Self;
    /// Iterations of one program at most.
    const MAX_ITERATIONS: usize;
}

impl SplitReal for f64 {
    fn of(x: f64) -> f64 {
        x
    }
    fn root(self) -> f64 {
        #[cfg(feature = "std")]
        {
            self.sqrt()
        }
        #[cfg(not(feature = "std"))]
        {
            crate::sqrt::sqrt(self)
        }
    }
    fn magnitude(self) -> f64 {
        if self < 0.0 {
            -self
        } else {
            self
        }
    }
    const INFINITY: f64 = f64::INFINITY;
    /// 1e-10, as the reference solver (Clarabel) is set to in the tests.
    const TOLERANCE: f64 = 1e-10;
    const MAX_ITERATIONS: usize = 50;
}

impl SplitReal for f32 {
    fn of(x: f64) -> f32 {
        x as f32
    }
    fn root(self) -> f32 {
        #[cfg(feature = "std")]
        {
            self.sqrt()
        }
        #[cfg(not(feature = "std"))]
        {
            crate::sqrt::sqrt(self as f64) as f32
        }
    }
    fn magnitude(self) -> f32 {
        if self < 0.0 {
            -self
        } else {
            self
        }
    }
    const INFINITY: f32 = f32::INFINITY;
    /// 1e-5: some 80 ulps of 1, as close as the cones' `s^2 - |u|^2` allows in f32.
    const TOLERANCE: f32 = 1e-5;
    const MAX_ITERATIONS: usize = 50;
}

/// One wheel unit's data in a sample's program: its two motors (drive, then steer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheel<T> {
    /// The columns of B (rows of Q, docs/model.md §10) of the drive and the steer motor.
    pub columns: [[T; 3]; 2],
    /// The start: the minimum-norm split's two torques, N m (`B x_mn = tau`).
    pub start: [T; 2],
    /// The motors' torque limits, N m (infinite where a motor has none).
    pub limits: [T; 2],
    /// sigma: `1 / (r_i mu_i N_i)` and `1 / (d_i mu_i N_i)`, 1 / (N m).
    pub scale: [T; 2],
    /// The torques at which the force components vanish, N m (docs/model.md §12).
    pub offset: [T; 2],
    /// Whether the wheel is on the ground (`N_i > 0`); a wheel off it has no cone.
    pub on_ground: bool,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SplitStatus<T> {
    /// The optimum within the motor limits.
    Optimal,
    /// No split meets the motor limits; the one returned exceeds them by at most `excess`
    /// and has the least utilisation among those that do.
    Infeasible {
        /// The least excess t over every limit, N m.
        excess: T,
    },
    /// [`SplitReal::MAX_ITERATIONS`] were not enough; x is the best iterate.
    IterationLimit,
}

/// Why a program could not be solved at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SplitError {
    /// The workspaces' lengths do not match the number of wheels (see [`dense_len`]).
    Shape,
    /// A value is NaN or infinite (limits may be infinite), or a limit is negative.
    NonFinite,
    /// No wheel is on the ground: the utilisation has no minimum.
    NoContact,
    /// B lacks full rank, or a Newton system is singular (a force bounded by nothing).
    Singular,
}

impl core::fmt::Display for SplitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            SplitError::Shape => "the split's workspaces do not fit the number of wheels",
            SplitError::NonFinite => "the cone program's data are not finite",
            SplitError::NoContact => "no wheel is on the ground",
            SplitError::Singular => "the cone program's Newton system is singular",
        })
    }
}

/// The result of one solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitSolution<T> {
    /// How the solve ended.
    pub status: SplitStatus<T>,
    /// The largest utilisation at the returned x, over the wheels on the ground.
    pub util: T,
    /// Interior-point iterations over both programs.
    pub iterations: usize,
    /// The last program's duality gap `s^T z` at the returned iterate (the complementarity
    /// of the tight constraints' multipliers where `warm`).
    pub gap: T,
    /// Whether the previous sample's tight constraints gave this optimum (Newton's method on
    /// their optimality conditions, see [`solve_split_warm`]) rather than the interior-point
    /// method.
    pub warm: bool,
}

/// A solve whose residuals and gap end within this multiple of the tolerance counts as
/// converged: round-off stopped it short of the tolerance itself.
const LOOSE: f64 = 100.0;

/// Iterative refinement steps of each Newton solve.
const REFINEMENTS: usize = 1;

/// Rows of a wheel's constraints: 0..3 its cone `(s, u_drive, u_steer)`, then the upper and
/// lower limit of the drive (3, 4) and of the steer motor (5, 6).
const ROWS: usize = 7;

/// The length of the dense workspace of [`solve_split`] for n wheels: the null-space basis
/// (2n x k), the Newton matrix and its factor ((k + 1)^2 each), four vectors of k + 1, the
/// QR's reflectors (3 x 2n) and the warm start's augmented system (p x (p + 1), p = k + 1 + 3n
/// at most), with k = 2n - 3.
pub const fn dense_len(n: usize) -> usize {
    let m = 2 * n;
    let k = m.saturating_sub(3);
    let v = k + 1;
    let p = v + 3 * n;
    m * k + 2 * v * v + 4 * v + m * 3 + p * (p + 1)
}

/// One wheel's iterate and the pieces of its Newton system: the per-wheel workspace of
/// [`solve_split`].
#[derive(Debug, Clone, Copy)]
pub struct WheelWork<T> {
    x: [T; 2],
    s: [T; ROWS],
    z: [T; ROWS],
    active: [bool; ROWS],
    /// The cone's Nesterov-Todd scaling: w-bar and eta, and W^-2 (00, 01, 02, 11, 12, 22).
    w: [T; 3],
    eta: T,
    m: [T; 6],
    /// sqrt(s / z) of each limit row.
    lp_w: [T; ROWS],
    /// z / s of each limit row (its W^-2) and 1 / sqrt(s / z).
    lp_weight: [T; ROWS],
    lp_inv: [T; ROWS],
    lambda: [T; ROWS],
    /// The block D (00, 01, 11) of `G^T W^-2 G` in x and its border u to v.
    d: [T; 3],
    u: [T; 2],
    /// The dual residual's x part, and a Newton right-hand side's x part.
    rx: [T; 2],
    r1: [T; 2],
    dx: [T; 2],
    /// x at the best iterate so far.
    best: [T; 2],
    rz: [T; ROWS],
    /// The Newton right-hand side's per-row part g.
    g: [T; ROWS],
    ds: [T; ROWS],
    dz: [T; ROWS],
    dsa: [T; ROWS],
    dza: [T; ROWS],
    /// The wheel's tight constraints at the last optimum and their multipliers.
    warm: Warm<T>,
}

impl<T: SplitReal> Default for WheelWork<T> {
    fn default() -> Self {
        let z = T::ZERO;
        WheelWork {
            x: [z; 2],
            s: [z; ROWS],
            z: [z; ROWS],
            active: [false; ROWS],
            w: [z; 3],
            eta: z,
            m: [z; 6],
            lp_w: [z; ROWS],
            lp_weight: [z; ROWS],
            lp_inv: [z; ROWS],
            lambda: [z; ROWS],
            d: [z; 3],
            u: [z; 2],
            rx: [z; 2],
            r1: [z; 2],
            dx: [z; 2],
            best: [z; 2],
            rz: [z; ROWS],
            g: [z; ROWS],
            ds: [z; ROWS],
            dz: [z; ROWS],
            dsa: [z; ROWS],
            dza: [z; ROWS],
            warm: Warm::default(),
        }
    }
}

impl<T: SplitReal> WheelWork<T> {
    /// The wheel's two torques (drive, steer) at the end of a solve, N m.
    pub fn torques(&self) -> [T; 2] {
        self.x
    }
}

/// Which program the interior-point method works on; the last variable v is s or t.
#[derive(Clone, Copy, PartialEq)]
enum Phase<T> {
    /// `min t` subject to `|x_j| <= limit_j + t`.
    Excess,
    /// `min s` subject to the cones and `|x_j| <= limit_j + widen`.
    Utilisation { widen: T },
}

impl<T: SplitReal> Phase<T> {
    /// The coefficient kappa of v in the limit rows' slack `limit + widen -+ x + kappa v`.
    fn kappa(self) -> T {
        match self {
            Phase::Excess => T::ONE,
            Phase::Utilisation { .. } => T::ZERO,
        }
    }
    fn widen(self) -> T {
        match self {
            Phase::Excess => T::ZERO,
            Phase::Utilisation { widen } => widen,
        }
    }
}

fn dot3<T: SplitReal>(a: &[T], b: &[T]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `s0^2 - |s1|^2`, as `(s0 - |s1|)(s0 + |s1|)` so that it keeps its digits near the boundary.
fn cone_det<T: SplitReal>(s: &[T]) -> T {
    let r = (s[1] * s[1] + s[2] * s[2]).root();
    (s[0] - r) * (s[0] + r)
}

/// M v for a symmetric 3 x 3 M stored as (00, 01, 02, 11, 12, 22).
fn sym3<T: SplitReal>(m: &[T; 6], v: &[T]) -> [T; 3] {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[1] * v[0] + m[3] * v[1] + m[4] * v[2],
        m[2] * v[0] + m[4] * v[1] + m[5] * v[2],
    ]
}

/// W-bar v for the scaling w-bar (without eta).
fn w_bar<T: SplitReal>(w: &[T; 3], v: &[T], inverse: bool) -> [T; 3] {
    let sign = if inverse { -T::ONE } else { T::ONE };
    let w1v1 = w[1] * v[1] + w[2] * v[2];
    let k = w1v1 / (T::ONE + w[0]);
    [
        w[0] * v[0] + sign * w1v1,
        sign * v[0] * w[1] + v[1] + k * w[1],
        sign * v[0] * w[2] + v[2] + k * w[2],
    ]
}

/// The Jordan product `a o b = (a^T b, a0 b1 + b0 a1)` of the second-order cone.
fn jordan<T: SplitReal>(a: &[T], b: &[T]) -> [T; 3] {
    [
        dot3(a, b),
        a[0] * b[1] + b[0] * a[1],
        a[0] * b[2] + b[0] * a[2],
    ]
}

/// u with `l o u = r` (l in the cone's interior).
fn jordan_div<T: SplitReal>(l: &[T], r: &[T]) -> [T; 3] {
    let l1r1 = l[1] * r[1] + l[2] * r[2];
    let u0 = (l[0] * r[0] - l1r1) / cone_det(l);
    [u0, (r[1] - u0 * l[1]) / l[0], (r[2] - u0 * l[2]) / l[0]]
}

/// The largest alpha in (0, limit] with `u + alpha d` in the cone, u in its interior.
fn cone_step<T: SplitReal>(u: &[T], d: &[T], limit: T) -> T {
    let zero = T::ZERO;
    // (u0 + a d0)^2 - |u1 + a d1|^2 = qa a^2 + 2 qb a + qc, with u0 + a d0 >= 0.
    let qa = d[0] * d[0] - d[1] * d[1] - d[2] * d[2];
    let qb = u[0] * d[0] - u[1] * d[1] - u[2] * d[2];
    let qc = cone_det(u).max_of(zero);
    let mut alpha = limit;
    if d[0] < zero {
        alpha = alpha.min_of(-u[0] / d[0]);
    }
    let disc = qb * qb - qa * qc;
    if qa < zero {
        // One positive root.
        let root = disc.max_of(zero).root();
        let q = -(qb - root);
        let a = if q > zero { qc / q } else { (-qb - root) / qa };
        if a > zero {
            alpha = alpha.min_of(a);
        }
    } else if qb < zero && disc >= zero {
        // Both roots positive (or none real): the smaller one, qc / (-qb + sqrt(disc)).
        let a = qc / (-qb + disc.root());
        if a > zero {
            alpha = alpha.min_of(a);
        }
    }
    alpha
}

/// Min and max on a partial order (NaN-free operands).
trait Order: Sized {
    fn min_of(self, other: Self) -> Self;
    fn max_of(self, other: Self) -> Self;
}

impl<T: SplitReal> Order for T {
    fn min_of(self, other: T) -> T {
        if other < self {
            other
        } else {
            self
        }
    }
    fn max_of(self, other: T) -> T {
        if other > self {
            other
        } else {
            self
        }
    }
}

/// The predictor's per-row g (the affine direction): `W^-2 r_z + z`, since `d = -lambda`
/// and `W^-1 lambda = z`.
fn predictor_g<T: SplitReal>(wk: &WheelWork<T>) -> [T; ROWS] {
    let mut g = [T::ZERO; ROWS];
    if wk.active[0] {
        let t = sym3(&wk.m, &wk.rz[..3]);
        for r in 0..3 {
            g[r] = t[r] + wk.z[r];
        }
    }
    for r in 3..ROWS {
        if wk.active[r] {
            g[r] = wk.rz[r] * wk.lp_weight[r] + wk.z[r];
        }
    }
    g
}

/// The corrector's per-row g: `W^-2 r_z' - W^-1 d` with `r_z' = keep r_z`,
/// `d = lambda \ r_c` and `r_c = -lambda o lambda - (W^-1 ds_a) o (W dz_a) + target e`
/// (target = sigma mu), from the predictor's steps ds_a, dz_a.
fn corrector_g<T: SplitReal>(wk: &WheelWork<T>, target: T, keep: T) -> [T; ROWS] {
    let mut g = [T::ZERO; ROWS];
    if wk.active[0] {
        let e = wk.eta;
        let l = &wk.lambda[..3];
        let a = w_bar(&wk.w, &wk.dsa[..3], true);
        let a = [a[0] / e, a[1] / e, a[2] / e];
        let b = w_bar(&wk.w, &wk.dza[..3], false);
        let b = [b[0] * e, b[1] * e, b[2] * e];
        let ll = jordan(l, l);
        let ab = jordan(&a, &b);
        let rc = [-ll[0] - ab[0] + target, -ll[1] - ab[1], -ll[2] - ab[2]];
        let d = jordan_div(l, &rc);
        let wd = w_bar(&wk.w, &d, true);
        let rz = [keep * wk.rz[0], keep * wk.rz[1], keep * wk.rz[2]];
        let t = sym3(&wk.m, &rz);
        for r in 0..3 {
            g[r] = t[r] - wd[r] / e;
        }
    }
    for r in 3..ROWS {
        if wk.active[r] {
            let l = wk.lambda[r];
            let a = wk.dsa[r] * wk.lp_inv[r];
            let b = wk.dza[r] * wk.lp_w[r];
            let d = (-l * l - a * b + target) / l;
            g[r] = keep * wk.rz[r] * wk.lp_weight[r] - d * wk.lp_inv[r];
        }
    }
    g
}

/// Where the dense workspace's parts start: N (m x k, row-major by motor), H and its
/// Cholesky factor ((k + 1)^2, row-major), four vectors of k + 1, the QR's reflectors (3 x m).
#[derive(Clone, Copy)]
struct Dense {
    m: usize,
    k: usize,
}

impl Dense {
    fn v(self) -> usize {
        self.k + 1
    }
    fn h(self) -> usize {
        self.m * self.k
    }
    fn l(self) -> usize {
        self.h() + self.v() * self.v()
    }
    fn vector(self, which: usize) -> usize {
        self.l() + self.v() * self.v() + which * self.v()
    }
    fn reflectors(self) -> usize {
        self.vector(4)
    }
    /// The warm start's augmented system, after the reflectors.
    fn kkt(self) -> usize {
        self.reflectors() + 3 * self.m
    }
}

/// The right-hand side, the solution, the refinement's residual and a scratch vector.
const RHS: usize = 0;
const SOL: usize = 1;
const RES: usize = 2;

/// N, an orthonormal basis of the null space of B (B^T = Q is m x 3), by Householder QR of
/// Q: the last m - 3 columns of its orthogonal factor. `false` where Q's rank is below 3.
fn null_space<T: SplitReal>(wheels: &[Wheel<T>], dense: &mut [T], lay: Dense) -> bool {
    let (m, k) = (lay.m, lay.k);
    let (zero, two) = (T::ZERO, T::of(2.0));
    let (basis, rest) = dense.split_at_mut(lay.h());
    let rest = &mut rest[lay.vector(RES) - lay.h()..];
    // The scratch vector (k), the reflectors (3 x m), and Q column by column (3 x m) in the
    // warm start's area, which is free here.
    let (scratch, rest) = rest.split_at_mut(lay.reflectors() - lay.vector(RES));
    let (reflectors, rest) = rest.split_at_mut(3 * m);
    let q = &mut rest[..3 * m];
    let mut largest = zero;
    for (j, w) in wheels.iter().flat_map(|w| &w.columns).enumerate() {
        for c in 0..3 {
            q[c * m + j] = w[c];
            largest = largest.max_of(w[c].magnitude());
        }
    }
    for c in 0..3 {
        // The reflector that zeroes column c below row c.
        let (done, todo) = q.split_at_mut((c + 1) * m);
        let column = &done[c * m + c..];
        let norm2 = column.iter().fold(zero, |a, e| a + *e * *e);
        let norm = norm2.root();
        if norm <= T::of(1e-12) * largest || !norm.finite() {
            return false;
        }
        let top = column[0];
        let alpha = if top > zero { -norm } else { norm };
        // v = x - alpha e_c, normalised so that H = 1 - 2 v v^T.
        let v0 = top - alpha;
        let vnorm = (norm2 - top * top + v0 * v0).root();
        let v = &mut reflectors[c * m..(c + 1) * m];
        v[..c].fill(zero);
        v[c] = v0 / vnorm;
        for (r, e) in v[c + 1..].iter_mut().zip(&column[1..]) {
            *r = *e / vnorm;
        }
        let v = &v[c..];
        for other in todo.chunks_exact_mut(m) {
            let other = &mut other[c..];
            let d = two
                * v.iter()
                    .zip(other.iter())
                    .fold(zero, |a, (x, y)| a + *x * *y);
            for (o, r) in other.iter_mut().zip(v) {
                *o = *o - d * *r;
            }
        }
    }
    // N = H1 H2 H3 [0; I], row by row: each reflector updates the rows it touches at once.
    let basis = &mut basis[..m * k];
    for (j, row) in basis.chunks_exact_mut(k).enumerate() {
        row.fill(zero);
        if j >= 3 {
            row[j - 3] = T::ONE;
        }
    }
    let d = &mut scratch[..k];
    for c in (0..3).rev() {
        let v = &reflectors[c * m + c..(c + 1) * m];
        d.fill(zero);
        for (row, r) in basis.chunks_exact(k).skip(c).zip(v) {
            for (e, x) in d.iter_mut().zip(row) {
                *e += *r * *x;
            }
        }
        for (row, r) in basis.chunks_exact_mut(k).skip(c).zip(v) {
            let f = two * *r;
            for (x, e) in row.iter_mut().zip(d.iter()) {
                *x = *x - f * *e;
            }
        }
    }
    true
}

/// Index of entry (a, b) of a symmetric 3 x 3 matrix stored as (00, 01, 02, 11, 12, 22).
const SYM3: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];

/// The Nesterov-Todd scaling of a wheel's cone at its s and z: w-bar, eta, lambda = W z and
/// W^-2 into the workspace.
fn nesterov_todd<T: SplitReal>(wk: &mut WheelWork<T>) {
    let (zero, one, two) = (T::ZERO, T::ONE, T::of(2.0));
    let (s, z) = (&wk.s[..3], &wk.z[..3]);
    let (sn, zn) = (cone_det(s).root(), cone_det(z).root());
    let sb = [s[0] / sn, s[1] / sn, s[2] / sn];
    let zb = [z[0] / zn, z[1] / zn, z[2] / zn];
    let gamma = ((one + dot3(&sb, &zb)) / two).root();
    let g2 = two * gamma;
    let w = [
        (sb[0] + zb[0]) / g2,
        (sb[1] - zb[1]) / g2,
        (sb[2] - zb[2]) / g2,
    ];
    // w^T J w = 1 in exact arithmetic; renormalised so that W-bar's inverse is
    // J W-bar J to round-off.
    let wn = cone_det(&w).root();
    let w = [w[0] / wn, w[1] / wn, w[2] / wn];
    let eta = (sn / zn).root();
    let l = w_bar(&w, z, false);
    wk.lambda[..3].copy_from_slice(&[eta * l[0], eta * l[1], eta * l[2]]);
    wk.w = w;
    wk.eta = eta;
    // W^-2 = eta^-2 (2 q q^T - J), q = J w.
    let e2 = one / (eta * eta);
    let q = [w[0], -w[1], -w[2]];
    let m = |a: usize, b: usize| {
        let j = if a != b {
            zero
        } else if a == 0 {
            one
        } else {
            -one
        };
        e2 * (two * q[a] * q[b] - j)
    };
    wk.m = [m(0, 0), m(0, 1), m(0, 2), m(1, 1), m(1, 2), m(2, 2)];
}

/// One program's interior-point method over the wheels' workspaces and the dense one.
struct Ipm<'a, T> {
    wheels: &'a [Wheel<T>],
    work: &'a mut [WheelWork<T>],
    dense: &'a mut [T],
    lay: Dense,
    phase: Phase<T>,
    v: T,
    /// The residual and the step of v.
    rv: T,
    dv: T,
    degree: T,
}

impl<'a, T: SplitReal> Ipm<'a, T> {
    fn new(
        wheels: &'a [Wheel<T>],
        work: &'a mut [WheelWork<T>],
        dense: &'a mut [T],
        lay: Dense,
        phase: Phase<T>,
    ) -> Self {
        Ipm {
            wheels,
            work,
            dense,
            lay,
            phase,
            v: T::ZERO,
            rv: T::ZERO,
            dv: T::ZERO,
            degree: T::ONE,
        }
    }

    /// The constraint row's right-hand side h and the coefficients of G on (x_c, v):
    /// `slack_r = h_r - g_x x_c - g_v v`, with c the motor the row concerns.
    fn row(&self, i: usize, r: usize) -> (T, usize, T, T) {
        let w = &self.wheels[i];
        let (zero, one) = (T::ZERO, T::ONE);
        match r {
            0 => (zero, 0, zero, -one),
            1 | 2 => {
                let c = r - 1;
                (-w.scale[c] * w.offset[c], c, -w.scale[c], zero)
            }
            _ => {
                let c = (r - 3) / 2;
                let upper = (r - 3).is_multiple_of(2);
                let h = w.limits[c] + self.phase.widen();
                let gx = if upper { one } else { -one };
                (h, c, gx, -self.phase.kappa())
            }
        }
    }

    /// `G (dx, dv)` of wheel i's rows.
    fn g_apply(&self, i: usize, dx: &[T; 2], dv: T) -> [T; ROWS] {
        let mut out = [T::ZERO; ROWS];
        for (r, o) in out.iter_mut().enumerate() {
            if self.work[i].active[r] {
                let (_, c, gx, gv) = self.row(i, r);
                *o = gx * dx[c] + gv * dv;
            }
        }
        out
    }

    /// Adds `G^T q` of wheel i's rows to (x part, v).
    fn g_transpose(&self, i: usize, q: &[T; ROWS], x: &mut [T; 2], v: &mut T) {
        for (r, &qr) in q.iter().enumerate() {
            if self.work[i].active[r] {
                let (_, c, gx, gv) = self.row(i, r);
                x[c] += gx * qr;
                *v += gv * qr;
            }
        }
    }

    /// `N^T y` of the x-space vector y (each wheel's `r1`) into the dense vector `into`.
    fn project(&mut self, into: usize) {
        let (k, at) = (self.lay.k, self.lay.vector(into));
        let (basis, rest) = self.dense.split_at_mut(self.lay.h());
        let out = &mut rest[at - self.lay.h()..at - self.lay.h() + k];
        out.iter_mut().for_each(|e| *e = T::ZERO);
        for (rows, wk) in basis.chunks_exact(2 * k).zip(self.work.iter()) {
            let (a, b) = rows.split_at(k);
            let (ya, yb) = (wk.r1[0], wk.r1[1]);
            for ((o, &a), &b) in out.iter_mut().zip(a).zip(b) {
                *o += a * ya + b * yb;
            }
        }
    }

    /// The residuals `r_x = -(c + G^T z)` (x part kept per wheel, its projection N^T r_x
    /// measured) and `r_z = h - G x - s` into the workspaces; their relative sizes (primal,
    /// dual) and the gap `s^T z`.
    fn residuals(&mut self) -> (T, T, T) {
        let mut gv = T::ZERO;
        let (mut pres, mut gap) = (T::ZERO, T::ZERO);
        for i in 0..self.wheels.len() {
            let wk = self.work[i];
            let mut gx = [T::ZERO; 2];
            self.g_transpose(i, &wk.z, &mut gx, &mut gv);
            let gwx = self.g_apply(i, &wk.x, self.v);
            let mut rz = [T::ZERO; ROWS];
            for r in 0..ROWS {
                if wk.active[r] {
                    let (h, ..) = self.row(i, r);
                    rz[r] = h - gwx[r] - wk.s[r];
                    pres = pres.max_of(rz[r].magnitude() / (T::ONE + h.magnitude()));
                    gap += wk.s[r] * wk.z[r];
                }
            }
            let w = &mut self.work[i];
            w.rx = [-gx[0], -gx[1]];
            w.r1 = w.rx;
            w.rz = rz;
        }
        self.rv = -(T::ONE + gv);
        self.project(RES);
        let at = self.lay.vector(RES);
        // The dual residual is relative to the largest of the terms it sums (and 1, c's).
        let mut dres = self.rv.magnitude();
        let mut scale = T::ONE.max_of(gv.magnitude());
        for e in 0..self.lay.k {
            dres = dres.max_of(self.dense[at + e].magnitude());
        }
        for wk in self.work.iter() {
            scale = scale
                .max_of(wk.rx[0].magnitude())
                .max_of(wk.rx[1].magnitude());
        }
        (pres, dres / scale, gap)
    }

    /// Scalings, lambda, each wheel's block, and the Newton matrix
    /// `H = [N^T D N, N^T u; u^T N, hvv]` with its Cholesky factor (after a small static
    /// regularisation). `false` where H is not positive definite.
    fn factor(&mut self) -> bool {
        let (zero, one) = (T::ZERO, T::ONE);
        let kappa = self.phase.kappa();
        let (k, v) = (self.lay.k, self.lay.v());
        let (h0, l0) = (self.lay.h(), self.lay.l());
        for e in 0..v * v {
            self.dense[h0 + e] = zero;
        }
        let mut hvv = zero;
        for i in 0..self.wheels.len() {
            let wheel = self.wheels[i];
            let wk = &mut self.work[i];
            let mut d = [zero; 3];
            let mut u = [zero; 2];
            if wk.active[0] {
                nesterov_todd(wk);
                let m = |a: usize, b: usize| wk.m[SYM3[a][b]];
                let sc = wheel.scale;
                hvv += m(0, 0);
                u[0] += sc[0] * m(0, 1);
                u[1] += sc[1] * m(0, 2);
                d[0] += sc[0] * sc[0] * m(1, 1);
                d[1] += sc[0] * sc[1] * m(1, 2);
                d[2] += sc[1] * sc[1] * m(2, 2);
            }
            for r in 3..ROWS {
                if !wk.active[r] {
                    continue;
                }
                let (s, z) = (wk.s[r], wk.z[r]);
                let root = (s * z).root();
                let weight = z / s;
                // sqrt(s / z) = sqrt(s z) / z; its inverse is sqrt(s z) / s.
                wk.lp_w[r] = root / z;
                wk.lp_inv[r] = root / s;
                wk.lambda[r] = root;
                wk.lp_weight[r] = weight;
                let c = (r - 3) / 2;
                let gx = if (r - 3).is_multiple_of(2) { one } else { -one };
                d[2 * c] += weight;
                // G row (gx e_c - kappa e_v): the border gets -kappa gx weight.
                u[c] += -kappa * gx * weight;
                hvv += kappa * kappa * weight;
            }
            wk.d = d;
            wk.u = u;
        }
        // N^T D N and N^T u, wheel by wheel: with a, b the wheel's rows of N,
        // H += a (D00 a + D01 b)^T + b (D01 a + D11 b)^T.
        for (i, wk) in self.work.iter().enumerate() {
            let (ra, rb) = ((2 * i) * k, (2 * i + 1) * k);
            let [d00, d01, d11] = wk.d;
            for r in 0..k {
                let (ar, br) = (self.dense[ra + r], self.dense[rb + r]);
                let (pr, qr) = (d00 * ar + d01 * br, d01 * ar + d11 * br);
                for c in 0..=r {
                    let (ac, bc) = (self.dense[ra + c], self.dense[rb + c]);
                    self.dense[h0 + r * v + c] += pr * ac + qr * bc;
                }
                self.dense[h0 + k * v + r] += ar * wk.u[0] + br * wk.u[1];
            }
        }
        self.dense[h0 + k * v + k] = hvv;
        // Cholesky of H + delta I, delta = 1e-13 of the largest diagonal entry.
        let mut largest = zero;
        for r in 0..v {
            largest = largest.max_of(self.dense[h0 + r * v + r]);
        }
        let delta = T::of(1e-15) * largest;
        for r in 0..v {
            for c in 0..=r {
                let mut e = self.dense[h0 + r * v + c];
                if r == c {
                    e += delta;
                }
                for p in 0..c {
                    e = e - self.dense[l0 + r * v + p] * self.dense[l0 + c * v + p];
                }
                if r == c {
                    if e <= zero || !e.finite() {
                        return false;
                    }
                    self.dense[l0 + r * v + r] = e.root();
                } else {
                    self.dense[l0 + r * v + c] = e / self.dense[l0 + c * v + c];
                }
            }
        }
        true
    }

    /// `L L^T sol = rhs` in place of the dense vector `at`.
    fn cholesky_solve(&mut self, at: usize) {
        let (v, l0) = (self.lay.v(), self.lay.l());
        let (head, tail) = self.dense.split_at_mut(at);
        let l = &head[l0..l0 + v * v];
        let x = &mut tail[..v];
        for r in 0..v {
            let row = &l[r * v..r * v + r + 1];
            let mut e = x[r];
            for (a, b) in row[..r].iter().zip(x[..r].iter()) {
                e = e - *a * *b;
            }
            x[r] = e / row[r];
        }
        for r in (0..v).rev() {
            let mut e = x[r];
            for p in r + 1..v {
                e = e - l[p * v + r] * x[p];
            }
            x[r] = e / l[r * v + r];
        }
    }

    /// Solves the Newton system for the right-hand side in the workspaces (`rx`, rv and
    /// `rz` scaled by `scale`, and the per-row g): `H (dz, dv) = N^T (rx + G^T g)` in z and
    /// v, refined against the unregularised H; then `dx = N dz`, the dual step
    /// `W^-2 G dx - g` and the slack step `scale rz - G dx`.
    fn solve(&mut self, g: &dyn Fn(&WheelWork<T>) -> [T; ROWS], scale: T) {
        let n = self.wheels.len();
        let (k, v) = (self.lay.k, self.lay.v());
        let mut r1v = scale * self.rv;
        for i in 0..n {
            let gi = g(&self.work[i]);
            let wk = &self.work[i];
            let mut r1x = [scale * wk.rx[0], scale * wk.rx[1]];
            self.g_transpose(i, &gi, &mut r1x, &mut r1v);
            let wk = &mut self.work[i];
            wk.r1 = r1x;
            wk.g = gi;
        }
        self.project(RHS);
        let (rhs, sol, res, h0) = (
            self.lay.vector(RHS),
            self.lay.vector(SOL),
            self.lay.vector(RES),
            self.lay.h(),
        );
        self.dense[rhs + k] = r1v;
        for e in 0..v {
            self.dense[sol + e] = self.dense[rhs + e];
        }
        self.cholesky_solve(sol);
        for _ in 0..REFINEMENTS {
            // res = rhs - H sol, H's lower triangle read symmetrically.
            {
                let (head, vectors) = self.dense.split_at_mut(rhs);
                let h = &head[h0..h0 + v * v];
                let (b, rest) = vectors.split_at_mut(v);
                let (x, rest) = rest.split_at_mut(v);
                let out = &mut rest[..v];
                for r in 0..v {
                    let mut e = b[r];
                    for c in 0..=r {
                        e = e - h[r * v + c] * x[c];
                    }
                    for c in r + 1..v {
                        e = e - h[c * v + r] * x[c];
                    }
                    out[r] = e;
                }
            }
            self.cholesky_solve(res);
            for e in 0..v {
                let c = self.dense[res + e];
                self.dense[sol + e] += c;
            }
        }
        self.dv = self.dense[sol + k];
        for i in 0..n {
            let mut dx = [T::ZERO; 2];
            {
                let (basis, rest) = self.dense.split_at(self.lay.h());
                let x = &rest[sol - self.lay.h()..sol - self.lay.h() + k];
                for (c, d) in dx.iter_mut().enumerate() {
                    let row = &basis[(2 * i + c) * k..(2 * i + c + 1) * k];
                    for (a, b) in row.iter().zip(x) {
                        *d += *a * *b;
                    }
                }
            }
            let gi = self.work[i].g;
            let gdx = self.g_apply(i, &dx, self.dv);
            let wk = &mut self.work[i];
            wk.dx = dx;
            // dz = W^-2 (G dx) - g, per cone and per limit row.
            if wk.active[0] {
                let t = sym3(&wk.m, &gdx[..3]);
                for r in 0..3 {
                    wk.dz[r] = t[r] - gi[r];
                }
            }
            for r in 3..ROWS {
                if wk.active[r] {
                    wk.dz[r] = gdx[r] * wk.lp_weight[r] - gi[r];
                }
            }
            for r in 0..ROWS {
                wk.ds[r] = if wk.active[r] {
                    scale * wk.rz[r] - gdx[r]
                } else {
                    T::ZERO
                };
            }
        }
    }

    /// The largest step in (0, 1] keeping s and z in their cones.
    fn step_length(&self) -> T {
        let mut alpha = T::ONE;
        for wk in self.work.iter() {
            if wk.active[0] {
                alpha = cone_step(&wk.s[..3], &wk.ds[..3], alpha);
                alpha = cone_step(&wk.z[..3], &wk.dz[..3], alpha);
            }
            for r in 3..ROWS {
                if wk.active[r] {
                    if wk.ds[r] < T::ZERO {
                        alpha = alpha.min_of(-wk.s[r] / wk.ds[r]);
                    }
                    if wk.dz[r] < T::ZERO {
                        alpha = alpha.min_of(-wk.z[r] / wk.dz[r]);
                    }
                }
            }
        }
        alpha
    }

    /// Runs the method from the iterate in the workspaces: the iterations taken and the
    /// final gap, or the iteration limit. Round-off ends every interior-point method: once
    /// the residuals stop shrinking the steps are noise, so the best iterate seen is kept
    /// (x and v) and returned when the residuals have grown a hundredfold past it; it
    /// counts as converged within [`LOOSE`] times the tolerance.
    fn run(&mut self) -> Result<(usize, T), SplitError> {
        let tol = T::TOLERANCE;
        let n = self.wheels.len();
        let mut best = (T::INFINITY, T::ZERO, T::INFINITY);
        for wk in self.work[..n].iter_mut() {
            wk.best = wk.x;
        }
        let mut iteration = 0;
        let outcome = loop {
            let (pres, dres, gap) = self.residuals();
            if !(pres.finite() && dres.finite() && gap.finite()) {
                break None;
            }
            let score = pres
                .max_of(dres)
                .max_of(gap / (T::ONE + self.v.magnitude()));
            if score < best.0 {
                best = (score, self.v, gap);
                for wk in self.work[..n].iter_mut() {
                    wk.best = wk.x;
                }
            }
            if score <= tol {
                break Some(iteration);
            }
            if iteration >= T::MAX_ITERATIONS || score > T::of(100.0) * best.0 {
                break None;
            }
            iteration += 1;
            if !self.factor() {
                if best.0 > T::of(LOOSE) * tol {
                    break None;
                }
                break None;
            }
            let mu = gap / self.degree;
            // Predictor: the affine direction.
            let affine = |wk: &WheelWork<T>| predictor_g(wk);
            self.solve(&affine, T::ONE);
            let alpha = self.step_length();
            let mut after = T::ZERO;
            for wk in self.work.iter_mut() {
                for r in 0..ROWS {
                    if wk.active[r] {
                        after += (wk.s[r] + alpha * wk.ds[r]) * (wk.z[r] + alpha * wk.dz[r]);
                    }
                }
                wk.dsa = wk.ds;
                wk.dza = wk.dz;
            }
            let ratio = (after / gap).max_of(T::ZERO).min_of(T::ONE);
            let sigma = ratio * ratio * ratio;
            // Corrector: centring by sigma and Mehrotra's second-order term.
            let keep = T::ONE - sigma;
            let combined = |wk: &WheelWork<T>| corrector_g(wk, sigma * mu, keep);
            // The residuals are scaled by (1 - sigma) through `scale`.
            self.solve(&combined, keep);
            let alpha = (T::of(0.99) * self.step_length()).min_of(T::ONE);
            self.v += alpha * self.dv;
            for wk in self.work[..n].iter_mut() {
                for c in 0..2 {
                    wk.x[c] += alpha * wk.dx[c];
                }
                for r in 0..ROWS {
                    if wk.active[r] {
                        wk.s[r] += alpha * wk.ds[r];
                        wk.z[r] += alpha * wk.dz[r];
                    }
                }
            }
        };
        if let Some(taken) = outcome {
            return Ok((taken, best.2));
        }
        self.v = best.1;
        for wk in self.work[..n].iter_mut() {
            wk.x = wk.best;
        }
        if best.0 <= T::of(LOOSE) * tol {
            Ok((iteration, best.2))
        } else {
            Ok((T::MAX_ITERATIONS, best.2))
        }
    }

    /// The limit rows' slacks at x and v (at least `floor`), every other row inactive.
    fn start_limits(&mut self, floor: T) {
        for i in 0..self.wheels.len() {
            self.work[i].active = [false; ROWS];
            self.work[i].s = [T::ZERO; ROWS];
            self.work[i].z = [T::ZERO; ROWS];
            for r in 3..ROWS {
                let c = (r - 3) / 2;
                if !self.wheels[i].limits[c].finite() {
                    continue;
                }
                let (h, c, gx, gv) = self.row(i, r);
                let wk = &mut self.work[i];
                wk.active[r] = true;
                wk.s[r] = (h - gx * wk.x[c] - gv * self.v).max_of(floor);
            }
        }
    }

    /// Duals on the central path through the slacks for mu: `z = mu s^-1` (the cone's
    /// inverse `J s / (s0^2 - |s1|^2)`), and the degree.
    fn centre(&mut self, mu: T) {
        let mut degree = 0usize;
        for wk in self.work.iter_mut() {
            if wk.active[0] {
                let d = cone_det(&wk.s[..3]);
                wk.z[0] = mu * wk.s[0] / d;
                wk.z[1] = -mu * wk.s[1] / d;
                wk.z[2] = -mu * wk.s[2] / d;
                degree += 1;
            }
            for r in 3..ROWS {
                if wk.active[r] {
                    wk.z[r] = mu / wk.s[r];
                    degree += 1;
                }
            }
        }
        self.degree = T::of(degree as f64);
    }
}

/// wheel i's cone point `(v, sigma (x - o))`.
fn cone_point<T: SplitReal>(w: &Wheel<T>, x: &[T; 2], v: T) -> [T; 3] {
    [
        v,
        w.scale[0] * (x[0] - w.offset[0]),
        w.scale[1] * (x[1] - w.offset[1]),
    ]
}

/// The largest utilisation `max |sigma (x - o)|` over the wheels on the ground.
fn peak<T: SplitReal>(wheels: &[Wheel<T>], work: &[WheelWork<T>]) -> T {
    wheels
        .iter()
        .zip(work)
        .filter(|(w, _)| w.on_ground)
        .map(|(w, wk)| {
            let p = cone_point(w, &wk.x, T::ZERO);
            (p[1] * p[1] + p[2] * p[2]).root()
        })
        .fold(T::ZERO, |a, b| a.max_of(b))
}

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

/// The interior-point method on both programs from the minimum-norm split, over the null-space
/// basis in `dense`; records the tight constraints of an optimum for [`solve_split_warm`].
fn cold<T: SplitReal>(
    wheels: &[Wheel<T>],
    work: &mut [WheelWork<T>],
    dense: &mut [T],
    lay: Dense,
) -> Result<SplitSolution<T>, SplitError> {
    let zero = T::ZERO;
    let largest = wheels
        .iter()
        .flat_map(|w| w.limits)
        .filter(|l| l.finite())
        .fold(T::ONE, |a, l| a.max_of(l));
    let margin = T::of(10.0) * T::TOLERANCE * largest;
    let breach = wheels
        .iter()
        .flat_map(|w| (0..2).map(move |c| (w.start[c], w.limits[c])))
        .filter(|(_, l)| l.finite())
        .map(|(x, l)| x.magnitude() - l)
        .fold(-T::INFINITY, |a, e| a.max_of(e));
    for (w, wk) in wheels.iter().zip(work.iter_mut()) {
        *wk = WheelWork::default();
        wk.x = w.start;
    }
    let mut iterations = 0;
    let mut widen = zero;
    let mut excess = None;
    if breach > -margin {
        let mut ipm = Ipm::new(wheels, work, &mut *dense, lay, Phase::Excess);
        ipm.v = breach + largest;
        ipm.start_limits(margin);
        let weights: T = ipm
            .work
            .iter()
            .flat_map(|wk| {
                (3..ROWS)
                    .filter(|r| wk.active[*r])
                    .map(|r| T::ONE / wk.s[r])
            })
            .fold(zero, |a, e| a + e);
        ipm.centre(T::ONE / weights);
        let (taken, _) = ipm.run()?;
        let t = ipm.v;
        iterations += taken;
        if taken >= T::MAX_ITERATIONS {
            return Ok(SplitSolution {
                status: SplitStatus::IterationLimit,
                util: peak(wheels, work),
                iterations,
                gap: T::INFINITY,
                warm: false,
            });
        }
        if t > -margin {
            // No split is strictly within the limits: widen them by the least excess and a
            // little, so that this x is strictly inside.
            widen = t.max_of(zero) * T::of(1.0 + 1e-6) + margin;
            if t > margin {
                excess = Some(t);
            }
        }
    }
    let mut ipm = Ipm::new(wheels, work, dense, lay, Phase::Utilisation { widen });
    ipm.v = T::of(1.5) * peak(wheels, ipm.work) + T::of(1e-4);
    // Slacks near 0 would give duals near infinity: the start's slacks are at least a
    // tenth of the largest limit, an infeasible start that the first steps correct.
    ipm.start_limits(T::of(0.1) * largest);
    let mut weights = zero;
    for (w, wk) in wheels.iter().zip(ipm.work.iter_mut()) {
        if w.on_ground {
            let p = cone_point(w, &wk.x, ipm.v);
            wk.s[..3].copy_from_slice(&p);
            wk.active[..3].copy_from_slice(&[true; 3]);
            weights += p[0] / cone_det(&p);
        }
    }
    ipm.centre(T::ONE / weights);
    let (taken, gap) = ipm.run()?;
    iterations += taken;
    let status = match excess {
        _ if taken >= T::MAX_ITERATIONS => SplitStatus::IterationLimit,
        Some(excess) => SplitStatus::Infeasible { excess },
        None => SplitStatus::Optimal,
    };
    let util = peak(wheels, work);
    // Only an optimum of the program itself (limits not widened) starts the next sample.
    active_set::record(
        wheels,
        work,
        util,
        status == SplitStatus::Optimal && widen == zero,
    );
    Ok(SplitSolution {
        status,
        util,
        iterations,
        gap,
        warm: false,
    })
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
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for (j, &nj) in null.iter().enumerate() {
                let x0 = wheels[j / 2].start[j % 2];
                let (a, b) = ((-limit - x0) / nj, (limit - x0) / nj);
                lo = lo.max(a.min(b));
                hi = hi.min(a.max(b));
            }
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
                let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
                for (j, &nj) in null.iter().enumerate() {
                    let x0 = wheels[j / 2].start[j % 2];
                    let (a, b) = ((-limit - x0) / nj, (limit - x0) / nj);
                    lo = lo.max(a.min(b));
                    hi = hi.min(a.max(b));
                }
                let s = splitter.split(&wheels).unwrap();
                let narrow = wheels.map(|w| Wheel {
                    columns: w.columns.map(|c| c.map(|e| e as f32)),
                    start: w.start.map(|e| e as f32),
                    limits: w.limits.map(|e| e as f32),
                    scale: w.scale.map(|e| e as f32),
                    offset: w.offset.map(|e| e as f32),
                    on_ground: w.on_ground,
                });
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
            let narrow = wheels.map(|w| Wheel {
                columns: w.columns.map(|c| c.map(|e| e as f32)),
                start: w.start.map(|e| e as f32),
                limits: w.limits.map(|e| e as f32),
                scale: w.scale.map(|e| e as f32),
                offset: w.offset.map(|e| e as f32),
                on_ground: w.on_ground,
            });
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
