//! The C of `platform::accelerations` and of the joint-coordinate `accelerations` (docs/model.md §16): the
//! platform terms, the joint damping and the cofactor solve of `wmr_model::cofactor_solve3`,
//! in the same order of operations as the Rust.

use std::fmt::Write as _;

use wmr_derive::Vehicle;

use super::printer::C;
use crate::target::{Precision, Printer};

/// The declaration (with its comment) and the definition of `wmr_<v>_platform_accelerations[_f32]`.
pub fn platform_accelerations(v: &Vehicle, t: C) -> (String, String) {
    let (s, joints, suffix) = (t.scalar(), 2 * v.n(), suffix(t));
    let name = &v.name;
    let signature = signature(v, t, "platform_accelerations", "twist", "t_a_dot");
    let declaration = format!(
        "/* The forward dynamics in platform coordinates (docs/model.md §10):\n \
         * t_a_dot = I_P^-1 (C_P t_a + tau - Q^T D Q t_a), with the vehicle's joint damping D and\n \
         * I_P solved by cofactors (no square root).\n \
         * psi: the steering angles, unit order; twist: the platform twist t_a = [w, v_Cx, v_Cy]\n \
         * (WPILib and ROS order: v_x, v_y, w); tau: the platform generalized force;\n \
         * t_a_dot: 3 entries.\n \
         * Returns WMR_NOT_SPD, writing nothing, where I_P is not positive definite (no valid\n \
         * vehicle reaches it with finite inputs); 0 otherwise.\n */\n{signature};\n"
    );
    let mut d = format!("{signature}\n{{\n");
    let _ = write!(
        d,
        "    {s} q[{}], a[9], f[3];\n    (void)wmr_{name}_platform_dynamics{suffix}(psi, twist, q, a, f);\n",
        3 * joints
    );
    d += "    for (int k = 0; k < 3; k++) {\n        f[k] += tau[k];\n    }\n";
    d += &damping(v, t, |c| {
        format!(
            "q[{0}] * twist[0] + q[{1}] * twist[1] + q[{2}] * twist[2]",
            3 * c,
            3 * c + 1,
            3 * c + 2
        )
    });
    d += &cofactor_solve(t, "t_a_dot[k] = x[k];");
    (declaration, d)
}

/// The damping -Q^T D q_dot subtracted from f, one block per joint of non-zero damping
/// (canonical order, docs/model.md §5, N m s), with `q` row-major (2n x 3) and `q_dot(c)`
/// the expression of joint c's rate.
fn damping(v: &Vehicle, t: C, q_dot: impl Fn(usize) -> String) -> String {
    let s = t.scalar();
    let mut out = String::new();
    for (c, d) in v.damped_joints() {
        let _ = write!(
            out,
            "    {{\n        const {s} torque = {} * ({});\n        \
             for (int k = 0; k < 3; k++) {{\n            f[k] -= q[{} + k] * torque;\n        }}\n    }}\n",
            t.literal(d),
            q_dot(c),
            3 * c
        );
    }
    out
}

/// `cofactor_solve3` of I_P (row-major `a`) and `f` into `x`, then `store` (a statement of
/// k) for k = 0, 1, 2 and `return 0`; WMR_NOT_SPD where I_P is not SPD or x not finite.
fn cofactor_solve(t: C, store: &str) -> String {
    let (s, zero, one) = (t.scalar(), t.literal(0.0), t.literal(1.0));
    format!(
        "    /* Cofactors of I_P (lower triangle), SPD by Sylvester's test, x = adj(I_P) f / det. */\n    \
         const {s} a00 = a[0], a10 = a[3], a20 = a[6], a11 = a[4], a21 = a[7], a22 = a[8];\n    \
         const {s} c00 = a11 * a22 - a21 * a21;\n    \
         const {s} c01 = a20 * a21 - a10 * a22;\n    \
         const {s} c02 = a10 * a21 - a20 * a11;\n    \
         const {s} c11 = a00 * a22 - a20 * a20;\n    \
         const {s} c12 = a10 * a20 - a00 * a21;\n    \
         const {s} c22 = a00 * a11 - a10 * a10;\n    \
         const {s} det = a00 * c00 + a10 * c01 + a20 * c02;\n    \
         if (!(a00 > {zero} && c22 > {zero} && det > {zero} && isfinite(det))) {{\n        return WMR_NOT_SPD;\n    }}\n    \
         const {s} r = {one} / det;\n    \
         const {s} x[3] = {{\n        \
         (c00 * f[0] + c01 * f[1] + c02 * f[2]) * r,\n        \
         (c01 * f[0] + c11 * f[1] + c12 * f[2]) * r,\n        \
         (c02 * f[0] + c12 * f[1] + c22 * f[2]) * r,\n    }};\n    \
         if (!(isfinite(x[0]) && isfinite(x[1]) && isfinite(x[2]))) {{\n        return WMR_NOT_SPD;\n    }}\n    \
         for (int k = 0; k < 3; k++) {{\n        {store}\n    }}\n    return 0;\n}}\n"
    )
}

