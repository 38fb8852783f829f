//! The closed-form partial derivatives behind the Jacobians of the forward dynamics
//! (docs/model.md §13): the generalized force `f = C rates + delta` (28, 32) with the
//! vehicle's viscous damping, and the partial derivatives of f and I with respect to the
//! steering angles and the rates. The Jacobians themselves follow at run time from one
//! factorisation of I: `dqdd/dz = I^-1 (df/dz - (dI/dz) qdd)`.
//!
//! I depends on psi only and is symmetric, so `dI/dpsi_k` is kept as its six upper entries.

use crate::expr::{Graph, Id, Mat, TimeDerivative};
use crate::vehicle::Vehicle;

/// The upper-triangle entries of a symmetric 3x3 matrix, in the order the derivatives store them.
pub const SYMMETRIC_ENTRIES: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// The terms of the forward-dynamics Jacobians (docs/model.md §13) at one state.
#[derive(Debug, Clone)]
pub struct DynamicsDerivatives {
    /// f = C rates + delta (28, 32), 3 x 1: the generalized force without tau.
    pub force: Mat,
    /// Column k: the six upper entries of dI/dpsi_k (see [`SYMMETRIC_ENTRIES`]), 6 x n.
    pub inertia_d_psi: Mat,
    /// df/dpsi (3 x n).
    pub force_d_psi: Mat,
    /// df/drates (3 x 3).
    pub force_d_rates: Mat,
}

/// The partial derivative of every entry of m with respect to the symbol `sym`, the other
/// inputs and the symbols `held` (the speeds, which may be bound to expressions in psi) fixed.
pub(super) fn partial_of(g: &mut Graph, sym: Id, m: &Mat, held: &[Id]) -> Mat {
    let (zero, one) = (g.zero(), g.one());
    let mut d = TimeDerivative::new();
    for &h in held {
        d.rate(g, h, zero);
    }
    d.rate(g, sym, one);
    m.derivative(g, &mut d)
}

/// The dissipation `delta = -E^T D E rates` (docs/model.md §5) of the joint rates
/// `joint_rates` (canonical order, each linear in the rates), with the vehicle's damping.
fn dissipation(g: &mut Graph, v: &Vehicle, rates: [Id; 3], joint_rates: &[Id]) -> Mat {
    let damping: Vec<f64> = v
        .units
        .iter()
        .flat_map(|u| [u.drive_damping, u.steer_damping])
        .collect();
    let mut delta = vec![g.zero(); 3];
    for (&q, &c) in joint_rates.iter().zip(&damping) {
        if c == 0.0 {
            continue;
        }
        let c = g.constant(-c);
        for (k, &r) in rates.iter().enumerate() {
            let e = g.partial(q, r);
            let term = g.product(&[c, q, e]);
            delta[k] = g.add(delta[k], term);
        }
    }
    Mat::column(&delta)
}

/// The partial derivatives of I and f = C rates + delta (docs/model.md §13).
pub fn derivatives(
    g: &mut Graph,
    v: &Vehicle,
    psi: &[Id],
    rates: [Id; 3],
    inertia: &Mat,
    c_rates: &Mat,
    joint_rates: &[Id],
) -> DynamicsDerivatives {
    let delta = dissipation(g, v, rates, joint_rates);
    let force = c_rates.add(g, &delta);
    let upper: Vec<Id> = SYMMETRIC_ENTRIES
        .iter()
        .map(|&(r, c)| inertia.get(r, c))
        .collect();
    let upper = Mat::column(&upper);
    let mut inertia_cols = vec![];
    let mut force_cols = vec![];
    for &p in psi {
        inertia_cols.push(partial_of(g, p, &upper, &rates).entries().to_vec());
        force_cols.push(partial_of(g, p, &force, &rates).entries().to_vec());
    }
    let rate_cols: Vec<Vec<Id>> = rates
        .iter()
        .map(|&r| partial_of(g, r, &force, &rates).entries().to_vec())
        .collect();
    DynamicsDerivatives {
        force,
        inertia_d_psi: Mat::from_rows(&inertia_cols).transpose(),
        force_d_psi: Mat::from_rows(&force_cols).transpose(),
        force_d_rates: Mat::from_rows(&rate_cols).transpose(),
    }
}

