//! The 3x3 symmetric positive definite solves of a forward-dynamics step (33): LDL^T for any
//! condition, cofactors for a well-conditioned matrix such as I_P; no square root, so they need
//! nothing beyond `core`.

use core::ops::{Add, BitAnd, Div, Mul, Sub};

use nalgebra::{Matrix3, Vector3};

use crate::ModelError;

/// The scalars a generated model computes in: f64, or f32 (docs/model.md §14).
pub trait Real:
    nalgebra::Scalar
    + Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Neither infinite nor NaN.
    fn finite(self) -> bool;
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Real for f32 {
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
    fn finite(self) -> bool {
        self.is_finite()
    }
}

/// The arithmetic of the cofactor solves: a scalar, or one state per lane of a two-lane
/// vector (the batch functions), each lane bit for bit the scalar result.
pub trait Lane:
    nalgebra::Scalar
    + Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// A truth value per lane.
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    /// 1 in every lane.
    fn one() -> Self;
    /// Greater than 0 (false for NaN).
    fn positive(self) -> Self::Mask;
    /// Neither infinite nor NaN.
    fn finite_lanes(self) -> Self::Mask;
}

impl<T: Real> Lane for T {
    type Mask = bool;
    #[inline(always)]
    fn one() -> T {
        T::ONE
    }
    #[inline(always)]
    fn positive(self) -> bool {
        self > T::ZERO
    }
    #[inline(always)]
    fn finite_lanes(self) -> bool {
        self.finite()
    }
}

impl Lane for wide::f64x2 {
    type Mask = wide::f64x2;
    #[inline(always)]
    fn one() -> Self {
        wide::f64x2::ONE
    }
    #[inline(always)]
    fn positive(self) -> Self {
        use wide::CmpGt;
        self.cmp_gt(wide::f64x2::ZERO)
    }
    #[inline(always)]
    fn finite_lanes(self) -> Self {
        self.is_finite()
    }
}

/// Solves `A x = b` for a symmetric positive definite A by LDL^T (only the lower triangle
/// is read), backward stable at any condition; `None` where a pivot is not positive and
/// finite, i.e. A is not SPD. Three reciprocals, one test at the end.
#[inline]
pub fn ldlt_solve3<T: Real>(a: &Matrix3<T>, b: &Vector3<T>) -> Option<Vector3<T>> {
    let one = T::ONE;
    let [a00, a10, a20, a11, a21, a22] = lower(a);
    let d0 = a00;
    let r0 = one / d0;
    let (l10, l20) = (a10 * r0, a20 * r0);
    let d1 = a11 - l10 * a10;
    let r1 = one / d1;
    let l21 = (a21 - l20 * a10) * r1;
    let d2 = a22 - l20 * a20 - l21 * l21 * d1;
    let r2 = one / d2;
    let pivots = (d0 > T::ZERO) & (d1 > T::ZERO) & (d2 > T::ZERO) & d2.finite() & r0.finite();
    // L y = b, D z = y, L^T x = z.
    let y0 = b[0];
    let y1 = b[1] - l10 * y0;
    let y2 = b[2] - l20 * y0 - l21 * y1;
    let x2 = y2 * r2;
    let x1 = y1 * r1 - l21 * x2;
    let x0 = y0 * r0 - l10 * x1 - l20 * x2;
    let finite = x0.finite() & x1.finite() & x2.finite();
    (pivots & finite).then(|| Vector3::new(x0, x1, x2))
}

/// Solves `A x = b` for a symmetric positive definite 3x3 A by its cofactors (only the lower
/// triangle is read): x = adj(A) b (1 / det A), no chain of pivots, so the products run side by
/// side. Its error grows like cond(A)^2 eps, not cond(A) eps: for well-conditioned matrices
/// only (I_P, docs/model.md §10), [`ldlt_solve3`] elsewhere. A is SPD exactly where a00, the
/// leading 2x2 minor and det A are positive (Sylvester); `None` elsewhere, or where a result
/// is not finite.
#[inline]
pub fn cofactor_solve3<T: Real>(a: &Matrix3<T>, b: &Vector3<T>) -> Option<Vector3<T>> {
    let (x, ok) = cofactor_solve_lanes(lower(a), [b[0], b[1], b[2]]);
    ok.then(|| Vector3::from(x))
}