/// The declaration (with its comment) and the definition of `wmr_<v>_accelerations[_f32]`: the joint
/// forward step of `joint_accelerations` (f + P_a^T tau, the cofactor solve, P_a t_a_dot + h).
pub fn joint_accelerations(v: &Vehicle, t: C) -> (String, String) {
    let (s, joints, suffix) = (t.scalar(), 2 * v.n(), suffix(t));
    let name = &v.name;
    let signature = signature(v, t, "accelerations", "rates", "theta_ddot_a");
    let declaration = format!(
        "/* The forward dynamics in joint coordinates (33) through the platform terms\n \
         * (docs/model.md §16): t_a_dot = I_P^-1 (C_P t_a - Q^T D Q t_a + P_a^T tau) by cofactors,\n \
         * theta_ddot_a = P_a t_a_dot + P_a_dot t_a, with the vehicle's joint damping D.\n \
         * psi: the steering angles, unit order; rates: theta_dot_a; tau: the generalized forces\n \
         * of the independent joints; theta_ddot_a: 3 entries.\n \
         * Returns WMR_SINGULAR where J_b is singular or ill-conditioned, WMR_NOT_SPD where I_P is\n \
         * not positive definite or the result not finite, writing nothing; 0 otherwise.\n */\n{signature};\n"
    );
    let mut d = format!("{signature}\n{{\n");
    let _ = write!(
        d,
        "    {s} twist[3], q_dot[{joints}], q[{}], a[9], f[3], pa[9], h[3];\n    \
         const int code = wmr_{name}_acceleration_terms{suffix}(psi, rates, twist, q_dot, q, a, f, pa, h);\n    \
         if (code != 0) {{\n        return code;\n    }}\n",
        3 * joints
    );
    d += &damping(v, t, |c| format!("q_dot[{c}]"));
    d += "    /* f + P_a^T tau. */\n    for (int k = 0; k < 3; k++) {\n        \
          f[k] += pa[k] * tau[0] + pa[3 + k] * tau[1] + pa[6 + k] * tau[2];\n    }\n";
    d += &cofactor_solve(
        t,
        "theta_ddot_a[k] = (pa[3 * k] * x[0] + pa[3 * k + 1] * x[1] + pa[3 * k + 2] * x[2]) + h[k];",
    );
    (declaration, d)
}

/// The name suffix of a precision: none for double, `_f32` for float.
fn suffix(t: C) -> &'static str {
    match t.0 {
        Precision::F64 => "",
        Precision::F32 => "_f32",
    }
}

/// `int wmr_<v>_<function>[_f32](psi, <rates>[3], tau, <out>[3])` of the forward dynamics.
fn signature(v: &Vehicle, t: C, function: &str, rates: &str, out: &str) -> String {
    let (s, n, name, suffix) = (t.scalar(), v.n(), &v.name, suffix(t));
    format!(
        "int wmr_{name}_{function}{suffix}(const {s} psi[{n}], const {s} {rates}[3], const {s} tau[3], {s} {out}[3])"
    )
}
