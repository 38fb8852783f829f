//! Identities the numeric reference must satisfy, checked against formulas that
//! the reference does not use: finite differences along the motion, rolling
//! without slip, the velocity of C through every wheel unit, the kinetic energy
//! body by body, the power balance, invariance under a rotation about the
//! vertical. Every vehicle file in `vehicles/`, 10,000 seeded random states each.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use wmr::reference::{Reference, State, COND_LIMIT};
use wmr_derive::vehicle::WheelUnit;
use wmr_derive::Vehicle;
use wmr_model::{DynamicsTerms, Evaluation, JointKind, Layout, Model, ModelError, PathTerms};

/// Central-difference step, as the angle the fastest joint (or the heading) turns
/// through in one step. Derivatives are central differences with one Richardson
/// step, `(4 D(h/2) - D(h)) / 3`, truncation error O(step^4).
///
/// Near a singularity at angular distance delta ~ 1 / cond(J_b), the matrices built
/// on G vary on that angular scale, so for them the step is divided by cond(J_b):
/// the truncation error, relative to the derivative, is then about STEP^4 / 100
/// ~ 1e-10, and the rounding error about (rounding of the matrix ~ 1e-16 cond) /
/// (relative change over a step ~ STEP) ~ 1e-14 cond, at most 1e-8 for the skip
/// threshold cond = 1e6. Body positions are trigonometric in the angles with no
/// such amplification and use the plain step.
const STEP: f64 = 1e-2;

/// Tolerance of derivatives of matrices built on G against central differences,
/// relative to the largest entry of the derivative. The rounding estimate above is
/// an order of magnitude: measured, the worst figure per decade of cond(J_b) grows
/// from ~1e-11 (cond < 100) to ~1e-7 (cond near 1e6), printed by the tests. 1e-6
/// leaves a factor of ten over the worst, and is still five orders of magnitude
/// below what a missing term (the frame rotation w K T, say) would give.
const FD_TOL: f64 = 1e-6;

/// Tolerance of twists against differentiated body positions, relative to the
/// largest twist entry: the truncation estimate STEP^4 / 100 ~ 1e-10 times ten.
const POSITION_TOL: f64 = 1e-9;

/// Tolerance of identities that hold exactly in exact arithmetic and involve only
/// a few hundred well-scaled flops after the LU solve (backward stable, so the
/// residuals do not grow with cond(J_b)): 1e-12 relative is ~4,000 units of
/// rounding.
const EXACT_TOL: f64 = 1e-12;

/// Every accepted state of a vehicle: (checked, skipped for cond(J_b) > COND_SKIP).
fn sweep(
    r: &Reference,
    test: u64,
    mut each: impl FnMut(&[f64], &[f64; 3], &State),
) -> (usize, usize) {
    let mut rng = rng(r.name(), test);
    let (mut checked, mut skipped) = (0, 0);
    for _ in 0..STATES {
        let (psi, rates) = random_state(&mut rng, r.layout().n());
        if r.cond_jb(&psi) > COND_SKIP {
            skipped += 1;
            continue;
        }
        let s = r
            .state(&psi, &rates)
            .unwrap_or_else(|e| panic!("{}: psi {psi:?} rates {rates:?}: {e}", r.name()));
        each(&psi, &rates, &s);
        checked += 1;
    }
    assert!(
        checked > STATES / 2,
        "{}: too many states skipped",
        r.name()
    );
    (checked, skipped)
}

/// The full joint-rate vector [theta_dot_1, psi_dot_1, ..., w] from G, written
/// from docs/model.md §3 directly (independent of the reference's own split).
fn full_rates(layout: &Layout, g: &DMatrix<f64>, rates: &[f64; 3]) -> Vec<f64> {
    let n = layout.n();
    let mut q = vec![0.0; 2 * n + 1];
    for (k, j) in layout.independent().unwrap().iter().enumerate() {
        q[j.canonical()] = rates[k];
    }
    let theta_b = g * DVector::from_column_slice(rates);
    for (k, j) in layout.dependent().enumerate() {
        q[j.canonical()] = theta_b[k];
    }
    q[2 * n] = theta_b[theta_b.len() - 1];
    q
}

/// u_i and e_i at angle `angle` (docs/model.md §2).
fn u_e(angle: f64) -> ([f64; 2], [f64; 2]) {
    let (s, c) = angle.sin_cos();
    ([c, s], [-s, c])
}

