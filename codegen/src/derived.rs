//! What every target of a vehicle shares: its derivation (the joint-coordinate and platform
//! derivations and the joint-coordinate Jacobian terms) and the plan of each function, each
//! made once whichever targets (f64, f32, the lanes of the batch module, C) are emitted.

use std::borrow::Cow;

use wmr_derive::expr::Graph;
use wmr_derive::mechanics::{Derivation, PlatformDerivation};
use wmr_derive::Vehicle;

use crate::jacobian::JointTerms;
use crate::order::{joint_functions, platform_specs};
use crate::plan::{Guard, Plan};
use crate::spec::{FunctionError, Source, Spec};

/// The derivations of one vehicle.
pub struct Derived {
    /// The joint-coordinate derivation, for a vehicle that names an independent set.
    pub d: Option<Derivation>,
    /// The platform-coordinate derivation.
    pub p: PlatformDerivation,
    /// The joint-coordinate Jacobian terms, for a vehicle that names an independent set.
    pub terms: Option<JointTerms>,
    /// The check of the joint derivation's pivot.
    guard: Option<[Guard; 1]>,
}

impl Derived {
    /// Derives a vehicle: the joint-coordinate derivation on this thread, the platform
    /// derivation and the Jacobian terms on another (each is a function of the vehicle
    /// alone, so the result is the same whichever finishes first).
    pub fn new(v: &Vehicle) -> Self {
        let (d, (p, terms)) = std::thread::scope(|s| {
            let other = s.spawn(|| {
                (
                    wmr_derive::mechanics::derive_platform(v),
                    JointTerms::new(v),
                )
            });
            let d = wmr_derive::mechanics::derive(v);
            let other = other
                .join()
                .unwrap_or_else(|e| std::panic::resume_unwind(e));
            (d, other)
        });
        let guard = d.as_ref().map(|d| [Guard::of(&d.pivot)]);
        Derived { d, p, terms, guard }
    }

    /// The joint-coordinate derivation, its pivot's check and the Jacobian terms, for a
    /// vehicle that names an independent set.
    pub fn joints(&self) -> Option<(&Derivation, &[Guard; 1], &JointTerms)> {
        match (&self.d, &self.guard, &self.terms) {
            (Some(d), Some(guard), Some(terms)) => Some((d, guard, terms)),
            _ => None,
        }
    }

    /// Every function a target emits, each with the graph it is emitted from.
    fn functions(&self) -> Vec<(Spec, Source<'_>)> {
        let mut out = vec![];
        if let Some((d, guard, terms)) = self.joints() {
            out.extend(joint_functions(d, guard, terms));
            out.push((
                crate::accelerations::spec(&terms.derivation),
                terms.source(),
            ));
        }
        let platform = Source::platform(&self.p);
        out.extend(platform_specs(&self.p).into_iter().map(|s| (s, platform)));
        out
    }
}

/// The plan of every function of a vehicle, by graph and name, and whether it reads the
/// rates (or why it cannot be emitted).
pub struct Plans<'a> {
    plans: Vec<(&'a Graph, &'static str, PlanResult)>,
}

type PlanResult = Result<(Plan, bool), FunctionError>;

impl<'a> Plans<'a> {
    /// Plans every function of a vehicle, on two threads; each plan is a function of its
    /// spec and graph alone, and the plans are kept in the functions' order.
    pub fn new(derived: &'a Derived) -> Self {
        let functions = derived.functions();
        let planned = crate::parallel::map(&functions, |(spec, src)| plan(spec, *src));
        let plans = functions
            .iter()
            .zip(planned)
            .map(|((spec, src), plan)| (src.graph, spec.name, plan))
            .collect();
        Plans { plans }
    }

    /// No plans made in advance: each function is planned when it is emitted.
    #[cfg(test)]
    pub fn none() -> Self {
        Plans { plans: vec![] }
    }

    /// The plan of a function, planned in advance or now.
    pub fn get(&self, spec: &Spec, src: Source) -> Result<Cow<'_, (Plan, bool)>, FunctionError> {
        let found = self
            .plans
            .iter()
            .find(|(g, name, _)| std::ptr::eq(*g, src.graph) && *name == spec.name);
        match found {
            Some((_, _, Ok(plan))) => Ok(Cow::Borrowed(plan)),
            Some((_, _, Err(e))) => Err(e.clone()),
            None => plan(spec, src).map(Cow::Owned),
        }
    }
}

/// The plan of one spec's outputs, and whether it reads the rates (an error unless declared).
fn plan(spec: &Spec, src: Source) -> Result<(Plan, bool), FunctionError> {
    let error = |reason: String| FunctionError {
        function: spec.name,
        reason,
    };
    let roots: Vec<_> = spec
        .outputs
        .iter()
        .flat_map(|(_, _, m)| m.entries().to_vec())
        .collect();
    let mut plan = Plan::new(src.graph, &roots, src.guards).map_err(|e| error(e.to_string()))?;
    // Scaled products as lets or inlined into the sums: whichever emits fewer operations.
    if let Some(in_sums) = plan.lets_inlining_scaled(src.graph) {
        let total = |p: &Plan| crate::emit::count(src.graph, p, &roots).total();
        let with_lets = total(&plan);
        let lets = std::mem::replace(&mut plan.lets, in_sums);
        if total(&plan) >= with_lets {
            plan.lets = lets;
        }
    }
    let uses_rates = src.rates.iter().any(|r| plan.uses[r.index()] > 0);
    if uses_rates && !spec.rates {
        return Err(error("reads the rates but is declared without them".into()));
    }
    Ok((plan, uses_rates))
}
