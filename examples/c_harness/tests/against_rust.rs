//! The emitted C, compiled by the system C compiler, against the Rust module on 10,000
//! seeded states: the same operations in the same order, so they agree to round-off.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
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
fn state<const N: usize>(rng: &mut ChaCha8Rng) -> ([f64; N], [f64; 3]) {
    (
        std::array::from_fn(|_| rng.gen_range(-PI..PI)),
        std::array::from_fn(|_| rng.gen_range(-5.0..5.0)),
    )
}

/// Calls the C function `c::$f` on the input arrays and on fresh zeroed buffers of `BUF`
/// entries, one for each output named; binds the buffers by those names and the return
/// code as `$code`.
macro_rules! c_call {
    ($code:ident = $f:ident($($input:expr),+ => $($output:ident),+)) => {
        $(let mut $output = [0.0; BUF];)+
        let $code = unsafe { c::$f($($input.as_ptr(),)+ $($output.as_mut_ptr()),+) };
    };
}

/// The worst relative difference ([`rel`]) of the C buffers named against the fields of the
/// same names of a Rust result.
macro_rules! worst {
    ($rust:ident; $($field:ident),+) => {
        [$(rel(&$field, &$rust.$field)),+].into_iter().fold(0.0f64, f64::max)
    };
}

/// The C `evaluate_all` (`c::$f`) against the Rust one at one state: `Some(worst relative
/// difference)` of its eleven outputs, `None` where both report the state singular; a
/// verdict of only one side fails the test.
macro_rules! evaluate_all {
    ($f:ident => $($rust:ident)::+($psi:ident, $rates:ident)) => {{
        c_call!(code = $f($psi, $rates =>
            j_a, j_b, g, h, tp, tp_dot, t, t_dot, inertia, c, c_rates));
        match $($rust)::+(&$psi, &$rates) {
            Ok(e) => {
                assert_eq!(code, 0, "singular in C only at {:?}", $psi);
                Some(worst!(e; j_a, j_b, g, h, tp, tp_dot, t, t_dot, inertia, c, c_rates))
            }
            Err(_) => {
                assert_eq!(code, c::WMR_SINGULAR, "singular in Rust only at {:?}", $psi);
                None
            }
        }
    }};
}

/// The relative difference of the C platform accelerations (`c::$f`) against the Rust one at one
/// state and torques; both must accept it (I_P is positive definite at every finite state).
macro_rules! accelerations {
    ($f:ident => $($rust:ident)::+($psi:ident, $rates:ident, $tau:ident)) => {{
        c_call!(code = $f($psi, $rates, $tau => t_a_dot));
        assert_eq!(code, 0, "I_P is positive definite at every finite state");
        rel(&t_a_dot, &$($rust)::+(&$psi, &$rates, &$tau).unwrap())
    }};
}

// The bound: both compute every output by the same sequence of IEEE operations (the C is
// compiled with -ffp-contract=off, as the build script does), so they should agree bit for
// bit; 1e-13 relative leaves room for a compiler that evaluates a libm call differently.
const DOUBLE_BOUND: f64 = 1e-13;

