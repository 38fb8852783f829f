//! The nested module `f32` of a vehicle's module: every function again in f32
//! (docs/model.md §14), from the same plans, with constants rounded once from their f64
//! values, `sin_cos_f32` and the singularity threshold scaled for f32.

use proc_macro2::{Literal, TokenStream};
use quote::quote;
use wmr_derive::Vehicle;

use crate::accelerations::platform_accelerations;
use crate::derived::{Derived, Plans};
use crate::flat::Bodies;
use crate::function::{function, FunctionError};
use crate::order::{joint_functions, platform_specs};
use crate::spec::Source;
use crate::target::{Precision, Rust};

const RUST_F32: Rust = Rust(Precision::F32);

/// The tokens of `pub mod f32 { ... pub mod platform { ... } }` for one vehicle.
pub fn module(
    v: &Vehicle,
    derived: &Derived,
    plans: &Plans,
    bodies: &mut Bodies,
) -> Result<TokenStream, FunctionError> {
    let mut items = TokenStream::new();
    if let Some((d, guard, terms)) = derived.joints() {
        for (spec, src) in joint_functions(d, guard, terms) {
            items.extend(function(&spec, src, v.n(), RUST_F32, plans, bodies)?.0);
        }
    }
    let mut platform = TokenStream::new();
    let p = &derived.p;
    for spec in platform_specs(p) {
        let (tokens, _) = function(&spec, Source::platform(p), v.n(), RUST_F32, plans, bodies)?;
        platform.extend(tokens);
    }
    platform.extend(platform_accelerations(v, RUST_F32));
    let ratio_sq = Literal::f32_unsuffixed(
        (wmr_model::SINGULAR_RATIO_F32 * wmr_model::SINGULAR_RATIO_F32) as f32,
    );
    Ok(quote! {
        /// The functions in f32 (docs/model.md §14): the same arithmetic as the f64 ones, with
        /// every constant rounded once from its f64 value and sin_cos fitted for f32.
        pub mod f32 {
            #[allow(unused_imports)]
            use ::wmr_model::nalgebra::{ArrayStorage, SMatrix};
            #[allow(unused_imports)]
            use ::wmr_model::__private::sin_cos_f32 as sin_cos;
            #[allow(unused_imports)]
            use ::wmr_model::Singular;

            /// det^2 below this fraction of the squared row-norm product is reported as
            /// `Singular`: `wmr_model::SINGULAR_RATIO_F32` squared.
            pub const SINGULAR_RATIO_SQ: f32 = #ratio_sq;

            #items

            /// Platform coordinates (docs/model.md §10) in f32; every function is defined at
            /// every state.
            pub mod platform {
                #[allow(unused_imports)]
                use ::wmr_model::__private::sin_cos_f32 as sin_cos;
                use ::wmr_model::nalgebra::{ArrayStorage, SMatrix};
                const UNITS_P: usize = super::super::UNITS;
                #platform
            }
        }
    })
}
