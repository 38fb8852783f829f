//! The compiled generated code against the expression graph it came from
//! (emission and CSE preserve values), and where it reports `Singular`.

use nalgebra::{DMatrix, SMatrix};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use wmr_derive::expr::Mat;
use wmr_derive::mechanics::derive;
use wmr_derive::Vehicle;
use wmr_generated::paper;

fn vehicle(name: &str) -> Vehicle {
    let path = format!("vehicles/{name}.toml");
    Vehicle::from_toml(wmr_generated::source(name).unwrap(), path.as_ref(), name).unwrap()
}

fn rel<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &DMatrix<f64>) -> f64 {
    let a = DMatrix::from_fn(R, C, |i, j| a[(i, j)]);
    (&a - b).amax() / a.amax().max(b.amax()).max(1e-300)
}

#[test]
fn emitted_code_evaluates_to_the_graph_values() {
    let v = vehicle("paper");
    let d = derive(&v).expect("paper names an independent set");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for _ in 0..2000 {
        let psi: [f64; 4] = [0; 4].map(|_| rng.gen_range(-PI..PI));
        let rates: [f64; 3] = [0; 3].map(|_| rng.gen_range(-5.0..5.0));
        let Ok(all) = paper::evaluate_all(&psi, &rates) else {
            continue;
        };
        let mut inputs = psi.to_vec();
        inputs.extend_from_slice(&rates);
        let vals = d.graph.evaluate(&inputs);
        let num = |m: &Mat| DMatrix::from_fn(m.rows(), m.cols(), |i, j| vals.get(m.get(i, j)));
        for e in [
            rel(&all.j_a, &num(&d.j_a)),
            rel(&all.j_b, &num(&d.j_b)),
            rel(&all.g, &num(&d.g)),
            rel(&all.h, &num(&d.h)),
            rel(&all.tp, &num(&d.tp)),
            rel(&all.tp_dot, &num(&d.tp_dot)),
            rel(&all.t, &num(&d.t)),
            rel(&all.t_dot, &num(&d.t_dot)),
            rel(&all.inertia, &num(&d.inertia)),
            rel(&all.c, &num(&d.c)),
            rel(&all.c_rates, &num(&d.c_rates)),
        ] {
            worst = worst.max(e);
        }
        // The single-purpose functions agree with the fused one bit for bit or to round-off.
        let (i, cr) = paper::inertia_and_c_rates(&psi, &rates).unwrap();
        let dy = paper::dynamics(&psi, &rates).unwrap();
        worst = worst
            .max(rel(&i, &num(&d.inertia)))
            .max(rel(&cr, &num(&d.c_rates)));
        worst = worst
            .max(rel(&dy.g, &num(&d.g)))
            .max(rel(&dy.tp, &num(&d.tp)));
        let pt = paper::path_terms(&psi, &rates).unwrap();
        for e in [
            rel(&pt.g, &num(&d.g)),
            rel(&pt.tp, &num(&d.tp)),
            rel(&pt.tp_dot, &num(&d.tp_dot)),
            rel(&pt.inertia, &num(&d.inertia)),
            rel(&pt.c_rates, &num(&d.c_rates)),
        ] {
            worst = worst.max(e);
        }
        worst = worst.max(rel(&paper::g(&psi).unwrap(), &num(&d.g)));
        worst = worst.max(rel(&paper::t_dot(&psi, &rates).unwrap(), &num(&d.t_dot)));
        checked += 1;
    }
    println!("paper: {checked} states, worst generated-vs-graph difference {worst:.2e}");
    assert!(checked > 1900);
    // Both evaluate the same operations in a different association order: round-off only.
    assert!(worst < 1e-12, "{worst}");
}

fn cond(m: &SMatrix<f64, 6, 6>) -> f64 {
    let sv = DMatrix::from_fn(6, 6, |i, j| m[(i, j)]).singular_values();
    sv.max() / sv.min()
}

