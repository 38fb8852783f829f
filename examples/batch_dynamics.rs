//! The dynamics terms of 100,000 states on every core (`wmr::parallel::map_in_order`, one
//! thread per core), timed: the Rust figure beside `python/examples/bench.py`'s.
//!
//! `cargo run --release --example batch_dynamics [-- STATES]`

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wmr::parallel::{available_threads, map_in_order};
use wmr_model::{DynamicsTerms, Model};

/// The numbers of one state's terms for the paper vehicle: G (6 x 3), Tp, I (3 x 3), C theta_dot_a.
const WIDTH: usize = 18 + 9 + 9 + 3;

fn main() {
    let states: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("STATES: a number of states"))
        .unwrap_or(100_000);
    let model = wmr_generated::model("paper").expect("the paper vehicle is bundled");
    let model: &dyn Model = model.as_ref();
    // The states of bench.py's batch: steering within +-1 rad, rates within +-2 rad/s.
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let inputs: Vec<([f64; 4], [f64; 3])> = (0..states)
        .map(|_| {
            (
                [0; 4].map(|_| rng.gen_range(-1.0..1.0)),
                [0; 3].map(|_| rng.gen_range(-2.0..2.0)),
            )
        })
        .collect();
    let threads = available_threads();
    let run = || {
        map_in_order(
            &inputs,
            threads,
            || DynamicsTerms::new(4),
            |terms, (psi, rates)| {
                let mut out = [0.0; WIDTH];
                if model.dynamics(psi, rates, terms).is_ok() {
                    let numbers = terms.g.iter().chain(terms.tp.iter());
                    let numbers = numbers
                        .chain(terms.inertia.iter())
                        .chain(terms.c_rates.iter());
                    for (slot, x) in out.iter_mut().zip(numbers) {
                        *slot = *x;
                    }
                }
                out
            },
        )
    };
    let mut best = f64::INFINITY;
    let mut checksum = 0.0;
    for _ in 0..20 {
        let start = Instant::now();
        let out = run();
        best = best.min(start.elapsed().as_secs_f64());
        checksum = out.iter().map(|o| o[27]).sum::<f64>();
    }
    println!(
        "rust: dynamics of {states} states on {threads} threads: {:.2} ms (best of 20; {:.1} ns per state; checksum {checksum:.6})",
        best * 1e3,
        best * 1e9 / states as f64
    );
}
