//! One vehicle's generated module: constants, the model functions, the `Model` impl.

use proc_macro2::{Literal, Span, TokenStream};
use quote::quote;
use wmr_derive::mechanics::PlatformDerivation;
use wmr_derive::vehicle::JointKind;
use wmr_derive::Vehicle;

use crate::accelerations::{self, platform_accelerations};
use crate::closed_form;
use crate::derived::{Derived, Plans};
use crate::flat::Bodies;
use crate::function::{
    batch_module, function, function_inlined, FunctionError, FunctionStats, RUST_F64,
};
use crate::jacobian;
use crate::order::{joint_functions, platform_specs};
use crate::spec::Source;

/// The imports and constants at the top of a module.
fn header(v: &Vehicle, source: &str) -> TokenStream {
    let name = &v.name;
    let nn = Literal::usize_unsuffixed(v.n());
    let names: Vec<&str> = v.units.iter().map(|u| u.name.as_str()).collect();
    let independent = match v.independent {
        Some(set) => {
            let joints = set.map(|j| {
                let u = Literal::usize_unsuffixed(j.unit);
                match j.kind {
                    JointKind::Drive => quote! { Joint::drive(#u) },
                    JointKind::Steer => quote! { Joint::steer(#u) },
                }
            });
            quote! { Some([#(#joints),*]) }
        }
        None => quote! { None },
    };
    // `{:e}` of a finite float is always a valid literal.
    let ratio_sq = syn::LitFloat::new(
        &format!(
            "{:e}",
            wmr_model::SINGULAR_RATIO * wmr_model::SINGULAR_RATIO
        ),
        Span::call_site(),
    );
    quote! {
        #[allow(unused_imports)]
        use ::wmr_model::nalgebra::{ArrayStorage, SMatrix};
        #[allow(unused_imports)]
        use ::wmr_model::__private::sin_cos;
        #[allow(unused_imports)]
        use ::wmr_model::{Joint, ModelError, Singular};

        /// The vehicle's name.
        pub const NAME: &str = #name;
        /// Number of wheel units n.
        pub const UNITS: usize = #nn;
        /// The wheel units' names, in unit order.
        pub const UNIT_NAMES: [&str; #nn] = [#(#names),*];
        /// theta_dot_a: the independent joints, in the vehicle file's order; `None` for a
        /// vehicle with platform coordinates only.
        pub const INDEPENDENT: Option<[Joint; 3]> = #independent;
        /// The vehicle file this module was generated from.
        pub const SOURCE: &str = #source;
        /// det^2 below this fraction of the squared row-norm product is reported as `Singular`.
        pub const SINGULAR_RATIO_SQ: f64 = #ratio_sq;
    }
}

/// A part of a vehicle's module: consecutive top-level items, emitted and formatted apart
/// from the others (the module is the parts' text in order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The imports and constants, the joint-coordinate functions and the steps over them.
    Joint,
    /// The batch module, `ClosedForm` and the module `platform`.
    Platform,
    /// The module `f32`.
    F32,
}

/// The parts of a vehicle's module, in order; `f32` when it has the module `f32`.
pub fn parts(f32: bool) -> Vec<Part> {
    let mut parts = vec![Part::Joint, Part::Platform];
    if f32 {
        parts.push(Part::F32);
    }
    parts
}

/// What a part of a module is emitted from: the vehicle, its derivation and plans, the
/// vehicle file's text and the feature the `Model` implementation needs, if any.
#[derive(Clone, Copy)]
pub struct Input<'a> {
    /// The vehicle.
    pub v: &'a Vehicle,
    /// Its derivation.
    pub derived: &'a Derived,
    /// The plans of its functions.
    pub plans: &'a Plans<'a>,
    /// The vehicle file's text.
    pub source: &'a str,
    /// The feature of the `Model` implementation.
    pub std_feature: Option<&'a str>,
}

/// The tokens of one part of a vehicle's module and the op counts of its functions.
pub fn part(
    part: Part,
    input: Input,
    bodies: &mut Bodies,
) -> Result<(TokenStream, Vec<FunctionStats>), FunctionError> {
    let Input {
        v, derived, plans, ..
    } = input;
    let mut items = TokenStream::new();
    let mut stats = vec![];
    match part {
        Part::Joint => {
            items.extend(header(v, input.source));
            if let (Some((d, guard, terms)), Some(set)) = (derived.joints(), v.independent) {
                for (spec, src) in joint_functions(d, guard, terms) {
                    let (tokens, s) = function(&spec, src, v.n(), RUST_F64, plans, bodies)?;
                    items.extend(tokens);
                    stats.push(s);
                }
                items.extend(jacobian::combine(Some(set.map(|j| j.unit))));
                // Always inlined: `step` and the `Model` method read only some of its outputs
                // and keep the others out of memory.
                let inline = quote! { #[inline(always)] };
                let accelerations_spec = accelerations::spec(&terms.derivation);
                let (tokens, s) = function_inlined(
                    &accelerations_spec,
                    terms.source(),
                    v.n(),
                    RUST_F64,
                    inline,
                    plans,
                    bodies,
                )?;
                items.extend(tokens);
                stats.push(s);
                items.extend(accelerations::combine());
            }
        }
        Part::Platform => {
            if let (Some((d, guard, terms)), Some(_)) = (derived.joints(), v.independent) {
                let accelerations_spec = accelerations::spec(&terms.derivation);
                items.extend(batch_module(
                    d,
                    guard,
                    (&accelerations_spec, terms.source()),
                    v.n(),
                    plans,
                    bodies,
                )?);
            }
            let cfg = match input.std_feature {
                Some(f) => quote! { #[cfg(feature = #f)] },
                None => quote! {},
            };
            items.extend(closed_form::items(v.n(), derived.d.is_some(), &cfg));
            let (platform, platform_stats) = platform_module(v, &derived.p, plans, bodies)?;
            items.extend(platform);
            stats.extend(platform_stats);
        }
        Part::F32 => items.extend(crate::rust_f32::module(v, derived, plans, bodies)?),
    }
    Ok((items, stats))
}

/// The nested module `platform`: the platform-coordinate functions (docs/model.md §10), where
/// the rates are the platform twist t_a = [w, v_Cx, v_Cy] and nothing can be singular.
fn platform_module(
    v: &Vehicle,
    p: &PlatformDerivation,
    plans: &Plans,
    bodies: &mut Bodies,
) -> Result<(TokenStream, Vec<FunctionStats>), FunctionError> {
    let mut items = TokenStream::new();
    let mut stats = vec![];
    for spec in platform_specs(p) {
        let (tokens, mut s) = function(&spec, Source::platform(p), v.n(), RUST_F64, plans, bodies)?;
        items.extend(tokens);
        s.name = format!("platform::{}", s.name);
        stats.push(s);
    }
    items.extend(platform_accelerations(v, RUST_F64));
    items.extend(jacobian::combine(None));
    let tokens = quote! {
        /// Platform coordinates (docs/model.md §10): the generalized speeds are the platform twist
        /// t_a = [w, v_Cx, v_Cy] in B components; every function is defined at every state.
        pub mod platform {
            #[allow(unused_imports)]
            use ::wmr_model::__private::sin_cos;
            use ::wmr_model::nalgebra::{ArrayStorage, SMatrix};
            const UNITS_P: usize = super::UNITS;
            #items
        }
    };
    Ok((tokens, stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRICYCLE: &str = include_str!("../../vehicles/tricycle.toml");

    fn tricycle() -> (Vehicle, wmr_derive::mechanics::Derivation) {
        let v = Vehicle::from_toml(TRICYCLE, "tricycle.toml".as_ref(), "tricycle").unwrap();
        let d = wmr_derive::mechanics::derive(&v).expect("the tricycle names an independent set");
        (v, d)
    }

    #[test]
    fn the_header_squares_the_model_crates_ratio() {
        let (v, _) = tricycle();
        let h = header(&v, TRICYCLE).to_string();
        assert!(h.contains("SINGULAR_RATIO_SQ : f64 = 1e-24"), "{h}");
        assert!(h.contains(":: wmr_model :: nalgebra"));
    }
}
