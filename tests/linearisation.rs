//! The growth-rate linearisation (docs/model.md §13) from the closed-form Jacobians against
//! the same by central differences of the forward dynamics, along the paper manoeuvre in
//! both coordinate systems and on both backends.

mod common;

use wmr::reference::Reference;
use wmr::sim::coordinates::{CoordinateChoice, Coordinates};
use wmr::sim::stability::{growth, numeric_jacobian};
use wmr::sim::{damping, simulate, Manoeuvre, Options};
use wmr_model::Model;

#[test]
fn the_jacobian_linearisation_matches_central_differences() {
    let v = common::paper();
    let man = Manoeuvre::paper();
    let generated = wmr_generated::model("paper").unwrap();
    let reference = Reference::new(&v);
    let models: [(&str, &dyn Model); 2] =
        [("generated", generated.as_ref()), ("reference", &reference)];
    for (choice, coordinates) in [
        (CoordinateChoice::Joints, Coordinates::Joints),
        (CoordinateChoice::Platform, Coordinates::Platform),
    ] {
        for (backend, model) in models {
            // The reference is slow: its path every 0.5 s, its linearisations every 10 s.
            let opts = Options {
                coordinates: choice,
                dt: if backend == "reference" { 0.5 } else { 0.1 },
                stability_interval: if backend == "reference" { 10.0 } else { 1.0 },
                ..Options::default()
            };
            let sim = simulate(model, &v, &man, &opts, &mut |_, _| {}).unwrap();
            assert!(
                sim.stability.len() >= 7,
                "{backend}: {}",
                sim.stability.len()
            );
            let n = v.n();
            let (mut worst_entry, mut worst_rate) = (0.0f64, 0.0f64);
            let mut report = vec![];
            for l in &sim.stability {
                let s = sim.samples.iter().find(|s| s.t == l.t).unwrap();
                let psi = &s.angles[n..];
                let numeric =
                    numeric_jacobian(coordinates, model, &damping(&v), &man, l.t, psi).unwrap();
                let closed = wmr::sim::stability::linearise(
                    coordinates,
                    model,
                    &damping(&v),
                    &man,
                    l.t,
                    psi,
                )
                .unwrap();
                assert_eq!(
                    closed.growth_rate, l.growth_rate,
                    "the simulator's own linearisation"
                );
                let by_differences = growth(l.t, numeric.clone()).unwrap();
                let entry = {
                    let mut inverse = wmr::sim::dynamics::InverseDynamics::in_coordinates(
                        coordinates,
                        model,
                        &damping(&v),
                    );
                    let p = inverse
                        .solve(&man.twist(l.t), &man.twist_dot(l.t), psi)
                        .unwrap();
                    let closed_jac = wmr::sim::linear::reduced_jacobian(
                        coordinates,
                        model,
                        psi,
                        &p.rates,
                        &p.tau,
                    )
                    .unwrap();
                    (closed_jac - &numeric).amax() / numeric.amax()
                };
                worst_entry = worst_entry.max(entry);
                worst_rate =
                    worst_rate.max((closed.growth_rate - by_differences.growth_rate).abs());
                report.push(format!(
                    "{:.0}: {:.6} / {:.6}",
                    l.t, closed.growth_rate, by_differences.growth_rate
                ));
            }
            println!(
                "{backend} {coordinates:?}: growth rates (Jacobians / differences) at t = {}",
                report.join(", ")
            );
            println!("{backend} {coordinates:?}: worst entry difference {worst_entry:.2e}, growth-rate difference {worst_rate:.2e} 1/s");
            // Central differences with h = 1e-6: ~1e-10 relative round-off and ~1e-12
            // truncation per entry (stability.rs); allow 1e-7 for the larger entries'
            // cancellation. The growth rates then agree far below the 1e-3 1/s the
            // simulator reports.
            assert!(
                worst_entry < 1e-7,
                "{backend} {coordinates:?}: {worst_entry:e}"
            );
            assert!(
                worst_rate < 1e-6,
                "{backend} {coordinates:?}: {worst_rate:e}"
            );
        }
    }
}