/// [`cofactor_solve3`] lane by lane, A as its lower triangle a00, a10, a20, a11, a21, a22:
/// x and where A is SPD and x finite.
#[inline(always)]
pub fn cofactor_solve_lanes<L: Lane>(a: [L; 6], b: [L; 3]) -> ([L; 3], L::Mask) {
    let ([c00, c01, c02, c11, c12, c22], det, spd) = cofactors(a);
    // One reciprocal, which needs A only: it is ready before b is.
    let r = L::one() / det;
    let [b0, b1, b2] = b;
    let x = [
        (c00 * b0 + c01 * b1 + c02 * b2) * r,
        (c01 * b0 + c11 * b1 + c12 * b2) * r,
        (c02 * b0 + c12 * b1 + c22 * b2) * r,
    ];
    (x, spd & finite3(&x))
}

/// Every lane of three values finite.
#[inline(always)]
fn finite3<L: Lane>(x: &[L; 3]) -> L::Mask {
    x[0].finite_lanes() & x[1].finite_lanes() & x[2].finite_lanes()
}

/// The forward dynamics in joint coordinates (33) through the platform terms
/// (docs/model.md §16): t_a_dot = I_P^-1 (f + P_a^T tau) by [`cofactor_solve3`], then
/// theta_ddot_a = P_a t_a_dot + h, with f = C_P t_a + delta_P and h = P_a_dot t_a. This is
/// I^-1 (C theta_dot_a + tau + delta) without forming I = Tp^T I_P Tp, whose condition is up to
/// cond(Tp)^2 cond(I_P); `None` where I_P is not positive definite or a result is not finite.
#[inline(always)]
pub fn joint_accelerations<T: Real>(
    platform_inertia: &Matrix3<T>,
    force: &Vector3<T>,
    pa: &Matrix3<T>,
    turning: &Vector3<T>,
    tau: &[T; 3],
) -> Option<Vector3<T>> {
    let (x, ok) = joint_accelerations_terms(
        platform_inertia,
        [force[0], force[1], force[2]],
        pa,
        turning,
        *tau,
    );
    ok.then(|| Vector3::from(x))
}

/// [`joint_accelerations_lanes`] over the matrices of the acceleration terms (docs/model.md §16), for one
/// state or one state per lane: I_P, P_a and h as `acceleration_terms` gives them.
#[inline(always)]
pub fn joint_accelerations_terms<L: Lane>(
    platform_inertia: &Matrix3<L>,
    force: [L; 3],
    pa: &Matrix3<L>,
    turning: &Vector3<L>,
    tau: [L; 3],
) -> ([L; 3], L::Mask) {
    joint_accelerations_lanes(
        lower(platform_inertia),
        force,
        core::array::from_fn(|r| [pa[(r, 0)], pa[(r, 1)], pa[(r, 2)]]),
        [turning[0], turning[1], turning[2]],
        tau,
    )
}

/// The joint-coordinate accelerations of one state as a result (docs/model.md §16): theta_ddot_a, or `NonFinite`
/// where it is not regular (I_P not positive definite or a result not finite).
#[inline(always)]
pub fn regular_accelerations((x, regular): ([f64; 3], bool)) -> Result<Vector3<f64>, ModelError> {
    if regular {
        Ok(Vector3::from(x))
    } else {
        Err(ModelError::NonFinite {
            what: "result",
            index: 0,
        })
    }
}

/// [`joint_accelerations`] lane by lane: I_P as its lower triangle, P_a by rows; theta_ddot_a and where
/// I_P is SPD and the result finite.
#[inline(always)]
pub fn joint_accelerations_lanes<L: Lane>(
    inertia: [L; 6],
    force: [L; 3],
    pa: [[L; 3]; 3],
    turning: [L; 3],
    tau: [L; 3],
) -> ([L; 3], L::Mask) {
    let [t0, t1, t2] = tau;
    // f + P_a^T tau: the power of tau on theta_dot_a = P_a t_a, as a platform force.
    let f = core::array::from_fn(|i| force[i] + (pa[0][i] * t0 + pa[1][i] * t1 + pa[2][i] * t2));
    let ([a0, a1, a2], spd) = cofactor_solve_lanes(inertia, f);
    let qdd =
        core::array::from_fn(|r| (pa[r][0] * a0 + pa[r][1] * a1 + pa[r][2] * a2) + turning[r]);
    (qdd, spd & finite3(&qdd))
}

