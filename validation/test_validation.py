"""The exported models in MuJoCo against wmr (docs/model.md §22).

Run with `validation/run_tests.sh` (installs mujoco and numpy into validation/.venv).
"""

import sys
import unittest
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import wmrmj  # noqa: E402
from replay import validate  # noqa: E402

VEHICLES = sorted(p.stem for p in (wmrmj.ROOT / "vehicles").glob("*.toml"))
CONFIGURATIONS = 40

# Each entry of these matrices is a sum of a few dozen products of O(1) numbers (masses,
# lever arms and inertias of at most 1e1 in SI units), so round-off stays near 1e-15 of the
# largest entry; 1e-12 leaves three decades and still fails on any wrong mass, inertia or
# placement in the export (those show as 1e-4 or more).
RELATIVE = 1e-12


def configurations(vehicle, n_units, seed):
    """Random upright configurations: position, heading, steering and wheel angles."""
    rng = np.random.default_rng(seed)
    for _ in range(CONFIGURATIONS):
        yield (rng.normal(), rng.normal(), rng.uniform(-np.pi, np.pi),
               rng.uniform(-np.pi, np.pi, n_units), rng.uniform(-10, 10, n_units))


def relative(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


class MassMatrix(unittest.TestCase):
    def test_the_free_tree_mass_matrix_is_section_5s(self):
        """mj_fullM equals J^T M J, M = blockdiag(I_b, m_b 1) of section 5 from the vehicle file."""
        for vehicle in VEHICLES:
            spec = wmrmj.read_vehicle(vehicle)
            units = [u["name"] for u in spec["unit"]]
            model = wmrmj.load(vehicle)
            data = mujoco.MjData(model)
            layout = wmrmj.Layout(model, units)
            worst = 0.0
            for x, y, beta, psi, theta in configurations(vehicle, len(units), 1):
                wmrmj.set_planar(model, data, layout, x, y, beta, psi, theta)
                mj = wmrmj.full_mass_matrix(model, data)
                ref = wmrmj.section5_tree_mass_matrix(spec, layout, model.nv, beta, psi)
                worst = max(worst, relative(mj, ref))
            with self.subTest(vehicle=vehicle):
                self.assertLess(worst, RELATIVE)

    def test_the_platform_inertia_is_wmrs(self):
        """E^T mj_fullM E equals `wmr eval`'s I_P (section 10), E the map from t_a to MuJoCo's speeds."""
        for vehicle in VEHICLES:
            spec = wmrmj.read_vehicle(vehicle)
            units = [u["name"] for u in spec["unit"]]
            model = wmrmj.load(vehicle)
            data = mujoco.MjData(model)
            layout = wmrmj.Layout(model, units)
            states = list(configurations(vehicle, len(units), 2))
            evaluated = wmrmj.eval_platform(vehicle, [s[3] for s in states])
            worst = 0.0
            for (x, y, beta, psi, theta), (q, inertia) in zip(states, evaluated):
                wmrmj.set_planar(model, data, layout, x, y, beta, psi, theta)
                e = wmrmj.platform_speeds_map(layout, model.nv, beta, q)
                worst = max(worst, relative(e.T @ wmrmj.full_mass_matrix(model, data) @ e, inertia))
            with self.subTest(vehicle=vehicle):
                self.assertLess(worst, RELATIVE)

    def test_the_urdf_has_the_mjcfs_joints_and_inertias(self):
        """MuJoCo loads the URDF (root fixed); its joint-space mass matrix is the MJCF's hinge block."""
        for vehicle in VEHICLES:
            units = [u["name"] for u in wmrmj.read_vehicle(vehicle)["unit"]]
            mjcf, urdf = wmrmj.load(vehicle, "mjcf"), wmrmj.load(vehicle, "urdf")
            d_mjcf, d_urdf = mujoco.MjData(mjcf), mujoco.MjData(urdf)
            l_mjcf = wmrmj.Layout(mjcf, units)
            l_urdf = wmrmj.Layout(urdf, units)
            self.assertEqual(urdf.nv, 2 * len(units))
            worst = 0.0
            for _, _, _, psi, theta in configurations(vehicle, len(units), 3):
                wmrmj.set_planar(mjcf, d_mjcf, l_mjcf, 0.0, 0.0, 0.0, psi, theta)
                d_urdf.qpos[[a for a, _ in l_urdf.steer]] = psi
                d_urdf.qpos[[a for a, _ in l_urdf.drive]] = theta
                hinges = wmrmj.full_mass_matrix(mjcf, d_mjcf)[np.ix_(l_mjcf.qvel, l_mjcf.qvel)]
                fixed = wmrmj.full_mass_matrix(urdf, d_urdf)[np.ix_(l_urdf.qvel, l_urdf.qvel)]
                worst = max(worst, relative(fixed, hinges))
            with self.subTest(vehicle=vehicle):
                self.assertLess(worst, RELATIVE)


class Replay(unittest.TestCase):
    def test_the_paper_run_with_joint_feedback_stays_on_the_circle(self):
        """The paper run's torques plus joint-level PD keep MuJoCo within 1 mm and 1e-3 rad."""
        result = validate("paper")
        pd = result["errors"]["PD + feed-forward"]
        self.assertLess(pd["path"], 1e-3)
        self.assertLess(pd["heading"], 1e-3)
        self.assertEqual(pd["off_ground"], 0)
        # The open loop is reported, not bounded: MuJoCo's soft contacts creep where the
        # rolling model has no slip, and nothing corrects the drift. It must still have run.
        self.assertTrue(np.isfinite(result["errors"]["open loop"]["path"]))


if __name__ == "__main__":
    unittest.main()