/// v_C through wheel unit i, (V_i) written out, and the largest magnitude of its three terms.
fn v_c_through(
    unit: &WheelUnit,
    psi: f64,
    theta_dot: f64,
    psi_dot: f64,
    w: f64,
) -> ([f64; 2], f64) {
    let (u, e) = u_e(psi);
    let [ax, ay] = unit.axis;
    let roll = unit.radius * theta_dot;
    let trail = unit.trail * (w + psi_dot);
    let v = [
        roll * u[0] + trail * e[0] + w * ay,
        roll * u[1] + trail * e[1] - w * ax,
    ];
    let scale = roll.abs().max(trail.abs()).max(w.abs() * ax.hypot(ay));
    (v, scale)
}

/// `blockdiag(K, K, ...) X`, K = [k]x, on every 3-row block of X.
fn k_blocks(x: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(x.nrows(), x.ncols());
    for b in 0..x.nrows() / 3 {
        for c in 0..x.ncols() {
            out[(3 * b, c)] = -x[(3 * b + 1, c)];
            out[(3 * b + 1, c)] = x[(3 * b, c)];
        }
    }
    out
}

/// Rotation about the vertical by beta applied to both 3-blocks of every twist (docs/model.md §5).
fn rotate_twists(beta: f64, x: &DMatrix<f64>) -> DMatrix<f64> {
    let (s, c) = beta.sin_cos();
    let mut out = x.clone();
    for b in 0..x.nrows() / 3 {
        for col in 0..x.ncols() {
            let (px, py) = (x[(3 * b, col)], x[(3 * b + 1, col)]);
            out[(3 * b, col)] = c * px - s * py;
            out[(3 * b + 1, col)] = s * px + c * py;
        }
    }
    out
}

/// The motion at a state: steering rates, yaw rate, and the time steps for matrices
/// built on G (divided by cond(J_b)) and for body positions.
struct Motion {
    psi_dot: Vec<f64>,
    w: f64,
    h_matrix: f64,
    h_position: f64,
}

fn motion(r: &Reference, s: &State) -> Motion {
    let n = r.layout().n();
    let sp = r.split();
    let psi_dot: Vec<f64> = (0..n).map(|j| s.q[sp.steer(j)]).collect();
    let w = s.q[sp.yaw()];
    let speed = psi_dot
        .iter()
        .fold(w.abs(), |m, x| m.max(x.abs()))
        .max(1e-9);
    Motion {
        h_matrix: STEP / (speed * s.cond_jb),
        h_position: STEP / speed,
        psi_dot,
        w,
    }
}

/// psi + tau psi_dot.
fn along(psi: &[f64], psi_dot: &[f64], tau: f64) -> Vec<f64> {
    psi.iter().zip(psi_dot).map(|(p, d)| p + tau * d).collect()
}

/// d/dtau at tau = 0 of each matrix f(tau) returns: central differences with one
/// Richardson step, `(4 D(h/2) - D(h)) / 3`.
fn derivative(f: impl Fn(f64) -> Vec<DMatrix<f64>>, h: f64) -> Vec<DMatrix<f64>> {
    let central = |h: f64| {
        let (p, m) = (f(h), f(-h));
        p.iter()
            .zip(&m)
            .map(|(p, m)| (p - m) / (2.0 * h))
            .collect::<Vec<_>>()
    };
    let (coarse, fine) = (central(h), central(h / 2.0));
    coarse
        .iter()
        .zip(&fine)
        .map(|(c, f)| (f * 4.0 - c) / 3.0)
        .collect()
}

/// A 3x3 matrix as a dynamic one.
fn dyn3(m: &Matrix3<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(3, 3, m.as_slice())
}

