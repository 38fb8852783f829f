//! One vehicle's generated module: constants, the model functions, the `Model` impl.

use proc_macro2::{Literal, Span, TokenStream};
use quote::quote;
use wmr_derive::mechanics::{Derivation, PlatformDerivation};
use wmr_derive::vehicle::JointKind;
use wmr_derive::Vehicle;

use crate::function::{
    batch_module, function, function_inlined, FunctionError, FunctionStats, RUST_F64,
};
use crate::jacobian;
use crate::order::{joint_functions, platform_specs};
use crate::plan::Guard;
use crate::spec::Source;
use crate::step::{self, platform_step};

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

/// The `ClosedForm` type and its `wmr_model::Model` impl over the fused functions.
fn model_impl(units: usize, joints: bool) -> TokenStream {
    let nn = Literal::usize_unsuffixed(units);
    let joint_methods = if joints {
        joint_methods()
    } else {
        no_joint_methods()
    };
    let jacobian_methods = jacobian::model_methods(joints);
    let step_method = step::model_method(joints);
    let jacobian_helpers = jacobian::model_helpers();
    let step_helper = if joints {
        step::model_helper()
    } else {
        quote! {}
    };
    quote! {
        /// This vehicle's closed-form model, as a `wmr_model::Model`.
        #[derive(Debug, Clone)]
        pub struct ClosedForm {
            layout: Layout,
        }

        impl ClosedForm {
            /// The model, with its joint layout.
            pub fn new() -> Self {
                ClosedForm {
                    layout: Layout::new(UNIT_NAMES.iter().map(|s| s.to_string()).collect(), INDEPENDENT),
                }
            }
        }

        impl Default for ClosedForm {
            fn default() -> Self {
                Self::new()
            }
        }

        fn angles(layout: &Layout, psi: &[f64], rates: &[f64; 3]) -> Result<[f64; #nn], ModelError> {
            check_state(layout, psi, rates)?;
            let mut a = [0.0; #nn];
            a.copy_from_slice(psi);
            Ok(a)
        }

        #jacobian_helpers

        #step_helper

        impl ::wmr_model::Model for ClosedForm {
            fn name(&self) -> &str {
                NAME
            }

            fn layout(&self) -> &Layout {
                &self.layout
            }

            #joint_methods

            #jacobian_methods

            #step_method

            fn platform_evaluate(&self, psi: &[f64], twist: &[f64; 3], out: &mut ::wmr_model::PlatformEvaluation) -> Result<(), ModelError> {
                let psi = angles(&self.layout, psi, twist)?;
                if !out.fits(UNITS) {
                    return Err(ModelError::Length { what: "platform evaluation buffer (units)", expected: UNITS, got: out.units() });
                }
                let e = platform::evaluate_all(&psi, twist);
                out.q.as_mut_slice().copy_from_slice(e.q.as_slice());
                out.t.as_mut_slice().copy_from_slice(e.t.as_slice());
                out.t_dot.as_mut_slice().copy_from_slice(e.t_dot.as_slice());
                out.inertia = e.inertia;
                out.c = e.c;
                out.c_rates = e.c_rates.column(0).into_owned();
                Ok(())
            }

            fn platform_gravity(&self, psi: &[f64]) -> Result<::wmr_model::nalgebra::Matrix3x2<f64>, ModelError> {
                let psi = angles(&self.layout, psi, &[0.0; 3])?;
                Ok(platform::gravity_map(&psi))
            }

            fn platform_gravity_jacobian(&self, psi: &[f64], g_body: &[f64; 2]) -> Result<(::wmr_model::nalgebra::Vector3<f64>, ::wmr_model::nalgebra::DMatrix<f64>), ModelError> {
                let psi = angles(&self.layout, psi, &[0.0; 3])?;
                let t = platform::gravity_jacobian(&psi);
                Ok(::wmr_model::gravity_force(&t.gravity, t.gravity_d_psi.as_slice(), g_body))
            }

            fn platform_dynamics(&self, psi: &[f64], twist: &[f64; 3], out: &mut ::wmr_model::PlatformTerms) -> Result<(), ModelError> {
                let psi = angles(&self.layout, psi, twist)?;
                if !out.fits(UNITS) {
                    return Err(ModelError::Length { what: "platform dynamics buffer (units)", expected: UNITS, got: out.units() });
                }
                let d = platform::dynamics(&psi, twist);
                out.q.as_mut_slice().copy_from_slice(d.q.as_slice());
                out.inertia = d.inertia;
                out.c_rates = d.c_rates.column(0).into_owned();
                Ok(())
            }
        }
    }
}

/// The joint-coordinate trait methods: the generated `evaluate_all`, `dynamics`, `path_terms`.
fn joint_methods() -> TokenStream {
    quote! {
            fn evaluate(&self, psi: &[f64], rates: &[f64; 3], out: &mut ::wmr_model::Evaluation) -> Result<(), ModelError> {
                let psi = angles(&self.layout, psi, rates)?;
                if !out.fits(UNITS) {
                    return Err(ModelError::Length { what: "evaluation buffer (units)", expected: UNITS, got: out.units() });
                }
                let a = evaluate_all(&psi, rates)?;
                out.j_a.as_mut_slice().copy_from_slice(a.j_a.as_slice());
                out.j_b.as_mut_slice().copy_from_slice(a.j_b.as_slice());
                out.g.as_mut_slice().copy_from_slice(a.g.as_slice());
                out.h.as_mut_slice().copy_from_slice(a.h.as_slice());
                out.tp = a.tp;
                out.tp_dot = a.tp_dot;
                out.t.as_mut_slice().copy_from_slice(a.t.as_slice());
                out.t_dot.as_mut_slice().copy_from_slice(a.t_dot.as_slice());
                out.inertia = a.inertia;
                out.c = a.c;
                out.c_rates = a.c_rates.column(0).into_owned();
                Ok(())
            }

            fn dynamics(&self, psi: &[f64], rates: &[f64; 3], out: &mut ::wmr_model::DynamicsTerms) -> Result<(), ModelError> {
                let psi = angles(&self.layout, psi, rates)?;
                if !out.fits(UNITS) {
                    return Err(ModelError::Length { what: "dynamics buffer (units)", expected: UNITS, got: out.units() });
                }
                let d = dynamics(&psi, rates)?;
                out.g.as_mut_slice().copy_from_slice(d.g.as_slice());
                out.tp = d.tp;
                out.inertia = d.inertia;
                out.c_rates = d.c_rates.column(0).into_owned();
                Ok(())
            }

            fn tp(&self, psi: &[f64], _scratch: &mut ::wmr_model::DynamicsTerms) -> Result<::wmr_model::nalgebra::Matrix3<f64>, ModelError> {
                let psi = angles(&self.layout, psi, &[0.0; 3])?;
                Ok(tp(&psi)?)
            }

            fn gravity(&self, psi: &[f64]) -> Result<::wmr_model::nalgebra::Matrix3x2<f64>, ModelError> {
                let psi = angles(&self.layout, psi, &[0.0; 3])?;
                Ok(gravity_map(&psi)?)
            }

            fn gravity_jacobian(&self, psi: &[f64], g_body: &[f64; 2]) -> Result<(::wmr_model::nalgebra::Vector3<f64>, ::wmr_model::nalgebra::DMatrix<f64>), ModelError> {
                let psi = angles(&self.layout, psi, &[0.0; 3])?;
                let t = gravity_jacobian(&psi)?;
                Ok(::wmr_model::gravity_force(&t.gravity, t.gravity_d_psi.as_slice(), g_body))
            }

            fn path_terms(&self, psi: &[f64], rates: &[f64; 3], out: &mut ::wmr_model::PathTerms) -> Result<(), ModelError> {
                let psi = angles(&self.layout, psi, rates)?;
                if !out.fits(UNITS) {
                    return Err(ModelError::Length { what: "path-terms buffer (units)", expected: UNITS, got: out.units() });
                }
                let p = path_terms(&psi, rates)?;
                out.g.as_mut_slice().copy_from_slice(p.g.as_slice());
                out.tp = p.tp;
                out.tp_dot = p.tp_dot;
                out.inertia = p.inertia;
                out.c_rates = p.c_rates.column(0).into_owned();
                Ok(())
            }
    }
}

/// The joint-coordinate trait methods of a vehicle without an independent set: each checks
/// its input and answers `NoIndependentSet`.
fn no_joint_methods() -> TokenStream {
    quote! {
        fn evaluate(&self, psi: &[f64], rates: &[f64; 3], _out: &mut ::wmr_model::Evaluation) -> Result<(), ModelError> {
            check_state(&self.layout, psi, rates)?;
            Err(ModelError::NoIndependentSet)
        }

        fn dynamics(&self, psi: &[f64], rates: &[f64; 3], _out: &mut ::wmr_model::DynamicsTerms) -> Result<(), ModelError> {
            check_state(&self.layout, psi, rates)?;
            Err(ModelError::NoIndependentSet)
        }

        fn path_terms(&self, psi: &[f64], rates: &[f64; 3], _out: &mut ::wmr_model::PathTerms) -> Result<(), ModelError> {
            check_state(&self.layout, psi, rates)?;
            Err(ModelError::NoIndependentSet)
        }

        fn gravity(&self, psi: &[f64]) -> Result<::wmr_model::nalgebra::Matrix3x2<f64>, ModelError> {
            check_state(&self.layout, psi, &[0.0; 3])?;
            Err(ModelError::NoIndependentSet)
        }

        fn gravity_jacobian(&self, psi: &[f64], _g_body: &[f64; 2]) -> Result<(::wmr_model::nalgebra::Vector3<f64>, ::wmr_model::nalgebra::DMatrix<f64>), ModelError> {
            check_state(&self.layout, psi, &[0.0; 3])?;
            Err(ModelError::NoIndependentSet)
        }
    }
}

/// The tokens of one vehicle's module and the op counts of its functions.
pub fn module(
    v: &Vehicle,
    d: Option<&Derivation>,
    p: &PlatformDerivation,
    source: &str,
    std_feature: Option<&str>,
    f32: bool,
) -> Result<(TokenStream, Vec<FunctionStats>), FunctionError> {
    let mut items = header(v, source);
    let mut stats = vec![];
    if let (Some(d), Some(terms), Some(set)) = (d, jacobian::JointTerms::new(v), v.independent) {
        let guard = [Guard::of(&d.pivot)];
        for (spec, src) in joint_functions(d, &guard, &terms) {
            let (tokens, s) = function(&spec, src, v.n(), RUST_F64)?;
            items.extend(tokens);
            stats.push(s);
        }
        items.extend(jacobian::combine(Some(set.map(|j| j.unit))));
        let step_spec = step::spec(&terms.derivation);
        // Always inlined: `step` and the `Model` method read only some of its outputs and
        // keep the others out of memory.
        let inline = quote! { #[inline(always)] };
        let (tokens, s) = function_inlined(&step_spec, terms.source(), v.n(), RUST_F64, inline)?;
        items.extend(tokens);
        stats.push(s);
        items.extend(step::combine(v));
        items.extend(batch_module(
            d,
            &guard,
            (&step_spec, terms.source()),
            v.n(),
        )?);
    }
    let model = model_impl(v.n(), d.is_some());
    let cfg = match std_feature {
        Some(f) => quote! { #[cfg(feature = #f)] },
        None => quote! {},
    };
    items.extend(quote! {
        /// The `wmr_model::Model` implementation (needs `std`: its buffers are dynamically sized).
        #cfg
        mod closed_form {
            #[allow(unused_imports)]
            use super::*;
            use ::wmr_model::Layout;
            use ::wmr_model::__private::check_state;
            #model
        }
        #cfg
        pub use closed_form::ClosedForm;
    });
    let (platform, platform_stats) = platform_module(v, p)?;
    items.extend(platform);
    stats.extend(platform_stats);
    if f32 {
        items.extend(crate::rust_f32::module(v, d, p)?);
    }
    Ok((items, stats))
}

/// The nested module `platform`: the platform-coordinate functions (docs/model.md §10), where
/// the rates are the platform twist t_a = [w, v_Cx, v_Cy] and nothing can be singular.
fn platform_module(
    v: &Vehicle,
    p: &PlatformDerivation,
) -> Result<(TokenStream, Vec<FunctionStats>), FunctionError> {
    let mut items = TokenStream::new();
    let mut stats = vec![];
    for spec in platform_specs(p) {
        let (tokens, mut s) = function(&spec, Source::platform(p), v.n(), RUST_F64)?;
        items.extend(tokens);
        s.name = format!("platform::{}", s.name);
        stats.push(s);
    }
    items.extend(platform_step(v, RUST_F64));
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

    fn tricycle() -> (Vehicle, Derivation) {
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

    #[test]
    fn the_model_impl_implements_every_trait_method() {
        for joints in [true, false] {
            let m = model_impl(3, joints).to_string();
            for method in [
                "fn evaluate",
                "fn dynamics",
                "fn path_terms",
                "fn platform_evaluate",
                "fn platform_dynamics",
                "fn gravity",
                "fn platform_gravity",
            ] {
                assert!(m.contains(method), "{method}");
            }
            assert!(m.contains("impl :: wmr_model :: Model for ClosedForm"));
            // Without an independent set the joint methods answer NoIndependentSet.
            assert_eq!(m.contains("NoIndependentSet"), !joints);
        }
    }
}
