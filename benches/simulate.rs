//! Forward dynamics of the paper manoeuvre on both backends (`paper/simulate/<backend>`), and
//! the time-optimal retiming of the lane change (`paper/plan/generated`, K = 400).

use std::path::Path;
use std::time::Duration;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use wmr::manoeuvre::Manoeuvre;
use wmr::reference::Reference;
use wmr::sim::dynamics::{Drive, ForwardDynamics};
use wmr::sim::integrate::{dopri5, Flow};
use wmr::sim::run::sample_times;
use wmr::sim::Options;
use wmr_derive::Vehicle;
use wmr_model::Model;

/// The computed-torque forward run (33) of the paper manoeuvre over its 60 s, Dormand-Prince
/// at the simulator's default tolerances; returns the number of right-hand-side evaluations.
fn forward(model: &dyn Model, vehicle: &Vehicle, manoeuvre: &Manoeuvre) -> usize {
    let opts = Options::default();
    let damping = wmr::sim::damping(vehicle);
    let psi0 = manoeuvre
        .initial_steering(vehicle)
        .expect("steady initial steering");
    let times = sample_times(manoeuvre.duration, opts.dt);
    let drive = Drive::ComputedTorque {
        kp: opts.kp,
        kd: opts.kd,
    };
    let mut sys = ForwardDynamics::new(model, &damping, manoeuvre, drive);
    let y0 = sys
        .initial_state(manoeuvre.pose, &psi0)
        .expect("a regular initial state");
    let outcome = dopri5(
        &mut sys,
        0.0,
        &y0,
        &times,
        opts.tolerances(),
        &mut |_, _, y| {
            black_box(y);
            Flow::Continue
        },
    );
    assert!(outcome.halt.is_none(), "the forward run stopped early");
    outcome.stats.evaluations
}

fn simulate(c: &mut Criterion) {
    let source = wmr_generated::source("paper").expect("the bundled paper vehicle");
    let vehicle =
        Vehicle::from_toml(source, Path::new("vehicles/paper.toml"), "paper").expect("valid");
    let manoeuvre = Manoeuvre::paper();
    let generated = wmr_generated::paper::ClosedForm::new();
    let reference = Reference::new(&vehicle);
    let mut group = c.benchmark_group("paper/simulate");
    group.sample_size(10);
    group.bench_function("generated", |b| {
        b.iter(|| forward(&generated, &vehicle, black_box(&manoeuvre)))
    });
    // One reference run takes most of a second: give its ten samples the time they need.
    group.measurement_time(Duration::from_secs(9));
    group.bench_function("reference", |b| {
        b.iter(|| forward(&reference, &vehicle, black_box(&manoeuvre)))
    });
    group.finish();
}

/// The plan of manoeuvres/lane_change.toml with the generated model, K = 400 (docs/model.md
/// §20): the path by arc length, the assembly of the cone program and Clarabel's solve.
fn plan(c: &mut Criterion) {
    let source = wmr_generated::source("paper").expect("the bundled paper vehicle");
    let vehicle =
        Vehicle::from_toml(source, Path::new("vehicles/paper.toml"), "paper").expect("valid");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("manoeuvres/lane_change.toml");
    let manoeuvre = Manoeuvre::from_file(file).expect("the bundled lane change");
    let generated = wmr_generated::paper::ClosedForm::new();
    let mut group = c.benchmark_group("paper/plan");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function("generated", |b| {
        b.iter(|| {
            let p =
                wmr::plan::plan(&generated, &vehicle, black_box(&manoeuvre), 400).expect("a plan");
            black_box(p.time)
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = simulate, plan
}
criterion_main!(benches);