/// What the chain rule from platform to joint coordinates needs (docs/model.md §13), over
/// psi and t_a: with theta_dot_a = P_a t_a, `theta_ddot_a = P_a t_a_dot + h`, where
/// `h = P_a_dot t_a` is the turning part of the independent joints' rates.
#[derive(Debug, Clone)]
pub struct JointMap {
    /// P_a (3 x 3): the rows of Q of the independent joints, `theta_dot_a = P_a t_a`.
    pub pa: Mat,
    /// Row r: d(P_a row r)/dpsi_u, u the unit of independent joint r (no other psi enters it).
    pub pa_d: Mat,
    /// h = P_a_dot t_a (3 x 1), psi_dot from Q t_a.
    pub turning: Mat,
    /// h again, psi_dot from the joint rates q_dot (sharing them where those are computed).
    pub turning_shared: Mat,
    /// dh/dt_a (3 x 3).
    pub turning_d_rates: Mat,
    /// dh/dpsi at fixed t_a (3 x n).
    pub turning_d_psi: Mat,
}

/// P_a, its derivatives and h = P_a_dot t_a for an independent set, from Q and the joint rates
/// q_dot = Q t_a (docs/model.md §10).
pub fn joint_map(
    g: &mut Graph,
    psi: &[Id],
    rates: [Id; 3],
    (q, joint_rates): (&Mat, &Mat),
    independent: [wmr_model::Joint; 3],
) -> JointMap {
    let pa = Mat::from_rows(
        &independent
            .iter()
            .map(|j| q.row(j.canonical()).entries().to_vec())
            .collect::<Vec<_>>(),
    );
    let mut pa_d_rows = vec![];
    let mut turning = vec![];
    let mut shared = vec![];
    for (r, j) in independent.iter().enumerate() {
        let row = partial_of(g, psi[j.unit], &pa.row(r), &rates);
        // h_r = (dP_a,r/dpsi_u . t_a) psi_dot_u with psi_dot_u = Q_steer(u) . t_a taken apart
        // from the joint rates (a shorter chain where h is added last, as in the step), bound
        // so that its uses share it; `turning_shared` takes psi_dot_u from the joint rates.
        let along: Vec<Id> = (0..3).map(|k| g.mul(row.get(0, k), rates[k])).collect();
        let along = g.sum(&along);
        let steer = q.row(2 * j.unit + 1);
        let psi_dot: Vec<Id> = (0..3).map(|k| g.mul(steer.get(0, k), rates[k])).collect();
        let psi_dot = g.sum(&psi_dot);
        let h = g.mul(along, psi_dot);
        turning.push(g.bind(&format!("h_{}", r + 1), h));
        let h = g.mul(along, joint_rates.get(2 * j.unit + 1, 0));
        shared.push(g.bind(&format!("h_shared_{}", r + 1), h));
        pa_d_rows.push(row.entries().to_vec());
    }
    let turning = Mat::column(&turning);
    let rate_cols: Vec<Vec<Id>> = rates
        .iter()
        .map(|&s| partial_of(g, s, &turning, &rates).entries().to_vec())
        .collect();
    let psi_cols: Vec<Vec<Id>> = psi
        .iter()
        .map(|&s| partial_of(g, s, &turning, &rates).entries().to_vec())
        .collect();
    JointMap {
        pa,
        pa_d: Mat::from_rows(&pa_d_rows),
        turning_shared: Mat::column(&shared),
        turning,
        turning_d_rates: Mat::from_rows(&rate_cols).transpose(),
        turning_d_psi: Mat::from_rows(&psi_cols).transpose(),
    }
}
