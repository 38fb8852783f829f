//! The emitted C, compiled by the system C compiler, against the Rust module on 10,000
//! seeded states: the same operations in the same order, so they agree to round-off.

use rand::{rngs::StdRng, Rng, SeedableRng};
use std::f64::consts::PI;
use wmr_c_harness as c;
use wmr_generated::{carrier6, paper};
use wmr_model::nalgebra::SMatrix;

const STATES: usize = 10_000;

/// Room for any output of the bundled vehicles (at most 12 x 12), so that no C function
/// can write past a buffer whatever its sizes; only the first rows x cols are compared.
const BUF: usize = 256;

/// max |c - rust| / max |rust| of a row-major C array's first rows x cols entries against
/// a matrix.
fn rel<T, const R: usize, const C: usize>(c: &[T], m: &SMatrix<T, R, C>) -> f64
where
    T: Into<f64> + Copy + wmr_model::nalgebra::Scalar,
{
    let mut diff: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for i in 0..R {
        for j in 0..C {
            let (a, b): (f64, f64) = (c[i * C + j].into(), m[(i, j)].into());
            diff = diff.max((a - b).abs());
            scale = scale.max(b.abs());
        }
    }
    diff / scale.max(f64::MIN_POSITIVE)
}

/// A seeded state: psi in [-pi, pi], rates in [-5, 5].
fn state<const N: usize>(rng: &mut StdRng) -> ([f64; N], [f64; 3]) {
    (
        std::array::from_fn(|_| rng.gen_range(-PI..PI)),
        std::array::from_fn(|_| rng.gen_range(-5.0..5.0)),
    )
}

// The bound: both compute every output by the same sequence of IEEE operations (the C is
// compiled with -ffp-contract=off, as the build script does), so they should agree bit for
// bit; 1e-13 relative leaves room for a compiler that evaluates a libm call differently.
const DOUBLE_BOUND: f64 = 1e-13;

