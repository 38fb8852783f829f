//! One vehicle's generated module: constants, the model functions, the `Model` impl.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use wmr_derive::expr::Mat;
use wmr_derive::mechanics::Derivation;
use wmr_derive::vehicle::JointKind;
use wmr_derive::Vehicle;

use crate::emit::Emitter;
use crate::ops::Ops;
use crate::plan::{Guard, Plan};

/// A generated function's name and operation counts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FunctionStats {
    /// The function's name.
    pub name: String,
    /// Its operation counts.
    pub ops: Ops,
}

/// What a function returns: one matrix, a tuple, or a struct of named matrices.
enum Ret {
    One,
    Tuple,
    Struct(&'static str, &'static str),
}

struct Spec {
    name: &'static str,
    doc: &'static str,
    rates: bool,
    outputs: Vec<(&'static str, &'static str, Mat)>,
    ret: Ret,
}

fn specs(d: &Derivation) -> Vec<Spec> {
    let one = |name, doc, rates, field, m: &Mat| Spec {
        name,
        doc,
        rates,
        outputs: vec![(field, "", m.clone())],
        ret: Ret::One,
    };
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
            ret: Ret::Struct("Dynamics", "G, Tp, I and C theta_dot_a at one state (11, 13, 28)."),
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
            ret: Ret::Struct("All", "Every matrix of the model at one state (10-31)."),
        },
    ]
}

