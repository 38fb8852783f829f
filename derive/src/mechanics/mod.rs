//! The mechanics of docs/model.md §4 and §5 as expression graphs.
//!
//! Structure known at build time keeps the graph small and every division
//! checked: each wheel unit's joint rates follow from the platform twist
//! `t_a = [w, v_Cx, v_Cy]` through its own rolling and castor geometry
//! (invertible at every angle, since r_i and d_i are non-zero), so the only
//! configuration-dependent inverse is the 3x3 map Tp^-1 = P_a from t_a to the
//! independent rates, whose determinant vanishes exactly where J_b is singular.

mod gravity;
mod inertia;
pub mod jacobian;
mod kinematics;
mod platform;
pub(crate) mod rows;
mod trig;
mod twists;

use crate::expr::{Graph, Id, Mat, TimeDerivative};
use crate::vehicle::Vehicle;

pub use gravity::gravity_d_psi;
pub use jacobian::{DynamicsDerivatives, JointMap};
pub use kinematics::Pivot;
pub use platform::{
    derive_joint_jacobian, derive_platform, JointJacobianDerivation, PlatformDerivation,
};

/// Every matrix of the model as expressions over `psi` and `theta_dot_a`.
#[derive(Debug, Clone)]
pub struct Derivation {
    /// The expression graph holding everything below.
    pub graph: Graph,
    /// The steering-angle symbols psi_1..psi_n.
    pub psi: Vec<Id>,
    /// The independent-rate symbols theta_dot_a.
    pub rates: [Id; 3],
    /// The one run-time pivot: det P_a, with its scale.
    pub pivot: Pivot,
    /// J_a (10).
    pub j_a: Mat,
    /// J_b (10).
    pub j_b: Mat,
    /// G = J_b^-1 J_a (11).
    pub g: Mat,
    /// H (12).
    pub h: Mat,
    /// Tp (13).
    pub tp: Mat,
    /// Tp_dot (14).
    pub tp_dot: Mat,
    /// Sa (29).
    pub sa: Mat,
    /// Sb (29).
    pub sb: Mat,
    /// T = Sa + Sb G (30).
    pub t: Mat,
    /// T_dot (31).
    pub t_dot: Mat,
    /// M (20), 6p x 6p.
    pub m: Mat,
    /// W (20), 6p x 6p.
    pub w: Mat,
    /// I = T^T M T (28).
    pub inertia: Mat,
    /// C = -T^T (M T_dot + W M T) (28).
    pub c: Mat,
    /// C theta_dot_a (28), 3 x 1.
    pub c_rates: Mat,
    /// Gamma = Tp^T Gamma_P (docs/model.md §19), 3 x 2: gamma = Gamma g_B.
    pub gravity: Mat,
}

/// Derives every matrix of docs/model.md §4 and §5 for a vehicle; `None` for a vehicle
/// file that names no independent set (it has only platform coordinates, §10).
pub fn derive(vehicle: &Vehicle) -> Option<Derivation> {
    let selected = kinematics::Selected {
        vehicle,
        independent: vehicle.independent?,
    };
    let mut g = Graph::new();
    let mut d = TimeDerivative::new();
    let k = kinematics::Kinematics::new(&mut g, &mut d, &selected);
    let tw = twists::Twists::new(&mut g, vehicle, &k, &mut d);
    let gi = inertia::GeneralizedInertia::new(&mut g, vehicle, &k.speeds(), &mut d);
    let gravity = gravity::gravity_map(&mut g, vehicle, &tw.t);
    Some(Derivation {
        psi: k.psi.clone(),
        rates: k.rates,
        pivot: k.pivot,
        j_a: k.j_a.clone(),
        j_b: k.j_b.clone(),
        g: k.g.clone(),
        h: k.tp.rows_of(1..3),
        tp: k.tp.clone(),
        tp_dot: k.tp_dot.clone(),
        sa: tw.sa,
        sb: tw.sb,
        t: tw.t,
        t_dot: tw.t_dot,
        m: tw.m,
        w: tw.w,
        inertia: gi.inertia,
        c: gi.c,
        c_rates: gi.c_rates,
        gravity,
        graph: g,
    })
}
