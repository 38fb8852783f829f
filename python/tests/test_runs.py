"""Odometry, simulation, planning and traction against the program's own outputs, and the GIL
released during a batch."""

import csv
import json
import math
import subprocess
import threading
import time

import numpy as np
import pytest

import wmr
from conftest import run_lines

# summary.json entries that are wall times of this run (they differ between any two runs) or
# that only the program writes (its plots and views).
WALL_TIMES = {"run_time_s", "assembly_time_s", "solve_time_s"}


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def without_times(obj):
    """A summary with every wall time removed, at any depth."""
    if isinstance(obj, dict):
        return {k: without_times(v) for k, v in obj.items() if k not in WALL_TIMES}
    if isinstance(obj, list):
        return [without_times(v) for v in obj]
    return obj


def cell(text):
    return math.nan if text == "" else float(text)


@pytest.fixture(scope="module")
def paper_run(wmr_program, tmp_path_factory):
    """The paper manoeuvre, by the program (CSV and summary only) and by the package."""
    out = tmp_path_factory.mktemp("sim") / "paper"
    subprocess.run(
        [wmr_program, "simulate", "paper", "--out", str(out), "--no-plots", "--no-animation", "--no-report"],
        check=True,
        capture_output=True,
    )
    header, rows = read_csv(out / "timeseries.csv")
    with open(out / "summary.json") as f:
        summary = json.load(f)
    return header, rows, summary, wmr.simulate("paper")


def test_simulate_returns_the_programs_columns_and_summary(paper_run):
    header, rows, summary, run = paper_run
    assert run["failure"] is None
    assert set(run) == set(header) | {"summary", "failure"}
    for k, name in enumerate(header):
        expected = np.array([cell(r[k]) for r in rows])
        # The simulation is deterministic (its threads are independent passes), and both
        # sides print and parse the shortest round-trip decimal: equal bit for bit.
        np.testing.assert_array_equal(run[name], expected, err_msg=name)
    assert without_times(run["summary"]) == without_times(summary)
    assert run["summary"]["coordinates"] == "joints"
    assert len(run["t"]) == 601 and run["t"][-1] == 60.0


def test_traction_equals_the_simulations_contact_columns(paper_run):
    _, _, _, run = paper_run
    v = wmr.Vehicle("paper")
    n = v.n
    psi = np.column_stack([run[f"psi_{i}"] for i in range(1, n + 1)])
    torques = np.column_stack([run[name] for name in v.motor_names])
    # The paper manoeuvre (docs/model.md §8): t_a = [beta_dot, R beta_dot, 0], R = 1 m.
    t = run["t"]
    a3, a4, a5 = 20 * np.pi / 60**3, -30 * np.pi / 60**4, 12 * np.pi / 60**5
    beta_dot = 3 * a3 * t**2 + 4 * a4 * t**3 + 5 * a5 * t**4
    beta_ddot = 6 * a3 * t + 12 * a4 * t**2 + 20 * a5 * t**3
    zero = np.zeros_like(t)
    twist = np.column_stack([beta_dot, beta_dot, zero])
    twist_dot = np.column_stack([beta_ddot, beta_ddot, zero])
    got = wmr.traction(v, psi, twist, twist_dot, torques)
    assert set(got) == {f"{q}_{i}" for q in ["f_long", "f_lat", "normal", "util"] for i in range(1, n + 1)}
    # The twist here is this file's polynomial, the simulator's its own evaluation of it: the
    # same to a few ulps, which the forces carry through the unit equations (divisions by
    # r = 0.1 m and d = 0.05 m). Bound: 1e-9 of each column's scale.
    for name, values in got.items():
        scale = max(1.0, np.abs(run[name]).max())
        np.testing.assert_allclose(values, run[name], rtol=0, atol=1e-9 * scale, err_msg=name)
    # On level ground the normal loads carry the weight: sum N_i = m g (docs/model.md §12).
    mass = 5 + 4 * (0.5 + 1.0)
    total = sum(got[f"normal_{i}"] for i in range(1, n + 1))
    np.testing.assert_allclose(total, mass * 9.81, rtol=1e-12)


def test_traction_errors():
    v = wmr.Vehicle("paper")
    with pytest.raises(ValueError, match=r"torques: expected shape \(8,\)"):
        wmr.traction(v, np.zeros(4), np.zeros(3), np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError):
        wmr.traction(v, np.zeros(4), np.zeros(3), np.zeros(3), np.zeros(8), slope=50.0)