fn mat_type(m: &Mat) -> TokenStream {
    let r = Literal::usize_unsuffixed(m.rows());
    let c = Literal::usize_unsuffixed(m.cols());
    quote! { SMatrix<f64, #r, #c> }
}

/// The tokens of one vehicle's module and the op counts of its functions.
pub fn module(
    v: &Vehicle,
    d: &Derivation,
    source: &str,
) -> Result<(TokenStream, Vec<FunctionStats>), String> {
    let n = v.n();
    let guard = Guard {
        recip: d.pivot.recip,
        pivot: d.pivot.det,
        scale_sq: d.pivot.scale_sq,
    };
    let mut items = TokenStream::new();
    let mut stats = vec![];
    let nn = Literal::usize_unsuffixed(n);
    for spec in specs(d) {
        let roots: Vec<_> = spec
            .outputs
            .iter()
            .flat_map(|(_, _, m)| m.entries().to_vec())
            .collect();
        let plan =
            Plan::new(&d.graph, &roots, &[guard]).map_err(|e| format!("{}: {e}", spec.name))?;
        let uses_rates = d.rates.iter().any(|r| plan.uses[r.index()] > 0);
        if uses_rates != spec.rates && uses_rates {
            return Err(format!(
                "{} reads the rates but is declared without them",
                spec.name
            ));
        }
        let mut em = Emitter::new(&d.graph, &plan);
        let body = em.statements("J_b (det P_a, Tp = P_a^-1)");
        let mut values = vec![];
        let mut types = vec![];
        for (_, _, m) in &spec.outputs {
            // Column-major storage of nalgebra.
            let cols: Vec<TokenStream> = (0..m.cols())
                .map(|j| {
                    let col: Vec<TokenStream> =
                        (0..m.rows()).map(|i| em.expr(m.get(i, j))).collect();
                    quote! { [#(#col),*] }
                })
                .collect();
            let ty = mat_type(m);
            values.push(quote! { SMatrix::from_array_storage(ArrayStorage([#(#cols),*])) });
            types.push(ty);
        }
        let ops = em.ops;
        stats.push(FunctionStats {
            name: spec.name.to_string(),
            ops,
        });
        let fallible = !plan.guards.is_empty();
        let (ret_ty, ret_val) = match &spec.ret {
            Ret::One => (types[0].clone(), values[0].clone()),
            Ret::Tuple => (quote! { (#(#types),*) }, quote! { (#(#values),*) }),
            Ret::Struct(sname, sdoc) => {
                let sname = format_ident!("{}", sname);
                let fields: Vec<_> = spec
                    .outputs
                    .iter()
                    .map(|(f, _, _)| format_ident!("{}", f))
                    .collect();
                let docs: Vec<String> = spec
                    .outputs
                    .iter()
                    .map(|(_, doc, _)| format!(" {doc}"))
                    .collect();
                let sdoc = format!(" {sdoc}");
                items.extend(quote! {
                    #[doc = #sdoc]
                    #[derive(Debug, Clone, Copy, PartialEq)]
                    pub struct #sname { #( #[doc = #docs] pub #fields: #types, )* }
                });
                (
                    quote! { #sname },
                    quote! { #sname { #( #fields: #values, )* } },
                )
            }
        };
        let (ret_ty, ret_val) = if fallible {
            (
                quote! { Result<#ret_ty, Singular> },
                quote! { Ok(#ret_val) },
            )
        } else {
            (ret_ty, ret_val)
        };
        let name = format_ident!("{}", spec.name);
        let doc1 = format!(" {}", spec.doc);
        let doc2 = format!(" Operations: {ops}.");
        let err_doc = if fallible {
            " Returns `Singular` where J_b is singular or ill-conditioned: |det P_a| below 1e-12 of the product of its row norms."
        } else {
            " Never fails; the inputs must be finite."
        };
        let rates_arg = if spec.rates {
            if uses_rates {
                quote! { , rates: &[f64; 3] }
            } else {
                quote! { , _rates: &[f64; 3] }
            }
        } else {
            quote! {}
        };
        items.extend(quote! {
            #[doc = #doc1]
            #[doc = ""]
            #[doc = #doc2]
            #[doc = #err_doc]
            #[inline]
            pub fn #name(psi: &[f64; #nn] #rates_arg) -> #ret_ty {
                #body
                #ret_val
            }
        });
    }
    let name = &v.name;
    let names: Vec<&str> = v.units.iter().map(|u| u.name.as_str()).collect();
    let independent: Vec<TokenStream> = v
        .independent
        .iter()
        .map(|j| {
            let u = Literal::usize_unsuffixed(j.unit);
            match j.kind {
                JointKind::Drive => quote! { Joint::drive(#u) },
                JointKind::Steer => quote! { Joint::steer(#u) },
            }
        })
        .collect();
    let ratio_sq: TokenStream = format!(
        "{:e}",
        crate::emit::SINGULAR_RATIO * crate::emit::SINGULAR_RATIO
    )
    .parse()
    .map_err(|e| format!("ratio literal: {e}"))?;
    let header = quote! {
        use nalgebra::{ArrayStorage, SMatrix};
        use wmr_model::{check_state, sin_cos, DynamicsTerms, Evaluation, Joint, Layout, ModelError, Singular};

        /// The vehicle's name.
        pub const NAME: &str = #name;
        /// Number of wheel units n.
        pub const UNITS: usize = #nn;
        /// The wheel units' names, in unit order.
        pub const UNIT_NAMES: [&str; #nn] = [#(#names),*];
        /// theta_dot_a: the independent joints, in the vehicle file's order.
        pub const INDEPENDENT: [Joint; 3] = [#(#independent),*];
        /// The vehicle file this module was generated from.
        pub const SOURCE: &str = #source;
        /// det^2 below this fraction of the squared row-norm product is reported as `Singular`.
        pub const SINGULAR_RATIO_SQ: f64 = #ratio_sq;
    };
    let model = quote! {
        /// This vehicle as a [`wmr_model::Model`].
        #[derive(Debug, Clone)]
        pub struct Model {
            layout: Layout,
        }

        impl Model {
            /// The model, with its joint layout.
            pub fn new() -> Self {
                Model {
                    layout: Layout::new(UNIT_NAMES.iter().map(|s| s.to_string()).collect(), INDEPENDENT),
                }
            }
        }

        impl Default for Model {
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

        impl wmr_model::Model for Model {
            fn name(&self) -> &str {
                NAME
            }

            fn layout(&self) -> &Layout {
                &self.layout
            }

            fn evaluate(&self, psi: &[f64], rates: &[f64; 3], out: &mut Evaluation) -> Result<(), ModelError> {
                let psi = angles(&self.layout, psi, rates)?;
                if !out.fits(UNITS) {
                    return Err(ModelError::Length { what: "evaluation buffer (units)", expected: UNITS, got: out.units() });
                }
                let a = evaluate_all(&psi, rates)?;
                out.j_a.copy_from(&a.j_a);
                out.j_b.copy_from(&a.j_b);
                out.g.copy_from(&a.g);
                out.h.copy_from(&a.h);
                out.tp = a.tp;
                out.tp_dot = a.tp_dot;
                out.t.copy_from(&a.t);
                out.t_dot.copy_from(&a.t_dot);
                out.i = a.inertia;
                out.c = a.c;
                out.c_rates = a.c_rates.column(0).into_owned();
                Ok(())
            }

            fn dynamics(&self, psi: &[f64], rates: &[f64; 3], out: &mut DynamicsTerms) -> Result<(), ModelError> {
                let psi = angles(&self.layout, psi, rates)?;
                if !out.fits(UNITS) {
                    return Err(ModelError::Length { what: "dynamics buffer (units)", expected: UNITS, got: out.units() });
                }
                let d = dynamics(&psi, rates)?;
                out.g.copy_from(&d.g);
                out.tp = d.tp;
                out.i = d.inertia;
                out.c_rates = d.c_rates.column(0).into_owned();
                Ok(())
            }
        }
    };
    Ok((quote! { #header #items #model }, stats))
}
