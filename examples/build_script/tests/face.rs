//! The generated module through the crate's public face: free functions, the model type
//! and the index, with nothing but `wmr-model` in scope.

use wmr_example_build_script::tricycle;
use wmr_model::{DynamicsTerms, Model, PathTerms};

const PSI: [f64; 3] = [0.1, -0.2, 0.3];
const RATES: [f64; 3] = [1.0, 2.0, 0.5];

#[test]
fn dynamics_and_the_model_agree() {
    let d = tricycle::dynamics(&PSI, &RATES).unwrap();
    let model = tricycle::ClosedForm::new();
    let mut terms = DynamicsTerms::new(tricycle::UNITS);
    model.dynamics(&PSI, &RATES, &mut terms).unwrap();
    assert_eq!(terms.inertia, d.inertia);
    assert_eq!(terms.tp, d.tp);
    assert_eq!(terms.g.as_slice(), d.g.as_slice());
}

#[test]
fn path_terms_share_the_dynamics_values() {
    let d = tricycle::dynamics(&PSI, &RATES).unwrap();
    let mut p = PathTerms::new(tricycle::UNITS);
    tricycle::ClosedForm::new()
        .path_terms(&PSI, &RATES, &mut p)
        .unwrap();
    assert_eq!(p.tp, d.tp);
    let tp_dot = tricycle::tp_dot(&PSI, &RATES).unwrap();
    assert!((p.tp_dot - tp_dot).amax() <= 1e-12 * tp_dot.amax());
}

#[test]
fn the_index_names_the_vehicles() {
    assert_eq!(
        wmr_example_build_script::NAMES,
        ["tricycle", "tricycle_platform"]
    );
    assert!(wmr_example_build_script::source("tricycle").is_some());
    assert!(wmr_example_build_script::model("paper").is_none());
}

#[test]
fn a_vehicle_without_an_independent_set_has_platform_coordinates_only() {
    use wmr_example_build_script::{tricycle, tricycle_platform};
    use wmr_model::{Evaluation, Model, ModelError, PlatformTerms};
    assert!(tricycle_platform::INDEPENDENT.is_none());
    let psi = [0.1, -0.2, 0.3];
    let t_a = [0.2, 0.5, -0.1];
    // The same platform functions as the vehicle with a set, to the last bit: the
    // platform derivation does not depend on the set.
    let (a, b) = (
        tricycle_platform::platform::dynamics(&psi, &t_a),
        tricycle::platform::dynamics(&psi, &t_a),
    );
    assert_eq!((a.q, a.inertia, a.c_rates), (b.q, b.inertia, b.c_rates));
    let model = tricycle_platform::ClosedForm::new();
    assert!(model.layout().independent().is_none());
    let mut eval = Evaluation::new(3);
    assert_eq!(
        model.evaluate(&psi, &t_a, &mut eval),
        Err(ModelError::NoIndependentSet)
    );
    let mut terms = PlatformTerms::new(3);
    model.platform_dynamics(&psi, &t_a, &mut terms).unwrap();
    assert!(terms.inertia.iter().all(|x| x.is_finite()));
}