/// The lower triangle of a symmetric 3x3 matrix: a00, a10, a20, a11, a21, a22.
#[inline(always)]
fn lower<T: Lane>(a: &Matrix3<T>) -> [T; 6] {
    [
        a[(0, 0)],
        a[(1, 0)],
        a[(2, 0)],
        a[(1, 1)],
        a[(2, 1)],
        a[(2, 2)],
    ]
}

/// The cofactors c00, c01, c02, c11, c12, c22 and the determinant of a symmetric 3x3 matrix
/// (lower triangle read), where it is positive definite by Sylvester's criterion (a00, the
/// leading 2x2 minor c22 and det positive) and det is finite; `None` elsewhere.
#[inline]
pub(crate) fn spd_cofactors<T: Real>(a: &Matrix3<T>) -> Option<([T; 6], T)> {
    let (c, det, spd) = cofactors(lower(a));
    spd.then_some((c, det))
}

/// The cofactors c00, c01, c02, c11, c12, c22 and the determinant of a symmetric 3x3 matrix
/// given by its lower triangle, and where it is SPD by Sylvester's criterion.
#[inline(always)]
fn cofactors<L: Lane>(a: [L; 6]) -> ([L; 6], L, L::Mask) {
    let [a00, a10, a20, a11, a21, a22] = a;
    let c00 = a11 * a22 - a21 * a21;
    let c01 = a20 * a21 - a10 * a22;
    let c02 = a10 * a21 - a20 * a11;
    let c11 = a00 * a22 - a20 * a20;
    let c12 = a10 * a20 - a00 * a21;
    let c22 = a00 * a11 - a10 * a10;
    let det = a00 * c00 + a10 * c01 + a20 * c02;
    let spd = a00.positive() & c22.positive() & det.positive() & det.finite_lanes();
    ([c00, c01, c02, c11, c12, c22], det, spd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_solve_spd_systems_and_refuse_others() {
        let a = Matrix3::new(4.0, 1.0, -0.5, 1.0, 3.0, 0.2, -0.5, 0.2, 2.0);
        let b = Vector3::new(1.0, -2.0, 0.5);
        let indefinite = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let semidefinite = Matrix3::new(1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        for solve in [ldlt_solve3, cofactor_solve3] {
            let x = solve(&a, &b).unwrap();
            assert!((a * x - b).amax() < 1e-15);
            assert!(solve(&indefinite, &b).is_none());
            assert!(solve(&semidefinite, &b).is_none());
            assert!(solve(&Matrix3::zeros(), &b).is_none());
            assert!(solve(&(a * f64::NAN), &b).is_none());
        }
    }

    /// The worst forward error of `solve` on 200 random SPD systems of each condition
    /// 10^0 .. 10^k_max, in units of cond(A) eps (2-norm): A = R diag(l) R^T with random
    /// rotations R, x known, b = A x.
    fn worst_error(
        solve: fn(&Matrix3<f64>, &Vector3<f64>) -> Option<Vector3<f64>>,
        k_max: i32,
    ) -> f64 {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst: f64 = 0.0;
        for k in 0..=k_max {
            let cond = 10f64.powi(k);
            for _ in 0..200 {
                let axis = Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
                let r = nalgebra::Rotation3::from_scaled_axis(axis * 6.0).into_inner();
                let l = Vector3::new(1.0, cond.sqrt().powf(uniform()), cond);
                let a = r * Matrix3::from_diagonal(&l) * r.transpose();
                let a = (a + a.transpose()) * 0.5;
                let x = Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
                let got = solve(&a, &(a * x)).expect("SPD");
                worst = worst.max((got - x).norm() / x.norm() / (cond * f64::EPSILON));
            }
        }
        worst
    }

    #[test]
    fn ldlt_is_accurate_to_the_condition_number_and_cofactors_where_it_is_small() {
        // A backward-stable solve errs by O(cond eps): 8 cond eps allowed, up to cond 1e8
        // (measured 0.81). The cofactors lose a further factor of about cond (measured 5.2
        // cond eps at 1e2, 2.7e6 at 1e8): the same bound, up to cond 1e2 only.
        let ldlt = worst_error(ldlt_solve3, 8);
        assert!(ldlt <= 8.0, "LDL^T: {ldlt:.2} cond eps");
        let cofactors = worst_error(cofactor_solve3, 2);
        assert!(cofactors <= 8.0, "cofactors: {cofactors:.2} cond eps");
    }
}
