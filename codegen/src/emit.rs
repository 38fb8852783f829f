//! Emission of one function body: `let`s in id order (a product at its negated twin's place),
//! expressions through a printer.
//!
//! One walk of the plan serves every target (target.rs): the printer spells the
//! syntax, the emitter decides what is a let, how signs and constants fold and
//! counts the operations, so every target has the same arithmetic and op counts.

use wmr_derive::expr::{Graph, Id, Node};

use crate::ops::Ops;
use crate::plan::Plan;
use crate::target::{Op, Printer};

/// The operations a plan emits for these roots (whichever target: they share the arithmetic).
pub fn count(g: &Graph, plan: &Plan, roots: &[Id]) -> Ops {
    let mut em = Emitter::new(g, plan, crate::target::Counting);
    em.statements("");
    for &r in roots {
        em.expr(r);
    }
    em.ops
}

/// Emits expressions of one function under its plan.
pub struct Emitter<'a, P: Printer> {
    g: &'a Graph,
    plan: &'a Plan,
    p: P,
    /// The name of each node that is a let, by node index.
    names: Vec<Option<String>>,
    /// Lets that hold the magnitude of a negative product.
    negated: Vec<bool>,
    /// Operations counted so far.
    pub ops: Ops,
    /// Whether an emitted expression reads `psi`.
    pub reads_psi: bool,
    /// The name of the rates' input array: `rates` (theta_dot_a) or `twist` (t_a).
    rates: &'static str,
    next: usize,
}

/// Sign and magnitude of a term inside a sum.
enum Term<C> {
    Plus(C),
    Minus(C),
}

impl<'a, P: Printer> Emitter<'a, P> {
    /// An emitter for a planned function, printing through `p`.
    pub fn new(g: &'a Graph, plan: &'a Plan, p: P) -> Self {
        Emitter {
            g,
            plan,
            p,
            names: vec![None; g.len()],
            negated: vec![false; g.len()],
            ops: Ops::default(),
            reads_psi: false,
            rates: "rates",
            next: 0,
        }
    }

    /// The same, reading the rates from the input array `rates` (`rates` or `twist`).
    pub fn reading(mut self, rates: &'static str) -> Self {
        self.rates = rates;
        self
    }

    /// The statements of the body: sin_cos of every angle used, then every let and check.
    pub fn statements(&mut self, singular_what: &str) -> P::Stmts {
        let g = self.g;
        // One sin_cos per angle whose sine or cosine is used.
        let mut angles: Vec<usize> = Vec::new();
        for (i, &u) in self.plan.uses.iter().enumerate() {
            if u == 0 {
                continue;
            }
            if let Node::Sin(s) | Node::Cos(s) = g.node(g.id_at(i)) {
                angles.push(s.index());
            }
        }
        angles.sort_unstable();
        angles.dedup();
        self.ops.sin_cos += angles.len();
        self.reads_psi |= !angles.is_empty();
        let mut out = self.p.sin_cos(&angles);
        for id in self.plan.let_order() {
            if let Some(gd) = self.plan.guards.iter().find(|gd| gd.recip == id).copied() {
                let p = self.expr(gd.pivot);
                let s = self.expr(gd.scale_sq);
                self.ops.mul += 2;
                let check = self.p.guard(p, s, singular_what);
                self.p.then(&mut out, check);
            }
            let value = match g.node(id) {
                Node::Symbol(s) => {
                    let def = g.definition(*s).expect("only bound symbols are lets");
                    self.expr(def)
                }
                // A negative product is stored by its magnitude; users subtract it.
                Node::Product(fs)
                    if !self.plan.twins.contains_key(&id)
                        && !self.plan.roots.contains(&id)
                        && !self.folds_into_sum(fs) =>
                {
                    match self.signed_product(fs, 1.0) {
                        Term::Plus(t) => t,
                        Term::Minus(t) => {
                            self.negated[id.index()] = true;
                            t
                        }
                    }
                }
                _ => self.inline(id),
            };
            let name = match g.node(id) {
                // A printer that prints nothing needs no names.
                _ if !P::NAMES => String::new(),
                Node::Symbol(s) => g.symbol_name(*s).to_string(),
                _ => {
                    self.next += 1;
                    format!("t{}", self.next)
                }
            };
            let stmt = self.p.let_(&name, value);
            self.p.then(&mut out, stmt);
            self.names[id.index()] = Some(name);
        }
        out
    }

