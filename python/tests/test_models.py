"""The models on arrays against `wmr eval` on the same states, batches against loops, errors.

The generated backend's results must equal the program's bit for bit: both run the same Rust
code on the same doubles, and JSON carries every double exactly (the program prints the
shortest string that reads back to the same double, and Python's json reads it back so).
"""

import json

import numpy as np
import pytest

import wmr
from conftest import REPO, run_lines

EVAL_KEYS = ["Ja", "Jb", "G", "H", "Tp", "Tp_dot", "T", "T_dot", "I", "C", "C_rates", "cond_Jb"]
PLATFORM_KEYS = ["Q", "T", "T_dot", "I", "C", "C_rates"]
JACOBIAN_KEYS = ["qdd", "dqdd_dpsi", "dqdd_drates", "dqdd_dtau"]
EPS = np.finfo(float).eps


def states(n, count, seed):
    """Seeded states: steering angles over the whole circle, rates, forces, in-plane gravity."""
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-np.pi, np.pi, (count, n)),
        rng.uniform(-2.0, 2.0, (count, 3)),
        rng.uniform(-1.0, 1.0, (count, 3)),
        rng.uniform(-1.5, 1.5, (count, 2)),
    )


def eval_lines(psi, rates, tau, g):
    return [
        {"psi": list(p), "rates": list(r), "tau": list(t), "g_body": list(b)}
        for p, r, t, b in zip(psi, rates, tau, g)
    ]


def column(out, key):
    return np.array([o[key] for o in out], dtype=float)


@pytest.mark.parametrize("name", ["paper", "tricycle", "carrier6"])
@pytest.mark.parametrize("backend", ["generated", "reference"])
def test_joint_coordinates_equal_eval_bit_for_bit(wmr_program, name, backend):
    v = wmr.Vehicle(name, backend=backend)
    assert v.backend == backend
    psi, rates, tau, g = states(v.n, 300, seed=1)
    out = run_lines(
        wmr_program, ["eval", name, "--backend", backend, "--jacobians"], eval_lines(psi, rates, tau, g)
    )
    good = [k for k, o in enumerate(out) if "error" not in o]
    assert len(good) > 250, "nearly every random state is regular"
    out = [out[k] for k in good]
    psi, rates, tau, g = psi[good], rates[good], tau[good], g[good]

    e = v.evaluate(psi, rates, g_body=g)
    for key in EVAL_KEYS + ["Gamma", "gamma"]:
        np.testing.assert_array_equal(e[key], column(out, key), err_msg=key)
    j = v.jacobians(psi, rates, tau, g_body=g)
    for key in JACOBIAN_KEYS:
        np.testing.assert_array_equal(j[key], column(out, key), err_msg=key)
    np.testing.assert_array_equal(v.gravity(psi), column(out, "Gamma"))

    # `dynamics` (and `inertia_and_c_rates`, the same terms) is the forward dynamics' route,
    # I = Tp^T I_P Tp (docs/library.md), where `wmr eval` reports I = T^T M T (28): G, Tp and
    # C theta_dot_a agree bit for bit, I to round-off amplified by the conditioning of Tp.
    # The forward dynamics (platform terms and a cofactor solve, docs/model.md §16) and the
    # Jacobians' qdd differ likewise. Bound for both: 16 eps cond(Tp)^2 of the largest entry
    # (the route through I loses cond(Tp)^2 eps; measured at most 1.0 eps cond(Tp)^2 here).
    cond = np.linalg.cond(e["Tp"])
    d = v.dynamics(psi, rates)
    for key in ["G", "Tp", "C_rates"]:
        np.testing.assert_array_equal(d[key], column(out, key), err_msg=key)
    inertia = column(out, "I")
    bound = 16 * EPS * cond**2 * np.abs(inertia).max(axis=(1, 2))
    assert np.all(np.abs(d["I"] - inertia).max(axis=(1, 2)) <= bound)
    i2, c2 = v.inertia_and_c_rates(psi, rates)
    np.testing.assert_array_equal(i2, d["I"])
    np.testing.assert_array_equal(c2, d["C_rates"])
    step = v.accelerations(psi, rates, tau, g_body=g)
    qdd = column(out, "qdd")
    bound = 16 * EPS * cond**2 * np.maximum(1.0, np.abs(qdd).max(axis=1))
    assert np.all(np.abs(step - qdd).max(axis=1) <= bound)


