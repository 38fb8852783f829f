//! Platform coordinates (docs/model.md §10): the platform twist t_a = [w, v_Cx, v_Cy] as
//! generalized speeds. Each unit's two joint rates follow from t_a through its own rolling
//! and castor geometry, dividing only by r_i and d_i, so nothing here can be singular:
//! Q (all joint rates), Q_dot, T_P (30 with t_a), T_P_dot (31), I_P and C_P (28).

use wmr_model::JointKind;

use super::inertia::{GeneralizedInertia, Speeds};
use super::jacobian::{joint_map, DynamicsDerivatives, JointMap};
use super::kinematics::rates_of_twist;
use super::kinematics::{platform_map, Pivot, Selected};
use super::rows::unit_row;
use super::trig::Trig;
use super::twists::{stacked_twist, twist_map_rate};
use crate::expr::{Graph, Id, Mat, TimeDerivative};
use crate::vehicle::Vehicle;

/// Every platform-coordinate matrix as expressions over `psi` and `t_a`.
#[derive(Debug, Clone)]
pub struct PlatformDerivation {
    /// The expression graph holding everything below.
    pub graph: Graph,
    /// The steering-angle symbols psi_1..psi_n.
    pub psi: Vec<Id>,
    /// The generalized-speed symbols t_a = [w, v_Cx, v_Cy] (B components).
    pub rates: [Id; 3],
    /// Q (2n x 3): all joint rates in canonical order, `q_dot = Q t_a` (docs/model.md §10).
    pub q: Mat,
    /// q_dot = Q t_a (2n x 1): theta_dot_i and psi_dot_i = Omega_i - w, canonical order.
    pub joint_rates: Mat,
    /// Q_dot = sum_j dQ/dpsi_j psi_dot_j along the motion (docs/model.md §11).
    pub q_dot: Mat,
    /// T_P (6p x 3): the stacked body twists `t = T_P t_a`, N components at beta = 0.
    pub t: Mat,
    /// T_P_dot (6p x 3), as (31) with psi_dot from Q t_a.
    pub t_dot: Mat,
    /// I_P = T_P^T M T_P (28), symmetric positive definite at every state.
    pub inertia: Mat,
    /// C_P = -T_P^T (M T_P_dot + W M T_P) (28).
    pub c: Mat,
    /// C_P t_a (28), 3 x 1.
    pub c_rates: Mat,
    /// Gamma_P (docs/model.md §19), 3 x 2: gamma_P = Gamma_P g_B, the platform generalized
    /// force of the in-plane weight.
    pub gravity: Mat,
    /// dGamma_P/dpsi (6 x n, [`gravity_d_psi`](super::gravity_d_psi)'s layout).
    pub gravity_d_psi: Mat,
    /// The partial derivatives of I_P and C_P t_a - Q^T D Q t_a (docs/model.md §13).
    pub derivatives: DynamicsDerivatives,
}

/// The platform terms over t_a = Tp theta_dot_a with P_a and its derivatives: everything the
/// joint-coordinate Jacobians need (docs/model.md §13), in one graph over psi and theta_dot_a.
#[derive(Debug, Clone)]
pub struct JointJacobianDerivation {
    /// The platform matrices, `rates` = t_a bound to Tp theta_dot_a; its graph holds the rest.
    pub platform: PlatformDerivation,
    /// The independent-rate symbols theta_dot_a.
    pub theta: [Id; 3],
    /// The one run-time pivot: det P_a, with its scale.
    pub pivot: Pivot,
    /// Tp (13).
    pub tp: Mat,
    /// P_a, dP_a/dpsi and h = P_a_dot t_a with its derivatives.
    pub map: JointMap,
}

/// Derives the platform-coordinate matrices of docs/model.md §10 for a vehicle.
pub fn derive_platform(v: &Vehicle) -> PlatformDerivation {
    let mut g = Graph::new();
    let psi: Vec<Id> = (1..=v.n()).map(|i| g.symbol(&format!("psi_{i}"))).collect();
    let rates = [0, 1, 2].map(|k| g.symbol(&format!("rate_{k}")));
    let trig = trig_of(&mut g, &psi);
    let (p, _) = platform_terms(g, v, psi, trig, rates);
    p
}

