//! C99 emission: a vehicle's functions as `<name>.h` and `<name>.c`, in double and in
//! float (suffix `_f32`), from the same plans and the same emitter as the Rust module.
//!
//! Every function is `int wmr_<vehicle>_<function>(inputs, outputs)`: the inputs are
//! `const` arrays, each output a caller-provided row-major array written only on success;
//! it returns 0, or `WMR_SINGULAR` where the Rust function returns `Singular`. The .c
//! includes only its header and `<math.h>` and allocates nothing.

mod accelerations;
mod printer;
mod trig;

use std::fmt::Write as _;

use wmr_derive::Vehicle;

use crate::derived::{Derived, Plans};
use crate::emit::Emitter;
use crate::function::{FunctionError, FunctionStats, SINGULAR_WHAT};
use crate::order::{joint_functions, platform_specs};
use crate::spec::{Source, Spec};
use crate::target::Precision;
use printer::C;

/// The emitted C of one vehicle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CModule {
    /// The vehicle's name: the files are `<name>.h` and `<name>.c`.
    pub name: String,
    /// The header: declarations and their documentation.
    pub header: String,
    /// The implementation.
    pub source: String,
    /// Op counts per function (the double and float variants have the same).
    pub functions: Vec<FunctionStats>,
}

/// One emitted C function: its documented declaration and its definition.
struct Function {
    declaration: String,
    definition: String,
}

/// The C name of a function: `wmr_<vehicle>_[platform_]<function>[_f32]`.
fn c_name(vehicle: &str, platform: bool, spec: &Spec, t: C) -> String {
    let p = if platform { "platform_" } else { "" };
    let suffix = match t.0 {
        Precision::F64 => "",
        Precision::F32 => "_f32",
    };
    format!("wmr_{vehicle}_{p}{}{suffix}", spec.name)
}

/// A string of the vehicle file as it may stand in a C comment: as it is when it holds only
/// ASCII letters, digits, `_`, `-`, `.` and spaces; otherwise quoted, every character but
/// printable ASCII escaped as in Rust (`\n`, `\u{e9}`), and `*/`, `/*` broken by a
/// backslash, so that it can neither end the comment nor open a nested one, and ending in
/// `"` (no trigraph `??/` splices the next line into it).
fn comment_string(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "_-. ".contains(c))
    {
        return s.to_string();
    }
    let escaped: String = s.escape_default().collect();
    let safe = escaped.replace("*/", "*\\/").replace("/*", "/\\*");
    format!("\"{safe}\"")
}

/// The parameter list: psi, the rates (`rates` or `twist`) if declared, then one output
/// array per matrix.
fn parameters(spec: &Spec, rates: &str, units: usize, t: C) -> String {
    let s = t.scalar();
    let mut params = vec![format!("const {s} psi[{units}]")];
    if spec.rates {
        params.push(format!("const {s} {rates}[3]"));
    }
    for (field, _, m) in &spec.outputs {
        params.push(format!("{s} {field}[{}]", m.rows() * m.cols()));
    }
    params.join(", ")
}

/// The header comment of one function: what it computes, its arrays, its op counts.
fn doc(spec: &Spec, platform: bool, stats: &FunctionStats, fallible: bool) -> String {
    let mut d = format!("/* {}\n", spec.doc);
    let rates = if platform {
        "twist: the platform twist t_a = [w, v_Cx, v_Cy] (WPILib and ROS order: v_x, v_y, w)"
    } else {
        "rates: theta_dot_a, in the vehicle file's order"
    };
    d += " * psi: the steering angles, unit order";
    if spec.rates {
        let _ = write!(d, "; {rates}");
    }
    d += ".\n";
    for (field, what, m) in &spec.outputs {
        let what = if what.is_empty() {
            spec.doc.split(':').next().unwrap_or(field)
        } else {
            what.trim_end_matches('.')
        };
        let _ = writeln!(
            d,
            " * {field}: {what}, {} x {}, row-major (element (i, j) at [i * {} + j]).",
            m.rows(),
            m.cols(),
            m.cols()
        );
    }
    let _ = writeln!(d, " * Operations: {}.", stats.ops);
    if fallible {
        d += " * Returns WMR_SINGULAR, writing nothing, where J_b is singular or ill-conditioned\n * (the Rust function's Singular); 0 otherwise.\n */\n";
    } else {
        d += " * Always returns 0; the inputs must be finite.\n */\n";
    }
    d
}

