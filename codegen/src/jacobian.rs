//! The Jacobians of the forward dynamics (docs/model.md §13) in a generated module: the
//! spec of the closed-form terms, the function that combines them with I^-1 computed
//! once.

use proc_macro2::{Literal, TokenStream};
use quote::quote;
use wmr_derive::expr::Mat;
use wmr_derive::mechanics::{derive_joint_jacobian, JointJacobianDerivation, PlatformDerivation};
use wmr_derive::Vehicle;

use crate::plan::Guard;
use crate::spec::{Ret, Source, Spec};

/// The joint-coordinate Jacobian terms of a vehicle that names an independent set: their
/// derivation and the guard of its pivot (Tp's determinant, as in the other joint functions).
pub(crate) struct JointTerms {
    /// The derivation over (psi, theta_dot_a).
    pub(crate) derivation: JointJacobianDerivation,
    guard: [Guard; 1],
    /// I = Tp^T I_P Tp and C theta_dot_a = Tp^T (C_P t_a + I_P Tp h) in the same graph.
    pub(crate) joint_dynamics: [Mat; 2],
    /// Gamma = Tp^T Gamma_P (docs/model.md §19) in the same graph, and dGamma/dpsi.
    gravity: [Mat; 2],
}

impl JointTerms {
    /// The terms of `v`, or `None` without an independent set.
    pub(crate) fn new(v: &Vehicle) -> Option<Self> {
        v.independent?;
        let mut derivation = derive_joint_jacobian(v)?;
        let guard = [Guard::of(&derivation.pivot)];
        // I = Tp^T I_P Tp and C theta_dot_a = Tp^T (C_P t_a + I_P Tp h): theta_dot_a = P_a t_a
        // gives theta_ddot_a = P_a t_a_dot + h, so t_a_dot = Tp (theta_ddot_a - h) in the
        // platform equation, premultiplied by Tp^T (docs/model.md §16).
        let j = &mut derivation;
        let g = &mut j.platform.graph;
        let inertia = j.tp.congruence(g, &j.platform.inertia);
        // I_P Tp is the congruence's own product (hash-consed): (I_P Tp) h reuses it.
        let ip_tp = j.platform.inertia.mul(g, &j.tp);
        let ip_tp_h = ip_tp.mul(g, &j.map.turning_shared);
        let force = j.platform.c_rates.add(g, &ip_tp_h);
        let c_rates = j.tp.transpose().mul(g, &force);
        let joint_dynamics = [inertia, c_rates];
        let gamma = j.tp.transpose().mul(g, &j.platform.gravity);
        let gravity_d_psi = wmr_derive::mechanics::gravity_d_psi(g, &j.platform.psi, &gamma);
        let gravity = [gamma, gravity_d_psi];
        Some(JointTerms {
            derivation,
            guard,
            joint_dynamics,
            gravity,
        })
    }

    /// `jacobian_terms`' spec.
    pub(crate) fn spec(&self) -> Spec {
        joint_spec(&self.derivation)
    }

    /// `inertia_and_c_rates` through the platform terms (docs/model.md §16).
    pub(crate) fn inertia_and_c_rates_spec(&self) -> Spec {
        let [inertia, c_rates] = &self.joint_dynamics;
        Spec {
            name: "inertia_and_c_rates",
            doc: "I and C theta_dot_a (28) through the platform terms (docs/model.md §16): I = Tp^T I_P Tp, C theta_dot_a = Tp^T (C_P t_a + I_P Tp h), sharing every temporary.",
            rates: true,
            outputs: vec![("inertia", "", inertia.clone()), ("c_rates", "", c_rates.clone())],
            ret: Ret::Tuple,
        }
    }

    /// `gravity_map` through the platform terms: Gamma = Tp^T Gamma_P (docs/model.md §19).
    pub(crate) fn gravity_spec(&self) -> Spec {
        Spec {
            name: "gravity_map",
            doc: "Gamma = Tp^T Gamma_P (docs/model.md §19): the generalized force of the in-plane weight on a slope, gamma = Gamma g_B.",
            rates: false,
            outputs: vec![("gravity", "", self.gravity[0].clone())],
            ret: Ret::One,
        }
    }

    /// `gravity_jacobian`: Gamma and dGamma/dpsi (docs/model.md §13, §19).
    pub(crate) fn gravity_jacobian_spec(&self) -> Spec {
        gravity_jacobian_spec(
            &self.gravity[0],
            &self.gravity[1],
            "Gamma = Tp^T Gamma_P (docs/model.md §19) and dGamma/dpsi: what the forward-dynamics Jacobians (§13) add on a slope, sharing every temporary.",
        )
    }

    /// The graph, rates and guard the spec is emitted from.
    pub(crate) fn source(&self) -> Source<'_> {
        Source {
            graph: &self.derivation.platform.graph,
            rates: &self.derivation.theta,
            rates_name: "rates",
            guards: &self.guard,
        }
    }
}

/// The outputs of the platform forward-dynamics Jacobian terms (docs/model.md §13), I_P as
/// the field `inertia` (`inertia` in the platform module, `platform_inertia` in the joint one).
fn platform_outputs(
    p: &PlatformDerivation,
    inertia: &'static str,
) -> Vec<(&'static str, &'static str, Mat)> {
    let d = &p.derivatives;
    vec![
        (inertia, "I_P (28).", p.inertia.clone()),
        (
            "force",
            "f = C_P t_a - Q^T D Q t_a (docs/model.md §10).",
            d.force.clone(),
        ),
        (
            "inertia_d_psi",
            "Column k: dI_P/dpsi_k as its upper entries 00, 01, 02, 11, 12, 22.",
            d.inertia_d_psi.clone(),
        ),
        ("force_d_psi", "df/dpsi.", d.force_d_psi.clone()),
        ("force_d_rates", "df/dt_a.", d.force_d_rates.clone()),
    ]
}

