"""The paper vehicle from Python: a batch of 100,000 states, the paper's manoeuvre, Figure 4.

    python python/examples/paper.py [--out DIR]

Loads the bundled `paper` vehicle (its generated closed-form model), evaluates the dynamics
terms and the forward dynamics at 100,000 random states in one call each, runs the paper's
manoeuvre (a circle of 1 m, the heading turning once in 60 s) and, if matplotlib is
installed, plots the joint rates and motor torques over time (the paper's Figure 4) to
DIR/figure4_python.png. Without matplotlib it says so and still runs.
"""

import argparse
import os
import pathlib
import time

import numpy as np

import wmr


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/python", help="folder for the figure")
    args = parser.parse_args()

    v = wmr.Vehicle("paper")
    print(f"{v.name}: {v.n} units {v.unit_names}, backend {v.backend}, independent {v.independent}")

    # 100,000 states: steering within +-1 rad (regular for the paper's joint set), rates.
    rng = np.random.default_rng(0)
    psi = rng.uniform(-1.0, 1.0, (100_000, v.n))  # rad
    rates = rng.uniform(-2.0, 2.0, (100_000, 3))  # theta_dot_1, theta_dot_2, psi_dot_3, rad/s
    tau = rng.uniform(-1.0, 1.0, (100_000, 3))  # N m on the independent joints
    start = time.perf_counter()
    terms = v.dynamics(psi, rates)  # G, Tp, I, C_rates
    qdd = v.accelerations(psi, rates, tau)  # theta_ddot_a, rad/s^2
    seconds = time.perf_counter() - start
    print(f"dynamics and accelerations of 100,000 states: {seconds * 1e3:.1f} ms; I {terms['I'].shape}, qdd {qdd.shape}")
    print(f"median |theta_ddot_a| {np.median(np.abs(qdd)):.3g} rad/s^2")

    # The paper's manoeuvre, as `wmr simulate paper` runs it.
    start = time.perf_counter()
    run = wmr.simulate(v)
    s = run["summary"]
    print(
        f"paper manoeuvre: {len(run['t'])} samples, coordinates {s['coordinates']}, closed loop max "
        f"|forward - inverse| {s['closed_loop']['max_abs_difference_all']:.2e} rad, "
        f"peak motor torque {s['peak_torque']['max_actuator']:.3f} N m ({time.perf_counter() - start:.2f} s)"
    )

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure (pip install matplotlib)")
        return

    t = run["t"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for i in range(1, v.n + 1):
        axes[0, 0].plot(t, run[f"theta_dot_{i}"], label=f"theta_dot_{i}")
        axes[1, 1].plot(t, run[f"tau_drive_{i}"], label=f"tau_drive_{i}")
        axes[1, 1].plot(t, run[f"tau_steer_{i}"], "--", label=f"tau_steer_{i}")
    # The steering stays constant on this manoeuvre (docs/model.md §8): its rates are round-off.
    steer = max(np.abs(run[f"psi_dot_{i}"]).max() for i in range(1, v.n + 1))
    axes[0, 1].plot(t, run["w"], label="w")
    for k in range(1, 4):
        axes[1, 0].plot(t, run[f"tau_{k}"], label=f"tau_{k}")
    titles = [
        ["drive rates (rad/s)", f"platform angular velocity (rad/s); |psi_dot| < {steer:.0e}"],
        ["independent torques tau_1..3 (N m)", "motor torques, minimum-norm split (N m)"],
    ]
    for r in range(2):
        for c in range(2):
            axes[r, c].set_title(titles[r][c])
            axes[r, c].legend(fontsize=7)
            axes[r, c].grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.suptitle("paper vehicle, paper manoeuvre (Figure 4)")
    fig.tight_layout()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # Written under a temporary name and renamed into place, so that an interrupted run
    # never leaves a half-written figure.
    target = out / "figure4_python.png"
    partial = out / ".figure4_python.png.partial"
    fig.savefig(partial, dpi=100, format="png")
    os.replace(partial, target)
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
