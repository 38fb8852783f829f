//! The generated code allocates nothing: every free function of every bundled vehicle, and the
//! `Model` trait methods on pre-allocated buffers, run under a counting global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr_model::{DynamicsTerms, Evaluation, Model, PathTerms, PlatformEvaluation, PlatformTerms};

/// The system allocator, counting the allocations the current thread makes while counting is on.
struct Counting;

/// Allocations (alloc, alloc_zeroed, realloc) made by counting threads.
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations are counted; other threads (the test harness) are not.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

impl Counting {
    fn note(&self) {
        if COUNTING.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
    }
}

// SAFETY: every call is forwarded unchanged to `System`; counting touches no memory it returns.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        self.note();
        System.alloc(layout)
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        self.note();
        System.alloc_zeroed(layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        self.note();
        System.realloc(ptr, layout, new_size)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` with this thread's allocations counted; returns how many it made.
fn count(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

/// States per vehicle; each is evaluated by every function.
const STATES: usize = 500;

/// Calls every generated function of one vehicle module on pre-drawn states, counting
/// allocations; returns (allocations, calls that succeeded, calls made).
macro_rules! exercise {
    ($m:ident) => {{
        use wmr_generated::$m as gen;
        const N: usize = gen::UNITS;
        // Everything the measured calls use is made before counting starts.
        let mut rng = ChaCha8Rng::seed_from_u64(0x0a11_0c00 + N as u64);
        let states: Vec<([f64; N], [f64; 3])> = (0..STATES)
            .map(|_| {
                (
                    std::array::from_fn(|_| rng.gen_range(-PI..=PI)),
                    std::array::from_fn(|_| rng.gen_range(-5.0..=5.0)),
                )
            })
            .collect();
        let model = gen::ClosedForm::new();
        let dyn_model: &dyn Model = &model;
        let mut eval = Evaluation::new(N);
        let mut terms = DynamicsTerms::new(N);
        let mut path = PathTerms::new(N);
        let mut platform_eval = PlatformEvaluation::new(N);
        let mut platform_terms = PlatformTerms::new(N);
        let mut jacobian = wmr_model::DynamicsJacobian::new(N);
        let mut ok = 0usize;
        let mut calls = 0usize;
        let allocations = count(|| {
            for _ in 0..3 {
                for (psi, rates) in &states {
                    let (psi, rates) = (black_box(psi), black_box(rates));
                    black_box(gen::j_a(psi));
                    black_box(gen::j_b(psi));
                    // Platform coordinates: total functions, rates read as t_a.
                    black_box(gen::platform::q(psi));
                    black_box(gen::platform::q_dot(psi, rates));
                    black_box(gen::platform::t(psi));
                    black_box(gen::platform::t_dot(psi, rates));
                    black_box(gen::platform::generalized_inertia(psi));
                    black_box(gen::platform::c_matrix(psi, rates));
                    black_box(gen::platform::c_rates(psi, rates));
                    black_box(gen::platform::dynamics(psi, rates));
                    black_box(gen::platform::evaluate_all(psi, rates));
                    black_box(gen::platform::jacobian_terms(psi, rates));
                    let results = [
                        black_box(gen::dynamics_jacobian(psi, rates, rates)).is_ok(),
                        black_box(gen::platform::dynamics_jacobian(psi, rates, rates)).is_some(),
                        dyn_model
                            .dynamics_jacobian(psi, rates, rates, &mut jacobian)
                            .is_ok(),
                        dyn_model
                            .platform_dynamics_jacobian(psi, rates, rates, &mut jacobian)
                            .is_ok(),
                        black_box(gen::g(psi)).is_ok(),
                        black_box(gen::h(psi)).is_ok(),
                        black_box(gen::tp(psi)).is_ok(),
                        black_box(gen::tp_dot(psi, rates)).is_ok(),
                        black_box(gen::t(psi)).is_ok(),
                        black_box(gen::t_dot(psi, rates)).is_ok(),
                        black_box(gen::generalized_inertia(psi)).is_ok(),
                        black_box(gen::c_matrix(psi, rates)).is_ok(),
                        black_box(gen::c_rates(psi, rates)).is_ok(),
                        black_box(gen::inertia_and_c_rates(psi, rates)).is_ok(),
                        black_box(gen::dynamics(psi, rates)).is_ok(),
                        black_box(gen::path_terms(psi, rates)).is_ok(),
                        black_box(gen::evaluate_all(psi, rates)).is_ok(),
                        model.evaluate(psi, rates, &mut eval).is_ok(),
                        model.dynamics(psi, rates, &mut terms).is_ok(),
                        model.path_terms(psi, rates, &mut path).is_ok(),
                        dyn_model.evaluate(psi, rates, &mut eval).is_ok(),
                        dyn_model.dynamics(psi, rates, &mut terms).is_ok(),
                        dyn_model.path_terms(psi, rates, &mut path).is_ok(),
                        dyn_model.tp(psi, &mut terms).is_ok(),
                        black_box(gen::platform::accelerations(psi, rates, rates)).is_some(),
                        dyn_model
                            .platform_evaluate(psi, rates, &mut platform_eval)
                            .is_ok(),
                        dyn_model
                            .platform_dynamics(psi, rates, &mut platform_terms)
                            .is_ok(),
                    ];
                    calls += results.len() + 2;
                    ok += results.iter().filter(|r| **r).count() + 2;
                    black_box((
                        &eval,
                        &terms,
                        &path,
                        &platform_eval,
                        &platform_terms,
                        &jacobian,
                    ));
                }
            }
        });
        (allocations, ok, calls)
    }};
}

#[test]
fn generated_code_allocates_nothing() {
    assert!(!wmr_generated::NAMES.is_empty(), "no bundled vehicles");
    for name in wmr_generated::NAMES {
        let (allocations, ok, calls) = match *name {
            "paper" => exercise!(paper),
            "tricycle" => exercise!(tricycle),
            "carrier6" => exercise!(carrier6),
            other => panic!("bundled vehicle `{other}` is not covered by this test: add it"),
        };
        println!("{name}: {calls} calls, {ok} succeeded, {allocations} allocations");
        assert!(
            ok * 10 > calls * 9,
            "{name}: only {ok} of {calls} calls succeeded; the states barely exercise the code"
        );
        assert_eq!(
            allocations, 0,
            "{name}: {allocations} allocations in {calls} calls"
        );
    }
    // The counter works: a heap allocation on this thread is seen.
    let seen = count(|| {
        black_box(vec![1.0f64; 16]);
    });
    assert_eq!(seen, 1, "the counting allocator missed an allocation");
}

#[test]
fn the_controller_functions_allocate_nothing_per_call() {
    use wmr::controller::{Branch, Kinematics, Odometry};
    for name in wmr_generated::NAMES {
        let vehicle = wmr::backend::vehicle(name).unwrap();
        let n = vehicle.n();
        let k = Kinematics::new(&vehicle);
        let mut odometry = Odometry::new(&vehicle);
        let mut rng = ChaCha8Rng::seed_from_u64(0x0c0_de00 + n as u64);
        let states: Vec<(Vec<f64>, [f64; 3])> = (0..STATES)
            .map(|_| {
                let psi = (0..n).map(|_| rng.gen_range(-PI..PI)).collect();
                let t = [0; 3].map(|_| rng.gen_range(-1.0..1.0));
                (psi, t)
            })
            .collect();
        let mut q = vec![[0.0; 3]; 2 * n];
        let mut rates = vec![0.0; 2 * n];
        let mut acc = vec![0.0; 2 * n];
        let mut psi_out = vec![0.0; n];
        let mut ok = 0usize;
        let allocations = count(|| {
            for (psi, t) in &states {
                k.q_matrix(psi, &mut q).unwrap();
                k.q_dot_matrix(psi, t, &mut q).unwrap();
                k.joint_accelerations(psi, t, t, &mut acc).unwrap();
                k.joint_rates(psi, t, &mut rates).unwrap();
                black_box(k.rate_scale(psi, t).unwrap());
                ok += usize::from(k.steady_steering(t, Branch::Forward, &mut psi_out).is_ok());
                ok += usize::from(k.steady_steering_nearest(t, psi, &mut psi_out).is_ok());
                rates[0] += 0.5; // one slipping wheel: the exclusion loop runs
                black_box(odometry.update(0.01, psi, &rates).unwrap());
            }
        });
        println!("{name}: controller calls on {STATES} states, {allocations} allocations");
        assert!(ok > STATES / 2);
        assert_eq!(allocations, 0, "{name}: {allocations} allocations");
    }
}

#[test]
fn the_simulators_right_hand_side_allocates_nothing() {
    use wmr::manoeuvre::Manoeuvre;
    use wmr::sim::coordinates::Coordinates;
    use wmr::sim::dynamics::{Drive, ForwardDynamics};
    use wmr::sim::integrate::System;
    let vehicle = wmr::backend::vehicle("paper").unwrap();
    let model = wmr_generated::paper::ClosedForm::new();
    let manoeuvre = Manoeuvre::paper();
    let psi0 = manoeuvre.initial_steering(&vehicle).unwrap();
    let damping = wmr::sim::damping(&vehicle);
    for coordinates in [Coordinates::Joints, Coordinates::Platform] {
        let drive = Drive::ComputedTorque { kp: 25.0, kd: 10.0 };
        let mut sys =
            ForwardDynamics::in_coordinates(coordinates, &model, &damping, &manoeuvre, drive);
        let y = sys.initial_state(manoeuvre.pose, &psi0).unwrap();
        let mut dy = vec![0.0; sys.dim()];
        let mut ok = 0usize;
        // Every stage of the integrator is one call: 1,000 calls over the manoeuvre.
        let allocations = count(|| {
            for k in 0..1000 {
                let t = k as f64 * 0.06;
                ok += usize::from(sys.rhs(t, black_box(&y), &mut dy).is_ok());
                black_box(&dy);
            }
        });
        assert_eq!(ok, 1000, "{coordinates:?}: every call succeeds");
        assert_eq!(allocations, 0, "{coordinates:?}: {allocations} allocations");
    }
}

/// The traction split (docs/model.md §12) allocates nothing: a `Splitter` of four wheels over
/// a drifting sequence of programs (the warm start and its fallback to the interior-point
/// method both run), and `solve_split` from nothing.
#[test]
fn the_traction_split_allocates_nothing() {
    use wmr_model::traction::{dense_len, solve_split, Splitter, Wheel};
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut wheels: [Wheel<f64>; 4] = std::array::from_fn(|_| Wheel {
        columns: [[0.0; 3]; 2],
        start: [0.0; 2],
        limits: [2.0, 1.0],
        scale: [1.0, 1.0],
        offset: [0.0; 2],
        on_ground: true,
    });
    for w in wheels.iter_mut() {
        w.columns = std::array::from_fn(|_| std::array::from_fn(|_| rng.gen_range(-1.0..1.0)));
        w.start = [rng.gen_range(-0.5..0.5), rng.gen_range(-0.5..0.5)];
        w.scale = [rng.gen_range(0.5..1.5), rng.gen_range(0.5..1.5)];
    }
    let drift: Vec<[f64; 2]> = (0..4)
        .map(|_| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)])
        .collect();
    let mut splitter = Splitter::<f64, 4, { dense_len(4) }>::new();
    let (mut warm, mut cold) = (0, 0);
    let allocations = count(|| {
        for step in 0..400 {
            for (w, d) in wheels.iter_mut().zip(&drift) {
                w.start = [w.start[0] + 0.003 * d[0], w.start[1] + 0.003 * d[1]];
            }
            if step % 100 == 99 {
                splitter.reset();
            }
            if let Ok(s) = splitter.split(black_box(&wheels)) {
                if s.warm {
                    warm += 1;
                } else {
                    cold += 1;
                }
            }
        }
        let mut work = [wmr_model::traction::WheelWork::default(); 4];
        let mut dense = [0.0; dense_len(4)];
        black_box(solve_split(&wheels, &mut work, &mut dense)).ok();
    });
    assert_eq!(allocations, 0);
    assert!(warm > 300 && cold >= 4, "{warm} warm, {cold} from nothing");
}