/// One spec in one precision.
fn function(
    vehicle: &str,
    spec: &Spec,
    src: Source,
    units: usize,
    platform: bool,
    t: C,
    plans: &Plans,
) -> Result<(Function, FunctionStats), FunctionError> {
    let planned = plans.get(spec, src)?;
    let (plan, uses_rates) = (&planned.0, planned.1);
    let mut em = Emitter::new(src.graph, plan, t).reading(src.rates_name);
    let mut body = em.statements(SINGULAR_WHAT);
    for (field, _, m) in &spec.outputs {
        for i in 0..m.rows() {
            for j in 0..m.cols() {
                let e = em.expr(m.get(i, j));
                let _ = writeln!(body, "    {field}[{}] = {e};", i * m.cols() + j);
            }
        }
    }
    let mut unused = String::new();
    if !em.reads_psi {
        unused += "    (void)psi;\n";
    }
    if spec.rates && !uses_rates {
        let _ = writeln!(unused, "    (void){};", src.rates_name);
    }
    let stats = FunctionStats {
        name: spec.name.to_string(),
        ops: em.ops,
    };
    let signature = format!(
        "int {}({})",
        c_name(vehicle, platform, spec, t),
        parameters(spec, src.rates_name, units, t)
    );
    let declaration = format!(
        "{}{signature};\n",
        doc(spec, platform, &stats, !plan.guards.is_empty())
    );
    let definition = format!("{signature}\n{{\n{unused}{body}    return 0;\n}}\n");
    Ok((
        Function {
            declaration,
            definition,
        },
        stats,
    ))
}

/// Every function of a vehicle, double then float, joint coordinates then platform.
fn functions(
    v: &Vehicle,
    derived: &Derived,
    plans: &Plans,
) -> Result<(Vec<Function>, Vec<FunctionStats>), FunctionError> {
    let mut out = vec![];
    let mut stats = vec![];
    let p = &derived.p;
    for t in [C(Precision::F64), C(Precision::F32)] {
        if let Some((d, guard, terms)) = derived.joints() {
            let acceleration_terms = (
                crate::accelerations::spec(&terms.derivation),
                terms.source(),
            );
            for (spec, src) in joint_functions(d, guard, terms)
                .into_iter()
                .chain([acceleration_terms])
            {
                let (f, s) = function(&v.name, &spec, src, v.n(), false, t, plans)?;
                out.push(f);
                if t.0 == Precision::F64 {
                    stats.push(s);
                }
            }
            let (declaration, definition) = accelerations::joint_accelerations(v, t);
            out.push(Function {
                declaration,
                definition,
            });
        }
        for spec in platform_specs(p) {
            let platform = Source::platform(p);
            let (f, mut s) = function(&v.name, &spec, platform, v.n(), true, t, plans)?;
            out.push(f);
            if t.0 == Precision::F64 {
                s.name = format!("platform::{}", s.name);
                stats.push(s);
            }
        }
        let (declaration, definition) = accelerations::platform_accelerations(v, t);
        out.push(Function {
            declaration,
            definition,
        });
    }
    Ok((out, stats))
}

