//! The forward dynamics in joint coordinates through the platform terms (docs/model.md
//! §16): the spec of `acceleration_terms` and the generated `accelerations` over it.

use proc_macro2::{Literal, TokenStream};
use quote::quote;
use wmr_derive::expr::Mat;
use wmr_derive::mechanics::JointJacobianDerivation;
use wmr_derive::Vehicle;

use crate::spec::{Ret, Spec};
use crate::target::{Precision, Printer, Rust};

/// `acceleration_terms`: t_a = Tp theta_dot_a, every joint rate, Q, I_P and C_P t_a at t_a, P_a and
/// h = P_a_dot t_a, from the graph of the joint-coordinate Jacobian terms.
pub(crate) fn spec(j: &JointJacobianDerivation) -> Spec {
    let (p, m) = (&j.platform, &j.map);
    Spec {
        name: "acceleration_terms",
        doc: "What a forward-dynamics step in joint coordinates needs through the platform terms (33, docs/model.md §16): t_a = Tp theta_dot_a (13), every joint rate Q t_a, Q, I_P and C_P t_a (28) at t_a, P_a and h = P_a_dot t_a, sharing every temporary.",
        rates: true,
        outputs: vec![
            ("twist", "t_a = Tp theta_dot_a (13).", Mat::column(&p.rates)),
            ("joint_rates", "q_dot = Q t_a, canonical order.", p.joint_rates.clone()),
            ("q", "Q (docs/model.md §10).", p.q.clone()),
            ("platform_inertia", "I_P (28).", p.inertia.clone()),
            ("c_rates", "C_P t_a (28).", p.c_rates.clone()),
            ("pa", "P_a: theta_dot_a = P_a t_a.", m.pa.clone()),
            ("turning", "h = P_a_dot t_a.", m.turning.clone()),
        ],
        ret: Ret::Struct("AccelerationTerms", "The platform terms of a joint-coordinate forward-dynamics step at one state (docs/model.md §16)."),
    }
}

