//! The generated models against the numeric reference: every bundled vehicle,
//! 10,000 seeded random states, every matrix of the evaluation and the
//! forward- and inverse-dynamics terms.

mod common;

use std::time::{Duration, Instant};

use common::*;
use wmr_model::{DynamicsTerms, Evaluation, Model, ModelError, PathTerms};

/// Largest difference between the generated and the reference value of a matrix,
/// relative to its largest-magnitude entry. The two evaluate the same closed
/// forms in different orders (elimination on a graph vs LU with pivoting, dual
/// numbers vs symbolic derivatives); both are backward stable for cond(J_b) up to
/// the skip threshold 1e6, so each has a relative error of about 1e-16 cond ~ 1e-10
/// in the worst case and far less at the typical cond of 10 to 1000.
const TOL: f64 = 1e-10;

/// Names of the matrices compared, in the order of [`entries`].
const NAMES: [&str; 11] = [
    "Ja", "Jb", "G", "H", "Tp", "Tp_dot", "T", "T_dot", "I", "C", "C_rates",
];

/// The compared matrices of an evaluation, in the order of [`NAMES`].
fn entries(e: &Evaluation) -> [&[f64]; 11] {
    [
        e.j_a.as_slice(),
        e.j_b.as_slice(),
        e.g.as_slice(),
        e.h.as_slice(),
        e.tp.as_slice(),
        e.tp_dot.as_slice(),
        e.t.as_slice(),
        e.t_dot.as_slice(),
        e.inertia.as_slice(),
        e.c.as_slice(),
        e.c_rates.as_slice(),
    ]
}

fn bundled() -> &'static [&'static str] {
    let names = wmr_generated::NAMES;
    assert!(
        !names.is_empty(),
        "wmr_generated::NAMES is empty: no generated models to check against the reference"
    );
    for file in vehicle_files() {
        let stem = file.file_stem().unwrap().to_str().unwrap().to_string();
        assert!(
            names.contains(&stem.as_str()),
            "{} is not bundled: wmr_generated::NAMES = {names:?}",
            file.display()
        );
    }
    names
}

fn generated(name: &str) -> Box<dyn Model> {
    wmr_generated::model(name)
        .unwrap_or_else(|| panic!("bundled vehicle `{name}` has no generated model"))
}

