//! Per-function benchmarks of the generated code against the numeric reference.
//!
//! Ids are `<vehicle>/<function>/<backend>`; every id of one vehicle runs on the
//! same pre-drawn states (see `benches/README.md`).

use std::f64::consts::PI;
use std::path::Path;
use std::time::Duration;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr::reference::Reference;
use wmr_derive::Vehicle;
use wmr_model::{DynamicsTerms, Evaluation, Model};

/// States drawn per vehicle; each benchmark cycles through them.
const STATES: usize = 256;

/// One pre-drawn state: steering angles, independent rates and a generalized force.
struct State<const N: usize> {
    psi: [f64; N],
    rates: [f64; 3],
    tau: Vector3<f64>,
}

/// Draws states with psi in [-pi, pi], rates in [-5, 5], tau in [-10, 10], keeping those
/// where both the generated code and the reference accept the state.
fn states<const N: usize>(
    seed: u64,
    generated_ok: impl Fn(&[f64; N], &[f64; 3]) -> bool,
    reference: &Reference,
) -> Vec<State<N>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(STATES);
    let mut terms = DynamicsTerms::new(N);
    while out.len() < STATES {
        let psi: [f64; N] = std::array::from_fn(|_| rng.gen_range(-PI..=PI));
        let rates: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-5.0..=5.0));
        let tau = Vector3::from_fn(|_, _| rng.gen_range(-10.0..=10.0));
        if generated_ok(&psi, &rates) && reference.dynamics(&psi, &rates, &mut terms).is_ok() {
            out.push(State { psi, rates, tau });
        }
    }
    out
}

/// The reference model of a bundled vehicle.
fn reference(name: &str) -> Reference {
    let source = wmr_generated::source(name).expect("a bundled vehicle");
    let file = format!("vehicles/{name}.toml");
    let vehicle = Vehicle::from_toml(source, Path::new(&file), name).expect("a valid vehicle");
    Reference::new(&vehicle)
}

/// theta_ddot_a = I^-1 (C theta_dot_a + tau) by a fixed-size Cholesky factorization.
#[inline]
fn solve3(inertia: Matrix3<f64>, rhs: Vector3<f64>) -> Vector3<f64> {
    inertia
        .cholesky()
        .map(|c| c.solve(&rhs))
        .unwrap_or_else(Vector3::zeros)
}

/// The same solve by a fixed-size LU factorization with partial pivoting.
#[inline]
fn solve3_lu(inertia: Matrix3<f64>, rhs: Vector3<f64>) -> Vector3<f64> {
    inertia.lu().solve(&rhs).unwrap_or_else(Vector3::zeros)
}

/// The same solve by nalgebra's closed-form 3x3 inverse (cofactors over the determinant).
#[inline]
fn solve3_inverse(inertia: Matrix3<f64>, rhs: Vector3<f64>) -> Vector3<f64> {
    inertia
        .try_inverse()
        .map(|inv| inv * rhs)
        .unwrap_or_else(Vector3::zeros)
}

/// The same solve by LDL^T (wmr-model's `ldlt_solve3`).
#[inline]
fn solve3_ldlt(inertia: Matrix3<f64>, rhs: Vector3<f64>) -> Vector3<f64> {
    wmr_model::ldlt_solve3(&inertia, &rhs).unwrap_or_else(Vector3::zeros)
}

/// The same solve by cofactors over the determinant (wmr-model's `cofactor_solve3`).
#[inline]
fn solve3_cofactor(inertia: Matrix3<f64>, rhs: Vector3<f64>) -> Vector3<f64> {
    wmr_model::cofactor_solve3(&inertia, &rhs).unwrap_or_else(Vector3::zeros)
}

/// One way of solving I x = C theta_dot_a + tau, alone, on pre-computed systems.
fn bench_solve(
    c: &mut Criterion,
    (vehicle, id): (&str, &str),
    systems: &[(Matrix3<f64>, Vector3<f64>)],
    solve: impl Fn(Matrix3<f64>, Vector3<f64>) -> Vector3<f64>,
) {
    let mut group = c.benchmark_group(format!("{vehicle}/{id}"));
    group.bench_function("generated", |b| {
        let mut cycle = Cycle::new(systems);
        b.iter(|| {
            let (i, rhs) = cycle.next();
            solve(black_box(*i), black_box(*rhs))
        })
    });
    group.finish();
}

