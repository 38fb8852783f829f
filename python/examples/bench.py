"""Speed from Python: a batch of 100,000 `dynamics` evaluations, and the cost of one call.

    python python/examples/bench.py [--states 100000] [--repeat 20]

Prints the best time of `Vehicle.dynamics` on a batch (all cores, the GIL released, the four
result arrays built), the same per state, and the per-call time of a single state (the
fixed cost of a call from Python: argument conversion, the evaluation, four small arrays).
The Rust figure for the same work on one thread per core is
`cargo run --release --example batch_dynamics` (wmr::parallel::map_in_order).
"""

import argparse
import os
import time

import numpy as np

import wmr


def best(f, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()

    v = wmr.Vehicle("paper")
    rng = np.random.default_rng(0)
    psi = rng.uniform(-1.0, 1.0, (args.states, v.n))
    rates = rng.uniform(-2.0, 2.0, (args.states, 3))
    batch = best(lambda: v.dynamics(psi, rates), args.repeat)
    print(
        f"python: dynamics of {args.states} states on {os.cpu_count()} cores: {batch * 1e3:.2f} ms "
        f"(best of {args.repeat}; {batch * 1e9 / args.states:.1f} ns per state)"
    )
    step = best(lambda: v.accelerations(psi, rates), args.repeat)
    print(f"python: accelerations of {args.states} states: {step * 1e3:.2f} ms ({step * 1e9 / args.states:.1f} ns per state)")

    one_psi, one_rates = psi[0].copy(), rates[0].copy()
    calls = 20_000
    single = best(lambda: [v.dynamics(one_psi, one_rates) for _ in range(calls)], 5) / calls
    single_step = best(lambda: [v.accelerations(one_psi, one_rates) for _ in range(calls)], 5) / calls
    print(f"python: one state per call: dynamics {single * 1e6:.2f} us, accelerations {single_step * 1e6:.2f} us")


if __name__ == "__main__":
    main()