/// The C header and source of one vehicle.
pub fn module(
    v: &Vehicle,
    derived: &Derived,
    plans: &Plans,
    origin: &str,
) -> Result<CModule, FunctionError> {
    let (fns, functions) = functions(v, derived, plans)?;
    let name = &v.name;
    let upper = name.to_uppercase();
    let generated = crate::origin::line(origin);
    let mut header = format!(
        "{generated}\
         /* The `{name}` vehicle's closed-form model. C99; the implementation needs only\n \
         * <math.h> and allocates nothing.\n \
         *\n \
         * Every function takes the steering angles psi, in unit order:\n \
         *     {units}\n \
         * and, where it needs them, the rates: theta_dot_a (joint coordinates, the vehicle\n \
         * file's independent joints in order) or the platform twist t_a = [w, v_Cx, v_Cy]\n \
         * (functions named _platform_, docs/model.md §10). Outputs are caller-provided arrays,\n \
         * row-major, written only on success. Each function returns 0, or WMR_SINGULAR where\n \
         * J_b is singular or ill-conditioned. The _f32 functions compute in float\n \
         * (docs/model.md §14). Compile without -ffast-math; with -ffp-contract=off the\n \
         * results equal the Rust module's bit for bit. */\n\
         #ifndef WMR_{upper}_H\n#define WMR_{upper}_H\n\n\
         #ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n\
         /* The return code of a singular or ill-conditioned state. */\n\
         #ifndef WMR_SINGULAR\n#define WMR_SINGULAR 1\n#endif\n\n\
         /* The return code of a platform step whose I_P is not positive definite. */\n\
         #ifndef WMR_NOT_SPD\n#define WMR_NOT_SPD 2\n#endif\n\n\
         /* Number of wheel units n. */\n#define WMR_{upper}_UNITS {n}\n\n",
        units = v
            .units
            .iter()
            .map(|u| comment_string(&u.name))
            .collect::<Vec<_>>()
            .join(", "),
        n = v.n(),
    );
    for f in &fns {
        header += &f.declaration;
        header += "\n";
    }
    header += &format!("#ifdef __cplusplus\n}}\n#endif\n\n#endif /* WMR_{upper}_H */\n");
    let ratio = wmr_model::SINGULAR_RATIO;
    let ratio_f32 = wmr_model::SINGULAR_RATIO_F32;
    let mut source = format!(
        "{generated}\
         /* The `{name}` vehicle's closed-form model. */\n\
         #include \"{name}.h\"\n#include <math.h>\n\n\
         /* det^2 below this fraction of the squared row-norm product is singular. */\n\
         static const double SINGULAR_RATIO_SQ = {:?};\n\
         static const float SINGULAR_RATIO_SQ_F32 = {:?}f;\n\n{}",
        ratio * ratio,
        (ratio_f32 * ratio_f32) as f32,
        trig::SIN_COS
    );
    for f in &fns {
        source += "\n";
        source += &f.definition;
    }
    Ok(CModule {
        name: name.clone(),
        header,
        source,
        functions,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comment_strings_cannot_end_or_nest_a_comment() {
        assert_eq!(comment_string("front_left"), "front_left");
        assert_eq!(comment_string("rear left-2.b"), "rear left-2.b");
        assert_eq!(comment_string("a */ b"), r#""a *\/ b""#);
        assert_eq!(comment_string("a /* b"), r#""a /\* b""#);
        assert_eq!(comment_string("*/*/"), r#""*\/\*\/""#);
        assert_eq!(comment_string("x\n\"\\é??/"), r#""x\n\"\\\u{e9}??/""#);
        for s in ["*/", "/*", "**//", "/*/", "*\\/", "a\r\n*/"] {
            let c = comment_string(s);
            assert!(
                !c.contains("*/") && !c.contains("/*") && c.is_ascii(),
                "{s:?}: {c}"
            );
            assert!(!c.contains('\n') && !c.contains('\r'), "{s:?}: {c}");
        }
    }

    #[test]
    fn names_and_parameters_follow_the_rust_function() {
        let text = include_str!("../../../vehicles/paper.toml");
        let v = Vehicle::from_toml(text, "paper.toml".as_ref(), "paper").unwrap();
        let d = wmr_derive::mechanics::derive(&v).unwrap();
        let s = crate::spec::specs(&d);
        let spec = s.iter().find(|s| s.name == "inertia_and_c_rates").unwrap();
        let t = C(Precision::F64);
        assert_eq!(
            format!("int {}({})", c_name("paper", false, spec, t), parameters(spec, "rates", 4, t)),
            "int wmr_paper_inertia_and_c_rates(const double psi[4], const double rates[3], double inertia[9], double c_rates[3])"
        );
        let f = C(Precision::F32);
        assert_eq!(
            c_name("paper", true, spec, f),
            "wmr_paper_platform_inertia_and_c_rates_f32"
        );
    }
}
