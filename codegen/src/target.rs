//! What the emitter prints into: Rust tokens in f64 or f32, Rust tokens over `f64x2` lanes,
//! or C text in double or float.
//!
//! The emitter walks a function's plan once (emit.rs) and asks a [`Printer`] for each
//! piece of syntax; a printer knows only its language's spelling of literals, names,
//! operators and the three statements (the sin_cos prologue, a let, a pivot check).

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// The floating-point type a function computes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// f64 / double.
    F64,
    /// f32 / float: every constant rounded once from its f64 value.
    F32,
}

/// A binary operator of the emitted arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

/// The spelling of emitted arithmetic in one target language and precision.
pub trait Printer {
    /// An expression.
    type Code: Clone;
    /// A run of statements.
    type Stmts;
    /// Whether the printer reads the names of lets (the counting walk does not).
    const NAMES: bool = true;
    /// A non-negative constant, in the target's precision.
    fn literal(&self, x: f64) -> Self::Code;
    /// A local variable or a constant by name.
    fn name(&self, name: &str) -> Self::Code;
    /// Element `k` of an input array (`psi` or `rates`).
    fn input(&self, array: &str, k: usize) -> Self::Code;
    /// `-x`.
    fn neg(&self, x: Self::Code) -> Self::Code;
    /// `(x)`.
    fn paren(&self, x: Self::Code) -> Self::Code;
    /// `a op b`.
    fn binary(&self, a: Self::Code, op: Op, b: Self::Code) -> Self::Code;
    /// The sin_cos prologue: `s<k+1>, c<k+1>` = sin and cos of `psi[k]` for each angle k.
    fn sin_cos(&self, angles: &[usize]) -> Self::Stmts;
    /// `let name = value;`.
    fn let_(&self, name: &str, value: Self::Code) -> Self::Stmts;
    /// Returns `Singular` unless `pivot^2 > SINGULAR_RATIO_SQ * scale_sq` (NaN fails too).
    fn guard(&self, pivot: Self::Code, scale_sq: Self::Code, what: &str) -> Self::Stmts;
    /// `a` followed by `b`.
    fn then(&self, a: &mut Self::Stmts, b: Self::Stmts);
}

/// No code at all: the emitter's walk for its operation counts alone.
#[derive(Debug, Clone, Copy)]
pub struct Counting;

impl Printer for Counting {
    type Code = ();
    type Stmts = ();
    const NAMES: bool = false;
    fn literal(&self, _: f64) {}
    fn name(&self, _: &str) {}
    fn input(&self, _: &str, _: usize) {}
    fn neg(&self, _: ()) {}
    fn paren(&self, _: ()) {}
    fn binary(&self, _: (), _: Op, _: ()) {}
    fn sin_cos(&self, _: &[usize]) {}
    fn let_(&self, _: &str, _: ()) {}
    fn guard(&self, _: (), _: (), _: &str) {}
    fn then(&self, _: &mut (), _: ()) {}
}

/// Rust tokens in f64 or f32 (the f32 module imports `sin_cos_f32` as `sin_cos` and its
/// own `SINGULAR_RATIO_SQ: f32`, so the statements read the same).
#[derive(Debug, Clone, Copy)]
pub struct Rust(pub Precision);

impl Rust {
    /// The scalar type's tokens.
    pub fn scalar(&self) -> TokenStream {
        match self.0 {
            Precision::F64 => quote! { f64 },
            Precision::F32 => quote! { f32 },
        }
    }

    /// A non-negative constant as a literal of this precision: an f32 constant rounded
    /// once from its f64 value, with the shortest digits that round back to it.
    pub fn lit(&self, x: f64) -> Literal {
        match self.0 {
            Precision::F64 => Literal::f64_unsuffixed(x),
            Precision::F32 => Literal::f32_unsuffixed(x as f32),
        }
    }
}

fn op_tokens(op: Op) -> TokenStream {
    match op {
        Op::Add => quote! { + },
        Op::Sub => quote! { - },
        Op::Mul => quote! { * },
        Op::Div => quote! { / },
    }
}

impl Printer for Rust {
    type Code = TokenStream;
    type Stmts = TokenStream;