#[test]
fn t_dot_and_tp_dot_match_central_differences_along_the_motion() {
    for v in vehicles() {
        let r = Reference::new(&v);
        let (mut wt, mut wdef, mut wtp) = (Worst::default(), Worst::default(), Worst::default());
        let mut decades = ByDecade::default();
        let (checked, skipped) = sweep(&r, 1, |psi, rates, s| {
            let m = motion(&r, s);
            let at = || format!("psi {psi:?} rates {rates:?}");
            // T in N components along the motion: heading tau w, psi + tau psi_dot.
            let d = derivative(
                |tau| {
                    vec![
                        r.state_at_heading(tau * m.w, &along(psi, &m.psi_dot, tau), rates)
                            .unwrap()
                            .t,
                    ]
                },
                m.h_matrix,
            );
            let err = rel_diff_m(&d[0], &s.t_dot);
            decades.see(s.cond_jb, err);
            wt.see(err, at);
            // docs/model.md's definition: w blockdiag(K) T + sum_j dT/dpsi_j psi_dot_j at beta = 0;
            // Tp is in B components, with no frame rotation.
            let d0 = derivative(
                |tau| {
                    let x = r.state(&along(psi, &m.psi_dot, tau), rates).unwrap();
                    vec![x.t, dyn3(&x.tp)]
                },
                m.h_matrix,
            );
            let def = k_blocks(&s.t) * m.w + &d0[0];
            wdef.see(rel_diff_m(&def, &s.t_dot), at);
            wtp.see(rel_diff_m(&d0[1], &dyn3(&s.tp_dot)), at);
        });
        println!(
            "{}: T_dot vs central differences of N-component T along the motion: worst rel {:.2e}; \
             vs w K T + dT/dpsi psi_dot: {:.2e}; Tp_dot vs differences of Tp: {:.2e} \
             ({checked} states, {skipped} skipped for cond(J_b) > {COND_SKIP:.0e})",
            v.name, wt.value, wdef.value, wtp.value
        );
        println!("{}: T_dot worst by cond(J_b): {decades}", v.name);
        for (what, worst) in [
            ("T_dot", &wt),
            ("T_dot (definition)", &wdef),
            ("Tp_dot", &wtp),
        ] {
            assert!(
                worst.value <= FD_TOL,
                "{}: {what} off by {:.3e} at {}",
                v.name,
                worst.value,
                worst.at
            );
        }
    }
}

#[test]
fn inertia_is_symmetric_positive_definite() {
    for v in vehicles() {
        let r = Reference::new(&v);
        let (mut asym, mut worst_ratio) = (Worst::default(), f64::INFINITY);
        let mut where_ratio = String::new();
        let (checked, skipped) = sweep(&r, 2, |psi, rates, s| {
            let i = s.inertia;
            asym.see(rel_diff(i.as_slice(), i.transpose().as_slice()), || {
                format!("psi {psi:?}")
            });
            let eig = nalgebra::SymmetricEigen::new(0.5 * (i + i.transpose())).eigenvalues;
            let ratio = eig.min() / eig.max();
            if ratio.is_nan() || ratio < worst_ratio {
                worst_ratio = ratio;
                where_ratio = format!("psi {psi:?} rates {rates:?} eigenvalues {eig:?}");
            }
            assert!(
                nalgebra::Cholesky::new(i).is_some(),
                "{}: I is not positive definite at psi {psi:?}: {i}",
                v.name
            );
        });
        println!(
            "{}: I symmetric to {:.2e} (rel), smallest eigenvalue / largest {:.3e} \
             ({checked} states, {skipped} skipped)",
            v.name, asym.value, worst_ratio
        );
        assert!(
            asym.value <= EXACT_TOL,
            "{}: I asymmetric at {}",
            v.name,
            asym.at
        );
        assert!(
            worst_ratio > 0.0,
            "{}: I not positive definite at {where_ratio}",
            v.name
        );
    }
}

#[test]
fn inertia_and_c_do_not_change_when_the_problem_is_rotated_about_the_vertical() {
    for v in vehicles() {
        let r = Reference::new(&v);
        let (mut wi, mut wc, mut wt, mut wtd) = Default::default();
        let mut rng = rng(&v.name, 103);
        let (checked, skipped) = sweep(&r, 3, |psi, rates, s| {
            use rand::Rng;
            let beta = rng.gen_range(-std::f64::consts::PI..=std::f64::consts::PI);
            let b = r.state_at_heading(beta, psi, rates).unwrap();
            let at = || format!("beta {beta} psi {psi:?} rates {rates:?}");
            Worst::see(
                &mut wi,
                rel_diff(b.inertia.as_slice(), s.inertia.as_slice()),
                at,
            );
            Worst::see(&mut wc, rel_diff(b.c.as_slice(), s.c.as_slice()), at);
            // T(beta) = R(beta) T(0) and the same for T_dot (docs/model.md §5).
            Worst::see(&mut wt, rel_diff_m(&b.t, &rotate_twists(beta, &s.t)), at);
            Worst::see(
                &mut wtd,
                rel_diff_m(&b.t_dot, &rotate_twists(beta, &s.t_dot)),
                at,
            );
        });
        let (wi, wc, wt, wtd): (Worst, Worst, Worst, Worst) = (wi, wc, wt, wtd);
        println!(
            "{}: at a random heading vs heading 0: I {:.2e}, C {:.2e}, T vs R T(0) {:.2e}, \
             T_dot vs R T_dot(0) {:.2e} (worst rel; {checked} states, {skipped} skipped)",
            v.name, wi.value, wc.value, wt.value, wtd.value
        );
        for (what, w) in [("I", &wi), ("C", &wc), ("T", &wt), ("T_dot", &wtd)] {
            assert!(
                w.value <= EXACT_TOL,
                "{}: {what} changes with heading by {:.3e} at {}",
                v.name,
                w.value,
                w.at
            );
        }
    }
}

