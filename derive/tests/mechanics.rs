//! The derived expressions against the model's definitions, evaluated numerically.
//!
//! These checks do not reuse the derivation's own shortcuts: (V_i) is
//! evaluated from docs/model.md's formula, T^T M T and -T^T (M T_dot + W M T) from the
//! graph's T, T_dot, M and W, which are built by a separate route (body
//! twists in N components) from I and C (built in body frames).

use nalgebra::{DMatrix, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr_derive::expr::{Graph, Mat, Values};
use wmr_derive::mechanics::{derive, Derivation};
use wmr_derive::Vehicle;

fn vehicles() -> Vec<Vehicle> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../vehicles");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| Vehicle::from_file(p).unwrap())
        .collect()
}

fn num(_g: &Graph, vals: &Values, m: &Mat) -> DMatrix<f64> {
    DMatrix::from_fn(m.rows(), m.cols(), |i, j| vals.get(m.get(i, j)))
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = a.amax().max(b.amax()).max(1e-300);
    (a - b).amax() / scale
}

struct State {
    psi: Vec<f64>,
    rates: [f64; 3],
}

fn states(n: usize, count: usize, seed: u64) -> Vec<State> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| State {
            psi: (0..n)
                .map(|_| rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI))
                .collect(),
            rates: [0; 3].map(|_| rng.gen_range(-5.0..5.0)),
        })
        .collect()
}

fn values(d: &Derivation, s: &State) -> Option<Values> {
    let mut inputs = s.psi.clone();
    inputs.extend_from_slice(&s.rates);
    let v = d.graph.evaluate(&inputs);
    let ratio = v.get(d.pivot.det).powi(2) / v.get(d.pivot.scale_sq);
    (ratio > 1e-12).then_some(v)
}

/// Round-off bound for relations among O(1)-conditioned matrices built in double precision.
const TOL: f64 = 1e-11;

#[test]
fn every_wheel_gives_the_same_platform_velocity() {
    for v in vehicles() {
        let d = derive(&v).expect("bundled vehicles name an independent set");
        let mut worst: f64 = 0.0;
        for s in states(v.n(), 500, 1) {
            let Some(vals) = values(&d, &s) else { continue };
            let g = num(&d.graph, &vals, &d.g);
            // all joint rates in canonical order, then w
            let n = v.n();
            let mut q = vec![0.0; 2 * n + 1];
            for (k, j) in v.independent.unwrap().iter().enumerate() {
                q[j.canonical()] = s.rates[k];
            }
            let gb = &g * nalgebra::Vector3::from(s.rates);
            let dep: Vec<usize> = (0..2 * n)
                .filter(|c| !v.independent.unwrap().iter().any(|j| j.canonical() == *c))
                .chain([2 * n])
                .collect();
            for (r, &c) in dep.iter().enumerate() {
                q[c] = gb[r];
            }
            let w = q[2 * n];
            let vc: Vec<Vector2<f64>> = v
                .units
                .iter()
                .enumerate()
                .map(|(i, u)| {
                    let (sn, cs) = s.psi[i].sin_cos();
                    let uu = Vector2::new(cs, sn);
                    let e = Vector2::new(-sn, cs);
                    let kxa = Vector2::new(-u.axis[1], u.axis[0]);
                    u.radius * q[2 * i] * uu + u.trail * (w + q[2 * i + 1]) * e - w * kxa
                })
                .collect();
            let scale = vc[0].amax().max(1.0);
            for x in &vc[1..] {
                worst = worst.max((x - vc[0]).amax() / scale);
            }
            // H gives the same v_C
            let h = num(&d.graph, &vals, &d.h);
            let vh = &h * nalgebra::Vector3::from(s.rates);
            worst = worst.max((Vector2::new(vh[0], vh[1]) - vc[0]).amax() / scale);
        }
        println!("{}: worst (V_i) mismatch {worst:.2e}", v.name);
        assert!(worst < 1e-12, "{}: {worst}", v.name);
    }
}

