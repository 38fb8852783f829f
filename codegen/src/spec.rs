//! What a generated function is: its name, doc, outputs and return, and the graph it is
//! emitted from; the joint-coordinate specs of a derivation.

use wmr_derive::expr::Mat;
use wmr_derive::expr::{Graph, Id};
use wmr_derive::mechanics::{Derivation, PlatformDerivation};

use crate::plan::Guard;

/// Why one function of a module could not be emitted: a bug of the generator.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FunctionError {
    /// The function's name.
    pub function: &'static str,
    /// What is wrong.
    pub reason: String,
}

/// What a function returns: one matrix, a tuple, a struct of named matrices declared in the
/// module (name, doc), or one of wmr-model's, const-generic over the unit count, that the
/// module names through an alias (alias, wmr-model type, doc).
pub(crate) enum Ret {
    One,
    Tuple,
    Struct(&'static str, &'static str),
    Model(&'static str, &'static str, &'static str),
}

/// One generated function: name, doc, whether it takes rates, its output matrices
/// (field, doc, matrix) and how they are returned.
pub(crate) struct Spec {
    pub(crate) name: &'static str,
    pub(crate) doc: &'static str,
    pub(crate) rates: bool,
    pub(crate) outputs: Vec<(&'static str, &'static str, Mat)>,
    pub(crate) ret: Ret,
}

/// A function with one matrix output.
pub(crate) fn one(
    name: &'static str,
    doc: &'static str,
    rates: bool,
    field: &'static str,
    m: &Mat,
) -> Spec {
    Spec {
        name,
        doc,
        rates,
        outputs: vec![(field, "", m.clone())],
        ret: Ret::One,
    }
}

/// The joint-coordinate functions of a derivation, in emission order.
pub(crate) fn specs(d: &Derivation) -> Vec<Spec> {
    vec![
        one("j_a", "J_a (10): the negated coefficients of theta_dot_a in (V_1) - (V_k).", false, "j_a", &d.j_a),
        one("j_b", "J_b (10): the coefficients of theta_dot_b in (V_1) - (V_k).", false, "j_b", &d.j_b),
        one("g", "G = J_b^-1 J_a (11): theta_dot_b = G theta_dot_a.", false, "g", &d.g),
        one("h", "H (12): v_C = H theta_dot_a, B components.", false, "h", &d.h),
        one("tp", "Tp (13): [w, v_Cx, v_Cy] = Tp theta_dot_a.", false, "tp", &d.tp),
        one("tp_dot", "Tp_dot (14): the derivative of Tp along the motion.", true, "tp_dot", &d.tp_dot),
        one("t", "T = Sa + Sb G (30): the stacked body twists t = T theta_dot_a, N components at beta = 0.", false, "t", &d.t),
        one("t_dot", "T_dot (31): the derivative of T in N components along the motion.", true, "t_dot", &d.t_dot),
        one("generalized_inertia", "I = T^T M T (28): the generalized inertia.", false, "inertia", &d.inertia),
        one("c_matrix", "C = -T^T (M T_dot + W M T) (28).", true, "c", &d.c),
        one("c_rates", "C theta_dot_a (28), without forming C.", true, "c_rates", &d.c_rates),
        one("gravity_map", "Gamma = Tp^T Gamma_P (docs/model.md §19): the generalized force of the in-plane weight on a slope, gamma = Gamma g_B.", false, "gravity", &d.gravity),
        Spec {
            name: "inertia_and_c_rates",
            doc: "I and C theta_dot_a (28), sharing every temporary.",
            rates: true,
            outputs: vec![("inertia", "", d.inertia.clone()), ("c_rates", "", d.c_rates.clone())],
            ret: Ret::Tuple,
        },
        Spec {
            name: "dynamics",
            doc: "What a forward-dynamics step (33) needs: G (11), Tp (13), I and C theta_dot_a (28), sharing every temporary.",
            rates: true,
            outputs: vec![
                ("g", "G (11).", d.g.clone()),
                ("tp", "Tp (13).", d.tp.clone()),
                ("inertia", "I (28).", d.inertia.clone()),
                ("c_rates", "C theta_dot_a (28).", d.c_rates.clone()),
            ],
            ret: Ret::Struct("DynamicsTerms", "G, Tp, I and C theta_dot_a at one state (11, 13, 28)."),
        },
        Spec {
            name: "path_terms",
            doc: "What inverse dynamics (16, 32) needs at a path point: G (11), Tp (13), Tp_dot (14), I and C theta_dot_a (28), sharing every temporary.",
            rates: true,
            outputs: vec![
                ("g", "G (11).", d.g.clone()),
                ("tp", "Tp (13).", d.tp.clone()),
                ("tp_dot", "Tp_dot (14).", d.tp_dot.clone()),
                ("inertia", "I (28).", d.inertia.clone()),
                ("c_rates", "C theta_dot_a (28).", d.c_rates.clone()),
            ],
            ret: Ret::Struct("PathTerms", "G, Tp, Tp_dot, I and C theta_dot_a at one path point (11, 13, 14, 28)."),
        },
        Spec {
            name: "evaluate_all",
            doc: "Every matrix of the model at one state (10-31), sharing every temporary.",
            rates: true,
            outputs: vec![
                ("j_a", "J_a (10).", d.j_a.clone()),
                ("j_b", "J_b (10).", d.j_b.clone()),
                ("g", "G (11).", d.g.clone()),
                ("h", "H (12).", d.h.clone()),
                ("tp", "Tp (13).", d.tp.clone()),
                ("tp_dot", "Tp_dot (14).", d.tp_dot.clone()),
                ("t", "T (30).", d.t.clone()),
                ("t_dot", "T_dot (31).", d.t_dot.clone()),
                ("inertia", "I (28).", d.inertia.clone()),
                ("c", "C (28).", d.c.clone()),
                ("c_rates", "C theta_dot_a (28).", d.c_rates.clone()),
            ],
            ret: Ret::Struct("Evaluation", "Every matrix of the model at one state (10-31)."),
        },
    ]
}

/// The graph a function is emitted from: its rate symbols and the guarded divisions.
#[derive(Clone, Copy)]
pub(crate) struct Source<'a> {
    pub(crate) graph: &'a Graph,
    pub(crate) rates: &'a [Id; 3],
    /// The name of the rates' input array: `rates` (theta_dot_a) or `twist` (t_a).
    pub(crate) rates_name: &'static str,
    pub(crate) guards: &'a [Guard],
}

impl<'a> Source<'a> {
    /// Joint coordinates: the rates theta_dot_a, the pivot of J_b guarded.
    pub(crate) fn joints(d: &'a Derivation, guard: &'a [Guard; 1]) -> Self {
        Source {
            graph: &d.graph,
            rates: &d.rates,
            rates_name: "rates",
            guards: guard,
        }
    }

    /// Platform coordinates: the twist t_a, no division.
    pub(crate) fn platform(p: &'a PlatformDerivation) -> Self {
        Source {
            graph: &p.graph,
            rates: &p.rates,
            rates_name: "twist",
            guards: &[],
        }
    }
}