    fn literal(&self, x: f64) -> TokenStream {
        let lit = self.lit(x);
        quote! { #lit }
    }

    fn name(&self, name: &str) -> TokenStream {
        let n = format_ident!("{}", name);
        quote! { #n }
    }

    fn input(&self, array: &str, k: usize) -> TokenStream {
        let a = format_ident!("{}", array);
        let k = Literal::usize_unsuffixed(k);
        quote! { #a[#k] }
    }

    fn neg(&self, x: TokenStream) -> TokenStream {
        quote! { -#x }
    }

    fn paren(&self, x: TokenStream) -> TokenStream {
        quote! { (#x) }
    }

    fn binary(&self, a: TokenStream, op: Op, b: TokenStream) -> TokenStream {
        let op = op_tokens(op);
        quote! { #a #op #b }
    }

    fn sin_cos(&self, angles: &[usize]) -> TokenStream {
        let sines = angles.iter().map(|s| format_ident!("s{}", s + 1));
        let cosines = angles.iter().map(|s| format_ident!("c{}", s + 1));
        let idx = angles.iter().map(|&s| Literal::usize_unsuffixed(s));
        match (self.0, angles.len()) {
            (_, 0) => TokenStream::new(),
            // Several f64 angles go through one lane-wise call, which evaluates them together.
            (Precision::F64, n) if n > 1 => quote! {
                let ([#(#sines),*], [#(#cosines),*]) =
                    ::wmr_model::__private::sin_cos_array([#(psi[#idx]),*]);
            },
            _ => quote! { #(let (#sines, #cosines) = sin_cos(psi[#idx]);)* },
        }
    }

    fn let_(&self, name: &str, value: TokenStream) -> TokenStream {
        let n = format_ident!("{}", name);
        quote! { let #n = #value; }
    }

    fn guard(&self, p: TokenStream, s: TokenStream, what: &str) -> TokenStream {
        // Singular reports in f64 whatever the precision computed in; what a check reads
        // is a let or atomic, so `as` needs no parentheses.
        let (pivot, scale_sq) = match self.0 {
            Precision::F64 => (p.clone(), s.clone()),
            Precision::F32 => (quote! { #p as f64 }, quote! { #s as f64 }),
        };
        quote! {
            let well_conditioned = #p * #p > SINGULAR_RATIO_SQ * #s;
            if !well_conditioned {
                return Err(Singular { what: #what, pivot: #pivot, scale: ::wmr_model::__private::sqrt(#scale_sq) });
            }
        }
    }

    fn then(&self, a: &mut TokenStream, b: TokenStream) {
        a.extend(b);
    }
}

/// Rust tokens over `f64x2`, one state per lane (the batch module): the f64 statements
/// with the lane-wise sin_cos, and each pivot check a lane mask `regular` (a lane that
/// fails it is answered by the scalar function, which reports the error).
#[derive(Debug, Clone, Copy)]
pub struct RustLanes;

/// The f64 spelling the lanes share: every operation is lane-wise and in the same order,
/// so each lane is bit for bit the scalar result.
const LANE_SCALAR: Rust = Rust(Precision::F64);

impl Printer for RustLanes {
    type Code = TokenStream;
    type Stmts = TokenStream;

    fn literal(&self, x: f64) -> TokenStream {
        LANE_SCALAR.literal(x)
    }

    fn name(&self, name: &str) -> TokenStream {
        LANE_SCALAR.name(name)
    }

    fn input(&self, array: &str, k: usize) -> TokenStream {
        LANE_SCALAR.input(array, k)
    }

    fn neg(&self, x: TokenStream) -> TokenStream {
        LANE_SCALAR.neg(x)
    }

    fn paren(&self, x: TokenStream) -> TokenStream {
        LANE_SCALAR.paren(x)
    }

    fn binary(&self, a: TokenStream, op: Op, b: TokenStream) -> TokenStream {
        LANE_SCALAR.binary(a, op, b)
    }

    fn sin_cos(&self, angles: &[usize]) -> TokenStream {
        if angles.is_empty() {
            return TokenStream::new();
        }
        let sines = angles.iter().map(|s| format_ident!("s{}", s + 1));
        let cosines = angles.iter().map(|s| format_ident!("c{}", s + 1));
        let idx = angles.iter().map(|&s| Literal::usize_unsuffixed(s));
        quote! { let ([#(#sines),*], [#(#cosines),*]) = sin_cos_x2([#(psi[#idx]),*]); }
    }

    fn let_(&self, name: &str, value: TokenStream) -> TokenStream {
        LANE_SCALAR.let_(name, value)
    }

    fn guard(&self, p: TokenStream, s: TokenStream, _what: &str) -> TokenStream {
        quote! { regular &= (#p * #p).cmp_gt(SINGULAR_RATIO_SQ * #s); }
    }

    fn then(&self, a: &mut TokenStream, b: TokenStream) {
        a.extend(b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_constants_are_rounded_once_from_the_f64_value() {
        let (f64_, f32_) = (Rust(Precision::F64), Rust(Precision::F32));
        assert_eq!(f64_.literal(0.1).to_string(), "0.1");
        assert_eq!(f32_.literal(1.0 / 3.0).to_string(), "0.33333334");
        // 1 + 2^-30 is 1 in f32.
        assert_eq!(f32_.literal(1.0 + 2f64.powi(-30)).to_string(), "1.0");
        assert_eq!(f32_.scalar().to_string(), "f32");
    }

    #[test]
    fn the_f32_guard_reports_in_f64() {
        let t = Rust(Precision::F32).guard(quote! { t1 }, quote! { t2 }, "the pivot");
        let s = t.to_string();
        assert!(s.contains("t1 * t1 > SINGULAR_RATIO_SQ * t2"), "{s}");
        assert!(s.contains("pivot : t1 as f64"), "{s}");
    }

    #[test]
    fn lanes_check_by_masks_and_take_the_lane_wise_sin_cos() {
        let l = RustLanes;
        assert_eq!(
            l.sin_cos(&[0, 2]).to_string(),
            quote! { let ([s1, s3], [c1, c3]) = sin_cos_x2([psi[0], psi[2]]); }.to_string()
        );
        assert_eq!(
            l.sin_cos(&[1]).to_string(),
            quote! { let ([s2], [c2]) = sin_cos_x2([psi[1]]); }.to_string()
        );
        assert!(l.sin_cos(&[]).is_empty());
        assert_eq!(
            l.guard(quote! { t1 }, quote! { t2 }, "the pivot")
                .to_string(),
            quote! { regular &= (t1 * t1).cmp_gt(SINGULAR_RATIO_SQ * t2); }.to_string()
        );
    }
}
