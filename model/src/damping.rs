//! The joints' viscous damping in the generated forward dynamics (docs/model.md §5, §10,
//! §16): a vehicle's damped joints as a table of (joint, coefficient) pairs, and the force
//! -Q^T D q_dot they add, one damped joint at a time in the table's order.

use core::ops::Mul;

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::solve::{cofactor_solve3, Lane, Real};

/// `force` - Q^T D q_dot (docs/model.md §10) for the joints of `damped` (canonical index,
/// coefficient in N m s) whose rate is `rate(joint)`: per joint, torque = d q_dot_j, then
/// f_k -= Q_jk torque.
#[inline(always)]
fn damp<L, S, const J: usize, const K: usize>(
    mut force: [L; 3],
    q: &SMatrix<L, J, 3>,
    rate: impl Fn(usize) -> L,
    damped: &[(usize, S); K],
) -> [L; 3]
where
    L: Lane,
    S: Copy + Mul<L, Output = L>,
{
    for &(j, d) in damped {
        let torque = d * rate(j);
        for (k, f) in force.iter_mut().enumerate() {
            *f = *f - q[(j, k)] * torque;
        }
    }
    force
}

/// C_P t_a - Q^T D q_dot in joint coordinates (docs/model.md §16): the damping of the joints
/// of `damped` at the joint rates q_dot = Q t_a of the acceleration terms joined to C_P t_a,
/// for one state or one state per lane.
#[inline(always)]
pub fn joint_damping_force<L: Lane, const J: usize, const K: usize>(
    c_rates: &Vector3<L>,
    q: &SMatrix<L, J, 3>,
    joint_rates: &SMatrix<L, J, 1>,
    damped: &[(usize, f64); K],
) -> [L; 3]
where
    f64: Mul<L, Output = L>,
{
    damp(
        [c_rates[0], c_rates[1], c_rates[2]],
        q,
        |j| joint_rates[j],
        damped,
    )
}

/// t_a_dot = I_P^-1 (C_P t_a + tau_P - Q^T D Q t_a) (docs/model.md §10): the damping of the
/// joints of `damped` at q_dot = Q t_a, then [`cofactor_solve3`]; `None` where I_P is not
/// positive definite or a result is not finite.
#[inline(always)]
pub fn platform_accelerations<T: Real, const J: usize, const K: usize>(
    inertia: &Matrix3<T>,
    c_rates: &Vector3<T>,
    q: &SMatrix<T, J, 3>,
    twist: &[T; 3],
    tau: &[T; 3],
    damped: &[(usize, T); K],
) -> Option<Vector3<T>> {
    let mut f = *c_rates;
    for k in 0..3 {
        f[k] = f[k] + tau[k];
    }
    let rate = |j: usize| q[(j, 0)] * twist[0] + q[(j, 1)] * twist[1] + q[(j, 2)] * twist[2];
    let f = damp([f[0], f[1], f[2]], q, rate, damped);
    cofactor_solve3(inertia, &Vector3::from(f))
}