/// `accelerations_from_terms` (the vehicle's damping -Q^T D q_dot, only its non-zero joints, unrolled,
/// and `wmr_model::joint_accelerations_terms`, for one state or one state per lane) and
/// `accelerations(psi, rates, tau)` over `acceleration_terms`.
pub(crate) fn combine(v: &Vehicle) -> TokenStream {
    let t = Rust(Precision::F64);
    let joints = Literal::usize_unsuffixed(2 * v.n());
    let damping: Vec<TokenStream> = v
        .damped_joints()
        .into_iter()
        .map(|(c, d)| {
            let (c, d) = (Literal::usize_unsuffixed(c), t.literal(d));
            quote! {
                let torque = #d * joint_rates[#c];
                for (k, f) in force.iter_mut().enumerate() {
                    *f = *f - q[(#c, k)] * torque;
                }
            }
        })
        .collect();
    let (q, joint_rates, mutable) = if damping.is_empty() {
        (quote! { _q }, quote! { _joint_rates }, quote! {})
    } else {
        (quote! { q }, quote! { joint_rates }, quote! { mut })
    };
    quote! {
        /// theta_ddot_a from the terms of one state, or of one state per lane (33, docs/model.md
        /// §16): the vehicle's damping -Q^T D q_dot joins C_P t_a, then
        /// `wmr_model::joint_accelerations_terms`; the result and where it is regular.
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        fn accelerations_from_terms<L: ::wmr_model::Lane>(
            platform_inertia: &SMatrix<L, 3, 3>,
            c_rates: &SMatrix<L, 3, 1>,
            #q: &SMatrix<L, #joints, 3>,
            #joint_rates: &SMatrix<L, #joints, 1>,
            pa: &SMatrix<L, 3, 3>,
            turning: &SMatrix<L, 3, 1>,
            tau: [L; 3],
        ) -> ([L; 3], L::Mask)
        where
            f64: core::ops::Mul<L, Output = L>,
        {
            let #mutable force = [c_rates[0], c_rates[1], c_rates[2]];
            #(#damping)*
            ::wmr_model::joint_accelerations_terms(platform_inertia, force, pa, turning, tau)
        }

        /// The forward dynamics in joint coordinates (33) through the platform terms
        /// (docs/model.md §16): t_a_dot = I_P^-1 (C_P t_a - Q^T D Q t_a + P_a^T tau) by
        /// cofactors, theta_ddot_a = P_a t_a_dot + h, with the vehicle's damping; I is never
        /// formed. `Singular` where J_b is; `NonFinite` where I_P is not positive definite or a
        /// result overflows, which no valid vehicle reaches with moderate finite inputs.
        #[inline]
        pub fn accelerations(psi: &[f64; UNITS], rates: &[f64; 3], tau: &[f64; 3]) -> Result<SMatrix<f64, 3, 1>, ModelError> {
            let t = acceleration_terms(psi, rates)?;
            ::wmr_model::__private::regular_accelerations(accelerations_from_terms(&t.platform_inertia, &t.c_rates, &t.q, &t.joint_rates, &t.pa, &t.turning, *tau))
        }

        /// The forward dynamics on a slope (33, docs/model.md §19): as `accelerations`, with the
        /// platform force of the in-plane weight gamma_P = Gamma_P g_B joined to C_P t_a;
        /// `g_body` is gravity's in-plane part in platform axes, m/s^2 ([0, 0] on level ground).
        #[inline]
        pub fn accelerations_on_slope(psi: &[f64; UNITS], rates: &[f64; 3], tau: &[f64; 3], g_body: &[f64; 2]) -> Result<SMatrix<f64, 3, 1>, ModelError> {
            let t = acceleration_terms(psi, rates)?;
            let c_rates = t.c_rates + platform::gravity_map(psi) * SMatrix::<f64, 2, 1>::from(*g_body);
            ::wmr_model::__private::regular_accelerations(accelerations_from_terms(&t.platform_inertia, &c_rates, &t.q, &t.joint_rates, &t.pa, &t.turning, *tau))
        }
    }
}

/// The forward dynamics in platform coordinates, `accelerations`: `dynamics`, the dissipation
/// -Q^T D Q t_a with the vehicle's damping, and the cofactor solve of wmr-model.
pub(crate) fn platform_accelerations(v: &Vehicle, t: Rust) -> TokenStream {
    let joints = Literal::usize_unsuffixed(2 * v.n());
    let damping: Vec<TokenStream> = v.damping().into_iter().map(|x| t.literal(x)).collect();
    // Only the joints with damping: the others add exactly nothing.
    let dissipation = v.damped_joints().into_iter().map(|(c, d)| {
        let (c, d) = (Literal::usize_unsuffixed(c), t.literal(d));
        quote! {
            let q_dot = d.q[(#c, 0)] * twist[0] + d.q[(#c, 1)] * twist[1] + d.q[(#c, 2)] * twist[2];
            let torque = #d * q_dot;
            for k in 0..3 {
                f[k] -= d.q[(#c, k)] * torque;
            }
        }
    });
    let s = t.scalar();
    quote! {
        /// The viscous damping of every joint, canonical order (docs/model.md §5), N m s.
        pub const DAMPING: [#s; #joints] = [#(#damping),*];

        /// The forward dynamics in platform coordinates (docs/model.md §10):
        /// t_a_dot = I_P^-1 (C_P t_a + tau_P - Q^T D Q t_a), I_P solved by cofactors
        /// (no square root). `None` only where I_P is not positive definite, which no valid
        /// vehicle reaches with finite inputs.
        #[inline]
        pub fn accelerations(psi: &[#s; UNITS_P], twist: &[#s; 3], tau: &[#s; 3]) -> Option<SMatrix<#s, 3, 1>> {
            let d = dynamics(psi, twist);
            let mut f = d.c_rates;
            for k in 0..3 {
                f[k] += tau[k];
            }
            #(#dissipation)*
            ::wmr_model::cofactor_solve3(&d.inertia, &f)
        }

        /// The forward dynamics on a slope (docs/model.md §19): as `accelerations`, with the
        /// generalized force of the in-plane weight gamma_P = Gamma_P g_B joined to tau_P;
        /// `g_body` is gravity's in-plane part in platform axes, m/s^2 ([0, 0] on level ground).
        #[inline]
        pub fn accelerations_on_slope(psi: &[#s; UNITS_P], twist: &[#s; 3], tau: &[#s; 3], g_body: &[#s; 2]) -> Option<SMatrix<#s, 3, 1>> {
            let gamma = gravity_map(psi);
            let tau: [#s; 3] = core::array::from_fn(|k| tau[k] + (gamma[(k, 0)] * g_body[0] + gamma[(k, 1)] * g_body[1]));
            accelerations(psi, twist, &tau)
        }
    }
}