/// Derives the terms of the joint-coordinate Jacobians (docs/model.md §13): the platform
/// terms at t_a = Tp theta_dot_a and P_a with its derivatives; `None` without an independent set.
pub fn derive_joint_jacobian(v: &Vehicle) -> Option<JointJacobianDerivation> {
    let independent = v.independent?;
    let mut g = Graph::new();
    let psi: Vec<Id> = (1..=v.n()).map(|i| g.symbol(&format!("psi_{i}"))).collect();
    let theta = [0, 1, 2].map(|k| g.symbol(&format!("rate_{k}")));
    let trig = trig_of(&mut g, &psi);
    let selected = Selected {
        vehicle: v,
        independent,
    };
    let map = platform_map(&mut g, &selected, &trig);
    let names = ["w", "v_x", "v_y"];
    // t_a = (adj(P_a) theta_dot_a) / det: the products run beside the division, which then
    // scales three sums rather than nine entries before them.
    let t_a = [0, 1, 2].map(|i| {
        let terms: Vec<Id> = (0..3).map(|k| g.mul(map.adj.get(i, k), theta[k])).collect();
        let e = g.sum(&terms);
        let e = g.mul(e, map.pivot.recip);
        g.bind(names[i], e)
    });
    let (mut platform, q) = platform_terms(g, v, psi, trig, t_a);
    let joint_map = joint_map(
        &mut platform.graph,
        &platform.psi,
        t_a,
        (&q, &platform.joint_rates),
        independent,
    );
    Some(JointJacobianDerivation {
        platform,
        theta,
        pivot: map.pivot,
        tp: map.tp,
        map: joint_map,
    })
}

/// cos psi_i and sin psi_i of every unit.
fn trig_of(g: &mut Graph, psi: &[Id]) -> Vec<Trig> {
    psi.iter()
        .map(|&p| Trig {
            c: g.cos(p),
            s: g.sin(p),
        })
        .collect()
}

/// The platform-coordinate matrices over the speeds `rates` = t_a (input symbols, or bound
/// ones held fixed in the partial derivatives), and Q again for the caller.
fn platform_terms(
    mut g: Graph,
    v: &Vehicle,
    psi: Vec<Id>,
    trig: Vec<Trig>,
    rates: [Id; 3],
) -> (PlatformDerivation, Mat) {
    let mut d = TimeDerivative::new();
    // The speeds are constant along the motion (a bound t_a too: its definition is not followed).
    let zero = g.zero();
    for &r in &rates {
        d.rate(&g, r, zero);
    }
    let n = v.n();
    let (roll, omega, psi_dot) = unit_speeds(&mut g, &mut d, v, &trig, &psi, rates);
    let z_map = z_map(&mut g, v, &trig);
    let q = joint_rate_map(&mut g, &z_map, n);
    let q_dot = q.derivative(&mut g, &mut d);
    let t = twist_map(&mut g, v, &trig, &q);
    let t_dot = twist_map_rate(&mut g, &t, rates[0], &mut d);
    let gravity = super::gravity::gravity_map(&mut g, v, &t);
    let gravity_d_psi = super::gravity::gravity_d_psi(&mut g, &psi, &gravity);
    let speeds = Speeds {
        t_a: rates,
        roll: &roll,
        omega: &omega,
        trig: &trig,
        tp: None,
        e_map: &z_map,
    };
    let gi = GeneralizedInertia::new(&mut g, v, &speeds, &mut d);
    // Joint rates in canonical order: theta_dot_i, psi_dot_i = Omega_i - w (docs/model.md §10).
    let joint_rates: Vec<Id> = roll
        .iter()
        .zip(&psi_dot)
        .flat_map(|(&r, &p)| [r, p])
        .collect();
    let derivatives = super::jacobian::derivatives(
        &mut g,
        v,
        &psi,
        rates,
        &gi.inertia,
        &gi.c_rates,
        &joint_rates,
    );
    let p = PlatformDerivation {
        psi,
        rates,
        q: q.clone(),
        joint_rates: Mat::column(&joint_rates),
        q_dot,
        t,
        t_dot,
        inertia: gi.inertia,
        c: gi.c,
        c_rates: gi.c_rates,
        gravity,
        gravity_d_psi,
        derivatives,
        graph: g,
    };
    (p, q)
}