/// Cycles through a slice: each call returns the next element.
struct Cycle<'a, T> {
    items: &'a [T],
    next: usize,
}

impl<'a, T> Cycle<'a, T> {
    fn new(items: &'a [T]) -> Self {
        Cycle { items, next: 0 }
    }

    #[inline]
    fn next(&mut self) -> &'a T {
        let item = &self.items[self.next];
        self.next += 1;
        if self.next == self.items.len() {
            self.next = 0;
        }
        item
    }
}

/// A generated per-matrix function against the reference's `evaluate`, which forms every matrix.
fn pair<const N: usize, R>(
    c: &mut Criterion,
    (vehicle, id): (&str, &str),
    states: &[State<N>],
    reference: &Reference,
    eval: &mut Evaluation,
    generated: impl Fn(&State<N>) -> R,
) {
    let mut group = c.benchmark_group(format!("{vehicle}/{id}"));
    group.bench_function("generated", |b| {
        let mut cycle = Cycle::new(states);
        b.iter(|| generated(cycle.next()))
    });
    group.bench_function("reference", |b| {
        let mut cycle = Cycle::new(states);
        b.iter(|| {
            let s = cycle.next();
            reference.evaluate(black_box(&s.psi), black_box(&s.rates), eval)
        })
    });
    group.finish();
}

/// The emitted C's I and C theta_dot_a (through FFI), as the Rust function returns them.
type InertiaAndCRatesC<const N: usize> = fn(&[f64; N], &[f64; 3]) -> (i32, [f64; 9], [f64; 3]);

/// `wmr_paper_inertia_and_c_rates` of the emitted C, compiled by wmr-c-harness.
fn paper_inertia_and_c_rates_c(psi: &[f64; 4], rates: &[f64; 3]) -> (i32, [f64; 9], [f64; 3]) {
    let (mut inertia, mut c_rates) = ([0.0; 9], [0.0; 3]);
    // SAFETY: the arrays have the lengths the C function's parameters declare.
    let code = unsafe {
        wmr_c_harness::wmr_paper_inertia_and_c_rates(
            psi.as_ptr(),
            rates.as_ptr(),
            inertia.as_mut_ptr(),
            c_rates.as_mut_ptr(),
        )
    };
    (code, inertia, c_rates)
}

/// Central differences of the generated forward dynamics over z = (psi, rates, tau), step
/// `1e-6 max(1, |z_j|)` per input: qdd and the three blocks, for scale against the closed form.
fn central_differences<const N: usize>(
    psi: &[f64; N],
    rates: &[f64; 3],
    tau: &[f64; 3],
    qdd: impl Fn(&[f64; N], &[f64; 3], &[f64; 3]) -> Option<Vector3<f64>>,
) -> Option<(Vector3<f64>, [Vector3<f64>; 16])> {
    let mut z = [0.0; 16];
    z[..N].copy_from_slice(psi);
    z[N..N + 3].copy_from_slice(rates);
    z[N + 3..N + 6].copy_from_slice(tau);
    let at = |z: &[f64; 16]| {
        let p: [f64; N] = std::array::from_fn(|i| z[i]);
        qdd(
            &p,
            &[z[N], z[N + 1], z[N + 2]],
            &[z[N + 3], z[N + 4], z[N + 5]],
        )
    };
    let centre = at(&z)?;
    let mut cols = [Vector3::zeros(); 16];
    for (j, col) in cols.iter_mut().enumerate().take(N + 6) {
        let x = z[j];
        let h = 1e-6 * x.abs().max(1.0);
        z[j] = x + h;
        let plus = at(&z)?;
        z[j] = x - h;
        let minus = at(&z)?;
        z[j] = x;
        *col = (plus - minus) / (2.0 * h);
    }
    Some((centre, cols))
}

/// The generated dynamics step's solve (wmr-model's LDL^T, as in `batch::accelerations`).
fn solve_ldlt(inertia: &Matrix3<f64>, rhs: &Vector3<f64>) -> Option<Vector3<f64>> {
    wmr_model::ldlt_solve3(inertia, rhs)
}