#[test]
fn power_balance_without_forces() {
    // d/dt (1/2 theta_dot_a^T I theta_dot_a) = theta_dot_a^T (I theta_ddot_a + 1/2 I_dot theta_dot_a)
    // = theta_dot_a^T (C + 1/2 I_dot) theta_dot_a with tau = delta = 0, which must vanish.
    for v in vehicles() {
        let r = Reference::new(&v);
        let mut worst = Worst::default();
        let mut decades = ByDecade::default();
        let (checked, skipped) = sweep(&r, 4, |psi, rates, s| {
            let m = motion(&r, s);
            let d = derivative(
                |tau| {
                    vec![dyn3(
                        &r.state(&along(psi, &m.psi_dot, tau), rates)
                            .unwrap()
                            .inertia,
                    )]
                },
                m.h_matrix,
            );
            let i_dot = Matrix3::from_fn(|i, k| d[0][(i, k)]);
            let x = Vector3::from_column_slice(rates);
            let a = x.dot(&(s.c * x));
            let b = 0.5 * x.dot(&(i_dot * x));
            // Scale: both terms' natural size, |x|^2 times the largest entries of C and I_dot.
            let scale = x.norm_squared() * (max_abs(s.c.as_slice()) + max_abs(i_dot.as_slice()));
            decades.see(s.cond_jb, (a + b).abs() / scale);
            worst.see((a + b).abs() / scale, || {
                format!("psi {psi:?} rates {rates:?}: {a:e} + {b:e}")
            });
        });
        println!(
            "{}: power balance theta_dot^T C theta_dot + 1/2 theta_dot^T I_dot theta_dot (I_dot by central \
             differences): worst |sum| / scale {:.2e} ({checked} states, {skipped} skipped); by cond(J_b): {decades}",
            v.name, worst.value
        );
        assert!(
            worst.value <= FD_TOL,
            "{}: power balance fails at {}",
            v.name,
            worst.at
        );
    }
}

#[test]
fn every_wheel_unit_gives_the_same_platform_velocity() {
    for v in vehicles() {
        let r = Reference::new(&v);
        let layout = v.layout();
        let mut worst = Worst::default();
        let (checked, skipped) = sweep(&r, 5, |psi, rates, s| {
            let q = full_rates(&layout, &s.g, rates);
            let w = q[2 * v.n()];
            let h = &s.h * DVector::from_column_slice(rates);
            for (i, unit) in v.units.iter().enumerate() {
                let (vc, scale) = v_c_through(unit, psi[i], q[2 * i], q[2 * i + 1], w);
                let diff = (vc[0] - h[0]).abs().max((vc[1] - h[1]).abs());
                worst.see(diff / scale.max(f64::MIN_POSITIVE), || {
                    format!("unit {i} psi {psi:?} rates {rates:?}")
                });
            }
        });
        println!(
            "{}: v_C through every (V_i) with theta_dot_b = G theta_dot_a vs H theta_dot_a: worst rel {:.2e} \
             ({checked} states, {skipped} skipped)",
            v.name, worst.value
        );
        assert!(
            worst.value <= EXACT_TOL,
            "{}: (V_i) disagree at {}",
            v.name,
            worst.at
        );
    }
}