    /// The name of a node that is a let.
    fn name_of(&self, id: Id) -> Option<&String> {
        self.names[id.index()].as_ref()
    }

    /// Whether a node is a let.
    fn is_let(&self, id: Id) -> bool {
        self.names[id.index()].is_some()
    }

    /// Code for a node where it is used: its let's name, or the node inlined.
    pub fn expr(&mut self, id: Id) -> P::Code {
        if let Some(name) = self.name_of(id) {
            let n = self.p.name(name);
            if self.negated[id.index()] {
                self.ops.add += 1;
                return self.p.paren(self.p.neg(n));
            }
            return n;
        }
        self.inline(id)
    }

    fn inline(&mut self, id: Id) -> P::Code {
        let g = self.g;
        if let Some(&twin) = self.plan.twins.get(&id) {
            let t = self.factor(twin);
            self.ops.add += 1;
            return self.p.neg(t);
        }
        match g.node(id) {
            Node::Const(bits) => {
                let x = f64::from_bits(*bits);
                let lit = self.p.literal(x.abs());
                if x < 0.0 {
                    self.p.neg(lit)
                } else {
                    lit
                }
            }
            Node::Symbol(s) => {
                let name = g.symbol_name(*s);
                // Inputs are array elements: psi_k (1-based) and rate_k (0-based).
                let input = g.definition(*s).is_none();
                let index = |prefix: &str| {
                    name.strip_prefix(prefix)
                        .and_then(|k| k.parse::<usize>().ok())
                };
                match (input, index("psi_"), index("rate_")) {
                    (true, Some(k), _) if k >= 1 => {
                        self.reads_psi = true;
                        self.p.input("psi", k - 1)
                    }
                    (true, _, Some(k)) => self.p.input(self.rates, k),
                    _ => self.p.name(name),
                }
            }
            Node::Sin(s) => self.p.name(&format!("s{}", s.index() + 1)),
            Node::Cos(s) => self.p.name(&format!("c{}", s.index() + 1)),
            Node::Recip(x) => {
                let d = self.factor(*x);
                self.ops.div += 1;
                self.p.binary(self.p.literal(1.0), Op::Div, d)
            }
            Node::Product(fs) if self.folds_into_sum(fs) => {
                let k = g.as_const(fs[0]).unwrap_or(1.0);
                let Node::Sum(ts) = g.node(fs[1]) else {
                    unreachable!()
                };
                self.sum(ts, k)
            }
            Node::Product(fs) => match self.signed_product(fs, 1.0) {
                Term::Plus(t) => t,
                Term::Minus(t) => {
                    self.ops.add += 1;
                    let atomic = fs.iter().filter(|f| self.g.as_const(**f).is_none()).count() == 1;
                    if atomic {
                        self.p.neg(t)
                    } else {
                        self.p.neg(self.p.paren(t))
                    }
                }
            },
            Node::Sum(ts) => self.sum(ts, 1.0),
        }
    }

    /// `k * (t_1 + ... + t_m)` with k folded into the terms' coefficients; terms that share
    /// a coefficient magnitude other than 1 are factored: `c a + c b - c d` is `c (a + b - d)`,
    /// one multiplication instead of three.
    fn sum(&mut self, ts: &[Id], k: f64) -> P::Code {
        if let Some((x, reduced)) = self.common_factor(ts) {
            // x a + x b - x c is x (a + b - c): one multiplication instead of three.
            let parts: Vec<Part<P::Code>> =
                reduced.iter().map(|fs| self.product_part(fs, k)).collect();
            let inner = self.grouped(parts);
            let inner = self.p.paren(inner);
            let x = self.factor(x);
            self.ops.mul += 1;
            return self.p.binary(x, Op::Mul, inner);
        }
        let parts: Vec<Part<P::Code>> = ts.iter().map(|t| self.part(*t, k)).collect();
        self.grouped(parts)
    }