@pytest.mark.parametrize("name", ["paper", "tricycle", "carrier6"])
def test_platform_coordinates_equal_eval_bit_for_bit(wmr_program, name):
    v = wmr.Vehicle(name)
    psi, twist, tau, g = states(v.n, 300, seed=2)
    out = run_lines(
        wmr_program, ["eval", name, "--coordinates", "platform", "--jacobians"], eval_lines(psi, twist, tau, g)
    )
    assert all("error" not in o for o in out), "no state is singular in platform coordinates"
    e = v.evaluate(psi, twist, coordinates="platform", g_body=g)
    for key in PLATFORM_KEYS + ["Gamma", "gamma"]:
        np.testing.assert_array_equal(e[key], column(out, key), err_msg=key)
    j = v.jacobians(psi, twist, tau, coordinates="platform", g_body=g)
    for key in JACOBIAN_KEYS:
        np.testing.assert_array_equal(j[key], column(out, key), err_msg=key)
    np.testing.assert_array_equal(v.gravity(psi, coordinates="platform"), column(out, "Gamma"))

    def relative(a, b):
        axes = tuple(range(1, b.ndim))
        return np.abs(a - b).max(axis=axes) / np.abs(b).max(axis=axes)

    # `dynamics` (the forward dynamics' terms) and the controller's Q are expressions of their own, the
    # same quantities as `wmr eval`'s to round-off: bound 8 eps of the largest entry
    # (measured at most 1.5 eps). C_P t_a is the same expression: bit for bit.
    d = v.dynamics(psi, twist, coordinates="platform")
    np.testing.assert_array_equal(d["C_rates"], column(out, "C_rates"))
    for key, got in [("Q", d["Q"]), ("I", d["I"]), ("Q", v.q_matrix(psi))]:
        assert np.all(relative(got, column(out, key)) <= 8 * EPS), key
    # The platform accelerations solve I_P t_a_dot = f by cofactors, the Jacobians by their own
    # route; I_P is SPD and well conditioned (docs/model.md §10). Bound: 64 eps of the
    # largest component (measured at most 4.7 eps).
    step = v.accelerations(psi, twist, tau, coordinates="platform", g_body=g)
    assert np.all(relative(step, column(out, "qdd")) <= 64 * EPS)


def test_a_file_path_uses_the_reference_and_equals_the_bundled_model():
    path = str(REPO / "vehicles" / "paper.toml")
    v = wmr.Vehicle(path)
    assert (v.backend, v.name, v.n) == ("reference", "paper", 4)
    assert wmr.Vehicle(path, backend="generated").backend == "generated"
    psi, rates, _, _ = states(4, 50, seed=3)
    # The reference (LU, dual numbers) and the closed form agree to round-off, 1e-9 relative
    # (docs/library.md: 2e-12 and better for well-conditioned states; a few random states
    # reach cond(J_b) ~ 1e3).
    i_ref, c_ref = v.inertia_and_c_rates(psi, rates)
    i_gen, c_gen = wmr.Vehicle("paper").inertia_and_c_rates(psi, rates)
    np.testing.assert_allclose(i_ref, i_gen, rtol=1e-9, atol=1e-9 * np.abs(i_gen).max())
    np.testing.assert_allclose(c_ref, c_gen, rtol=1e-9, atol=1e-9 * np.abs(c_gen).max())