#[test]
fn wheel_twists_of_t_roll_without_slip() {
    for v in vehicles() {
        let r = Reference::new(&v);
        let layout = v.layout();
        let mut worst = Worst::default();
        let (checked, skipped) = sweep(&r, 6, |psi, _, s| {
            let scale = max_abs(s.t.as_slice());
            // Column k of T is the twist for theta_dot_a = the k-th unit vector.
            for k in 0..3 {
                let mut unit_rates = [0.0; 3];
                unit_rates[k] = 1.0;
                let q = full_rates(&layout, &s.g, &unit_rates);
                let w = q[2 * v.n()];
                for (i, unit) in v.units.iter().enumerate() {
                    let (u, e) = u_e(psi[i]);
                    let row = 6 * (2 * i + 2);
                    let col = s.t.column(k);
                    let (theta_dot, psi_dot) = (q[2 * i], q[2 * i + 1]);
                    let expected = [
                        theta_dot * e[0],
                        theta_dot * e[1],
                        w + psi_dot,
                        unit.radius * theta_dot * u[0],
                        unit.radius * theta_dot * u[1],
                        0.0,
                    ];
                    for (x, want) in expected.iter().enumerate() {
                        worst.see((col[row + x] - want).abs() / scale, || {
                            format!("wheel {i} row {x} column {k} psi {psi:?}")
                        });
                    }
                }
            }
        });
        println!(
            "{}: wheel twists in T vs rolling without slip (centre moves with r theta_dot u, none along the axle; \
             omega = (w + psi_dot) k + theta_dot e): worst rel {:.2e} ({checked} states, {skipped} skipped)",
            v.name, worst.value
        );
        assert!(worst.value <= EXACT_TOL, "{}: slip at {}", v.name, worst.at);
    }
}

/// `R_z(angle) J R_z(angle)^T` for an inertia J given in axes rotated by angle about k.
fn rotate_inertia(angle: f64, j: &Matrix3<f64>) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let rot = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    rot * j * rot.transpose()
}

/// (mass, inertia about the mass centre in N axes at heading 0) of every body, from the vehicle file.
fn bodies(v: &Vehicle, psi: &[f64]) -> Vec<(f64, Matrix3<f64>)> {
    let m3 = |a: &[[f64; 3]; 3]| Matrix3::from_fn(|r, c| a[r][c]);
    let mut out = vec![(v.platform.mass, m3(&v.platform.inertia))];
    for (unit, &p) in v.units.iter().zip(psi) {
        out.push((unit.link.mass, rotate_inertia(p, &m3(&unit.link.inertia))));
        let wh = &unit.wheel;
        let j = Matrix3::from_diagonal(&Vector3::new(
            wh.diametral_inertia,
            wh.axial_inertia,
            wh.diametral_inertia,
        ));
        out.push((wh.mass, rotate_inertia(p, &j)));
    }
    out
}

#[test]
fn kinetic_energy_body_by_body_equals_the_reduced_form() {
    for v in vehicles() {
        let r = Reference::new(&v);
        let mut worst = Worst::default();
        let (checked, skipped) = sweep(&r, 7, |psi, rates, s| {
            let x = DVector::from_column_slice(rates);
            let t = &s.t * &x;
            let mut energy = 0.0;
            for (b, (mass, inertia)) in bodies(&v, psi).iter().enumerate() {
                let omega = Vector3::new(t[6 * b], t[6 * b + 1], t[6 * b + 2]);
                let vel = Vector3::new(t[6 * b + 3], t[6 * b + 4], t[6 * b + 5]);
                energy += 0.5 * (mass * vel.norm_squared() + omega.dot(&(inertia * omega)));
            }
            let x3 = Vector3::from_column_slice(rates);
            let reduced = 0.5 * x3.dot(&(s.inertia * x3));
            // The rounding error of I is relative to its largest entry, not to its smallest eigenvalue.
            let scale = 0.5 * max_abs(s.inertia.as_slice()) * x3.norm_squared();
            worst.see((energy - reduced).abs() / scale, || {
                format!("psi {psi:?} rates {rates:?}")
            });
        });
        println!(
            "{}: kinetic energy sum of 1/2 (m |v|^2 + omega^T I omega) over bodies vs 1/2 theta_dot^T I theta_dot: \
             worst rel {:.2e} ({checked} states, {skipped} skipped)",
            v.name, worst.value
        );
        assert!(
            worst.value <= EXACT_TOL,
            "{}: energy differs at {}",
            v.name,
            worst.at
        );
    }
}