    /// A non-constant factor that every term of a sum has, each term a product inlined here
    /// (not a let, a twin or a scaled shared product), and the terms without it.
    fn common_factor(&self, ts: &[Id]) -> Option<(Id, Vec<Vec<Id>>)> {
        let factors = |t: &Id| -> Option<&[Id]> {
            let shared = self.is_let(*t)
                || self.plan.twins.contains_key(t)
                || self.plan.scaled.contains_key(t);
            match self.g.node(*t) {
                Node::Product(fs) if !shared => Some(fs),
                _ => None,
            }
        };
        let products: Vec<&[Id]> = ts.iter().map(factors).collect::<Option<_>>()?;
        let (first, others) = products.split_first()?;
        let x = first
            .iter()
            .copied()
            .find(|f| self.g.as_const(*f).is_none() && others.iter().all(|fs| fs.contains(f)))?;
        let without = |fs: &[Id]| {
            let mut fs = fs.to_vec();
            let at = fs.iter().position(|f| *f == x).expect("every term has x");
            fs.remove(at);
            fs
        };
        Some((x, products.iter().map(|fs| without(fs)).collect()))
    }

    /// Parts summed, those that share a coefficient magnitude factored (see [`Self::sum`]).
    fn grouped(&mut self, parts: Vec<Part<P::Code>>) -> P::Code {
        self.ops.add += parts.len() - 1;
        // Group by magnitude (bitwise), in the order of each group's first term.
        let keys: Vec<u64> = parts
            .iter()
            .enumerate()
            .map(|(i, part)| match part.rest {
                Some(_) if part.magnitude != 1.0 => part.magnitude.to_bits(),
                // Constants and unit coefficients stand alone.
                _ => u64::MAX - i as u64,
            })
            .collect();
        let mut terms = Vec::with_capacity(parts.len());
        let mut members = Vec::with_capacity(parts.len());
        for (i, key) in keys.iter().enumerate() {
            if keys[..i].contains(key) {
                continue;
            }
            members.clear();
            members.extend((i..keys.len()).filter(|&j| keys[j] == *key));
            let term = if members.len() == 1 {
                self.whole(&parts[i])
            } else {
                self.factored(&parts, &members)
            };
            terms.push(term);
        }
        self.join(terms)
    }

    /// `c (r_1 + ... - r_m)` for parts that share the magnitude c; the sign comes out
    /// when every part is negative.
    fn factored(&mut self, parts: &[Part<P::Code>], members: &[usize]) -> Term<P::Code> {
        let all_negative = members.iter().all(|&i| parts[i].negative);
        let inner: Vec<Term<P::Code>> = members
            .iter()
            .map(|&i| {
                let rest = parts[i].rest.clone().expect("only coefficients group");
                if parts[i].negative != all_negative {
                    Term::Minus(rest)
                } else {
                    Term::Plus(rest)
                }
            })
            .collect();
        let joined = self.join(inner);
        let inner = self.p.paren(joined);
        self.ops.mul += 1;
        let t = self
            .p
            .binary(self.p.literal(parts[members[0]].magnitude), Op::Mul, inner);
        if all_negative {
            Term::Minus(t)
        } else {
            Term::Plus(t)
        }
    }

    /// A part printed whole: `c * r`, `r` or the literal.
    fn whole(&mut self, part: &Part<P::Code>) -> Term<P::Code> {
        let t = match part.rest.clone() {
            None => self.p.literal(part.magnitude),
            Some(r) if part.magnitude == 1.0 => r,
            Some(r) => {
                self.ops.mul += 1;
                self.p.binary(self.p.literal(part.magnitude), Op::Mul, r)
            }
        };
        if part.negative {
            Term::Minus(t)
        } else {
            Term::Plus(t)
        }
    }

    /// Signed terms joined as `(sum of the positive ones) - (sum of the negative ones)`, each
    /// sum a balanced tree, so that its depth grows with the logarithm of its length (the adds
    /// are counted by the caller, except a leading negation).
    fn join(&mut self, terms: Vec<Term<P::Code>>) -> P::Code {
        let mut plus = vec![];
        let mut minus = vec![];
        for t in terms {
            match t {
                Term::Plus(x) => plus.push(x),
                Term::Minus(x) => minus.push(x),
            }
        }
        let negative = (!minus.is_empty()).then(|| self.balanced(minus));
        match (plus.is_empty(), negative) {
            (false, None) => self.balanced(plus).0,
            (false, Some((m, single))) => {
                let (p, _) = self.balanced(plus);
                let m = if single { m } else { self.p.paren(m) };
                self.p.binary(p, Op::Sub, m)
            }
            (true, Some((m, single))) => {
                self.ops.add += 1;
                self.p.neg(if single { m } else { self.p.paren(m) })
            }
            (true, None) => unreachable!("a sum has a term"),
        }
    }

