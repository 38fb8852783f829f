//! The interior-point method of the traction split's cone program (docs/model.md §12):
//! Mehrotra's predictor-corrector with Nesterov-Todd scaling over the null space of B, and the
//! least-excess linear program before it where the start breaks a limit.

// Rows, motors and cone components index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use super::active_set;
use super::program::{
    cone_point, peak, Dense, SplitError, SplitSolution, SplitStatus, Wheel, WheelWork, RES, RHS,
    ROWS, SOL,
};
use super::real::{Order, SplitReal};

/// A solve whose residuals and gap end within this multiple of the tolerance counts as
/// converged: round-off stopped it short of the tolerance itself.
const LOOSE: f64 = 100.0;

/// Iterative refinement steps of each Newton solve.
const REFINEMENTS: usize = 1;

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

/// N, an orthonormal basis of the null space of B (B^T = Q is m x 3), by Householder QR of
/// Q: the last m - 3 columns of its orthogonal factor. `false` where Q's rank is below 3.
pub(super) fn null_space<T: SplitReal>(wheels: &[Wheel<T>], dense: &mut [T], lay: Dense) -> bool {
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

/// The interior-point method on both programs from the minimum-norm split, over the null-space
/// basis in `dense`; records the tight constraints of an optimum for [`solve_split_warm`](super::solve_split_warm).
pub(super) fn cold<T: SplitReal>(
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
