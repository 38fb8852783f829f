//! The C of `platform::step`: the platform dynamics, the joint damping and the LDL^T solve
//! of `wmr_model::ldlt_solve3`, in the same order of operations as the Rust.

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
         * I_P factorised by LDL^T (no square root).\n \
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
    // ldlt_solve3 on the lower triangle of the row-major I_P.
    let _ = write!(
        d,
        "    /* LDL^T of I_P (lower triangle), then L y = f, D z = y, L^T x = z. */\n    \
         const {s} d0 = a[0];\n    \
         if (!(d0 > {zero} && isfinite(d0))) {{\n        return WMR_NOT_SPD;\n    }}\n    \
         const {s} l10 = a[3] / d0;\n    \
         const {s} l20 = a[6] / d0;\n    \
         const {s} d1 = a[4] - l10 * l10 * d0;\n    \
         if (!(d1 > {zero} && isfinite(d1))) {{\n        return WMR_NOT_SPD;\n    }}\n    \
         const {s} l21 = (a[7] - l20 * l10 * d0) / d1;\n    \
         const {s} d2 = a[8] - l20 * l20 * d0 - l21 * l21 * d1;\n    \
         if (!(d2 > {zero} && isfinite(d2))) {{\n        return WMR_NOT_SPD;\n    }}\n    \
         const {s} y0 = f[0];\n    \
         const {s} y1 = f[1] - l10 * y0;\n    \
         const {s} y2 = f[2] - l20 * y0 - l21 * y1;\n    \
         const {s} x2 = y2 / d2;\n    \
         const {s} x1 = y1 / d1 - l21 * x2;\n    \
         const {s} x0 = y0 / d0 - l10 * x1 - l20 * x2;\n    \
         if (!(isfinite(x0) && isfinite(x1) && isfinite(x2))) {{\n        return WMR_NOT_SPD;\n    }}\n    \
         t_a_dot[0] = x0;\n    t_a_dot[1] = x1;\n    t_a_dot[2] = x2;\n    return 0;\n}}\n"
    );
    (declaration, d)
}