/// Position (N, x y) of every body's mass centre and its angle about k, with C at the origin.
fn placement(v: &Vehicle, c: [f64; 2], beta: f64, psi: &[f64]) -> Vec<([f64; 2], f64)> {
    let (sb, cb) = beta.sin_cos();
    let to_n = |p: [f64; 2]| [c[0] + cb * p[0] - sb * p[1], c[1] + sb * p[0] + cb * p[1]];
    let mut out = vec![(to_n(v.platform.mass_centre), beta)];
    for (unit, &p) in v.units.iter().zip(psi) {
        let (u, e) = u_e(p);
        let [ax, ay] = unit.axis;
        let [su, se] = unit.link.mass_centre;
        let link = [ax + su * u[0] + se * e[0], ay + su * u[1] + se * e[1]];
        let wheel = [ax - unit.trail * u[0], ay - unit.trail * u[1]];
        out.push((to_n(link), beta + p));
        out.push((to_n(wheel), beta + p));
    }
    out
}

#[test]
fn twists_are_the_time_derivatives_of_body_positions() {
    for v in vehicles() {
        let r = Reference::new(&v);
        let layout = v.layout();
        let mut worst = Worst::default();
        let mut rng = rng(&v.name, 108);
        let (checked, skipped) = sweep(&r, 8, |psi, rates, s| {
            use rand::Rng;
            let beta = rng.gen_range(-std::f64::consts::PI..=std::f64::consts::PI);
            let b = r.state_at_heading(beta, psi, rates).unwrap();
            let t = &b.t * DVector::from_column_slice(rates);
            let q = full_rates(&layout, &s.g, rates);
            let m = motion(&r, s);
            // C moves with v_C = H theta_dot_a (B components), rotated into N at heading beta.
            let vb = &s.h * DVector::from_column_slice(rates);
            let (sn, cs) = beta.sin_cos();
            let vn = [cs * vb[0] - sn * vb[1], sn * vb[0] + cs * vb[1]];
            // Each body's (x, y, angle) as a 3 x 1 matrix, along the motion.
            let d = derivative(
                |tau| {
                    placement(
                        &v,
                        [tau * vn[0], tau * vn[1]],
                        beta + tau * m.w,
                        &along(psi, &m.psi_dot, tau),
                    )
                    .iter()
                    .map(|(p, a)| DMatrix::from_column_slice(3, 1, &[p[0], p[1], *a]))
                    .collect()
                },
                m.h_position,
            );
            let scale = max_abs(t.as_slice());
            for (body, dp) in d.iter().enumerate() {
                let row = 6 * body;
                let mut expected = [0.0, 0.0, dp[2], dp[0], dp[1], 0.0];
                if body > 0 && body % 2 == 0 {
                    // A wheel also spins about its axle e_i at theta_dot_i.
                    let i = body / 2 - 1;
                    let (_, e) = u_e(beta + psi[i]);
                    expected[0] = q[2 * i] * e[0];
                    expected[1] = q[2 * i] * e[1];
                }
                for (x, want) in expected.iter().enumerate() {
                    worst.see((t[row + x] - want).abs() / scale, || {
                        format!("body {body} row {x} beta {beta} psi {psi:?} rates {rates:?}")
                    });
                }
            }
        });
        println!(
            "{}: twists t = T theta_dot_a at a random heading vs central differences of mass-centre \
             positions and body angles along the motion: worst rel {:.2e} ({checked} states, {skipped} skipped)",
            v.name, worst.value
        );
        assert!(
            worst.value <= POSITION_TOL,
            "{}: twist off at {}",
            v.name,
            worst.at
        );
    }
}

