//! One generated function: the plan of its spec, its body, return type and doc, and the
//! batch module over the scalar `dynamics` and `acceleration_terms`.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use wmr_derive::expr::Mat;
use wmr_derive::mechanics::Derivation;

use crate::batch;
use crate::derived::Plans;
use crate::emit::Emitter;
use crate::flat::{Bodies, EmitFault, Flat, IntoTokens};
use crate::layout::Tail;
use crate::ops::Ops;
use crate::plan::Guard;
pub(crate) use crate::spec::FunctionError;
use crate::spec::{specs, Ret, Source, Spec};
use crate::target::{Precision, Printer, Rust, RustLanes};

/// A generated function's name and operation counts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FunctionStats {
    /// The function's name.
    pub name: String,
    /// Its operation counts.
    pub ops: Ops,
}

/// What a `Singular` from the pivot of J_b names.
pub(crate) const SINGULAR_WHAT: &str = "J_b (det P_a, Tp = P_a^-1)";

/// The f64 Rust target.
pub(crate) const RUST_F64: Rust = Rust(Precision::F64);

fn mat_type(m: &Mat, s: &TokenStream) -> TokenStream {
    let r = Literal::usize_unsuffixed(m.rows());
    let c = Literal::usize_unsuffixed(m.cols());
    quote! { SMatrix<#s, #r, #c> }
}

/// The emitted body of one function: statements, output values and what they need.
struct Body {
    statements: TokenStream,
    /// Each output's entries.
    entries: Vec<Entries>,
    types: Vec<TokenStream>,
    ops: Ops,
    fallible: bool,
    uses_rates: bool,
}

/// Plans and emits one spec's statements and output matrices through a Rust printer
/// whose scalar type is `scalar`: the token printer `t`, or on the fast path of `bodies`
/// the flat printer over it (`lets` spells the lets' literals).
#[allow(clippy::too_many_arguments)]
fn body<P>(
    spec: &Spec,
    src: Source,
    t: P,
    lets: Rust,
    scalar: &TokenStream,
    plans: &Plans,
    bodies: &mut Bodies,
) -> Result<Body, FunctionError>
where
    P: Printer<Code = TokenStream, Stmts = TokenStream> + Copy,
{
    if bodies.is_fast() {
        let flat = Flat {
            spelling: lets,
            statements: t,
        };
        body_through(spec, src, flat, scalar, plans, bodies)
    } else {
        body_through(spec, src, t, scalar, plans, bodies)
    }
}

/// [`body`] through the printer `t`.
fn body_through<P>(
    spec: &Spec,
    src: Source,
    t: P,
    scalar: &TokenStream,
    plans: &Plans,
    bodies: &mut Bodies,
) -> Result<Body, FunctionError>
where
    P: Printer,
    P::Code: Entry,
    P::Stmts: IntoTokens,
{
    let error = |reason: EmitFault| FunctionError {
        function: spec.name,
        reason: reason.to_string(),
    };
    let planned = plans.get(spec, src)?;
    let (plan, uses_rates) = (&planned.0, planned.1);
    let mut em = Emitter::new(src.graph, plan, t).reading(src.rates_name);
    let statements = em
        .statements(SINGULAR_WHAT)
        .into_tokens(bodies)
        .map_err(error)?;
    let mut entries = vec![];
    let mut types = vec![];
    for (_, _, m) in &spec.outputs {
        // Column-major storage of nalgebra.
        let cols: Vec<Vec<P::Code>> = (0..m.cols())
            .map(|j| (0..m.rows()).map(|i| em.expr(m.get(i, j))).collect())
            .collect();
        entries.push(Entry::entries(cols));
        types.push(mat_type(m, scalar));
    }
    Ok(Body {
        statements,
        entries,
        types,
        ops: em.ops,
        fallible: !plan.guards.is_empty(),
        uses_rates,
    })
}

/// One output's entries, column by column: tokens, or flat text on the fast path.
enum Entries {
    Tokens(Vec<Vec<TokenStream>>),
    Text(Vec<Vec<String>>),
}

/// An expression of a printer as an entry of an output matrix.
trait Entry: Sized {
    /// The entries of one output, column by column.
    fn entries(columns: Vec<Vec<Self>>) -> Entries;
}

impl Entry for TokenStream {
    fn entries(columns: Vec<Vec<Self>>) -> Entries {
        Entries::Tokens(columns)
    }
}

impl Entry for String {
    fn entries(columns: Vec<Vec<Self>>) -> Entries {
        Entries::Text(columns)
    }
}

impl Body {
    /// Each output's value: `SMatrix::from_array_storage(ArrayStorage([[..], ..]))`.
    fn values(&self) -> Result<Vec<TokenStream>, EmitFault> {
        let value = |cols: Vec<TokenStream>| {
            quote! { SMatrix::from_array_storage(ArrayStorage([#(#cols),*])) }
        };
        let column = |col: &[TokenStream]| quote! { [#(#col),*] };
        self.entries
            .iter()
            .map(|e| match e {
                Entries::Tokens(cols) => Ok(value(cols.iter().map(|c| column(c)).collect())),
                Entries::Text(cols) => {
                    let mut tokens = Vec::with_capacity(cols.len());
                    for col in cols {
                        let col = col
                            .iter()
                            .map(|x| crate::flat::tokens(x))
                            .collect::<Result<Vec<_>, _>>()?;
                        tokens.push(column(&col));
                    }
                    Ok(value(tokens))
                }
            })
            .collect()
    }

    /// What the function returns, with flat text entries, for the layout of its tail.
    fn tail(&self, spec: &Spec) -> Option<Tail> {
        let matrices = self
            .entries
            .iter()
            .map(|e| match e {
                Entries::Text(cols) => Some(Tail::Matrix(cols.clone())),
                Entries::Tokens(_) => None,
            })
            .collect::<Option<Vec<Tail>>>()?;
        let value = match &spec.ret {
            Ret::One => matrices.into_iter().next()?,
            Ret::Tuple => Tail::Tuple(matrices),
            Ret::Struct(sname, _) | Ret::Model(sname, _, _) => Tail::Struct(
                sname.to_string(),
                spec.outputs
                    .iter()
                    .zip(matrices)
                    .map(|((f, _, _), m)| (f.to_string(), m))
                    .collect(),
            ),
        };
        Some(if self.fallible {
            Tail::Ok(Box::new(value))
        } else {
            value
        })
    }
}

/// What a function returns and how: (struct declaration if any, return type, return value);
/// on the fast path of `bodies` the value is laid out apart and spliced in.
fn return_type(
    spec: &Spec,
    body: &Body,
    (scalar, units): (&TokenStream, usize),
    bodies: &mut Bodies,
) -> Result<(TokenStream, TokenStream, TokenStream), EmitFault> {
    let tail = body.tail(spec).filter(|_| bodies.is_fast());
    let values = match tail {
        Some(_) => vec![],
        None => body.values()?,
    };
    let types = &body.types;
    let (item, ty, val) = match &spec.ret {
        Ret::One => (
            quote! {},
            types[0].clone(),
            values.first().cloned().unwrap_or_default(),
        ),
        Ret::Tuple => (
            quote! {},
            quote! { (#(#types),*) },
            quote! { (#(#values),*) },
        ),
        Ret::Struct(sname, sdoc) | Ret::Model(sname, _, sdoc) => {
            let sname = format_ident!("{}", sname);
            let fields: Vec<_> = spec
                .outputs
                .iter()
                .map(|(f, _, _)| format_ident!("{}", f))
                .collect();
            let sdoc = format!(" {sdoc}");
            let item = match &spec.ret {
                Ret::Model(_, model, _) => {
                    let (model, nn) =
                        (format_ident!("{}", model), Literal::usize_unsuffixed(units));
                    quote! {
                        #[doc = #sdoc]
                        pub type #sname = ::wmr_model::#model<#scalar, #nn>;
                    }
                }
                _ => {
                    let docs = spec.outputs.iter().map(|(_, doc, _)| format!(" {doc}"));
                    quote! {
                        #[doc = #sdoc]
                        #[derive(Debug, Clone, Copy, PartialEq)]
                        pub struct #sname { #( #[doc = #docs] pub #fields: #types, )* }
                    }
                }
            };
            (
                item,
                quote! { #sname },
                quote! { #sname { #( #fields: #values, )* } },
            )
        }
    };
    let (ty, val) = if body.fallible {
        (quote! { Result<#ty, Singular> }, quote! { Ok(#val) })
    } else {
        (ty, val)
    };
    let val = match tail {
        Some(tail) => bodies.tail(tail),
        None => val,
    };
    Ok((item, ty, val))
}

/// The outputs of a spec's body (their values `values`) as the batch module reads them.
fn batch_outputs<'a>(spec: &'a Spec, values: &'a [TokenStream]) -> Vec<batch::Output<'a>> {
    spec.outputs
        .iter()
        .zip(values)
        .map(|((field, _, m), value)| batch::Output {
            field,
            rows: m.rows(),
            cols: m.cols(),
            value,
        })
        .collect()
}

/// The batch module (four states per call) from the scalar `dynamics` and `acceleration_terms` specs.
pub(crate) fn batch_module(
    d: &Derivation,
    guard: &[Guard; 1],
    terms: (&Spec, Source),
    units: usize,
    plans: &Plans,
    bodies: &mut Bodies,
) -> Result<TokenStream, FunctionError> {
    let spec = specs(d)
        .into_iter()
        .find(|s| s.name == "dynamics")
        .expect("a dynamics spec");
    let lanes = quote! { f64x2 };
    let terms_body = body(terms.0, terms.1, RustLanes, RUST_F64, &lanes, plans, bodies)?;
    let body = body(
        &spec,
        Source::joints(d, guard),
        RustLanes,
        RUST_F64,
        &lanes,
        plans,
        bodies,
    )?;
    let error = |function| {
        move |fault: EmitFault| FunctionError {
            function,
            reason: fault.to_string(),
        }
    };
    let values = body.values().map_err(error(spec.name))?;
    let terms_values = terms_body.values().map_err(error(terms.0.name))?;
    let outputs = batch_outputs(&spec, &values);
    let terms_outputs = batch_outputs(terms.0, &terms_values);
    let lanes = |statements, outputs| batch::Lanes {
        statements,
        outputs,
    };
    batch::module(
        units,
        &lanes(&body.statements, &outputs),
        &lanes(&terms_body.statements, &terms_outputs),
    )
    .map_err(|e| FunctionError {
        function: "batch",
        reason: e.to_string(),
    })
}

/// One spec as items: its return struct (if any) and the documented function, `#[inline]`.
pub(crate) fn function(
    spec: &Spec,
    src: Source,
    units: usize,
    t: Rust,
    plans: &Plans,
    bodies: &mut Bodies,
) -> Result<(TokenStream, FunctionStats), FunctionError> {
    function_inlined(spec, src, units, t, quote! { #[inline] }, plans, bodies)
}

/// [`function`] with the given inlining attribute.
pub(crate) fn function_inlined(
    spec: &Spec,
    src: Source,
    units: usize,
    t: Rust,
    inline: TokenStream,
    plans: &Plans,
    bodies: &mut Bodies,
) -> Result<(TokenStream, FunctionStats), FunctionError> {
    let s = t.scalar();
    let body = body(spec, src, t, t, &s, plans, bodies)?;
    let (item, ret_ty, ret_val) =
        return_type(spec, &body, (&s, units), bodies).map_err(|reason| FunctionError {
            function: spec.name,
            reason: reason.to_string(),
        })?;
    let name = format_ident!("{}", spec.name);
    let nn = Literal::usize_unsuffixed(units);
    let doc1 = format!(" {}", spec.doc);
    let doc2 = format!(" Operations: {}.", body.ops);
    let ratio = match t.0 {
        Precision::F64 => wmr_model::SINGULAR_RATIO,
        Precision::F32 => wmr_model::SINGULAR_RATIO_F32,
    };
    let err_doc = if body.fallible {
        format!(
            " Returns `Singular` where J_b is singular or ill-conditioned: |det P_a| below {ratio:e} of the product of its row norms."
        )
    } else {
        " Never fails; the inputs must be finite.".to_string()
    };
    let rates = quote::format_ident!("{}", src.rates_name);
    let unused = quote::format_ident!("_{}", src.rates_name);
    let rates_arg = match (spec.rates, body.uses_rates) {
        (true, true) => quote! { , #rates: &[#s; 3] },
        (true, false) => quote! { , #unused: &[#s; 3] },
        (false, _) => quote! {},
    };
    let statements = &body.statements;
    let tokens = quote! {
        #item
        #[doc = #doc1]
        #[doc = ""]
        #[doc = #doc2]
        #[doc = #err_doc]
        #inline
        pub fn #name(psi: &[#s; #nn] #rates_arg) -> #ret_ty {
            #statements
            #ret_val
        }
    };
    let stats = FunctionStats {
        name: spec.name.to_string(),
        ops: body.ops,
    };
    Ok((tokens, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use wmr_derive::Vehicle;

    const TRICYCLE: &str = include_str!("../../vehicles/tricycle.toml");

    fn derivation() -> Derivation {
        let v = Vehicle::from_toml(TRICYCLE, "tricycle.toml".as_ref(), "tricycle").unwrap();
        wmr_derive::mechanics::derive(&v).expect("the tricycle names an independent set")
    }

    #[test]
    fn a_function_reading_undeclared_rates_is_an_error() {
        let d = derivation();
        let spec = Spec {
            name: "c_rates_without_rates",
            doc: "",
            rates: false,
            outputs: vec![("c_rates", "", d.c_rates.clone())],
            ret: Ret::One,
        };
        let e = function(
            &spec,
            Source::joints(&d, &[Guard::of(&d.pivot)]),
            3,
            RUST_F64,
            &Plans::none(),
            &mut Bodies::new(false),
        )
        .err()
        .unwrap();
        assert_eq!(e.function, "c_rates_without_rates");
        assert!(e.reason.contains("rates"), "{}", e.reason);
    }

    #[test]
    fn a_struct_return_declares_its_struct_and_wraps_fallible_values() {
        let d = derivation();
        let specs = specs(&d);
        let spec = specs.iter().find(|s| s.name == "path_terms").unwrap();
        let guard = [Guard::of(&d.pivot)];
        let body = body(
            spec,
            Source::joints(&d, &guard),
            RUST_F64,
            RUST_F64,
            &quote! { f64 },
            &Plans::none(),
            &mut Bodies::new(false),
        )
        .unwrap();
        assert!(body.fallible && body.uses_rates);
        let (item, ty, val) =
            return_type(spec, &body, (&quote! { f64 }, 3), &mut Bodies::new(false)).unwrap();
        assert!(item.to_string().contains("pub struct PathTerms"));
        assert_eq!(ty.to_string(), "Result < PathTerms , Singular >");
        assert!(val.to_string().starts_with("Ok (PathTerms {"));
    }
}
