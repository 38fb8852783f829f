//! The C of `platform::step`: the platform dynamics, the joint damping and the cofactor solve
//! of `wmr_model::cofactor_solve3`, in the same order of operations as the Rust.

use std::fmt::Write as _;

use wmr_derive::Vehicle;

use super::printer::C;
use crate::target::{Precision, Printer};

/// The declaration (with its comment) and the definition of `wmr_<v>_platform_step[_f32]`.
pub fn step(v: &Vehicle, t: C) -> (String, String) {
    let (s, n, joints) = (t.scalar(), v.n(), 2 * v.n());
    let suffix = match t.0 {
        Precision::F64 => "",
        Precision::F32 => "_f32",
    };
    let name = &v.name;
    let signature = format!(
        "int wmr_{name}_platform_step{suffix}(const {s} psi[{n}], const {s} rates[3], const {s} tau[3], {s} t_a_dot[3])"
    );
    let declaration = format!(
        "/* One forward-dynamics step in platform coordinates (docs/model.md §10):\n \
         * t_a_dot = I_P^-1 (C_P t_a + tau - Q^T D Q t_a), with the vehicle's joint damping D and\n \
         * I_P solved by cofactors (no square root).\n \
         * psi: the steering angles, unit order; rates: the platform twist t_a = [w, v_Cx, v_Cy];\n \
         * tau: the platform generalized force; t_a_dot: 3 entries.\n \
         * Returns WMR_NOT_SPD, writing nothing, where I_P is not positive definite (no valid\n \
         * vehicle reaches it with finite inputs); 0 otherwise.\n */\n{signature};\n"
    );
    let damping: Vec<String> = v
        .units
        .iter()
        .flat_map(|u| [u.drive_damping, u.steer_damping])
        .map(|x| t.literal(x))
        .collect();
    let zero = t.literal(0.0);
    let mut d = format!("{signature}\n{{\n");
    let _ = writeln!(
        d,
        "    /* The viscous damping of every joint, canonical order (docs/model.md §5), N m s. */"
    );
    let _ = writeln!(
        d,
        "    static const {s} damping[{joints}] = {{{}}};",
        damping.join(", ")
    );
    let _ = write!(
        d,
        "    {s} q[{}], a[9], f[3];\n    (void)wmr_{name}_platform_dynamics{suffix}(psi, rates, q, a, f);\n",
        3 * joints
    );
    d += "    for (int k = 0; k < 3; k++) {\n        f[k] += tau[k];\n    }\n";
    let _ = write!(
        d,
        "    for (int c = 0; c < {joints}; c++) {{\n        \
         const {s} q_dot = q[3 * c] * rates[0] + q[3 * c + 1] * rates[1] + q[3 * c + 2] * rates[2];\n        \
         const {s} torque = damping[c] * q_dot;\n        \
         for (int k = 0; k < 3; k++) {{\n            f[k] -= q[3 * c + k] * torque;\n        }}\n    }}\n"
    );
    // cofactor_solve3 on the lower triangle of the row-major I_P.
    let _ = write!(
        d,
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
         const {s} x0 = (c00 * f[0] + c01 * f[1] + c02 * f[2]) / det;\n    \
         const {s} x1 = (c01 * f[0] + c11 * f[1] + c12 * f[2]) / det;\n    \
         const {s} x2 = (c02 * f[0] + c12 * f[1] + c22 * f[2]) / det;\n    \
         if (!(isfinite(x0) && isfinite(x1) && isfinite(x2))) {{\n        return WMR_NOT_SPD;\n    }}\n    \
         t_a_dot[0] = x0;\n    t_a_dot[1] = x1;\n    t_a_dot[2] = x2;\n    return 0;\n}}\n"
    );
    (declaration, d)
}
