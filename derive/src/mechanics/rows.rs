//! A wheel unit's joint-rate rows in t_a = [w, v_Cx, v_Cy], from (V_i), written
//! once over an arithmetic that is either plain `f64` (the vehicle file's
//! singularity check) or graph expressions (P_a and Z in the mechanics).

use wmr_model::JointKind;

use crate::expr::{Graph, Id};
use crate::vehicle::WheelUnit;

/// The few operations the rows need: plain numbers or expression nodes.
pub(crate) trait Arith {
    /// A number or an expression.
    type Value: Copy;
    /// A constant.
    fn constant(&mut self, x: f64) -> Self::Value;
    /// -a.
    fn neg(&mut self, a: Self::Value) -> Self::Value;
    /// a + b.
    fn add(&mut self, a: Self::Value, b: Self::Value) -> Self::Value;
    /// a - b.
    fn sub(&mut self, a: Self::Value, b: Self::Value) -> Self::Value;
    /// a * b.
    fn mul(&mut self, a: Self::Value, b: Self::Value) -> Self::Value;
}

/// Arithmetic on plain numbers.
pub(crate) struct Numeric;

impl Arith for Numeric {
    type Value = f64;
    fn constant(&mut self, x: f64) -> f64 {
        x
    }
    fn neg(&mut self, a: f64) -> f64 {
        -a
    }
    fn add(&mut self, a: f64, b: f64) -> f64 {
        a + b
    }
    fn sub(&mut self, a: f64, b: f64) -> f64 {
        a - b
    }
    fn mul(&mut self, a: f64, b: f64) -> f64 {
        a * b
    }
}

impl Arith for Graph {
    type Value = Id;
    fn constant(&mut self, x: f64) -> Id {
        Graph::constant(self, x)
    }
    fn neg(&mut self, a: Id) -> Id {
        Graph::neg(self, a)
    }
    fn add(&mut self, a: Id, b: Id) -> Id {
        Graph::add(self, a, b)
    }
    fn sub(&mut self, a: Id, b: Id) -> Id {
        Graph::sub(self, a, b)
    }
    fn mul(&mut self, a: Id, b: Id) -> Id {
        Graph::mul(self, a, b)
    }
}

/// Row of a unit's rolling rate theta_dot_i or link yaw rate Omega_i in t_a = [w, v_Cx, v_Cy],
/// at the steering angle with cosine `c` and sine `s`.
///
/// From (V_i): `v_A = v_C + w k x a_i = r theta_dot u + d Omega e`, so
/// `theta_dot = u . v_A / r` and `Omega = e . v_A / d`.
pub(crate) fn unit_row<A: Arith>(
    a: &mut A,
    u: &WheelUnit,
    c: A::Value,
    s: A::Value,
    kind: JointKind,
) -> [A::Value; 3] {
    let [ax, ay] = u.axis;
    let ns = a.neg(s);
    let (dir, scale) = match kind {
        JointKind::Drive => ([c, s], 1.0 / u.radius),
        JointKind::Steer => ([ns, c], 1.0 / u.trail),
    };
    // dir . (k x a) with k x a = (-a_y, a_x)
    let k1 = a.constant(-ay);
    let k2 = a.constant(ax);
    let p1 = a.mul(k1, dir[0]);
    let p2 = a.mul(k2, dir[1]);
    let lever = a.add(p1, p2);
    let sc = a.constant(scale);
    [a.mul(sc, lever), a.mul(sc, dir[0]), a.mul(sc, dir[1])]
}

/// Row of an independent joint's rate in t_a: a row of P_a (Tp = P_a^-1, (13)).
///
/// A drive joint's rate is theta_dot_i; a steer joint's is psi_dot_i = Omega_i - w.
pub(crate) fn joint_row<A: Arith>(
    a: &mut A,
    u: &WheelUnit,
    c: A::Value,
    s: A::Value,
    kind: JointKind,
) -> [A::Value; 3] {
    let mut row = unit_row(a, u, c, s, kind);
    if kind == JointKind::Steer {
        let one = a.constant(1.0);
        row[0] = a.sub(row[0], one);
    }
    row
}