    /// `x_1 + ... + x_m` as a balanced tree, the halves' order kept; whether it is one term.
    fn balanced(&mut self, mut xs: Vec<P::Code>) -> (P::Code, bool) {
        if xs.len() == 1 {
            return (xs.pop().expect("one term"), true);
        }
        let right = xs.split_off(xs.len() / 2);
        let (l, _) = self.balanced(xs);
        let (r, single) = self.balanced(right);
        let r = if single { r } else { self.p.paren(r) };
        (self.p.binary(l, Op::Add, r), false)
    }

    /// True when every term of a sum carries a constant, so a factor folds in for free.
    fn weighted(&self, ts: &[Id]) -> bool {
        ts.iter().all(|&t| {
            !self.is_let(t)
                && !self.plan.twins.contains_key(&t)
                && match self.g.node(t) {
                    Node::Const(_) => true,
                    Node::Product(fs) => self.g.as_const(fs[0]).is_some(),
                    _ => false,
                }
        })
    }

    /// `k * (sum)` where the sum is inlined here and every term has a coefficient.
    fn folds_into_sum(&self, fs: &[Id]) -> bool {
        fs.len() == 2
            && self.g.as_const(fs[0]).is_some()
            && !self.is_let(fs[1])
            && matches!(self.g.node(fs[1]), Node::Sum(ts) if self.weighted(ts))
    }

    /// A node as an operand of `*` or `/`: parenthesised unless atomic.
    fn factor(&mut self, id: Id) -> P::Code {
        let t = self.expr(id);
        if self.is_let(id) {
            return t;
        }
        match self.g.node(id) {
            Node::Sum(_) | Node::Product(_) | Node::Recip(_) => self.p.paren(t),
            _ => t,
        }
    }

    /// A term of a sum, times k: its coefficient's magnitude, its sign and the rest.
    fn part(&mut self, id: Id, k: f64) -> Part<P::Code> {
        if let Some(name) = self.names[id.index()].as_deref() {
            let negative = self.negated[id.index()];
            let n = self.p.name(name);
            return Part::scaled(n, k, negative);
        }
        if let Some(&twin) = self.plan.twins.get(&id) {
            if let (None, Node::Product(fs)) = (self.name_of(twin), self.g.node(twin)) {
                let mut part = self.product_part(fs, k);
                part.negative ^= true;
                return part;
            }
            let t = self.factor(twin);
            return Part::scaled(t, k, true);
        }
        match self.g.node(id) {
            Node::Product(fs) => self.product_part(fs, k),
            Node::Const(bits) => {
                let c = f64::from_bits(*bits) * k;
                Part {
                    magnitude: c.abs(),
                    negative: c < 0.0,
                    rest: None,
                }
            }
            _ => {
                let t = self.expr(id);
                Part::scaled(t, k, false)
            }
        }
    }

    /// A product's magnitude and sign; a single-use reciprocal factor becomes a division.
    fn signed_product(&mut self, fs: &[Id], k: f64) -> Term<P::Code> {
        let part = self.product_part(fs, k);
        self.whole(&part)
    }

