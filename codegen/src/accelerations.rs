//! The forward dynamics in joint coordinates through the platform terms (docs/model.md
//! §16): the spec of `acceleration_terms` and the generated `accelerations` over it.

use proc_macro2::{Literal, TokenStream};
use quote::quote;
use wmr_derive::expr::Mat;
use wmr_derive::mechanics::JointJacobianDerivation;
use wmr_derive::Vehicle;

use crate::spec::{Ret, Spec};
use crate::target::{Printer, Rust};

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

/// `accelerations(psi, rates, tau)` and `accelerations_on_slope` over `acceleration_terms`:
/// the damping of `platform::DAMPED_JOINTS` by `wmr_model::joint_damping_force`, then
/// `wmr_model::joint_accelerations_terms`.
pub(crate) fn combine() -> TokenStream {
    quote! {
        /// The forward dynamics in joint coordinates (33) through the platform terms
        /// (docs/model.md §16): t_a_dot = I_P^-1 (C_P t_a - Q^T D Q t_a + P_a^T tau) by
        /// cofactors, theta_ddot_a = P_a t_a_dot + h, with the vehicle's damping; I is never
        /// formed. `Singular` where J_b is; `NonFinite` where I_P is not positive definite or a
        /// result overflows, which no valid vehicle reaches with moderate finite inputs.
        #[inline]
        pub fn accelerations(psi: &[f64; UNITS], rates: &[f64; 3], tau: &[f64; 3]) -> Result<SMatrix<f64, 3, 1>, ModelError> {
            let t = acceleration_terms(psi, rates)?;
            let force = ::wmr_model::joint_damping_force(&t.c_rates, &t.q, &t.joint_rates, &platform::DAMPED_JOINTS);
            ::wmr_model::__private::regular_accelerations(::wmr_model::joint_accelerations_terms(&t.platform_inertia, force, &t.pa, &t.turning, *tau))
        }

        /// The forward dynamics on a slope (33, docs/model.md §19): as `accelerations`, with
        /// the platform force of the in-plane weight gamma_P = Gamma_P g_B joined to C_P t_a;
        /// `g_body` is gravity's in-plane part in platform axes, m/s^2 ([0, 0] on level ground).
        #[inline]
        pub fn accelerations_on_slope(psi: &[f64; UNITS], rates: &[f64; 3], tau: &[f64; 3], g_body: &[f64; 2]) -> Result<SMatrix<f64, 3, 1>, ModelError> {
            let t = acceleration_terms(psi, rates)?;
            let c_rates = t.c_rates + platform::gravity_map(psi) * SMatrix::<f64, 2, 1>::from(*g_body);
            let force = ::wmr_model::joint_damping_force(&c_rates, &t.q, &t.joint_rates, &platform::DAMPED_JOINTS);
            ::wmr_model::__private::regular_accelerations(::wmr_model::joint_accelerations_terms(&t.platform_inertia, force, &t.pa, &t.turning, *tau))
        }
    }
}

/// The forward dynamics in platform coordinates, `accelerations`: `DAMPING`, the damped joints
/// as data (`DAMPED_JOINTS`), and `wmr_model::platform_accelerations` over `dynamics`.
pub(crate) fn platform_accelerations(v: &Vehicle, t: Rust) -> TokenStream {
    let joints = Literal::usize_unsuffixed(2 * v.n());
    let damping: Vec<TokenStream> = v.damping().into_iter().map(|x| t.literal(x)).collect();
    let damped = v.damped_joints();
    let count = Literal::usize_unsuffixed(damped.len());
    let damped = damped.into_iter().map(|(c, d)| {
        let (c, d) = (Literal::usize_unsuffixed(c), t.literal(d));
        quote! { (#c, #d) }
    });
    let s = t.scalar();
    quote! {
        /// The viscous damping of every joint, canonical order (docs/model.md §5), N m s.
        pub const DAMPING: [#s; #joints] = [#(#damping),*];

        /// The joints of non-zero damping (docs/model.md §5): (canonical index, N m s); the
        /// others add exactly nothing to the forward dynamics.
        pub const DAMPED_JOINTS: [(usize, #s); #count] = [#(#damped),*];

        /// The traction split of this vehicle's wheels kept from sample to sample
        /// (docs/model.md §12): `wmr_model::traction::Splitter` at its size, without a heap.
        pub type TractionSplitter = ::wmr_model::traction::Splitter<#s, UNITS_P, { ::wmr_model::traction::dense_len(UNITS_P) }>;

        /// The forward dynamics in platform coordinates (docs/model.md §10):
        /// t_a_dot = I_P^-1 (C_P t_a + tau_P - Q^T D Q t_a), I_P solved by cofactors
        /// (no square root). `None` only where I_P is not positive definite, which no valid
        /// vehicle reaches with finite inputs.
        #[inline]
        pub fn accelerations(psi: &[#s; UNITS_P], twist: &[#s; 3], tau: &[#s; 3]) -> Option<SMatrix<#s, 3, 1>> {
            let d = dynamics(psi, twist);
            ::wmr_model::platform_accelerations(&d.inertia, &d.c_rates, &d.q, twist, tau, &DAMPED_JOINTS)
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
