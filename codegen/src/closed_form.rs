//! A generated module's `ClosedForm`: the `wmr_model::Expressions` impl that hands each
//! generated function's outputs to wmr-model's `Model` (docs/model.md §3, §10), which holds
//! the checks, buffer shapes and errors.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// The module `closed_form` (the `Expressions` impl of `Functions`) and `ClosedForm`, each
/// behind `cfg` (the `Model` needs `std`); `joints` when the vehicle names an independent set.
pub(crate) fn items(units: usize, joints: bool, cfg: &TokenStream) -> TokenStream {
    let nn = Literal::usize_unsuffixed(units);
    let joint = if joints {
        joint_methods(&nn)
    } else {
        quote! {}
    };
    quote! {
        /// The closed-form functions behind `ClosedForm` (needs `std`: its buffers are
        /// dynamically sized).
        #cfg
        mod closed_form {
            #[allow(unused_imports)]
            use super::*;

            /// This vehicle's functions, as `wmr_model::Expressions`.
            #[derive(Debug, Clone, Copy)]
            pub struct Functions;

            impl ::wmr_model::Expressions<#nn> for Functions {
                const NAME: &'static str = NAME;
                const UNIT_NAMES: [&'static str; #nn] = UNIT_NAMES;
                const INDEPENDENT: Option<[Joint; 3]> = INDEPENDENT;

                #joint

                #[inline]
                fn platform_evaluate(psi: &[f64; #nn], twist: &[f64; 3], out: &mut ::wmr_model::PlatformEvaluation) {
                    let e = platform::evaluate_all(psi, twist);
                    out.q.copy_from(&e.q);
                    out.t.copy_from(&e.t);
                    out.t_dot.copy_from(&e.t_dot);
                    out.inertia = e.inertia;
                    out.c = e.c;
                    out.c_rates = e.c_rates;
                }

                #[inline]
                fn platform_dynamics(psi: &[f64; #nn], twist: &[f64; 3], out: &mut ::wmr_model::PlatformTerms) {
                    let d = platform::dynamics(psi, twist);
                    out.q.copy_from(&d.q);
                    out.inertia = d.inertia;
                    out.c_rates = d.c_rates;
                }

                #[inline]
                fn platform_gravity(psi: &[f64; #nn]) -> SMatrix<f64, 3, 2> {
                    platform::gravity_map(psi)
                }

                #[inline]
                fn platform_gravity_jacobian(psi: &[f64; #nn]) -> (SMatrix<f64, 3, 2>, SMatrix<f64, 6, #nn>) {
                    let t = platform::gravity_jacobian(psi);
                    (t.gravity, t.gravity_d_psi)
                }

                #[inline]
                fn platform_dynamics_jacobian(psi: &[f64; #nn], twist: &[f64; 3], tau: &[f64; 3]) -> Option<::wmr_model::ForwardJacobian<#nn>> {
                    platform::dynamics_jacobian(psi, twist, tau)
                }
            }
        }

        /// This vehicle's closed-form model, as a `wmr_model::Model`.
        #cfg
        pub type ClosedForm = ::wmr_model::ClosedForm<closed_form::Functions, #nn>;
    }
}

/// The joint-coordinate functions of `Expressions`: each generated function's outputs
/// into the buffer.
fn joint_methods(nn: &Literal) -> TokenStream {
    quote! {
        #[inline]
        fn evaluate(psi: &[f64; #nn], rates: &[f64; 3], out: &mut ::wmr_model::Evaluation) -> Result<(), ModelError> {
            let a = super::evaluate_all(psi, rates)?;
            out.j_a.copy_from(&a.j_a);
            out.j_b.copy_from(&a.j_b);
            out.g.copy_from(&a.g);
            out.h.copy_from(&a.h);
            out.t.copy_from(&a.t);
            out.t_dot.copy_from(&a.t_dot);
            out.tp = a.tp;
            out.tp_dot = a.tp_dot;
            out.inertia = a.inertia;
            out.c = a.c;
            out.c_rates = a.c_rates;
            Ok(())
        }

        #[inline]
        fn dynamics(psi: &[f64; #nn], rates: &[f64; 3], out: &mut ::wmr_model::DynamicsTerms) -> Result<(), ModelError> {
            let d = super::dynamics(psi, rates)?;
            out.g.copy_from(&d.g);
            out.tp = d.tp;
            out.inertia = d.inertia;
            out.c_rates = d.c_rates;
            Ok(())
        }

        #[inline]
        fn tp(psi: &[f64; #nn]) -> Result<SMatrix<f64, 3, 3>, ModelError> {
            Ok(super::tp(psi)?)
        }

        #[inline]
        fn path_terms(psi: &[f64; #nn], rates: &[f64; 3], out: &mut ::wmr_model::PathTerms) -> Result<(), ModelError> {
            let p = super::path_terms(psi, rates)?;
            out.g.copy_from(&p.g);
            out.tp = p.tp;
            out.tp_dot = p.tp_dot;
            out.inertia = p.inertia;
            out.c_rates = p.c_rates;
            Ok(())
        }

        #[inline]
        fn gravity(psi: &[f64; #nn]) -> Result<SMatrix<f64, 3, 2>, ModelError> {
            Ok(super::gravity_map(psi)?)
        }

        #[inline]
        fn gravity_jacobian(psi: &[f64; #nn]) -> Result<(SMatrix<f64, 3, 2>, SMatrix<f64, 6, #nn>), ModelError> {
            let t = super::gravity_jacobian(psi)?;
            Ok((t.gravity, t.gravity_d_psi))
        }

        #[inline]
        fn dynamics_jacobian(psi: &[f64; #nn], rates: &[f64; 3], tau: &[f64; 3]) -> Result<::wmr_model::ForwardJacobian<#nn>, ModelError> {
            super::dynamics_jacobian(psi, rates, tau)
        }

        #[inline]
        fn acceleration_terms(psi: &[f64; #nn], rates: &[f64; 3], out: &mut ::wmr_model::AccelerationTerms) -> Result<(), ModelError> {
            let t = super::acceleration_terms(psi, rates)?;
            out.joint_rates.copy_from_slice(t.joint_rates.as_slice());
            out.q.copy_from(&t.q);
            out.twist = t.twist;
            out.platform_inertia = t.platform_inertia;
            out.c_rates = t.c_rates;
            out.pa = t.pa;
            out.turning = t.turning;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_expressions_impl_declares_the_joint_functions_only_with_a_set() {
        for joints in [true, false] {
            let m = items(3, joints, &quote! {}).to_string();
            for f in [
                "fn platform_evaluate",
                "fn platform_dynamics",
                "fn platform_gravity",
            ] {
                assert!(m.contains(f), "{f}");
            }
            assert!(m.contains("impl :: wmr_model :: Expressions < 3 > for Functions"));
            for f in [
                "fn evaluate",
                "fn dynamics (",
                "fn acceleration_terms",
                "fn gravity (",
            ] {
                assert_eq!(m.contains(f), joints, "{f}");
            }
        }
    }
}