/// Per unit theta_dot_i and Omega_i from t_a (bound symbols), with their rates along the
/// motion at fixed t_a: `theta_dot_i' = (d_i / r_i) psi_dot_i Omega_i`,
/// `Omega_i' = -(r_i / d_i) psi_dot_i theta_dot_i` (u_i' = psi_dot_i e_i, e_i' = -psi_dot_i u_i);
/// sets psi_dot_i = Omega_i - w (bound, returned third) as the rate of psi_i.
fn unit_speeds(
    g: &mut Graph,
    d: &mut TimeDerivative,
    v: &Vehicle,
    trig: &[Trig],
    psi: &[Id],
    t_a: [Id; 3],
) -> (Vec<Id>, Vec<Id>, Vec<Id>) {
    let mut roll = vec![];
    let mut omega = vec![];
    let mut psi_dots = vec![];
    for (i, u) in v.units.iter().enumerate() {
        let (r, o) = rates_of_twist(g, u, trig[i], t_a);
        roll.push(g.bind(&format!("theta_dot_{}", i + 1), r));
        omega.push(g.bind(&format!("omega_{}", i + 1), o));
    }
    for (i, u) in v.units.iter().enumerate() {
        let psi_dot = g.sub(omega[i], t_a[0]);
        let psi_dot = g.bind(&format!("psi_dot_{}", i + 1), psi_dot);
        d.rate(g, psi[i], psi_dot);
        let a = g.constant(u.trail / u.radius);
        let b = g.constant(-u.radius / u.trail);
        let roll_rate = g.product(&[a, psi_dot, omega[i]]);
        let omega_rate = g.product(&[b, psi_dot, roll[i]]);
        d.rate(g, roll[i], roll_rate);
        d.rate(g, omega[i], omega_rate);
        psi_dots.push(psi_dot);
    }
    (roll, omega, psi_dots)
}

/// Z: rows t_a (identity), then per unit the rows of theta_dot_i and Omega_i in t_a.
fn z_map(g: &mut Graph, v: &Vehicle, trig: &[Trig]) -> Mat {
    let id3 = Mat::identity(g, 3);
    let mut rows: Vec<Vec<Id>> = (0..3).map(|i| id3.row(i).entries().to_vec()).collect();
    for (i, u) in v.units.iter().enumerate() {
        rows.push(unit_row(g, u, trig[i].c, trig[i].s, JointKind::Drive).to_vec());
        rows.push(unit_row(g, u, trig[i].c, trig[i].s, JointKind::Steer).to_vec());
    }
    Mat::from_rows(&rows)
}

/// Q (docs/model.md §10): the drive rows of Z, and the steer rows of Z less the w column
/// (psi_dot_i = Omega_i - w), in canonical order.
fn joint_rate_map(g: &mut Graph, z_map: &Mat, n: usize) -> Mat {
    let mut rows = vec![];
    for i in 0..n {
        rows.push(z_map.row(3 + 2 * i).entries().to_vec());
        let mut steer = z_map.row(4 + 2 * i).entries().to_vec();
        let one = g.one();
        steer[0] = g.sub(steer[0], one);
        rows.push(steer);
    }
    Mat::from_rows(&rows)
}

/// T_P: column k is the stacked twist of the joint rates `Q e_k` and w = (e_k)_0.
fn twist_map(g: &mut Graph, v: &Vehicle, trig: &[Trig], q: &Mat) -> Mat {
    let cols: Vec<Vec<Id>> = (0..3)
        .map(|k| {
            let mut rates: Vec<Id> = (0..q.rows()).map(|r| q.get(r, k)).collect();
            rates.push(if k == 0 { g.one() } else { g.zero() });
            stacked_twist(g, v, trig, &rates)
        })
        .collect();
    Mat::from_rows(&cols).transpose()
}