def test_vehicles_and_their_names():
    assert set(wmr.vehicles()) >= {"paper", "tricycle", "carrier6"}
    v = wmr.Vehicle("paper")
    assert (v.name, v.backend, v.n) == ("paper", "generated", 4)
    assert v.unit_names == ["rear_left", "rear_right", "front_left", "front_right"]
    assert v.joint_names[:4] == ["theta_1", "psi_1", "theta_2", "psi_2"]
    assert v.motor_names[:2] == ["tau_drive_1", "tau_steer_1"]
    assert v.independent == ["theta_1", "theta_2", "psi_3"]
    assert len(v.damping) == 8 and len(v.torque_limits) == 8
    assert "paper" in repr(v)
    assert "units" in wmr.Vehicle.__doc__ and "SingularError" in wmr.Vehicle.__doc__
    for method in ["evaluate", "dynamics", "accelerations", "jacobians", "odometry", "joint_rates"]:
        assert "rad" in getattr(wmr.Vehicle, method).__doc__, method
    assert issubclass(wmr.SingularError, ValueError)


def single_calls():
    """Every batched evaluation as (name, call(vehicle, *rows), row arrays)."""
    n = 4
    psi, rates, tau, g = states(n, 40, seed=4)
    psi[:, :] = np.clip(psi, -1.0, 1.0)  # regular for the paper's joint set
    rng = np.random.default_rng(5)
    twist_dot = rng.uniform(-1, 1, (40, 3))
    torques = rng.uniform(-1, 1, (40, 2 * n))
    # Twists some steering holds steady: |d_i w| <= |v_A| (docs/model.md §11).
    steady = np.column_stack([0.1 * rates[:, 0], 1.0 + np.abs(rates[:, 1]), rates[:, 2]])
    return [
        ("evaluate", lambda v, p, r: v.evaluate(p, r), (psi, rates)),
        ("evaluate_g", lambda v, p, r, b: v.evaluate(p, r, g_body=b), (psi, rates, g)),
        ("evaluate_platform", lambda v, p, r: v.evaluate(p, r, coordinates="platform"), (psi, rates)),
        ("dynamics", lambda v, p, r: v.dynamics(p, r), (psi, rates)),
        ("dynamics_platform", lambda v, p, r: v.dynamics(p, r, coordinates="platform"), (psi, rates)),
        ("inertia_and_c_rates", lambda v, p, r: v.inertia_and_c_rates(p, r), (psi, rates)),
        ("accelerations", lambda v, p, r, t, b: v.accelerations(p, r, t, g_body=b), (psi, rates, tau, g)),
        ("accelerations_platform", lambda v, p, r, t: v.accelerations(p, r, t, coordinates="platform"), (psi, rates, tau)),
        ("jacobians", lambda v, p, r, t, b: v.jacobians(p, r, t, g_body=b), (psi, rates, tau, g)),
        ("jacobians_platform", lambda v, p, r, t: v.jacobians(p, r, t, coordinates="platform"), (psi, rates, tau)),
        ("gravity", lambda v, p: v.gravity(p), (psi,)),
        ("q_matrix", lambda v, p: v.q_matrix(p), (psi,)),
        ("joint_rates", lambda v, p, r: v.joint_rates(p, r), (psi, rates)),
        ("joint_accelerations", lambda v, p, r, d: v.joint_accelerations(p, r, d), (psi, rates, twist_dot)),
        ("steady_steering", lambda v, r: v.steady_steering(r), (steady,)),
        ("traction", lambda v, p, r, d, x: wmr.traction(v, p, r, d, x), (psi, rates, twist_dot, torques)),
    ]


def as_list(result):
    if isinstance(result, dict):
        return [result[k] for k in sorted(result)]
    if isinstance(result, tuple):
        return list(result)
    return [result]


@pytest.mark.parametrize("name,call,args", single_calls(), ids=[c[0] for c in single_calls()])
def test_a_batch_equals_a_loop_of_single_states(name, call, args):
    v = wmr.Vehicle("paper")
    batched = as_list(call(v, *args))
    count = len(args[0])
    singles = [as_list(call(v, *[a[k] for a in args])) for k in range(count)]
    for i, b in enumerate(batched):
        b = np.asarray(b)
        assert b.shape[0] == count
        stacked = np.stack([np.asarray(s[i]) for s in singles])
        np.testing.assert_array_equal(b, stacked, err_msg=name)
        assert np.asarray(singles[0][i]).shape == b.shape[1:]
    # A single state goes with every state of a batch (here the first rates for all).
    if len(args) >= 2:
        mixed = as_list(call(v, args[0], args[1][0], *args[2:]))
        first = as_list(call(v, args[0][0], args[1][0], *[a[0] for a in args[2:]]))
        for m, f in zip(mixed, first):
            np.testing.assert_array_equal(np.asarray(m)[0], np.asarray(f))


