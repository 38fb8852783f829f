"""Odometry on a recorded stream of encoder samples, made by a simulation.

    python python/examples/odometry.py

Runs the paper manoeuvre, takes from it what the vehicle's encoders would record at 10 Hz
(the steering angles and all 8 joint rates), lets unit 3's drive encoder read 0.5 rad/s too
fast between 20 s and 25 s (a slipping wheel), and runs the slip-robust odometry over the
stream. Prints where the odometry ends (the manoeuvre returns to its start after one full
turn) and when unit 3 was flagged, beside the plain least-squares fit.
"""

import numpy as np

import wmr


def main():
    v = wmr.Vehicle("paper")
    run = wmr.simulate(v, open_loop="generalized")
    t = run["t"]  # s, every 0.1 s
    psi = np.column_stack([run[f"psi_{i}"] for i in range(1, v.n + 1)])  # rad
    # All joint rates in canonical order: theta_dot_1, psi_dot_1, ..., rad/s.
    rates = np.column_stack([run[f"{q}_dot_{i}"] for i in range(1, v.n + 1) for q in ("theta", "psi")])
    slipping = (t >= 20.0) & (t < 25.0)
    rates[slipping, v.joint_names.index("theta_3")] += 0.5
    dt = np.diff(t, prepend=0.0)  # the first sample's dt is ignored

    robust = v.odometry(dt, psi, rates)
    plain = v.odometry(dt, psi, rates, exclusion=False)
    flagged = t[robust["slip"][:, 2]]
    print(f"{len(t)} samples over {t[-1]:.0f} s; unit 3 flagged from {flagged.min():.1f} s to {flagged.max():.1f} s")
    for label, odo in [("slip-robust fit", robust), ("plain fit", plain)]:
        x, y, beta = odo["pose"][-1]
        print(f"{label:>15}: final pose X = {x:+.2e} m, Y = {y:+.2e} m, beta - 2 pi = {beta - 2 * np.pi:+.2e} rad")
    worst = np.linalg.norm(robust["residual"].reshape(len(t), v.n, 2), axis=2).max(axis=0)
    print("largest residual per unit (m/s):", np.array2string(worst, precision=3))


if __name__ == "__main__":
    main()