    /// A product times k as a part: the constant apart from the other factors.
    fn product_part(&mut self, fs: &[Id], k: f64) -> Part<P::Code> {
        let g = self.g;
        // k x y with x y a shared let: one multiplication (only such products are scaled).
        let maybe_scaled =
            fs.len() >= 3 && g.as_const(fs[0]).is_some() && !self.plan.scaled.is_empty();
        if let Some(base) = maybe_scaled
            .then(|| g.find(&Node::Product(fs.into())))
            .flatten()
            .and_then(|id| self.plan.scaled.get(&id))
        {
            if self.is_let(*base) {
                let c = g.as_const(fs[0]).unwrap_or(1.0) * k;
                let b = self.expr(*base);
                return Part::scaled(b, c, false);
            }
        }
        let mut negative = k < 0.0;
        let mut magnitude = k.abs();
        let mut num: Vec<P::Code> = vec![];
        let mut den: Vec<P::Code> = vec![];
        for &f in fs {
            if !self.is_let(f) {
                match g.node(f) {
                    Node::Const(bits) => {
                        let c = f64::from_bits(*bits) * k.abs();
                        negative ^= c < 0.0;
                        magnitude = c.abs();
                        continue;
                    }
                    Node::Recip(x) => {
                        den.push(self.factor(*x));
                        continue;
                    }
                    _ => {}
                }
            }
            num.push(self.factor(f));
        }
        // c / x keeps its constant as the dividend: it does not factor.
        let keeps_constant = num.is_empty();
        if keeps_constant {
            num.push(self.p.literal(magnitude));
            magnitude = 1.0;
        }
        self.ops.mul += num.len() - 1;
        self.ops.div += den.len();
        let mut acc = num.remove(0);
        for x in num {
            acc = self.p.binary(acc, Op::Mul, x);
        }
        for x in den {
            acc = self.p.binary(acc, Op::Div, x);
        }
        Part {
            magnitude,
            negative,
            rest: Some(acc),
        }
    }
}

/// A term of a sum taken apart: `magnitude * rest` with a sign; a constant has no rest.
struct Part<C> {
    magnitude: f64,
    negative: bool,
    rest: Option<C>,
}