def test_a_large_batch_is_the_same_on_every_thread_count():
    # 10,000 states are cut into chunks over the cores; the result must be the loop's.
    v = wmr.Vehicle("paper")
    psi, rates, tau, _ = states(4, 10_000, seed=6)
    psi = np.clip(psi, -1.0, 1.0)
    whole = v.accelerations(psi, rates, tau)
    parts = np.concatenate([v.accelerations(psi[k : k + 100], rates[k : k + 100], tau[k : k + 100]) for k in range(0, 10_000, 100)])
    np.testing.assert_array_equal(whole, parts)


@pytest.mark.parametrize(
    "psi,rates,message",
    [
        (np.zeros(3), np.zeros(3), r"psi: expected shape \(4,\) or \(N, 4\), got \(3,\)"),
        (np.zeros((2, 5)), np.zeros((2, 3)), r"got \(2, 5\)"),
        (np.zeros((2, 2, 4)), np.zeros((2, 3)), r"got \(2, 2, 4\)"),
        (np.zeros(4), np.zeros(2), r"(rates|twist): expected shape \(3,\)"),
        (np.zeros((2, 4)), np.zeros((3, 3)), r"psi has 2 states but (rates|twist) has 3"),
        ([0.0, np.nan, 0.0, 0.0], np.zeros(3), r"psi\[1\] = NaN is not a finite number"),
        (np.zeros((3, 4)), [[0, 0, 0], [0, np.inf, 0], [0, 0, 0]], r"(rates|twist)\[1, 1\] = inf"),
        ("abcd", np.zeros(3), r"psi: expected an array of numbers"),
    ],
)
def test_bad_input_is_a_value_error(psi, rates, message):
    v = wmr.Vehicle("paper")
    for call in [v.evaluate, v.dynamics, v.accelerations, v.jacobians, v.inertia_and_c_rates, v.joint_rates]:
        with pytest.raises(ValueError, match=message):
            call(psi, rates)


def test_other_bad_input():
    v = wmr.Vehicle("paper")
    with pytest.raises(ValueError, match="coordinates must be"):
        v.accelerations(np.zeros(4), np.zeros(3), coordinates="polar")
    with pytest.raises(ValueError, match=r"tau: expected shape \(3,\)"):
        v.accelerations(np.zeros(4), np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="branch must be"):
        v.steady_steering([1.0, 0.0, 0.0], "sideways")
    with pytest.raises(ValueError, match="backend must be"):
        wmr.Vehicle("paper", backend="fast")


def test_unknown_vehicles_and_bad_files(tmp_path):
    with pytest.raises(ValueError, match="is neither a bundled vehicle"):
        wmr.Vehicle("no_such_vehicle")
    bad = tmp_path / "bad.toml"
    bad.write_text("[platform]\nmass = -1\n")
    with pytest.raises(ValueError, match="bad.toml"):
        wmr.Vehicle(str(bad))
    with pytest.raises(ValueError):
        wmr.Vehicle(str(tmp_path / "missing.toml"))


def test_singular_states_raise_singular_error_naming_the_state():
    v = wmr.Vehicle("paper")
    psi = np.zeros((3, 4))
    psi[2] = np.pi / 2  # every wheel across: J_b singular for the paper's joint set
    with pytest.raises(wmr.SingularError, match="state 2: singular or ill-conditioned"):
        v.accelerations(psi, np.zeros(3))
    with pytest.raises(ValueError):  # a SingularError is a ValueError
        v.evaluate(psi[2], np.zeros(3))
    # Platform coordinates have no singular state (docs/model.md §10).
    assert np.all(np.isfinite(v.accelerations(psi, [0.0, 0.0, 0.3], coordinates="platform")))