/// det J_b as a function of psi_3 with the others fixed (independent of the generated pivot).
fn det_jb(psi: [f64; 4]) -> f64 {
    let m = paper::j_b(&psi);
    DMatrix::from_fn(6, 6, |i, j| m[(i, j)]).determinant()
}

/// A configuration where J_b is singular: psi_1, psi_2, psi_4 random, psi_3 a root of
/// det J_b found by a sign change on a 64-point grid and 200 bisections; `None` when
/// det J_b keeps its sign over psi_3 for these angles.
fn singular_configuration(rng: &mut ChaCha8Rng) -> Option<[f64; 4]> {
    let mut psi: [f64; 4] = [0; 4].map(|_| rng.gen_range(-PI..PI));
    let f = |x: f64| {
        let mut p = psi;
        p[2] = x;
        det_jb(p)
    };
    let grid: Vec<f64> = (0..=64).map(|k| -PI + 2.0 * PI * k as f64 / 64.0).collect();
    let w = grid.windows(2).find(|w| f(w[0]) * f(w[1]) < 0.0)?;
    let (mut lo, mut hi) = (w[0], w[1]);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(lo) * f(mid) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    psi[2] = 0.5 * (lo + hi);
    Some(psi)
}

#[test]
fn singular_is_reported_only_where_j_b_is_singular() {
    // Random states (all well away from a singularity) and states approaching singular
    // configurations at offsets 1e-1 .. 1e-14 in psi_3, so that both verdicts occur.
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut states: Vec<[f64; 4]> = (0..10000)
        .map(|_| [0; 4].map(|_| rng.gen_range(-PI..PI)))
        .collect();
    for _ in 0..200 {
        if let Some(psi) = singular_configuration(&mut rng) {
            for e in 1..=14 {
                let mut near = psi;
                near[2] += 10f64.powi(-e);
                states.push(near);
            }
        }
    }
    let (mut reported, mut accepted, mut worst_cond_ok) = (0usize, 0usize, 0.0f64);
    for psi in &states {
        let k = cond(&paper::j_b(psi));
        match paper::g(psi) {
            Ok(g) => {
                assert!(g.iter().all(|x| x.is_finite()));
                accepted += 1;
                worst_cond_ok = worst_cond_ok.max(k);
            }
            Err(s) => {
                reported += 1;
                // The pivot ratio 1e-12 is about 1 / cond; a Singular report below
                // cond 1e8 would be a false alarm four orders from the threshold.
                assert!(k >= 1e8, "Singular at cond(J_b) = {k:e}: {s}");
            }
        }
    }
    println!(
        "{} states: {reported} reported Singular; largest cond(J_b) accepted {worst_cond_ok:.2e}",
        states.len()
    );
    assert!(
        reported >= 100 && accepted >= 10000,
        "{reported} reported, {accepted} accepted"
    );
}

#[test]
fn singular_is_reported_at_singular_configurations() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut found = 0;
    for _ in 0..1000 {
        if found == 50 {
            break;
        }
        let Some(psi) = singular_configuration(&mut rng) else {
            continue;
        };
        // Approaching the singularity: accepted while cond(J_b) < 1e8.
        for e in 1..=14 {
            let mut near = psi;
            near[2] += 10f64.powi(-e);
            if cond(&paper::j_b(&near)) < 1e8 {
                assert!(
                    paper::g(&near).is_ok(),
                    "Singular at offset 1e-{e} with cond below 1e8"
                );
            }
        }
        let k = cond(&paper::j_b(&psi));
        let e = paper::g(&psi).expect_err("a singular J_b is reported");
        assert!(
            e.ratio() < 1e-12 && k > 1e12,
            "ratio {}, cond {k:e}",
            e.ratio()
        );
        assert!(paper::dynamics(&psi, &[1.0, 2.0, 3.0]).is_err());
        assert!(paper::evaluate_all(&psi, &[1.0, 2.0, 3.0]).is_err());
        found += 1;
    }
    assert_eq!(found, 50, "singular configurations found in 1000 attempts");
    // NaN input: an error, not NaN.
    assert!(paper::g(&[f64::NAN, 0.0, 0.0, 0.0]).is_err());
}