#[test]
fn a_singular_configuration_is_an_error_not_nan() {
    // Paper vehicle, psi = (0, 0, pi/2, 0). With theta_dot_1 = theta_dot_2 = 0 the rear wheel
    // centres stand still, so the platform, the two rear links and the ground form a four-bar
    // linkage; with both rear links along i (psi_1 = psi_2 = 0) its instantaneous motion is a
    // translation along j. With psi_dot_3 = 0, wheel 3 allows it exactly when it rolls along j,
    // psi_3 = pi/2; wheel 4 follows with its own drive and steer. So a non-zero theta_dot_b
    // solves J_b theta_dot_b = 0: J_b is singular.
    let r = Reference::new(&paper());
    let psi = [0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0];
    let cond = r.cond_jb(&psi);
    println!("paper at psi {psi:?}: cond(J_b) = {cond:.3e}");
    assert!(
        cond > COND_LIMIT,
        "cond(J_b) = {cond:e} at the singular configuration"
    );
    let rates = [1.0, -0.5, 0.3];
    let mut out = Evaluation::new(4);
    match r.evaluate(&psi, &rates, &mut out) {
        Err(ModelError::IllConditioned { cond: c, limit }) => {
            assert!(c > limit && limit == COND_LIMIT, "cond {c} limit {limit}")
        }
        other => panic!("expected IllConditioned, got {other:?}"),
    }
    let mut dyn_out = DynamicsTerms::new(4);
    assert!(matches!(
        r.dynamics(&psi, &rates, &mut dyn_out),
        Err(ModelError::IllConditioned { .. })
    ));
    // Away from it by 0.1 rad the state is fine and every number finite.
    let near = [0.0, 0.0, std::f64::consts::FRAC_PI_2 - 0.1, 0.0];
    r.evaluate(&near, &rates, &mut out).expect("regular state");
    assert!(out.c.iter().chain(out.t_dot.iter()).all(|x| x.is_finite()));
}

#[test]
fn bad_inputs_are_errors() {
    let r = Reference::new(&paper());
    let mut out = Evaluation::new(4);
    assert!(matches!(
        r.evaluate(&[0.1, 0.2, 0.3], &[1.0, 1.0, 1.0], &mut out),
        Err(ModelError::Length {
            what: "psi",
            expected: 4,
            got: 3
        })
    ));
    assert!(matches!(
        r.evaluate(&[0.1, f64::NAN, 0.3, 0.0], &[1.0, 1.0, 1.0], &mut out),
        Err(ModelError::NonFinite {
            what: "psi",
            index: 1
        })
    ));
    assert!(matches!(
        r.evaluate(&[0.1, 0.2, 0.3, 0.0], &[1.0, f64::INFINITY, 1.0], &mut out),
        Err(ModelError::NonFinite {
            what: "rates",
            index: 1
        })
    ));
    assert!(matches!(
        r.evaluate(&[0.1, 0.2, 0.3, 0.0], &[1e200, 1e200, 1e200], &mut out),
        Err(ModelError::NonFinite { .. })
    ));
    println!("paper: wrong length, NaN, infinity and overflowing rates are errors");
}

#[test]
fn dynamics_and_evaluate_agree_and_sizes_follow_the_layout() {
    for v in vehicles() {
        let r = Reference::new(&v);
        let n = v.n();
        let mut count = 0;
        let mut rng = rng(&v.name, 10);
        for _ in 0..200 {
            let (psi, rates) = random_state(&mut rng, n);
            let mut e = Evaluation::new(n);
            let mut d = DynamicsTerms::new(n);
            if r.evaluate(&psi, &rates, &mut e).is_err() {
                continue;
            }
            r.dynamics(&psi, &rates, &mut d).unwrap();
            assert_eq!(e.g, d.g);
            assert_eq!(e.tp, d.tp);
            assert_eq!(e.inertia, d.inertia);
            assert_eq!(e.c_rates, d.c_rates);
            let mut p = PathTerms::new(n);
            r.path_terms(&psi, &rates, &mut p).unwrap();
            assert_eq!((&e.g, e.tp, e.tp_dot), (&p.g, p.tp, p.tp_dot));
            assert_eq!((e.inertia, e.c_rates), (p.inertia, p.c_rates));
            let fresh = Evaluation::new(n);
            for (a, b) in [
                (&e.j_a, &fresh.j_a),
                (&e.j_b, &fresh.j_b),
                (&e.g, &fresh.g),
                (&e.h, &fresh.h),
                (&e.t, &fresh.t),
                (&e.t_dot, &fresh.t_dot),
            ] {
                assert_eq!(a.shape(), b.shape());
            }
            // Row 1 of Tp is the last row of G (w); C_rates = C theta_dot_a.
            let last = e.g.nrows() - 1;
            for k in 0..3 {
                assert_eq!(e.tp[(0, k)], e.g[(last, k)]);
            }
            assert_eq!(e.c_rates, e.c * Vector3::from_column_slice(&rates));
            count += 1;
        }
        println!(
            "{}: dynamics() equals evaluate() on {count} states; buffer shapes match",
            v.name
        );
        assert!(count > 100);
        let _ = JointKind::Drive;
    }
}
