//! The batch module of a vehicle: `dynamics` of four states at once, two pairs of states
//! with one state per lane of `f64x2` vectors (a vector register without target flags), from the statements of the scalar `dynamics` (11, 13, 28).
//!
//! The scalar statements are kept as they are (every operation is lane-wise and in the
//! same order, so each lane is bit for bit the scalar result) except for two kinds: the
//! sin_cos prologue takes the lane-wise sin_cos, and a pivot check becomes a lane mask;
//! a lane that fails it is answered by the scalar function, which reports the error.

use proc_macro2::{Literal, TokenStream};
use quote::quote;
use syn::{Block, Expr, Pat, Stmt, UnOp};

/// The statements with the checks as masks and the lane-wise sin_cos (the others as they
/// are); an error if they do not parse.
fn lane_statements(statements: &TokenStream) -> Result<TokenStream, String> {
    let block: Block = syn::parse2(quote! { { #statements } }).map_err(|e| e.to_string())?;
    let mut out = TokenStream::new();
    for stmt in block.stmts {
        match &stmt {
            Stmt::Local(local) => {
                let init = local.init.as_ref().map(|i| &*i.expr);
                match (&local.pat, init) {
                    (Pat::Ident(p), Some(Expr::Binary(b))) if p.ident == "well_conditioned" => {
                        let (l, r) = (&b.left, &b.right);
                        out.extend(quote! { regular &= (#l).cmp_gt(#r); });
                    }
                    (Pat::Tuple(t), Some(Expr::Call(call))) if is_call(call, "sin_cos") => {
                        let (s, c) = (&t.elems[0], &t.elems[1]);
                        let arg = &call.args[0];
                        out.extend(quote! { let ([#s], [#c]) = sin_cos_x2([#arg]); });
                    }
                    (pat, Some(Expr::Call(call))) if is_call(call, "sin_cos_array") => {
                        let args = &call.args;
                        out.extend(quote! { let #pat = sin_cos_x2(#args); });
                    }
                    _ => out.extend(quote! { #stmt }),
                }
            }
            // The early return of a failed check: the mask holds it.
            Stmt::Expr(Expr::If(i), _) if is_not_well_conditioned(&i.cond) => {}
            _ => out.extend(quote! { #stmt }),
        }
    }
    Ok(out)
}

/// Whether a call's function path ends in `name`.
fn is_call(call: &syn::ExprCall, name: &str) -> bool {
    matches!(&*call.func, Expr::Path(p) if p.path.segments.last().is_some_and(|s| s.ident == name))
}

/// Whether `cond` is `!well_conditioned`.
fn is_not_well_conditioned(cond: &Expr) -> bool {
    matches!(cond, Expr::Unary(u) if matches!(u.op, UnOp::Not(_))
        && matches!(&*u.expr, Expr::Path(p) if p.path.is_ident("well_conditioned")))
}

/// One output of the batch function: its field, rows, columns and value tokens.
pub struct Output<'a> {
    /// The field of `DynamicsTerms`.
    pub field: &'a str,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// The value (a `SMatrix::from_array_storage` of the lane expressions).
    pub value: &'a TokenStream,
}

/// `pub mod batch` for a vehicle of `units` units from the scalar `dynamics` statements
/// and outputs.
pub fn module(
    units: usize,
    statements: &TokenStream,
    outputs: &[Output],
) -> Result<TokenStream, String> {
    let body = lane_statements(statements)?;
    let nn = Literal::usize_unsuffixed(units);
    let names: Vec<_> = outputs
        .iter()
        .map(|o| quote::format_ident!("{}", o.field))
        .collect();
    let lets: Vec<TokenStream> = outputs
        .iter()
        .zip(&names)
        .map(|(o, name)| {
            let (r, c) = (
                Literal::usize_unsuffixed(o.rows),
                Literal::usize_unsuffixed(o.cols),
            );
            let value = o.value;
            quote! { let #name: SMatrix<f64x2, #r, #c> = #value; }
        })
        .collect();
    let types = outputs.iter().map(|o| {
        let (r, c) = (
            Literal::usize_unsuffixed(o.rows),
            Literal::usize_unsuffixed(o.cols),
        );
        quote! { SMatrix<f64x2, #r, #c> }
    });
    let position = |field: &str| {
        let k = outputs
            .iter()
            .position(|o| o.field == field)
            .ok_or_else(|| format!("dynamics has no output {field}"))?;
        Ok::<_, String>(syn::Index::from(k + 1))
    };
    let (inertia, c_rates) = (position("inertia")?, position("c_rates")?);
    // Each lane's result written out (no closure: the results are built in place).
    let bit = |lane: usize| Literal::i32_unsuffixed(1 << lane);
    let fields: Vec<syn::Index> = (1..=outputs.len()).map(syn::Index::from).collect();
    let terms = (0..2usize).map(|lane| {
        let (l, bit) = (Literal::usize_unsuffixed(lane), bit(lane));
        quote! {
            if t.0 & #bit == 0 {
                super::dynamics(&psi[#l], &rates[#l])
            } else {
                Ok(DynamicsTerms { #( #names: t.#fields.map(|x| x.to_array()[#l]), )* })
            }
        }
    });
    let steps = (0..2usize).map(|lane| {
        let (l, bit) = (Literal::usize_unsuffixed(lane), bit(lane));
        quote! {
            if t.0 & #bit == 0 {
                None
            } else {
                let inertia = t.#inertia.map(|x| x.to_array()[#l]);
                let c_rates = t.#c_rates.map(|x| x.to_array()[#l]);
                ::wmr_model::ldlt_solve3(&inertia, &(c_rates + SMatrix::from(tau[#l])))
            }
        }
    });
    Ok(quote! {
        /// Four states at once (sampling-based control, Monte Carlo over initial states):
        /// each function gives, state by state, bit for bit what the scalar one gives.
        pub mod batch {
            use super::{DynamicsTerms, Singular, SINGULAR_RATIO_SQ};
            use ::wmr_model::__private::{f64x2, sin_cos_x2, CmpGt};
            use ::wmr_model::nalgebra::{ArrayStorage, SMatrix};

            /// The states of one batch.
            pub const LANES: usize = 4;

            /// [`super::dynamics`] of four states (G, Tp, I and C theta_dot_a; 11, 13, 28),
            /// evaluated two by two, one state per vector lane.
            #[inline]
            pub fn dynamics(
                psi: &[[f64; #nn]; LANES],
                rates: &[[f64; 3]; LANES],
            ) -> [Result<DynamicsTerms, Singular>; LANES] {
                let [a, b] = pair(&[psi[0], psi[1]], &[rates[0], rates[1]]);
                let [c, d] = pair(&[psi[2], psi[3]], &[rates[2], rates[3]]);
                [a, b, c, d]
            }

            /// The forward-dynamics steps (33) of four states: theta_ddot_a = I^-1 (C
            /// theta_dot_a + tau) by LDL^T; `None` where J_b is singular or ill-conditioned
            /// or I is not positive definite.
            #[inline]
            pub fn dynamics_step(
                psi: &[[f64; #nn]; LANES],
                rates: &[[f64; 3]; LANES],
                tau: &[[f64; 3]; LANES],
            ) -> [Option<SMatrix<f64, 3, 1>>; LANES] {
                let [a, b] = step_pair(&[psi[0], psi[1]], &[rates[0], rates[1]], &[tau[0], tau[1]]);
                let [c, d] = step_pair(&[psi[2], psi[3]], &[rates[2], rates[3]], &[tau[2], tau[3]]);
                [a, b, c, d]
            }

            /// [`super::dynamics`] of two states.
            #[inline(always)]
            fn pair(
                psi: &[[f64; #nn]; 2],
                rates: &[[f64; 3]; 2],
            ) -> [Result<DynamicsTerms, Singular>; 2] {
                let t = lanes(psi, rates);
                [#(#terms),*]
            }

            /// The dynamics steps of two states: only I and C theta_dot_a are taken out.
            #[inline(always)]
            fn step_pair(
                psi: &[[f64; #nn]; 2],
                rates: &[[f64; 3]; 2],
                tau: &[[f64; 3]; 2],
            ) -> [Option<SMatrix<f64, 3, 1>>; 2] {
                let t = lanes(psi, rates);
                [#(#steps),*]
            }

            /// The terms of two states, one per lane, and the regular lanes (bit l of the
            /// mask: lane l passed every check).
            #[inline(always)]
            fn lanes(psi: &[[f64; #nn]; 2], rates: &[[f64; 3]; 2]) -> (i32, #(#types),*) {
                let (psi_lanes, rates_lanes) = (psi, rates);
                let psi: [f64x2; #nn] =
                    core::array::from_fn(|i| f64x2::new([psi_lanes[0][i], psi_lanes[1][i]]));
                let rates: [f64x2; 3] =
                    core::array::from_fn(|i| f64x2::new([rates_lanes[0][i], rates_lanes[1][i]]));
                // Both lanes regular until a check fails (all bits set: the mask's "true").
                let mut regular = f64x2::splat(f64::from_bits(u64::MAX));
                #body
                #(#lets)*
                (regular.move_mask(), #(#names),*)
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_become_masks_and_sin_cos_takes_four_lanes() {
        let statements = quote! {
            let ([s1, s2], [c1, c2]) = ::wmr_model::__private::sin_cos_array([psi[0], psi[1]]);
            let (s3, c3) = sin_cos(psi[2]);
            let t1 = s1 * c2 - s3;
            let well_conditioned = t1 * t1 > SINGULAR_RATIO_SQ * c1;
            if !well_conditioned {
                return Err(Singular { what: "x", pivot: t1, scale: c1 });
            }
            let t2 = 1.0 / t1;
        };
        let got = lane_statements(&statements).unwrap().to_string();
        let want = quote! {
            let ([s1, s2], [c1, c2]) = sin_cos_x2([psi[0], psi[1]]);
            let ([s3], [c3]) = sin_cos_x2([psi[2]]);
            let t1 = s1 * c2 - s3;
            regular &= (t1 * t1).cmp_gt(SINGULAR_RATIO_SQ * c1);
            let t2 = 1.0 / t1;
        };
        assert_eq!(got, want.to_string());
    }
}
