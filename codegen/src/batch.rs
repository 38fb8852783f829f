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
use quote::{format_ident, quote};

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
    /// `struct #strukt` holding the outputs named `fields` over lanes, and `fn #name` giving
    /// it for two states with the regular lanes (bit l of the mask: lane l passed every check).
    fn function(
        &self,
        (name, strukt): (&str, &str),
        fields: &[&str],
        units: usize,
    ) -> Result<TokenStream, BatchError> {
        let body = self.statements;
        let (name, strukt) = (format_ident!("{}", name), format_ident!("{}", strukt));
        let nn = Literal::usize_unsuffixed(units);
        let outputs = fields
            .iter()
            .map(|&f| {
                self.outputs
                    .iter()
                    .find(|o| o.field == f)
                    .ok_or_else(|| BatchError::MissingOutput(f.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let names: Vec<_> = outputs
            .iter()
            .map(|o| format_ident!("{}", o.field))
            .collect();
        let types: Vec<_> = outputs
            .iter()
            .map(|o| {
                let (r, c) = (
                    Literal::usize_unsuffixed(o.rows),
                    Literal::usize_unsuffixed(o.cols),
                );
                quote! { SMatrix<f64x2, #r, #c> }
            })
            .collect();
        let values = outputs.iter().map(|o| o.value);
        let doc = format!(" The outputs of `{name}`, one state per lane.");
        Ok(quote! {
            #[doc = #doc]
            struct #strukt { #( #names: #types, )* }

            #[inline(always)]
            fn #name(psi: &[[f64; #nn]; 2], rates: &[[f64; 3]; 2]) -> (i32, #strukt) {
                let (psi, rates) = (into_lanes(psi), into_lanes(rates));
                // Both lanes regular until a check fails (all bits set: the mask's "true").
                let mut regular = f64x2::splat(f64::from_bits(u64::MAX));
                #body
                #( let #names: #types = #values; )*
                (regular.move_mask(), #strukt { #(#names),* })
            }
        })
    }
}

/// The fields of the scalar `DynamicsTerms`, each an output of `dynamics`.
const DYNAMICS: [&str; 4] = ["g", "tp", "inertia", "c_rates"];

/// The outputs of `acceleration_terms` the batch accelerations read.
const ACCELERATIONS: [&str; 6] = [
    "joint_rates",
    "q",
    "platform_inertia",
    "c_rates",
    "pa",
    "turning",
];

/// `pub mod batch` for a vehicle of `units` units: `dynamics` from the scalar `dynamics`
/// statements and outputs, `accelerations` from those of `acceleration_terms` over lanes, then
/// `wmr_model::joint_damping_force` and `wmr_model::joint_accelerations_terms` lane-wise.
pub fn module(
    units: usize,
    dynamics: &Lanes,
    accelerations: &Lanes,
) -> Result<TokenStream, BatchError> {
    let nn = Literal::usize_unsuffixed(units);
    let dynamics_lanes = dynamics.function(("lanes", "DynamicsLanes"), &DYNAMICS, units)?;
    let acceleration_lanes = accelerations.function(
        ("acceleration_lanes", "AccelerationLanes"),
        &ACCELERATIONS,
        units,
    )?;
    let fields = DYNAMICS.map(|f| format_ident!("{}", f));
    Ok(quote! {
        /// Four states at once (sampling-based control, Monte Carlo over initial states):
        /// each function gives, state by state, bit for bit what the scalar one gives.
        pub mod batch {
            use super::{DynamicsTerms, Singular, SINGULAR_RATIO_SQ};
            use ::wmr_model::__private::{f64x2, into_lanes, lane, lane_accelerations, lanes_or_scalar, sin_cos_x2, CmpGt};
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
                let (regular, t) = lanes(psi, rates);
                lanes_or_scalar(
                    regular,
                    |l| DynamicsTerms { #( #fields: lane(&t.#fields, l), )* },
                    |l| super::dynamics(&psi[l], &rates[l]),
                )
            }

            /// [`super::accelerations`] of two states.
            #[inline(always)]
            fn accelerations_pair(
                psi: &[[f64; #nn]; 2],
                rates: &[[f64; 3]; 2],
                tau: &[[f64; 3]; 2],
            ) -> [Option<SMatrix<f64, 3, 1>>; 2] {
                let (regular, t) = acceleration_lanes(psi, rates);
                let force = joint_damping_force(&t.c_rates, &t.q, &t.joint_rates, &super::platform::DAMPED_JOINTS);
                let (x, solved) = joint_accelerations_terms(&t.platform_inertia, force, &t.pa, &t.turning, into_lanes(tau));
                lane_accelerations(&x, regular & solved.move_mask())
            }

            #dynamics_lanes

            #acceleration_lanes
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Outputs named `fields`, each a 1 x 1 matrix of the value `x`.
    fn outputs<'a>(fields: &[&'a str], x: &'a TokenStream) -> Vec<Output<'a>> {
        fields
            .iter()
            .map(|&field| Output {
                field,
                rows: 1,
                cols: 1,
                value: x,
            })
            .collect()
    }

    #[test]
    fn the_lane_structs_hold_the_read_outputs_and_a_missing_one_is_an_error() {
        let (x, statements) = (quote! { x }, quote! {});
        let dynamics = outputs(&DYNAMICS, &x);
        let mut read = ACCELERATIONS.to_vec();
        read.push("twist");
        let accelerations = outputs(&read, &x);
        let lanes = |outputs| Lanes {
            statements: &statements,
            outputs,
        };
        let m = module(2, &lanes(&dynamics), &lanes(&accelerations))
            .unwrap()
            .to_string();
        assert!(m.contains("struct DynamicsLanes { g : SMatrix < f64x2 , 1 , 1 > ,"));
        assert!(m.contains("struct AccelerationLanes { joint_rates :"));
        // Only what the accelerations read is carried out of the lanes.
        assert!(!m.contains("twist"));
        let without_q = outputs(&["joint_rates", "platform_inertia"], &x);
        let e = module(2, &lanes(&dynamics), &lanes(&without_q)).unwrap_err();
        assert_eq!(e.to_string(), "no output q");
    }
}