def test_odometry_on_a_simulated_stream_equals_the_programs(wmr_program, paper_run):
    _, _, _, run = paper_run
    v = wmr.Vehicle("paper")
    n = v.n
    psi = np.column_stack([run[f"psi_{i}"] for i in range(1, n + 1)])
    rates = np.column_stack(
        [run[f"{q}_dot_{i}"] for i in range(1, n + 1) for q in ["theta", "psi"]]
    )
    # Unit 3's drive encoder reads 0.5 rad/s too fast from 20 s to 25 s: it slips.
    slipping = (run["t"] >= 20) & (run["t"] < 25)
    rates[slipping, 4] += 0.5
    dt = np.diff(run["t"], prepend=0.0)
    odo = v.odometry(dt, psi, rates)
    lines = [{"dt": d, "psi": list(p), "rates": list(r)} for d, p, r in zip(dt, psi, rates)]
    out = run_lines(wmr_program, ["odometry", "paper"], lines)
    for key in ["t", "twist", "twist_cov", "pose", "residual"]:
        np.testing.assert_array_equal(odo[key], np.array([o[key] for o in out]), err_msg=key)
    flags = np.zeros((len(out), n), dtype=bool)
    for k, o in enumerate(out):
        for unit in o["slip"]:
            flags[k, unit - 1] = True
    np.testing.assert_array_equal(odo["slip"], flags)
    assert odo["slip"][slipping, 2].all() and not odo["slip"][~slipping].any()
    # The pose is the manoeuvre's: one full circle of radius 1 m back to the start. The
    # trapezoidal step over dt = 0.1 s leaves an error of order 1e-4 m here.
    assert np.abs(odo["pose"][-1, :2]).max() < 1e-3
    assert abs(odo["pose"][-1, 2] - 2 * np.pi) < 1e-3


def test_odometry_errors():
    v = wmr.Vehicle("paper")
    psi, rates = np.zeros((3, 4)), np.tile([1.0, 0.0], (3, 4))
    with pytest.raises(ValueError, match="sample 2"):
        v.odometry([0.0, 0.1, -0.1], psi, rates)
    with pytest.raises(ValueError, match=r"rates: expected shape \(8,\)"):
        v.odometry(0.1, psi, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="dt has 2 samples"):
        v.odometry([0.1, 0.1], psi, rates)


def test_plan_returns_the_programs_columns_and_summary(wmr_program, tmp_path):
    out = tmp_path / "plan"
    subprocess.run(
        [wmr_program, "plan", "paper", "--samples", "60", "--out", str(out)], check=True, capture_output=True
    )
    header, rows = read_csv(out / "plan.csv")
    with open(out / "summary.json") as f:
        summary = json.load(f)
    p = wmr.plan("paper", samples=60)
    assert set(p) == set(header) | {"summary", "planned"}
    for k, name in enumerate(header):
        if name == "binding":
            assert p[name] == [r[k] for r in rows]
        else:
            np.testing.assert_array_equal(p[name], np.array([cell(r[k]) for r in rows]), err_msg=name)
    assert without_times(p["summary"]) == without_times(summary)
    assert p["planned"] == (out / "planned.toml").read_text()
    assert p["summary"]["time_s"] < 60.0


def test_simulate_and_plan_errors(tmp_path):
    with pytest.raises(ValueError, match="distribution must be"):
        wmr.simulate("paper", distribution="even")
    with pytest.raises(ValueError):
        wmr.simulate("paper", str(tmp_path / "missing.toml"))
    with pytest.raises(ValueError, match="model must be"):
        wmr.plan("paper", model="exact")


def test_a_batch_releases_the_gil():
    """A Python thread keeps counting while a long batch runs: the batch does not hold the GIL."""
    v = wmr.Vehicle("paper")
    rng = np.random.default_rng(7)
    psi = rng.uniform(-1, 1, (400_000, 4))
    rates = rng.uniform(-1, 1, (400_000, 3))
    count = [0]
    stop = threading.Event()

    def counter():
        while not stop.is_set():
            count[0] += 1

    thread = threading.Thread(target=counter)
    thread.start()
    try:
        time.sleep(0.05)
        during = []
        for _ in range(3):
            before = count[0]
            start = time.perf_counter()
            v.jacobians(psi, rates)
            elapsed = time.perf_counter() - start
            during.append((count[0] - before, elapsed))
    finally:
        stop.set()
        thread.join()
    # Holding the GIL, the call would leave the counter where it was (the interpreter
    # switches threads only between bytecodes, every 5 ms). Released, the counter runs on:
    # at least 1000 increments in every call, each of which takes > 20 ms here.
    for increments, elapsed in during:
        assert elapsed > 0.02
        assert increments > 1000, during
