//! The functions of a generated module in emission order, each with the graph it is
//! emitted from.

use wmr_derive::mechanics::{Derivation, PlatformDerivation};

use crate::jacobian::{self, JointTerms};
use crate::plan::Guard;
use crate::spec::{one, specs, Ret, Source, Spec};

/// The joint-coordinate functions in emission order, each with the graph it is emitted from:
/// `specs` over the joint derivation, except `inertia_and_c_rates`, which is taken through the
/// platform terms (I = Tp^T I_P Tp, C theta_dot_a = Tp^T (C_P t_a + I_P Tp h), docs/model.md
/// §16) in the graph of the Jacobian terms, and `gravity_map` (Gamma = Tp^T Gamma_P, §19) from
/// the same graph, and then `jacobian_terms` from that graph.
pub(crate) fn joint_functions<'a>(
    d: &'a Derivation,
    guard: &'a [Guard; 1],
    terms: &'a JointTerms,
) -> Vec<(Spec, Source<'a>)> {
    let mut out: Vec<(Spec, Source)> = specs(d)
        .into_iter()
        .map(|spec| {
            if spec.name == "inertia_and_c_rates" {
                (terms.inertia_and_c_rates_spec(), terms.source())
            } else if spec.name == "gravity_map" {
                (terms.gravity_spec(), terms.source())
            } else {
                (spec, Source::joints(d, guard))
            }
        })
        .collect();
    out.push((terms.gravity_jacobian_spec(), terms.source()));
    out.push((terms.spec(), terms.source()));
    out
}

/// The platform-coordinate functions, in emission order.
pub(crate) fn platform_specs(p: &PlatformDerivation) -> Vec<Spec> {
    vec![
        one("q", "Q (docs/model.md §10): all joint rates in canonical order, q_dot = Q t_a.", false, "q", &p.q),
        one("q_dot", "Q_dot (docs/model.md §11): the derivative of Q along the motion, psi_dot from Q t_a.", true, "q_dot", &p.q_dot),
        one("t", "T_P (docs/model.md §10): the stacked body twists t = T_P t_a, N components at beta = 0.", false, "t", &p.t),
        one("t_dot", "T_P_dot (docs/model.md §10, as 31): the derivative of T_P along the motion.", true, "t_dot", &p.t_dot),
        one("generalized_inertia", "I_P = T_P^T M T_P (28, docs/model.md §10): symmetric positive definite at every state.", false, "inertia", &p.inertia),
        one("c_matrix", "C_P = -T_P^T (M T_P_dot + W M T_P) (28, docs/model.md §10).", true, "c", &p.c),
        one("c_rates", "C_P t_a (28, docs/model.md §10), without forming C_P.", true, "c_rates", &p.c_rates),
        one("gravity_map", "Gamma_P (docs/model.md §19): the platform generalized force of the in-plane weight on a slope, gamma_P = Gamma_P g_B.", false, "gravity", &p.gravity),
        Spec {
            name: "dynamics",
            doc: "What a forward-dynamics step in platform coordinates needs (docs/model.md §10): Q, I_P and C_P t_a, sharing every temporary.",
            rates: true,
            outputs: vec![
                ("q", "Q (docs/model.md §10).", p.q.clone()),
                ("inertia", "I_P (28).", p.inertia.clone()),
                ("c_rates", "C_P t_a (28).", p.c_rates.clone()),
            ],
            ret: Ret::Struct("DynamicsTerms", "Q, I_P and C_P t_a at one state (docs/model.md §10)."),
        },
        Spec {
            name: "evaluate_all",
            doc: "Every platform-coordinate matrix at one state (docs/model.md §10), sharing every temporary.",
            rates: true,
            outputs: vec![
                ("q", "Q (docs/model.md §10).", p.q.clone()),
                ("t", "T_P (docs/model.md §10).", p.t.clone()),
                ("t_dot", "T_P_dot (docs/model.md §10).", p.t_dot.clone()),
                ("inertia", "I_P (28).", p.inertia.clone()),
                ("c", "C_P (28).", p.c.clone()),
                ("c_rates", "C_P t_a (28).", p.c_rates.clone()),
            ],
            ret: Ret::Struct("Evaluation", "Every platform-coordinate matrix at one state (docs/model.md §10)."),
        },
        jacobian::gravity_jacobian_spec(&p.gravity, &p.gravity_d_psi, "Gamma_P (docs/model.md §19) and dGamma_P/dpsi: what the forward-dynamics Jacobians (§13) add on a slope, sharing every temporary."),
        jacobian::platform_spec(p),
    ]
}
