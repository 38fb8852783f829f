//! The batch module of a vehicle: `dynamics` and `accelerations` of four states at once, two pairs of
//! states with one state per lane of `f64x2` vectors (a vector register without target
//! flags), from the plans of the scalar `dynamics` (11, 13, 28) and `acceleration_terms` (§16)
//! emitted through the lane printer (`target::RustLanes`).
//!
//! Every operation is lane-wise and in the scalar order, so each lane is bit for bit the
//! scalar result; only the sin_cos prologue (lane-wise) and the pivot checks (a lane mask)
//! differ, and a lane that fails a check is answered by the scalar function, which reports
//! the error.

use std::fmt;

use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// Why the batch module cannot be formed from the scalar functions' outputs: a generator bug.
#[derive(Debug)]
#[non_exhaustive]
pub enum BatchError {
    /// A field the batch accelerations read is not among the outputs.
    MissingOutput(String),
}

impl fmt::Display for BatchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BatchError::MissingOutput(field) => write!(f, "no output {field}"),
        }
    }
}

impl std::error::Error for BatchError {}

/// One output of the batch function: its field, rows, columns and value tokens.
pub struct Output<'a> {
    /// The field of the scalar return struct.
    pub field: &'a str,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// The value (a `SMatrix::from_array_storage` of the lane expressions).
    pub value: &'a TokenStream,
}

/// The lane statements and outputs of one scalar function the batch evaluates lane-wise.
pub struct Lanes<'a> {
    /// The function's statements, emitted over lanes.
    pub statements: &'a TokenStream,
    /// Its outputs, in the order of its return struct.
    pub outputs: &'a [Output<'a>],
}

impl Lanes<'_> {
    /// `fn #name`: the outputs of two states, one per lane, and the regular lanes (bit l of
    /// the mask: lane l passed every check).
    fn function(&self, name: &str, units: usize) -> TokenStream {
        let body = self.statements;
        let name = quote::format_ident!("{}", name);
        let nn = Literal::usize_unsuffixed(units);
        let names = self.names();
        let dims = |o: &Output| {
            (
                Literal::usize_unsuffixed(o.rows),
                Literal::usize_unsuffixed(o.cols),
            )
        };
        let lets = self.outputs.iter().zip(&names).map(|(o, name)| {
            let ((r, c), value) = (dims(o), o.value);
            quote! { let #name: SMatrix<f64x2, #r, #c> = #value; }
        });
        let types = self.outputs.iter().map(|o| {
            let (r, c) = dims(o);
            quote! { SMatrix<f64x2, #r, #c> }
        });
        quote! {
            #[inline(always)]
            #[allow(clippy::type_complexity)]
            fn #name(psi: &[[f64; #nn]; 2], rates: &[[f64; 3]; 2]) -> (i32, #(#types),*) {
                let (psi, rates) = (into_lanes(psi), into_lanes(rates));
                // Both lanes regular until a check fails (all bits set: the mask's "true").
                let mut regular = f64x2::splat(f64::from_bits(u64::MAX));
                #body
                #(#lets)*
                (regular.move_mask(), #(#names),*)
            }
        }
    }

    fn names(&self) -> Vec<syn::Ident> {
        self.outputs
            .iter()
            .map(|o| quote::format_ident!("{}", o.field))
            .collect()
    }

    /// The position of an output in the tuple of [`Self::function`].
    fn index(&self, field: &str) -> Result<syn::Index, BatchError> {
        let k = self
            .outputs
            .iter()
            .position(|o| o.field == field)
            .ok_or_else(|| BatchError::MissingOutput(field.to_string()))?;
        Ok(syn::Index::from(k + 1))
    }

    /// `#strukt { field: lane l of output k, .. }` from the tuple `t` of [`Self::function`].
    fn lane(&self, strukt: &str, lane: usize) -> TokenStream {
        let strukt = quote::format_ident!("{}", strukt);
        let l = Literal::usize_unsuffixed(lane);
        let names = self.names();
        let fields: Vec<syn::Index> = (1..=self.outputs.len()).map(syn::Index::from).collect();
        quote! { #strukt { #( #names: t.#fields.map(|x| x.to_array()[#l]), )* } }
    }
}

/// `pub mod batch` for a vehicle of `units` units: `dynamics` from the scalar `dynamics`
/// statements and outputs, `accelerations` from those of `acceleration_terms` over lanes, then
/// `wmr_model::joint_damping_force` and `wmr_model::joint_accelerations_terms` lane-wise.
pub fn module(
    units: usize,
    dynamics: &Lanes,
    accelerations: &Lanes,
) -> Result<TokenStream, BatchError> {
    let nn = Literal::usize_unsuffixed(units);
    let dynamics_lanes = dynamics.function("lanes", units);
    let acceleration_lanes = accelerations.function("acceleration_lanes", units);
    // Each lane's result written out (no closure: the results are built in place).
    let bit = |lane: usize| Literal::i32_unsuffixed(1 << lane);
    let terms = (0..2usize).map(|lane| {
        let (l, bit) = (Literal::usize_unsuffixed(lane), bit(lane));
        let value = dynamics.lane("DynamicsTerms", lane);
        quote! {
            if t.0 & #bit == 0 {
                super::dynamics(&psi[#l], &rates[#l])
            } else {
                Ok(#value)
            }
        }
    });
    let field = |name| accelerations.index(name);
    let (platform_inertia, c_rates, q) =
        (field("platform_inertia")?, field("c_rates")?, field("q")?);
    let (joint_rates, pa, turning) = (field("joint_rates")?, field("pa")?, field("turning")?);
    Ok(quote! {
        /// Four states at once (sampling-based control, Monte Carlo over initial states):
        /// each function gives, state by state, bit for bit what the scalar one gives.
        pub mod batch {
            use super::{DynamicsTerms, Singular, SINGULAR_RATIO_SQ};
            use ::wmr_model::__private::{f64x2, into_lanes, lane_accelerations, sin_cos_x2, CmpGt};
            use ::wmr_model::{joint_accelerations_terms, joint_damping_force};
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

            /// [`super::accelerations`] of four states (33, docs/model.md §16): `acceleration_terms` two by
            /// two, one state per vector lane, then each state's damping and solve; `None`
            /// where J_b is singular or ill-conditioned or a result is not finite.
            #[inline]
            pub fn accelerations(
                psi: &[[f64; #nn]; LANES],
                rates: &[[f64; 3]; LANES],
                tau: &[[f64; 3]; LANES],
            ) -> [Option<SMatrix<f64, 3, 1>>; LANES] {
                let [a, b] = accelerations_pair(&[psi[0], psi[1]], &[rates[0], rates[1]], &[tau[0], tau[1]]);
                let [c, d] = accelerations_pair(&[psi[2], psi[3]], &[rates[2], rates[3]], &[tau[2], tau[3]]);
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

            /// [`super::accelerations`] of two states.
            #[inline(always)]
            fn accelerations_pair(
                psi: &[[f64; #nn]; 2],
                rates: &[[f64; 3]; 2],
                tau: &[[f64; 3]; 2],
            ) -> [Option<SMatrix<f64, 3, 1>>; 2] {
                let t = acceleration_lanes(psi, rates);
                let force = joint_damping_force(&t.#c_rates, &t.#q, &t.#joint_rates, &super::platform::DAMPED_JOINTS);
                let (x, regular) = joint_accelerations_terms(&t.#platform_inertia, force, &t.#pa, &t.#turning, into_lanes(tau));
                lane_accelerations(&x, t.0 & regular.move_mask())
            }

            #dynamics_lanes

            #acceleration_lanes
        }
    })
}