/// `platform::jacobian_terms`: I_P, f and their partial derivatives, sharing every temporary.
pub(crate) fn platform_spec(p: &PlatformDerivation) -> Spec {
    Spec {
        name: "jacobian_terms",
        doc: "What the Jacobians of the platform forward dynamics need (docs/model.md §13): I_P, f = C_P t_a - Q^T D Q t_a with the vehicle's damping, dI_P/dpsi (upper entries), df/dpsi and df/dt_a, sharing every temporary.",
        rates: true,
        outputs: platform_outputs(p, "inertia"),
        ret: Ret::Model("JacobianTerms", "PlatformJacobianTerms", "The closed-form terms of the platform forward-dynamics Jacobians at one state (docs/model.md §13), as wmr-model holds them."),
    }
}

/// `jacobian_terms` of the joint coordinates: Tp, t_a = Tp theta_dot_a, the platform terms at
/// t_a and P_a with its derivatives (the chain rule of docs/model.md §13), sharing every temporary.
fn joint_spec(j: &JointJacobianDerivation) -> Spec {
    let (p, m) = (&j.platform, &j.map);
    let twist = Mat::column(&p.rates);
    let mut outputs = platform_outputs(p, "platform_inertia");
    outputs.extend([
        ("tp", "Tp (13).", j.tp.clone()),
        ("twist", "t_a = Tp theta_dot_a.", twist),
        ("pa", "P_a: theta_dot_a = P_a t_a.", m.pa.clone()),
        (
            "pa_d",
            "Row r: d(P_a row r)/dpsi of the unit of independent joint r.",
            m.pa_d.clone(),
        ),
        ("turning", "h = P_a_dot t_a.", m.turning.clone()),
        ("turning_d_rates", "dh/dt_a.", m.turning_d_rates.clone()),
        (
            "turning_d_psi",
            "dh/dpsi at fixed t_a.",
            m.turning_d_psi.clone(),
        ),
    ]);
    Spec {
        name: "jacobian_terms",
        doc: "What the Jacobians of the joint-coordinate forward dynamics need (docs/model.md §13): Tp (13), t_a = Tp theta_dot_a, the platform terms at t_a (I_P, f, dI_P/dpsi, df/dpsi, df/dt_a) and P_a, dP_a/dpsi, h = P_a_dot t_a, dh/dt_a, dh/dpsi, sharing every temporary.",
        rates: true,
        outputs,
        ret: Ret::Model("JacobianTerms", "JointJacobianTerms", "The closed-form terms of the joint-coordinate forward-dynamics Jacobians at one state (docs/model.md §13), as wmr-model holds them."),
    }
}

/// `dynamics_jacobian(psi, rates, tau)`: `wmr_model::forward_jacobian` over `jacobian_terms`
/// in platform coordinates (`units` = `None`), or `wmr_model::joint_jacobian` in joint
/// coordinates with the units of the independent joints.
pub(crate) fn combine(units: Option<[usize; 3]>) -> TokenStream {
    match units {
        None => quote! {
            /// t_a_dot = I_P^-1 (C_P t_a + tau_P - Q^T D Q t_a) and its Jacobians with respect to
            /// psi, t_a and tau_P (docs/model.md §10, §13), from `jacobian_terms` and I_P^-1 computed
            /// once (cofactors). `None` only where I_P is not positive definite or a result
            /// overflows, which no valid vehicle reaches with moderate finite inputs.
            #[inline]
            pub fn dynamics_jacobian(psi: &[f64; UNITS_P], twist: &[f64; 3], tau: &[f64; 3]) -> Option<::wmr_model::ForwardJacobian<UNITS_P>> {
                ::wmr_model::forward_jacobian(&jacobian_terms(psi, twist), tau)
            }
        },
        Some(units) => {
            let units = units.map(Literal::usize_unsuffixed);
            quote! {
                /// theta_ddot_a = I^-1 (C theta_dot_a + tau + delta) (33) and its Jacobians with
                /// respect to psi, theta_dot_a and tau (docs/model.md §13): the platform terms at
                /// t_a = Tp theta_dot_a, I_P^-1 computed once (cofactors) and the chain rule
                /// through P_a. `Singular` where J_b is; `NonFinite` where a result overflows.
                #[inline]
                pub fn dynamics_jacobian(psi: &[f64; UNITS], rates: &[f64; 3], tau: &[f64; 3]) -> Result<::wmr_model::ForwardJacobian<UNITS>, ModelError> {
                    // Borrowed in place: moving the terms out of the `Result` would copy them.
                    match &jacobian_terms(psi, rates) {
                        Ok(t) => ::wmr_model::joint_jacobian(t, [#(#units),*], tau).ok_or(ModelError::NonFinite { what: "result", index: 0 }),
                        Err(e) => Err(ModelError::from(*e)),
                    }
                }
            }
        }
    }
}

/// `gravity_jacobian` of either coordinate system: a gravity map and its partial derivatives
/// with respect to psi (docs/model.md §13, §19), with the function's doc.
pub(crate) fn gravity_jacobian_spec(gravity: &Mat, d_psi: &Mat, doc: &'static str) -> Spec {
    Spec {
        name: "gravity_jacobian",
        doc,
        rates: false,
        outputs: vec![
            ("gravity", "The gravity map, 3 x 2.", gravity.clone()),
            (
                "gravity_d_psi",
                "Column j: the entries of its derivative by psi_j, row by row (6 x n).",
                d_psi.clone(),
            ),
        ],
        ret: Ret::Struct(
            "GravityTerms",
            "A gravity map and its derivative with respect to psi (docs/model.md §19).",
        ),
    }
}