/// Benchmarks one bundled vehicle: `$m` is its generated module, `$n` its number of units,
/// `$ffi` its emitted C's `inertia_and_c_rates`, if the harness compiles it.
macro_rules! vehicle_benches {
    ($c:expr, $m:ident, $n:literal, $seed:expr, $ffi:expr) => {{
        use wmr_generated::$m as gen;
        let name = stringify!($m);
        let reference = reference(name);
        let states: Vec<State<$n>> = states(
            $seed,
            |psi, rates| gen::evaluate_all(psi, rates).is_ok(),
            &reference,
        );
        let mut eval = Evaluation::new($n);
        let mut terms = DynamicsTerms::new($n);

        let (r, e) = (&reference, &mut eval);
        pair($c, (name, "g"), &states, r, e, |s| {
            gen::g(black_box(&s.psi))
        });
        pair($c, (name, "t"), &states, r, e, |s| {
            gen::t(black_box(&s.psi))
        });
        pair($c, (name, "t_dot"), &states, r, e, |s| {
            gen::t_dot(black_box(&s.psi), black_box(&s.rates))
        });
        pair($c, (name, "generalized_inertia"), &states, r, e, |s| {
            gen::generalized_inertia(black_box(&s.psi))
        });
        pair($c, (name, "c_matrix"), &states, r, e, |s| {
            gen::c_matrix(black_box(&s.psi), black_box(&s.rates))
        });

        let mut group = $c.benchmark_group(format!("{name}/inertia_and_c_rates"));
        group.bench_function("generated", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                gen::inertia_and_c_rates(black_box(&s.psi), black_box(&s.rates))
            })
        });
        // The same states rounded to f32.
        let states_f32: Vec<([f32; $n], [f32; 3])> = states
            .iter()
            .map(|s| (s.psi.map(|x| x as f32), s.rates.map(|x| x as f32)))
            .collect();
        group.bench_function("generated_f32", |b| {
            let mut cycle = Cycle::new(&states_f32);
            b.iter(|| {
                let (psi, rates) = cycle.next();
                gen::f32::inertia_and_c_rates(black_box(psi), black_box(rates))
            })
        });
        let ffi: Option<InertiaAndCRatesC<$n>> = $ffi;
        if let Some(ffi) = ffi {
            group.bench_function("c", |b| {
                let mut cycle = Cycle::new(&states);
                b.iter(|| {
                    let s = cycle.next();
                    ffi(black_box(&s.psi), black_box(&s.rates))
                })
            });
        }
        group.bench_function("reference", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                reference
                    .dynamics(black_box(&s.psi), black_box(&s.rates), &mut terms)
                    .map(|()| (terms.inertia, terms.c_rates))
            })
        });
        group.finish();

        // theta_ddot_a (33) at a state: the generated step through the platform terms, and
        // I, C theta_dot_a with the LDL^T solve.
        let mut group = $c.benchmark_group(format!("{name}/dynamics_step"));
        group.bench_function("generated", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                let tau = black_box(s.tau);
                gen::accelerations(
                    black_box(&s.psi),
                    black_box(&s.rates),
                    &[tau[0], tau[1], tau[2]],
                )
            })
        });
        group.bench_function("step_terms_only", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                gen::acceleration_terms(black_box(&s.psi), black_box(&s.rates))
                    .map(|t| (t.platform_inertia, t.c_rates, t.pa, t.turning))
            })
        });
        group.bench_function("generated_via_inertia", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                gen::inertia_and_c_rates(black_box(&s.psi), black_box(&s.rates))
                    .map(|(i, c)| solve_ldlt(&i, &(c + black_box(s.tau))))
            })
        });
        group.bench_function("reference", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                reference
                    .dynamics(black_box(&s.psi), black_box(&s.rates), &mut terms)
                    .map(|()| solve_ldlt(&terms.inertia, &(terms.c_rates + black_box(s.tau))))
            })
        });
        group.finish();

        // Four states per call (`batch`): the batches are the states taken four at a time.
        let batches: Vec<([[f64; $n]; 4], [[f64; 3]; 4], [[f64; 3]; 4])> = states
            .chunks_exact(4)
            .map(|q| {
                (
                    std::array::from_fn(|l| q[l].psi),
                    std::array::from_fn(|l| q[l].rates),
                    std::array::from_fn(|l| [q[l].tau[0], q[l].tau[1], q[l].tau[2]]),
                )
            })
            .collect();
        let mut group = $c.benchmark_group(format!("{name}/batch4_dynamics_step"));
        group.bench_function("generated", |b| {
            let mut cycle = Cycle::new(&batches);
            b.iter(|| {
                let (psi, rates, tau) = cycle.next();
                gen::batch::accelerations(black_box(psi), black_box(rates), black_box(tau))
            })
        });
        group.finish();
        let mut group = $c.benchmark_group(format!("{name}/batch4_dynamics"));
        group.bench_function("generated", |b| {
            let mut cycle = Cycle::new(&batches);
            b.iter(|| {
                let (psi, rates, _) = cycle.next();
                gen::batch::dynamics(black_box(psi), black_box(rates))
            })
        });
        group.finish();

        // Platform coordinates (docs/model.md §10): the rates are read as t_a; no P_a to invert.
        let mut group = $c.benchmark_group(format!("{name}/platform_dynamics_step"));
        group.bench_function("generated", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                gen::platform::accelerations(
                    black_box(&s.psi),
                    black_box(&s.rates),
                    black_box(&[s.tau[0], s.tau[1], s.tau[2]]),
                )
            })
        });
        group.bench_function("reference", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                reference
                    .platform_state(black_box(&s.psi), black_box(&s.rates))
                    .map(|p| solve3(p.inertia, p.c_rates + black_box(s.tau)))
            })
        });
        group.finish();

        // The forward dynamics and its Jacobians (docs/model.md §13), joint coordinates.
        let mut group = $c.benchmark_group(format!("{name}/dynamics_jacobian"));
        let tau3 = |s: &State<$n>| [s.tau[0], s.tau[1], s.tau[2]];
        group.bench_function("generated", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                gen::dynamics_jacobian(black_box(&s.psi), black_box(&s.rates), black_box(&tau3(s)))
            })
        });
        let mut jacobian = wmr_model::DynamicsJacobian::new($n);
        group.bench_function("reference", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                reference
                    .dynamics_jacobian(
                        black_box(&s.psi),
                        black_box(&s.rates),
                        black_box(&tau3(s)),
                        &mut jacobian,
                    )
                    .map(|()| jacobian.qdd)
            })
        });
        group.bench_function("finite_difference", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                central_differences::<$n>(
                    black_box(&s.psi),
                    black_box(&s.rates),
                    black_box(&tau3(s)),
                    |p, r, t| {
                        gen::dynamics(p, r)
                            .ok()
                            .and_then(|d| solve_ldlt(&d.inertia, &(d.c_rates + Vector3::from(*t))))
                    },
                )
            })
        });
        group.finish();

        // Where the time of the generated dynamics step goes.
        let mut group = $c.benchmark_group(format!("{name}/dynamics"));
        group.bench_function("generated", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                gen::dynamics(black_box(&s.psi), black_box(&s.rates))
            })
        });
        group.finish();

        // The generated code's lane-wise sin_cos of all n angles against the library's,
        // one call per unit.
        let mut group = $c.benchmark_group(format!("{name}/sin_cos"));
        group.bench_function("generated", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                let psi: [f64; $n] = *black_box(&s.psi);
                wmr_model::__private::sin_cos_array(psi)
            })
        });
        group.bench_function("std", |b| {
            let mut cycle = Cycle::new(&states);
            b.iter(|| {
                let s = cycle.next();
                let psi = black_box(&s.psi);
                let sc: [(f64, f64); $n] = std::array::from_fn(|k| psi[k].sin_cos());
                sc
            })
        });
        group.finish();

        let systems: Vec<(Matrix3<f64>, Vector3<f64>)> = states
            .iter()
            .map(|s| {
                let d = gen::dynamics(&s.psi, &s.rates).expect("a drawn state is regular");
                (d.inertia, d.c_rates + s.tau)
            })
            .collect();
        bench_solve($c, (name, "solve3"), &systems, solve3);
        bench_solve($c, (name, "solve3_lu"), &systems, solve3_lu);
        bench_solve($c, (name, "solve3_inverse"), &systems, solve3_inverse);
        bench_solve($c, (name, "solve3_ldlt"), &systems, solve3_ldlt);
        bench_solve($c, (name, "solve3_cofactor"), &systems, solve3_cofactor);
    }};
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(800))
        .measurement_time(Duration::from_millis(2500))
}

