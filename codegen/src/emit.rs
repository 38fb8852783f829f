//! Emission of one function body: `let`s in id order, expressions as tokens.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use wmr_derive::expr::{Graph, Id, Node};

use crate::ops::Ops;
use crate::plan::Plan;

/// Ratio |det| / prod |rows| below which the generated code reports `Singular`.
pub const SINGULAR_RATIO: f64 = 1e-12;

/// Emits expressions of one function under its plan.
pub struct Emitter<'a> {
    g: &'a Graph,
    plan: &'a Plan,
    names: Vec<Option<proc_macro2::Ident>>,
    /// Operations counted so far.
    pub ops: Ops,
    next: usize,
}

/// Sign and magnitude of a term inside a sum.
enum Term {
    Plus(TokenStream),
    Minus(TokenStream),
}

impl<'a> Emitter<'a> {
    /// An emitter for a planned function.
    pub fn new(g: &'a Graph, plan: &'a Plan) -> Self {
        Emitter {
            g,
            plan,
            names: vec![None; g.len()],
            ops: Ops::default(),
            next: 0,
        }
    }

    /// The statements of the body: sin_cos of every angle used, then every let and check.
    pub fn statements(&mut self, singular_what: &str) -> TokenStream {
        let g = self.g;
        let mut out = TokenStream::new();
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
        for s in angles {
            let k = s + 1;
            let (sn, cs) = (format_ident!("s{}", k), format_ident!("c{}", k));
            let idx = Literal::usize_unsuffixed(s);
            out.extend(quote! { let (#sn, #cs) = psi[#idx].sin_cos(); });
            self.ops.sin_cos += 1;
        }
        let lets: Vec<Id> = self.plan.lets.iter().copied().collect();
        for id in lets {
            if let Some(gd) = self.plan.guards.iter().find(|gd| gd.recip == id).copied() {
                let p = self.expr(gd.pivot);
                let s = self.expr(gd.scale_sq);
                self.ops.mul += 2;
                // NaN compares false, so a NaN pivot is reported too.
                out.extend(quote! {
                    let well_conditioned = #p * #p > SINGULAR_RATIO_SQ * #s;
                    if !well_conditioned {
                        return Err(Singular { what: #singular_what, pivot: #p, scale: #s.sqrt() });
                    }
                });
            }
            let value = match g.node(id) {
                Node::Symbol(s) => {
                    let def = g.definition(*s).expect("only bound symbols are lets");
                    self.expr(def)
                }
                _ => self.inline(id),
            };
            let name = match g.node(id) {
                Node::Symbol(s) => format_ident!("{}", g.symbol_name(*s)),
                _ => {
                    self.next += 1;
                    format_ident!("t{}", self.next)
                }
            };
            out.extend(quote! { let #name = #value; });
            self.names[id.index()] = Some(name);
        }
        out
    }

    /// Tokens for a node where it is used: its let's name, or the node inlined.
    pub fn expr(&mut self, id: Id) -> TokenStream {
        if let Some(name) = &self.names[id.index()] {
            return quote! { #name };
        }
        self.inline(id)
    }

    fn inline(&mut self, id: Id) -> TokenStream {
        let g = self.g;
        match g.node(id).clone() {
            Node::Const(bits) => {
                let x = f64::from_bits(bits);
                let lit = Literal::f64_unsuffixed(x.abs());
                if x < 0.0 {
                    quote! { -#lit }
                } else {
                    quote! { #lit }
                }
            }
            Node::Symbol(s) => {
                let name = g.symbol_name(s);
                if let Some(k) = name.strip_prefix("psi_") {
                    let k = Literal::usize_unsuffixed(k.parse::<usize>().expect("psi index") - 1);
                    quote! { psi[#k] }
                } else if let Some(k) = name.strip_prefix("rate_") {
                    let k = Literal::usize_unsuffixed(k.parse::<usize>().expect("rate index"));
                    quote! { rates[#k] }
                } else {
                    let n = format_ident!("{}", name);
                    quote! { #n }
                }
            }
            Node::Sin(s) => {
                let n = format_ident!("s{}", s.index() + 1);
                quote! { #n }
            }
            Node::Cos(s) => {
                let n = format_ident!("c{}", s.index() + 1);
                quote! { #n }
            }
            Node::Recip(x) => {
                let d = self.factor(x);
                self.ops.div += 1;
                quote! { 1.0 / #d }
            }
            Node::Product(fs) => match self.signed_product(&fs) {
                Term::Plus(t) => t,
                Term::Minus(t) => {
                    self.ops.add += 1;
                    let atomic = fs.iter().filter(|f| self.g.as_const(**f).is_none()).count() == 1;
                    if atomic {
                        quote! { -#t }
                    } else {
                        quote! { -(#t) }
                    }
                }
            },
            Node::Sum(ts) => {
                let mut plus = vec![];
                let mut minus = vec![];
                for t in ts.iter() {
                    match self.term(*t) {
                        Term::Plus(x) => plus.push(x),
                        Term::Minus(x) => minus.push(x),
                    }
                }
                self.ops.add += ts.len() - 1;
                let mut it = plus.into_iter();
                let mut acc = match it.next() {
                    Some(first) => first,
                    None => {
                        self.ops.add += 1;
                        let first = minus.remove(0);
                        quote! { -#first }
                    }
                };
                for x in it {
                    acc = quote! { #acc + #x };
                }
                for x in minus {
                    acc = quote! { #acc - #x };
                }
                acc
            }
        }
    }

    /// A node as an operand of `*` or `/`: parenthesised unless atomic.
    fn factor(&mut self, id: Id) -> TokenStream {
        let t = self.expr(id);
        if self.names[id.index()].is_some() {
            return t;
        }
        match self.g.node(id) {
            Node::Sum(_) | Node::Product(_) | Node::Recip(_) => quote! { (#t) },
            _ => t,
        }
    }

    fn term(&mut self, id: Id) -> Term {
        if self.names[id.index()].is_some() {
            return Term::Plus(self.expr(id));
        }
        match self.g.node(id).clone() {
            Node::Product(fs) => self.signed_product(&fs),
            Node::Const(bits) if f64::from_bits(bits) < 0.0 => {
                let lit = Literal::f64_unsuffixed(-f64::from_bits(bits));
                Term::Minus(quote! { #lit })
            }
            _ => Term::Plus(self.expr(id)),
        }
    }

    /// A product's magnitude and sign; a single-use reciprocal factor becomes a division.
    fn signed_product(&mut self, fs: &[Id]) -> Term {
        let g = self.g;
        let mut negative = false;
        let mut num: Vec<TokenStream> = vec![];
        let mut den: Vec<TokenStream> = vec![];
        for &f in fs {
            if self.names[f.index()].is_none() {
                match g.node(f).clone() {
                    Node::Const(bits) => {
                        let c = f64::from_bits(bits);
                        negative ^= c < 0.0;
                        if c.abs() != 1.0 {
                            let lit = Literal::f64_unsuffixed(c.abs());
                            num.push(quote! { #lit });
                        }
                        continue;
                    }
                    Node::Recip(x) => {
                        den.push(self.factor(x));
                        continue;
                    }
                    _ => {}
                }
            }
            num.push(self.factor(f));
        }
        if num.is_empty() {
            num.push(quote! { 1.0 });
        }
        self.ops.mul += num.len() - 1;
        self.ops.div += den.len();
        let mut acc = num.remove(0);
        for x in num {
            acc = quote! { #acc * #x };
        }
        for x in den {
            acc = quote! { #acc / #x };
        }
        if negative {
            Term::Minus(acc)
        } else {
            Term::Plus(acc)
        }
    }
}