#[test]
fn double_functions_match_the_rust_module() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let (mut worst, mut singular) = (0.0f64, 0);
    for _ in 0..STATES {
        let (psi, rates) = state::<4>(&mut rng);
        let Some(r) = evaluate_all!(wmr_paper_evaluate_all => paper::evaluate_all(psi, rates))
        else {
            singular += 1;
            continue;
        };
        worst = worst.max(r);
        c_call!(code = wmr_paper_inertia_and_c_rates(psi, rates => inertia, c_rates));
        assert_eq!(code, 0);
        let (i, cr) = paper::inertia_and_c_rates(&psi, &rates).unwrap();
        worst = worst.max(rel(&inertia, &i)).max(rel(&c_rates, &cr));
        c_call!(code = wmr_paper_platform_evaluate_all(psi, rates =>
            q, t, t_dot, inertia, c, c_rates));
        assert_eq!(code, 0, "platform functions never fail");
        let tau: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-10.0..10.0));
        let r = accelerations!(wmr_paper_platform_accelerations => paper::platform::accelerations(psi, rates, tau));
        worst = worst.max(r);
        c_call!(code = wmr_paper_accelerations(psi, rates, tau => theta_ddot_a));
        assert_eq!(code, 0, "a regular state");
        worst = worst.max(rel(
            &theta_ddot_a,
            &paper::accelerations(&psi, &rates, &tau).unwrap(),
        ));
        let p = paper::platform::evaluate_all(&psi, &rates);
        worst = worst.max(worst!(p; q, t, t_dot, inertia, c, c_rates));
        // The gravity maps of a slope and their derivatives (docs/model.md §19).
        c_call!(code = wmr_paper_platform_gravity_jacobian(psi => gravity, gravity_d_psi));
        assert_eq!(code, 0, "platform functions never fail");
        let g = paper::platform::gravity_jacobian(&psi);
        worst = worst.max(worst!(g; gravity, gravity_d_psi));
        c_call!(code = wmr_paper_gravity_jacobian(psi => gravity, gravity_d_psi));
        assert_eq!(code, 0, "a regular state");
        let g = paper::gravity_jacobian(&psi).unwrap();
        worst = worst.max(worst!(g; gravity, gravity_d_psi));
    }
    println!("paper, double: {STATES} states ({singular} singular in both), worst relative difference {worst:.2e}");
    assert!(singular < STATES / 10);
    assert!(worst <= DOUBLE_BOUND, "{worst:e}");
}

#[test]
fn six_units_match_too() {
    let mut rng = ChaCha8Rng::seed_from_u64(2025);
    let mut worst = 0.0f64;
    for _ in 0..STATES {
        let (psi, rates) = state::<6>(&mut rng);
        let tau: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-10.0..10.0));
        // carrier6's joints are damped: the damping term of the accelerations is compared too.
        let r = accelerations!(wmr_carrier6_platform_accelerations => carrier6::platform::accelerations(psi, rates, tau));
        worst = worst.max(r);
        if let Some(r) =
            evaluate_all!(wmr_carrier6_evaluate_all => carrier6::evaluate_all(psi, rates))
        {
            worst = worst.max(r);
            c_call!(code = wmr_carrier6_accelerations(psi, rates, tau => theta_ddot_a));
            assert_eq!(code, 0, "a regular state");
            let rust = carrier6::accelerations(&psi, &rates, &tau).unwrap();
            worst = worst.max(rel(&theta_ddot_a, &rust));
        }
    }
    println!("carrier6, double: worst relative difference {worst:.2e}");
    assert!(worst <= DOUBLE_BOUND, "{worst:e}");
}

#[test]
fn float_functions_match_the_rust_f32_module() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut worst = 0.0f64;
    let mut checked = 0;
    for _ in 0..STATES {
        let (psi, rates) = state::<4>(&mut rng);
        let (psi, rates) = (psi.map(|x| x as f32), rates.map(|x| x as f32));
        let tau: [f32; 3] = std::array::from_fn(|_| rng.gen_range(-10.0..10.0));
        let r = accelerations!(wmr_paper_platform_accelerations_f32 => paper::f32::platform::accelerations(psi, rates, tau));
        worst = worst.max(r);
        c_call!(code = wmr_paper_platform_dynamics_f32(psi, rates => q, inertia, c_rates));
        assert_eq!(code, 0);
        let p = paper::f32::platform::dynamics(&psi, &rates);
        worst = worst.max(worst!(p; q, inertia, c_rates));
        c_call!(code = wmr_paper_dynamics_f32(psi, rates => g, tp, inertia, c_rates));
        let Ok(d) = paper::f32::dynamics(&psi, &rates) else {
            assert_eq!(code, c::WMR_SINGULAR);
            continue;
        };
        assert_eq!(code, 0);
        worst = worst.max(worst!(d; g, tp, inertia, c_rates));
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
    let mut rng = ChaCha8Rng::seed_from_u64(2027);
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
            c_call!(code = wmr_paper_inertia_and_c_rates(psi, rates => i, cr));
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
    let nan = [f64::NAN, 0.0, 0.0, 0.0];
    c_call!(code = wmr_paper_inertia_and_c_rates(nan, [1.0f64; 3] => i, cr));
    assert_eq!(code, c::WMR_SINGULAR);
}