impl<C> Part<C> {
    /// `k t`, negated if `negative`.
    fn scaled(t: C, k: f64, negative: bool) -> Self {
        Part {
            magnitude: k.abs(),
            negative: negative ^ (k < 0.0),
            rest: Some(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Guard;
    use crate::target::{Precision, Rust};
    use quote::quote;

    /// The emitted statements, then each root's expression, and the ops counted.
    fn emit(g: &Graph, roots: &[Id], guards: &[Guard]) -> (String, Ops) {
        let plan = Plan::new(g, roots, guards).unwrap();
        let mut em = Emitter::new(g, &plan, Rust(Precision::F64));
        let mut out = em.statements("the pivot");
        for &r in roots {
            let e = em.expr(r);
            out.extend(quote! { out(#e); });
        }
        (out.to_string(), em.ops)
    }

    /// A graph over the inputs psi_1 and rate_0.
    fn graph() -> (Graph, Id, Id) {
        let mut g = Graph::new();
        let psi = g.symbol("psi_1");
        let rate = g.symbol("rate_0");
        (g, psi, rate)
    }

    fn ops(add: usize, mul: usize, div: usize, sin_cos: usize) -> Ops {
        Ops {
            add,
            mul,
            div,
            sqrt: 0,
            sin_cos,
        }
    }

    #[test]
    fn a_shared_product_is_one_let_and_inputs_are_array_elements() {
        let (mut g, psi, rate) = graph();
        let p = g.mul(psi, rate);
        let (a, b) = (g.add(p, psi), g.add(p, rate));
        let (code, counted) = emit(&g, &[a, b], &[]);
        assert_eq!(
            code,
            "let t1 = psi [0] * rates [0] ; out (psi [0] + t1) ; out (rates [0] + t1) ;"
        );
        assert_eq!(counted, ops(2, 1, 0, 0));
    }

    #[test]
    fn one_sin_cos_per_angle_and_signs_become_subtractions() {
        let (mut g, psi, _) = graph();
        let (s, c) = (g.sin(psi), g.cos(psi));
        let (k, two) = (g.constant(-3.0), g.constant(2.0));
        let p = g.product(&[k, s, c]);
        let root = g.add(p, two);
        let (code, counted) = emit(&g, &[root], &[]);
        assert_eq!(
            code,
            "let (s1 , c1) = sin_cos (psi [0]) ; out (2.0 - 3.0 * s1 * c1) ;"
        );
        assert_eq!(counted, ops(1, 2, 0, 1));
    }

    #[test]
    fn several_angles_share_one_lane_wise_call() {
        let (mut g, psi, _) = graph();
        let other = g.symbol("psi_2");
        let (s, c) = (g.sin(psi), g.cos(other));
        let root = g.mul(s, c);
        let (code, counted) = emit(&g, &[root], &[]);
        assert_eq!(
            code,
            "let ([s1 , s3] , [c1 , c3]) = :: wmr_model :: __private :: sin_cos_array ([psi [0] , psi [2]]) ; \
             out (s1 * c3) ;"
        );
        assert_eq!(counted, ops(0, 1, 0, 2));
    }

    #[test]
    fn a_guarded_division_is_checked_before_it_is_made() {
        let (mut g, psi, rate) = graph();
        let pivot = g.sub(psi, rate);
        let scale_sq = g.mul(psi, psi);
        let recip = g.recip(pivot);
        let root = g.mul(rate, recip);
        let guard = Guard {
            recip,
            pivot,
            scale_sq,
        };
        let (code, counted) = emit(&g, &[root], &[guard]);
        assert_eq!(
            code,
            "let t1 = psi [0] - rates [0] ; let t2 = psi [0] * psi [0] ; \
             let well_conditioned = t1 * t1 > SINGULAR_RATIO_SQ * t2 ; \
             if ! well_conditioned { return Err (Singular { what : \"the pivot\" , pivot : t1 , scale : :: wmr_model :: __private :: sqrt (t2) }) ; } \
             let t3 = 1.0 / t1 ; out (rates [0] * t3) ;"
        );
        // The two products of the check count; the error path's sqrt does not.
        assert_eq!(counted, ops(1, 4, 1, 0));
    }

    #[test]
    fn terms_that_share_a_coefficient_share_its_multiplication() {
        let (mut g, psi, rate) = graph();
        let other = g.symbol("psi_2");
        let (k, m, two) = (g.constant(0.4), g.constant(-0.4), g.constant(2.0));
        let (a, b, c) = (g.mul(k, psi), g.mul(k, rate), g.mul(m, other));
        let d = g.mul(two, psi);
        let e = g.mul(psi, rate);
        let root = g.sum(&[a, b, c, d, e]);
        let (code, counted) = emit(&g, &[root], &[]);
        // 0.4 psi_1 + 2 psi_1 collect into 2.4 psi_1 first; 0.4 rate, -0.4 psi_2 group.
        assert_eq!(
            code,
            "out (0.4 * (rates [0] - psi [1]) + (psi [0] * rates [0] + 2.4 * psi [0])) ;"
        );
        assert_eq!(counted, ops(3, 3, 0, 0));
        // Negative members only: the sign comes out of the group.
        let (mut g, psi, rate) = graph();
        let m = g.constant(-3.0);
        let (a, b) = (g.mul(m, psi), g.mul(m, rate));
        let root = g.add(a, b);
        let (code, counted) = emit(&g, &[root], &[]);
        assert_eq!(code, "out (- 3.0 * (psi [0] + rates [0])) ;");
        assert_eq!(counted, ops(2, 1, 0, 0));
    }

    #[test]
    fn a_factor_of_every_term_comes_out_of_the_sum() {
        let (mut g, psi, rate) = graph();
        let other = g.symbol("psi_2");
        let (three, minus) = (g.constant(3.0), g.constant(-0.5));
        let a = g.mul(psi, rate);
        let b = g.product(&[three, psi, other]);
        let c = g.product(&[minus, psi, psi]);
        let root = g.sum(&[a, b, c]);
        let (code, counted) = emit(&g, &[root], &[]);
        assert_eq!(
            code,
            "out (psi [0] * (rates [0] + 3.0 * psi [1] - 0.5 * psi [0])) ;"
        );
        assert_eq!(counted, ops(2, 3, 0, 0));
        // A term that is a let of its own stays whole: its product is computed once anyway.
        let twice = g.add(a, rate);
        let (code, counted) = emit(&g, &[root, twice], &[]);
        assert_eq!(
            code,
            "let t1 = psi [0] * rates [0] ; \
             out (t1 + 3.0 * psi [0] * psi [1] - 0.5 * psi [0] * psi [0]) ; out (rates [0] + t1) ;"
        );
        assert_eq!(counted, ops(3, 5, 0, 0));
    }

    #[test]
    fn a_bound_symbol_is_a_let_of_its_own_name() {
        let (mut g, psi, rate) = graph();
        let p = g.mul(psi, rate);
        let k = g.bind("k", p);
        let root = g.mul(k, k);
        let (code, counted) = emit(&g, &[root], &[]);
        assert_eq!(code, "let k = psi [0] * rates [0] ; out (k * k) ;");
        assert_eq!(counted, ops(0, 2, 0, 0));
    }
}