#[test]
fn inertia_and_c_match_their_definitions() {
    for v in vehicles() {
        let d = derive(&v).expect("bundled vehicles name an independent set");
        let (mut wi, mut wc, mut wr, mut wg) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for s in states(v.n(), 300, 2) {
            let Some(vals) = values(&d, &s) else { continue };
            let t = num(&d.graph, &vals, &d.t);
            let td = num(&d.graph, &vals, &d.t_dot);
            let m = num(&d.graph, &vals, &d.m);
            let w = num(&d.graph, &vals, &d.w);
            let i_def = t.transpose() * &m * &t;
            let c_def = -(t.transpose() * (&m * &td + &w * &m * &t));
            let i = num(&d.graph, &vals, &d.inertia);
            let c = num(&d.graph, &vals, &d.c);
            let cr = num(&d.graph, &vals, &d.c_rates);
            let rates = DMatrix::from_column_slice(3, 1, &s.rates);
            wi = wi.max(rel(&i, &i_def));
            wc = wc.max(rel(&c, &c_def));
            wr = wr.max(rel(&cr, &(&c_def * &rates)));
            // G solves J_b G = J_a
            let ja = num(&d.graph, &vals, &d.j_a);
            let jb = num(&d.graph, &vals, &d.j_b);
            let g = num(&d.graph, &vals, &d.g);
            wg = wg.max(rel(&(&jb * &g), &ja));
        }
        println!(
            "{}: I {wi:.2e}, C {wc:.2e}, C rates {wr:.2e}, J_b G - J_a {wg:.2e}",
            v.name
        );
        assert!(wi < TOL && wc < TOL && wr < TOL && wg < TOL, "{}", v.name);
    }
}

#[test]
fn wheels_roll_without_slip_and_inertia_is_positive_definite() {
    for v in vehicles() {
        let d = derive(&v).expect("bundled vehicles name an independent set");
        let n = v.n();
        let mut worst: f64 = 0.0;
        let mut min_eig = f64::INFINITY;
        for s in states(n, 300, 3) {
            let Some(vals) = values(&d, &s) else { continue };
            let t = num(&d.graph, &vals, &d.t);
            let g = num(&d.graph, &vals, &d.g);
            let rates = nalgebra::DVector::from_column_slice(&s.rates);
            let tw = &t * &rates;
            let gb = &g * &rates;
            let mut dep = 0;
            for i in 0..n {
                // theta_dot_i: independent, or the next dependent row of G in canonical order.
                let drive = wmr_model::Joint::drive(i);
                let th = match v.independent.unwrap().iter().position(|j| *j == drive) {
                    Some(k) => s.rates[k],
                    None => {
                        dep += 1;
                        gb[dep - 1]
                    }
                };
                if !v.independent.unwrap().contains(&wmr_model::Joint::steer(i)) {
                    dep += 1;
                }
                // A T = 0: the wheel centre moves with r theta_dot u, nothing along the axle.
                let (sn, cs) = s.psi[i].sin_cos();
                let b = 6 * (2 * i + 2);
                let vx = tw[b + 3];
                let vy = tw[b + 4];
                let scale = tw.amax().max(1.0);
                worst = worst.max((vx - v.units[i].radius * th * cs).abs() / scale);
                worst = worst.max((vy - v.units[i].radius * th * sn).abs() / scale);
                worst = worst.max((-sn * vx + cs * vy).abs() / scale);
            }
            let i = num(&d.graph, &vals, &d.inertia);
            assert_eq!(i, i.transpose(), "I is symmetric by construction");
            let e = i.symmetric_eigenvalues();
            min_eig = min_eig.min(e.min() / e.max());
        }
        println!(
            "{}: worst slip {worst:.2e}, smallest eigenvalue ratio of I {min_eig:.2e}",
            v.name
        );
        assert!(worst < 1e-12, "{}: {worst}", v.name);
        assert!(min_eig > 0.0, "{}: I not positive definite", v.name);
    }
}