#[test]
fn generated_models_match_the_reference_on_random_states() {
    for name in bundled() {
        let gen = generated(name);
        let refm = reference(name);
        assert_eq!(gen.name(), *name);
        assert_eq!(gen.layout(), refm.layout(), "{name}: layouts differ");
        let n = refm.layout().n();
        let (mut eg, mut er) = (Evaluation::new(n), Evaluation::new(n));
        let (mut dg, mut dr) = (DynamicsTerms::new(n), DynamicsTerms::new(n));
        let (mut pg, mut pr) = (PathTerms::new(n), PathTerms::new(n));
        let mut worst: Vec<Worst> = vec![Worst::default(); NAMES.len()];
        let mut worst_dyn = Worst::default();
        let mut worst_path = Worst::default();
        let (mut checked, mut skipped) = (0usize, 0usize);
        let (mut t_gen, mut t_ref, mut t_gen_dyn) =
            (Duration::ZERO, Duration::ZERO, Duration::ZERO);
        let mut rng = rng(name, 20);
        for _ in 0..STATES {
            let (psi, rates) = random_state(&mut rng, n);
            if refm.cond_jb(&psi) > COND_SKIP {
                skipped += 1;
                continue;
            }
            let start = Instant::now();
            let rg = gen.evaluate(&psi, &rates, &mut eg);
            t_gen += start.elapsed();
            let start = Instant::now();
            let rr = refm.evaluate(&psi, &rates, &mut er);
            t_ref += start.elapsed();
            rr.unwrap_or_else(|e| panic!("{name}: reference fails at psi {psi:?}: {e}"));
            rg.unwrap_or_else(|e| {
                panic!("{name}: generated fails at psi {psi:?} rates {rates:?}: {e}")
            });
            for (k, (a, b)) in entries(&eg).iter().zip(entries(&er)).enumerate() {
                worst[k].see(rel_diff(a, b), || format!("psi {psi:?} rates {rates:?}"));
            }
            let start = Instant::now();
            gen.dynamics(&psi, &rates, &mut dg)
                .unwrap_or_else(|e| panic!("{name}: generated dynamics fails at psi {psi:?}: {e}"));
            t_gen_dyn += start.elapsed();
            refm.dynamics(&psi, &rates, &mut dr).unwrap();
            let d = rel_diff(dg.g.as_slice(), dr.g.as_slice())
                .max(rel_diff(dg.tp.as_slice(), dr.tp.as_slice()))
                .max(rel_diff(dg.inertia.as_slice(), dr.inertia.as_slice()))
                .max(rel_diff(dg.c_rates.as_slice(), dr.c_rates.as_slice()));
            worst_dyn.see(d, || format!("psi {psi:?} rates {rates:?}"));
            gen.path_terms(&psi, &rates, &mut pg).unwrap_or_else(|e| {
                panic!("{name}: generated path_terms fails at psi {psi:?}: {e}")
            });
            refm.path_terms(&psi, &rates, &mut pr).unwrap();
            let d = rel_diff(pg.g.as_slice(), pr.g.as_slice())
                .max(rel_diff(pg.tp.as_slice(), pr.tp.as_slice()))
                .max(rel_diff(pg.tp_dot.as_slice(), pr.tp_dot.as_slice()))
                .max(rel_diff(pg.inertia.as_slice(), pr.inertia.as_slice()))
                .max(rel_diff(pg.c_rates.as_slice(), pr.c_rates.as_slice()));
            worst_path.see(d, || format!("psi {psi:?} rates {rates:?}"));
            checked += 1;
        }
        let per = |t: Duration| t.as_secs_f64() * 1e6 / checked.max(1) as f64;
        println!(
            "{name}: generated vs reference, worst relative difference per matrix over {checked} states \
             ({skipped} skipped for cond(J_b) > {COND_SKIP:.0e}):"
        );
        for (k, w) in worst.iter().enumerate() {
            println!("{name}:   {:<7} {:.2e}", NAMES[k], w.value);
        }
        println!(
            "{name}:   dynamics() terms (G, Tp, I, C_rates) {:.2e}",
            worst_dyn.value
        );
        println!(
            "{name}:   path_terms() terms (G, Tp, Tp_dot, I, C_rates) {:.2e}",
            worst_path.value
        );
        println!(
            "{name}: time per state: generated evaluate {:.2} us, generated dynamics {:.2} us, reference evaluate {:.2} us",
            per(t_gen),
            per(t_gen_dyn),
            per(t_ref)
        );
        for (k, w) in worst.iter().enumerate() {
            assert!(
                w.value <= TOL,
                "{name}: {} differs by {:.3e} at {}",
                NAMES[k],
                w.value,
                w.at
            );
        }
        assert!(
            worst_dyn.value <= TOL,
            "{name}: dynamics() differs at {}",
            worst_dyn.at
        );
        assert!(
            worst_path.value <= TOL,
            "{name}: path_terms() differs at {}",
            worst_path.at
        );
        assert!(checked > STATES / 2, "{name}: too many states skipped");
    }
}

#[test]
fn generated_models_reject_bad_states_like_the_reference() {
    for name in bundled() {
        let gen = generated(name);
        let n = gen.layout().n();
        let mut out = Evaluation::new(n);
        let short = vec![0.1; n - 1];
        assert!(
            matches!(
                gen.evaluate(&short, &[1.0, 1.0, 1.0], &mut out),
                Err(ModelError::Length { .. })
            ),
            "{name}: a short psi is not a length error"
        );
        let mut bad = vec![0.1; n];
        bad[n - 1] = f64::NAN;
        assert!(
            matches!(
                gen.evaluate(&bad, &[1.0, 1.0, 1.0], &mut out),
                Err(ModelError::NonFinite { .. })
            ),
            "{name}: NaN in psi is not a non-finite error"
        );
        assert!(
            matches!(
                gen.evaluate(&vec![0.1; n], &[1.0, f64::INFINITY, 1.0], &mut out),
                Err(ModelError::NonFinite { .. })
            ),
            "{name}: an infinite rate is not a non-finite error"
        );
    }
    // Paper vehicle at psi = (0, 0, pi/2, 0): J_b is singular (the geometric argument is in
    // tests/reference_identities.rs); the generated model must say so, not return NaN.
    let gen = generated("paper");
    let psi = [0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0];
    let mut out = Evaluation::new(4);
    let result = gen.evaluate(&psi, &[1.0, -0.5, 0.3], &mut out);
    println!("paper, generated, singular psi {psi:?}: {result:?}");
    assert!(
        matches!(
            result,
            Err(ModelError::Singular(_) | ModelError::IllConditioned { .. })
        ),
        "generated paper model at a singular state: {result:?}"
    );
    let mut d = DynamicsTerms::new(4);
    assert!(gen.dynamics(&psi, &[1.0, -0.5, 0.3], &mut d).is_err());
    let mut p = PathTerms::new(4);
    assert!(gen.path_terms(&psi, &[1.0, -0.5, 0.3], &mut p).is_err());
}
