//! C99 spelling of the emitted arithmetic, in double or float.

use crate::target::{Op, Precision, Printer};

/// C text in double or float; statements are indented one level, one per line.
#[derive(Debug, Clone, Copy)]
pub struct C(pub Precision);

impl C {
    /// The scalar type's name.
    pub fn scalar(&self) -> &'static str {
        match self.0 {
            Precision::F64 => "double",
            Precision::F32 => "float",
        }
    }

    /// The static sin_cos function of the .c file in this precision.
    pub fn sin_cos_name(&self) -> &'static str {
        match self.0 {
            Precision::F64 => "sin_cos",
            Precision::F32 => "sin_cos_f32",
        }
    }

    /// The static constant the pivot check compares with.
    pub fn ratio_name(&self) -> &'static str {
        match self.0 {
            Precision::F64 => "SINGULAR_RATIO_SQ",
            Precision::F32 => "SINGULAR_RATIO_SQ_F32",
        }
    }
}

impl Printer for C {
    type Code = String;
    type Stmts = String;

    fn literal(&self, x: f64) -> String {
        // `{:?}` gives the shortest digits that round back to the value, always with a `.`
        // or an exponent, so the `f` suffix is valid; the f32 value is rounded once.
        match self.0 {
            Precision::F64 => format!("{x:?}"),
            Precision::F32 => format!("{:?}f", x as f32),
        }
    }

    fn name(&self, name: &str) -> String {
        name.to_string()
    }

    fn input(&self, array: &str, k: usize) -> String {
        format!("{array}[{k}]")
    }

    fn neg(&self, x: String) -> String {
        // `--` would be a decrement.
        if x.starts_with('-') {
            format!("-({x})")
        } else {
            format!("-{x}")
        }
    }

    fn paren(&self, x: String) -> String {
        format!("({x})")
    }

    fn binary(&self, a: String, op: Op, b: String) -> String {
        let op = match op {
            Op::Add => "+",
            Op::Sub => "-",
            Op::Mul => "*",
            Op::Div => "/",
        };
        format!("{a} {op} {b}")
    }

    fn sin_cos(&self, angles: &[usize]) -> String {
        let mut out = String::new();
        for &k in angles {
            let (t, f) = (self.scalar(), self.sin_cos_name());
            let n = k + 1;
            out += &format!("    {t} s{n}, c{n};\n    {f}(psi[{k}], &s{n}, &c{n});\n");
        }
        out
    }

    fn let_(&self, name: &str, value: String) -> String {
        format!("    const {} {name} = {value};\n", self.scalar())
    }

    fn guard(&self, p: String, s: String, what: &str) -> String {
        // NaN compares false, so a NaN pivot is reported too; nothing is written yet.
        format!(
            "    /* {what}: singular or ill-conditioned unless the pivot is large enough. */\n    if (!({p} * {p} > {} * {s})) {{\n        return WMR_SINGULAR;\n    }}\n",
            self.ratio_name()
        )
    }

    fn then(&self, a: &mut String, b: String) {
        a.push_str(&b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::Emitter;
    use crate::plan::{Guard, Plan};
    use wmr_derive::expr::Graph;

    /// The C statements and root expressions of a small graph over psi_1 and rate_0.
    fn emit(t: C, build: impl Fn(&mut Graph) -> (Vec<wmr_derive::expr::Id>, Vec<Guard>)) -> String {
        let mut g = Graph::new();
        let (roots, guards) = build(&mut g);
        let plan = Plan::new(&g, &roots, &guards).unwrap();
        let mut em = Emitter::new(&g, &plan, t);
        let mut out = em.statements("the pivot");
        for r in roots {
            out += &format!("    out = {};\n", em.expr(r));
        }
        out
    }

    #[test]
    fn statements_are_c_with_the_precision_s_literals() {
        let build = |g: &mut Graph| {
            let psi = g.symbol("psi_1");
            let rate = g.symbol("rate_0");
            let (s, c) = (g.sin(psi), g.cos(psi));
            let third = g.constant(1.0 / 3.0);
            let p = g.product(&[third, s, rate]);
            (vec![g.add(p, c)], vec![])
        };
        assert_eq!(
            emit(C(Precision::F64), build),
            "    double s1, c1;\n    sin_cos(psi[0], &s1, &c1);\n    out = c1 + 0.3333333333333333 * rates[0] * s1;\n"
        );
        // The constant rounded once to float, with the shortest digits that give it back.
        assert_eq!(
            emit(C(Precision::F32), build),
            "    float s1, c1;\n    sin_cos_f32(psi[0], &s1, &c1);\n    out = c1 + 0.33333334f * rates[0] * s1;\n"
        );
    }

    #[test]
    fn a_guard_returns_the_code_and_a_negation_never_prints_a_decrement() {
        let p = C(Precision::F64);
        assert_eq!(p.neg(p.literal(2.0)), "-2.0");
        assert_eq!(p.neg(p.neg(p.literal(2.0))), "-(-2.0)");
        let code = emit(p, |g| {
            let psi = g.symbol("psi_1");
            let rate = g.symbol("rate_0");
            let pivot = g.sub(psi, rate);
            let scale_sq = g.mul(psi, psi);
            let recip = g.recip(pivot);
            let guard = Guard {
                recip,
                pivot,
                scale_sq,
            };
            (vec![g.mul(rate, recip)], vec![guard])
        });
        assert!(
            code.contains(
                "if (!(t1 * t1 > SINGULAR_RATIO_SQ * t2)) {\n        return WMR_SINGULAR;"
            ),
            "{code}"
        );
        assert!(code.contains("const double t3 = 1.0 / t1;"), "{code}");
    }
}
