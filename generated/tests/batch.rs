//! `<vehicle>::batch`: four states per call give, state by state, bit for bit what the
//! scalar functions give, including the states they refuse.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Every entry of the terms as bits (NaN-safe, -0.0 distinct from 0.0).
macro_rules! bits {
    ($d:expr) => {{
        let d = $d;
        d.g.iter()
            .chain(d.tp.iter())
            .chain(d.inertia.iter())
            .chain(d.c_rates.iter())
            .map(|x| x.to_bits())
            .collect::<Vec<u64>>()
    }};
}

/// Batches of seeded states of one vehicle module against the scalar functions; returns
/// (states compared, states refused by both).
macro_rules! cross_check {
    ($m:ident, $seed:expr) => {{
        use wmr_generated::$m as gen;
        const N: usize = gen::UNITS;
        let mut rng = ChaCha8Rng::seed_from_u64($seed);
        let (mut compared, mut refused) = (0usize, 0usize);
        for batch in 0..500 {
            let mut psi: [[f64; N]; 4] = [[0.0; N]; 4];
            let mut rates = [[0.0; 3]; 4];
            let mut tau = [[0.0; 3]; 4];
            for l in 0..4 {
                psi[l] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
                rates[l] = std::array::from_fn(|_| rng.gen_range(-5.0..5.0));
                tau[l] = std::array::from_fn(|_| rng.gen_range(-10.0..10.0));
            }
            // Lanes the scalar code refuses: a NaN angle, a large angle (the cold
            // sin_cos path), a straight-ahead state where J_b is singular for most sets.
            match batch % 5 {
                1 => psi[batch % 4][0] = f64::NAN,
                2 => psi[(batch + 1) % 4][N - 1] = 3e5,
                3 => psi[(batch + 2) % 4] = [0.0; N],
                _ => {}
            }
            let lanes = gen::batch::dynamics(&psi, &rates);
            let steps = gen::batch::accelerations(&psi, &rates, &tau);
            for l in 0..4 {
                // The accelerations, regular or refused, are the scalar `accelerations`'.
                let step = gen::accelerations(&psi[l], &rates[l], &tau[l]).ok();
                assert_eq!(
                    steps[l].map(|s| s.map(f64::to_bits)),
                    step.map(|s| s.map(f64::to_bits)),
                    "step of lane {l} of batch {batch}"
                );
                let scalar = gen::dynamics(&psi[l], &rates[l]);
                match (&lanes[l], &scalar) {
                    (Ok(a), Ok(b)) => {
                        assert_eq!(bits!(a), bits!(b), "lane {l} of batch {batch}");
                        assert!(step.is_some(), "lane {l} of batch {batch}");
                        compared += 1;
                    }
                    (Err(a), Err(b)) => {
                        assert_eq!(
                            format!("{a:?}"),
                            format!("{b:?}"),
                            "lane {l} of batch {batch}"
                        );
                        assert!(step.is_none(), "lane {l} of batch {batch}");
                        refused += 1;
                    }
                    _ => panic!(
                        "lane {l} of batch {batch}: {:?} against {:?}",
                        lanes[l].is_ok(),
                        scalar.is_ok()
                    ),
                }
            }
        }
        (compared, refused)
    }};
}

#[test]
fn four_states_per_call_give_the_scalar_results_bit_for_bit() {
    for (name, (compared, refused)) in [
        ("paper", cross_check!(paper, 21)),
        ("carrier6", cross_check!(carrier6, 22)),
        ("tricycle", cross_check!(tricycle, 23)),
    ] {
        println!("{name}: {compared} states equal bit for bit, {refused} refused by both");
        assert!(compared > 1500, "{name}: only {compared} regular states");
        assert!(
            refused >= 100,
            "{name}: the refusing lanes were not reached"
        );
    }
}