fn paper(c: &mut Criterion) {
    vehicle_benches!(c, paper, 4, 0x5eed_0004, Some(paper_inertia_and_c_rates_c));
}

fn carrier6(c: &mut Criterion) {
    vehicle_benches!(c, carrier6, 6, 0x5eed_0006, None);
}

/// The traction split of one sample (docs/model.md §12) along the accelerating turn, samples
/// in order as a run takes them, the solver kept between samples: the generated platform
/// dynamics (Q, I_P, C_P t_a), tau_P, the minimum-norm split, the contact maps and normal
/// loads, and the cone program.
fn traction(c: &mut Criterion) {
    use wmr::loads::contact::ContactModel;
    use wmr::loads::distribute::minimum_norm;
    use wmr::loads::traction::Traction;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let vehicle = Vehicle::from_file(root.join("vehicles/paper.toml")).expect("paper.toml");
    let manoeuvre =
        wmr::manoeuvre::Manoeuvre::from_file(root.join("manoeuvres/accelerating_turn.toml"))
            .expect("accelerating_turn.toml");
    let model = wmr_generated::model("paper").expect("the generated paper model");
    let opts = wmr::sim::Options {
        dt: 0.01,
        stability_interval: 1e9,
        ..wmr::sim::Options::default()
    };
    let sim = wmr::sim::simulate(model.as_ref(), &vehicle, &manoeuvre, &opts, &mut |_, _| {})
        .expect("the accelerating turn runs");
    let samples: Vec<([f64; 4], [f64; 3], [f64; 3])> = sim
        .samples
        .iter()
        .map(|s| {
            let psi = std::array::from_fn(|i| s.angles[4 + i]);
            (psi, manoeuvre.twist(s.t), manoeuvre.twist_dot(s.t))
        })
        .collect();
    let contact = ContactModel::new(&vehicle).expect("the paper vehicle has the traction keys");
    let mut split = Traction::new(&vehicle.torque_limits());
    let mut group = c.benchmark_group("paper/traction_split");
    // The cone program's data of one sample: the contact maps, Q and the minimum-norm split.
    let prepare = |psi: &[f64; 4], t_a: &[f64; 3], t_a_dot: &[f64; 3]| {
        let d = wmr_generated::paper::platform::dynamics(psi, t_a);
        let tau = d.inertia * Vector3::from(*t_a_dot) - d.c_rates;
        let q = nalgebra::DMatrix::from_column_slice(8, 3, d.q.as_slice());
        let x_mn = minimum_norm(&q.transpose(), &tau).expect("Q has full rank");
        let units = contact
            .units(psi, t_a, t_a_dot)
            .expect("wheel centres spread");
        (units, q, x_mn)
    };
    group.bench_function("generated", |b| {
        let mut cycle = Cycle::new(&samples);
        b.iter(|| {
            let (psi, t_a, t_a_dot) = cycle.next();
            let (units, q, x_mn) = prepare(black_box(psi), black_box(t_a), t_a_dot);
            split.split(&units, &q, x_mn.as_slice())
        })
    });
    // The cone program alone, on the same samples' data prepared at setup.
    let prepared: Vec<_> = samples
        .iter()
        .map(|(psi, t_a, t_a_dot)| prepare(psi, t_a, t_a_dot))
        .collect();
    group.bench_function("cone_program", |b| {
        let mut cycle = Cycle::new(&prepared);
        b.iter(|| {
            let (units, q, x_mn) = cycle.next();
            split.split(black_box(units), q, x_mn.as_slice())
        })
    });
    // The same cone programs from nothing: a fresh solver each sample, so that every program
    // runs the interior-point method (the first sample of a run, or one after a jump).
    let limits = vehicle.torque_limits();
    group.bench_function("cone_program_cold", |b| {
        let mut cycle = Cycle::new(&prepared);
        b.iter(|| {
            let (units, q, x_mn) = cycle.next();
            Traction::new(&limits).split(black_box(units), q, x_mn.as_slice())
        })
    });
    // The same cone programs in Clarabel, the general conic solver the split used before
    // (kept as the tests' reference), its solver object kept between samples.
    let mut reference =
        wmr::loads::traction_clarabel::ClarabelTraction::new(&vehicle.torque_limits());
    group.bench_function("cone_program_clarabel", |b| {
        let mut cycle = Cycle::new(&prepared);
        b.iter(|| {
            let (units, q, x_mn) = cycle.next();
            reference.split(black_box(units), q, x_mn.as_slice())
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = paper, carrier6, traction
}
criterion_main!(benches);