#[test]
fn double_functions_match_the_rust_module() {
    let mut rng = StdRng::seed_from_u64(2024);
    let (mut worst, mut singular) = (0.0f64, 0);
    for _ in 0..STATES {
        let (psi, rates) = state::<4>(&mut rng);
        let (mut j_a, mut j_b, mut g, mut h) = ([0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let (mut tp, mut tp_dot, mut t, mut t_dot) =
            ([0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let (mut inertia, mut cm, mut c_rates) = ([0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let code = unsafe {
            c::wmr_paper_evaluate_all(
                psi.as_ptr(),
                rates.as_ptr(),
                j_a.as_mut_ptr(),
                j_b.as_mut_ptr(),
                g.as_mut_ptr(),
                h.as_mut_ptr(),
                tp.as_mut_ptr(),
                tp_dot.as_mut_ptr(),
                t.as_mut_ptr(),
                t_dot.as_mut_ptr(),
                inertia.as_mut_ptr(),
                cm.as_mut_ptr(),
                c_rates.as_mut_ptr(),
            )
        };
        let Ok(e) = paper::evaluate_all(&psi, &rates) else {
            assert_eq!(code, c::WMR_SINGULAR, "Singular in Rust only at {psi:?}");
            singular += 1;
            continue;
        };
        assert_eq!(code, 0, "singular in C only at {psi:?}");
        for r in [
            rel(&j_a, &e.j_a),
            rel(&j_b, &e.j_b),
            rel(&g, &e.g),
            rel(&h, &e.h),
            rel(&tp, &e.tp),
            rel(&tp_dot, &e.tp_dot),
            rel(&t, &e.t),
            rel(&t_dot, &e.t_dot),
            rel(&inertia, &e.inertia),
            rel(&cm, &e.c),
            rel(&c_rates, &e.c_rates),
        ] {
            worst = worst.max(r);
        }
        let (mut i2, mut cr2) = ([0.0; BUF], [0.0; BUF]);
        let code = unsafe {
            c::wmr_paper_inertia_and_c_rates(
                psi.as_ptr(),
                rates.as_ptr(),
                i2.as_mut_ptr(),
                cr2.as_mut_ptr(),
            )
        };
        assert_eq!(code, 0);
        let (i, cr) = paper::inertia_and_c_rates(&psi, &rates).unwrap();
        worst = worst.max(rel(&i2, &i)).max(rel(&cr2, &cr));
        let (mut q, mut pt, mut pt_dot) = ([0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let (mut pi, mut pc, mut pcr) = ([0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let code = unsafe {
            c::wmr_paper_platform_evaluate_all(
                psi.as_ptr(),
                rates.as_ptr(),
                q.as_mut_ptr(),
                pt.as_mut_ptr(),
                pt_dot.as_mut_ptr(),
                pi.as_mut_ptr(),
                pc.as_mut_ptr(),
                pcr.as_mut_ptr(),
            )
        };
        assert_eq!(code, 0, "platform functions never fail");
        let tau: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-10.0..10.0));
        let mut t_a_dot = [0.0; BUF];
        let code = unsafe {
            c::wmr_paper_platform_step(
                psi.as_ptr(),
                rates.as_ptr(),
                tau.as_ptr(),
                t_a_dot.as_mut_ptr(),
            )
        };
        assert_eq!(code, 0, "I_P is positive definite at every finite state");
        let step = paper::platform::step(&psi, &rates, &tau).unwrap();
        worst = worst.max(rel(&t_a_dot, &step));
        let p = paper::platform::evaluate_all(&psi, &rates);
        for r in [
            rel(&q, &p.q),
            rel(&pt, &p.t),
            rel(&pt_dot, &p.t_dot),
            rel(&pi, &p.inertia),
            rel(&pc, &p.c),
            rel(&pcr, &p.c_rates),
        ] {
            worst = worst.max(r);
        }
    }
    println!("paper, double: {STATES} states ({singular} singular in both), worst relative difference {worst:.2e}");
    assert!(singular < STATES / 10);
    assert!(worst <= DOUBLE_BOUND, "{worst:e}");
}

#[test]
fn six_units_match_too() {
    let mut rng = StdRng::seed_from_u64(2025);
    let mut worst = 0.0f64;
    for _ in 0..STATES {
        let (psi, rates) = state::<6>(&mut rng);
        let (mut j_a, mut j_b, mut g, mut h) = ([0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let (mut tp, mut tp_dot, mut t, mut t_dot) =
            ([0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let (mut inertia, mut cm, mut c_rates) = ([0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let code = unsafe {
            c::wmr_carrier6_evaluate_all(
                psi.as_ptr(),
                rates.as_ptr(),
                j_a.as_mut_ptr(),
                j_b.as_mut_ptr(),
                g.as_mut_ptr(),
                h.as_mut_ptr(),
                tp.as_mut_ptr(),
                tp_dot.as_mut_ptr(),
                t.as_mut_ptr(),
                t_dot.as_mut_ptr(),
                inertia.as_mut_ptr(),
                cm.as_mut_ptr(),
                c_rates.as_mut_ptr(),
            )
        };
        let tau: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-10.0..10.0));
        let mut t_a_dot = [0.0; BUF];
        let scode = unsafe {
            c::wmr_carrier6_platform_step(
                psi.as_ptr(),
                rates.as_ptr(),
                tau.as_ptr(),
                t_a_dot.as_mut_ptr(),
            )
        };
        assert_eq!(scode, 0);
        // carrier6's joints are damped: the step's damping term is compared too.
        let step = carrier6::platform::step(&psi, &rates, &tau).unwrap();
        worst = worst.max(rel(&t_a_dot, &step));
        let Ok(e) = carrier6::evaluate_all(&psi, &rates) else {
            assert_eq!(code, c::WMR_SINGULAR);
            continue;
        };
        assert_eq!(code, 0);
        for r in [
            rel(&j_a, &e.j_a),
            rel(&j_b, &e.j_b),
            rel(&g, &e.g),
            rel(&h, &e.h),
            rel(&tp, &e.tp),
            rel(&tp_dot, &e.tp_dot),
            rel(&t, &e.t),
            rel(&t_dot, &e.t_dot),
            rel(&inertia, &e.inertia),
            rel(&cm, &e.c),
            rel(&c_rates, &e.c_rates),
        ] {
            worst = worst.max(r);
        }
    }
    println!("carrier6, double: worst relative difference {worst:.2e}");
    assert!(worst <= DOUBLE_BOUND, "{worst:e}");
}

#[test]
fn float_functions_match_the_rust_f32_module() {
    let mut rng = StdRng::seed_from_u64(2026);
    let mut worst = 0.0f64;
    let mut checked = 0;
    for _ in 0..STATES {
        let (psi, rates) = state::<4>(&mut rng);
        let (psi, rates) = (psi.map(|x| x as f32), rates.map(|x| x as f32));
        let (mut g, mut tp, mut inertia, mut c_rates) =
            ([0.0; BUF], [0.0; BUF], [0.0; BUF], [0.0; BUF]);
        let code = unsafe {
            c::wmr_paper_dynamics_f32(
                psi.as_ptr(),
                rates.as_ptr(),
                g.as_mut_ptr(),
                tp.as_mut_ptr(),
                inertia.as_mut_ptr(),
                c_rates.as_mut_ptr(),
            )
        };
        let (mut q, mut pi, mut pcr) = ([0.0f32; BUF], [0.0f32; BUF], [0.0f32; BUF]);
        let pcode = unsafe {
            c::wmr_paper_platform_dynamics_f32(
                psi.as_ptr(),
                rates.as_ptr(),
                q.as_mut_ptr(),
                pi.as_mut_ptr(),
                pcr.as_mut_ptr(),
            )
        };
        assert_eq!(pcode, 0);
        let tau: [f32; 3] = std::array::from_fn(|_| rng.gen_range(-10.0..10.0));
        let mut t_a_dot = [0.0f32; BUF];
        let scode = unsafe {
            c::wmr_paper_platform_step_f32(
                psi.as_ptr(),
                rates.as_ptr(),
                tau.as_ptr(),
                t_a_dot.as_mut_ptr(),
            )
        };
        assert_eq!(scode, 0);
        let step = paper::f32::platform::step(&psi, &rates, &tau).unwrap();
        worst = worst.max(rel(&t_a_dot, &step));
        let p = paper::f32::platform::dynamics(&psi, &rates);
        worst = worst
            .max(rel(&q, &p.q))
            .max(rel(&pi, &p.inertia))
            .max(rel(&pcr, &p.c_rates));
        let Ok(d) = paper::f32::dynamics(&psi, &rates) else {
            assert_eq!(code, c::WMR_SINGULAR);
            continue;
        };
        assert_eq!(code, 0);
        worst = worst
            .max(rel(&g, &d.g))
            .max(rel(&tp, &d.tp))
            .max(rel(&inertia, &d.inertia))
            .max(rel(&c_rates, &d.c_rates));
        checked += 1;
    }
    println!("paper, float: {checked} states, worst relative difference {worst:.2e}");
    assert!(checked > STATES / 2);
    // The same float operations in the same order: equal bit for bit on IEEE hardware;
    // 1e-6 (about 8 float ulps of the largest entry) leaves room for a compiler that
    // evaluates float expressions in a wider format (FLT_EVAL_METHOD != 0).
    assert!(worst <= 1e-6, "{worst:e}");
}

/// det J_b of the paper vehicle (LU of the Rust module's J_b), a function of the angles.
fn det_jb(psi: &[f64; 4]) -> f64 {
    paper::j_b(psi).determinant()
}

#[test]
fn singular_states_are_a_return_code_where_rust_returns_singular() {
    // Roots of det J_b in psi_3 (sign change on a grid, then bisection), and states
    // approaching them: C and Rust give the same verdict and, when accepted, the same values.
    let mut rng = StdRng::seed_from_u64(2027);
    let (mut roots, mut reported) = (0, 0);
    for _ in 0..200 {
        let (mut psi, rates) = state::<4>(&mut rng);
        let at = |x: f64| {
            let mut p = psi;
            p[2] = x;
            det_jb(&p)
        };
        let grid: Vec<f64> = (0..=64).map(|k| -PI + 2.0 * PI * k as f64 / 64.0).collect();
        let Some(w) = grid.windows(2).find(|w| at(w[0]) * at(w[1]) < 0.0) else {
            continue;
        };
        let (mut lo, mut hi) = (w[0], w[1]);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if at(lo) * at(mid) <= 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        roots += 1;
        let root = 0.5 * (lo + hi);
        for offset in [0.0, 1e-14, 1e-12, 1e-9, 1e-6, 1e-3] {
            psi[2] = root + offset;
            let (mut i, mut cr) = ([0.0; BUF], [0.0; BUF]);
            let code = unsafe {
                c::wmr_paper_inertia_and_c_rates(
                    psi.as_ptr(),
                    rates.as_ptr(),
                    i.as_mut_ptr(),
                    cr.as_mut_ptr(),
                )
            };
            match paper::inertia_and_c_rates(&psi, &rates) {
                Ok((ri, rcr)) => {
                    assert_eq!(code, 0);
                    assert!(rel(&i, &ri) <= DOUBLE_BOUND && rel(&cr, &rcr) <= DOUBLE_BOUND);
                }
                Err(_) => {
                    assert_eq!(code, c::WMR_SINGULAR);
                    // Nothing is written on failure.
                    assert!(i.iter().chain(cr.iter()).all(|&x| x == 0.0));
                    reported += 1;
                }
            }
        }
    }
    println!("{roots} roots of det J_b, {reported} states reported singular");
    assert!(
        roots >= 20 && reported >= roots,
        "{roots} roots, {reported} reported"
    );
    // NaN input: the return code, not NaN.
    let (mut i, mut cr) = ([0.0; BUF], [0.0; BUF]);
    let nan = [f64::NAN, 0.0, 0.0, 0.0];
    let code = unsafe {
        c::wmr_paper_inertia_and_c_rates(
            nan.as_ptr(),
            [1.0; 3].as_ptr(),
            i.as_mut_ptr(),
            cr.as_mut_ptr(),
        )
    };
    assert_eq!(code, c::WMR_SINGULAR);
}
