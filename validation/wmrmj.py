"""MuJoCo beside wmr: load an exported vehicle, build the matrices wmr defines, replay a run.

Everything here reads wmr's outputs (`wmr export`, `wmr eval`, `wmr simulate`) and the
vehicle file; nothing is copied from the Rust code. Section numbers refer to docs/model.md.
"""

import csv
import json
import os
import subprocess
import tomllib
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def wmr_binary():
    """The wmr program: $WMR, else the release build of this repository."""
    return os.environ.get("WMR", str(ROOT / "target" / "release" / "wmr"))


def wmr(*args, stdin=None):
    """Runs the wmr program; its standard output, or an error carrying its standard error."""
    done = subprocess.run(
        [wmr_binary(), *args], input=stdin, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(f"wmr {' '.join(args)}: {done.stderr.strip()}")
    return done.stdout


def vehicle_file(vehicle):
    """The vehicle file of a bundled name or a path."""
    path = Path(vehicle)
    if path.suffix == ".toml" or os.sep in vehicle:
        return path
    return ROOT / "vehicles" / f"{vehicle}.toml"


def read_vehicle(vehicle):
    """The vehicle file as a dictionary."""
    with open(vehicle_file(vehicle), "rb") as f:
        return tomllib.load(f)


def load(vehicle, fmt="mjcf"):
    """MuJoCo's model of `wmr export <vehicle> --format <fmt>`."""
    return mujoco.MjModel.from_xml_string(wmr("export", vehicle, "--format", fmt))


class Layout:
    """Where each of wmr's joints lives in MuJoCo's qpos and qvel (section 3's canonical order)."""

    def __init__(self, model, units):
        self.units = units
        def joint(name):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if j < 0:
                raise KeyError(f"the export has no joint `{name}`")
            return model.jnt_qposadr[j], model.jnt_dofadr[j]
        self.drive = [joint(f"{u}_drive") for u in units]
        self.steer = [joint(f"{u}_steer") for u in units]
        # Canonical order: theta_1, psi_1, theta_2, psi_2, ...
        self.qpos = [a for d, s in zip(self.drive, self.steer) for a in (d[0], s[0])]
        self.qvel = [a for d, s in zip(self.drive, self.steer) for a in (d[1], s[1])]
        self.wheels = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{u}_wheel") for u in units
        ]
        self.platform = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "platform")


def set_planar(model, data, layout, x, y, beta, psi, theta, z=0.0):
    """Sets the platform upright at (x, y, z) with heading beta, and every joint angle."""
    data.qpos[:] = 0.0
    data.qpos[0:3] = (x, y, z)
    data.qpos[3:7] = (np.cos(beta / 2), 0.0, 0.0, np.sin(beta / 2))
    for i in range(len(layout.units)):
        data.qpos[layout.drive[i][0]] = theta[i]
        data.qpos[layout.steer[i][0]] = psi[i]


def full_mass_matrix(model, data):
    """MuJoCo's joint-space mass matrix of the free tree at data's configuration."""
    mujoco.mj_forward(model, data)
    dense = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, dense)
    return dense


def rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def section5_tree_mass_matrix(vehicle, layout, nv, beta, psi):
    """J^T M J of the free tree, M = blockdiag(I_b^N, m_b 1) of section 5 from the vehicle file.

    J maps MuJoCo's velocities (the free joint's: velocity of the platform's origin C in
    world axes, angular velocity in platform axes; then the hinges) to each body's twist
    [omega_b; v_b] at its mass centre, built here from section 2's geometry and section 5's
    mass centres: the platform at C + c_0, a link at A_i + s_u u_i + s_e e_i, a wheel at
    O_i = A_i - d_i u_i, at the heights of section 7 (the export's defaults where absent).
    """
    p = vehicle["platform"]
    units = vehicle["unit"]
    r_max = max(u["radius"] for u in units)
    rot = rot_z(beta)
    blocks, jacobians = [], []

    def body(mass, inertia_local, angle, centre_b, steer_of=None, spin_of=None):
        # Mass centre relative to C, world axes.
        rel = rot @ centre_b
        j = np.zeros((6, nv))
        j[0:3, 3:6] = rot  # platform angular velocity, body axes -> world
        j[3:6, 0:3] = np.eye(3)
        j[3:6, 3:6] = -skew(rel) @ rot  # omega x rel
        if steer_of is not None:
            i, axis_b = steer_of
            dof = layout.steer[i][1]
            j[0:3, dof] = (0.0, 0.0, 1.0)
            j[3:6, dof] = np.cross((0.0, 0.0, 1.0), rot @ (centre_b - axis_b))
        if spin_of is not None:
            i, axle = spin_of
            j[0:3, layout.drive[i][1]] = axle  # the wheel's own centre does not move
        r = rot_z(angle)
        blocks.append((mass, r @ np.asarray(inertia_local) @ r.T))
        jacobians.append(j)

    c0 = p["mass_centre"]
    body(p["mass"], p["inertia"], beta, np.array([c0[0], c0[1], p.get("height", r_max)]))
    for i, u in enumerate(units):
        a = np.array([u["axis"][0], u["axis"][1], 0.0])
        uu = np.array([np.cos(psi[i]), np.sin(psi[i]), 0.0])
        ee = np.array([-np.sin(psi[i]), np.cos(psi[i]), 0.0])
        link = u["link"]
        su, se = link["mass_centre"]
        centre = a + su * uu + se * ee
        centre[2] = link.get("height", u["radius"])
        body(link["mass"], link["inertia"], beta + psi[i], centre, steer_of=(i, a))
        w = u["wheel"]
        o = a - u["trail"] * uu
        o[2] = u["radius"]
        wheel = np.diag([w["diametral_inertia"], w["axial_inertia"], w["diametral_inertia"]])
        body(w["mass"], wheel, beta + psi[i], o, steer_of=(i, a), spin_of=(i, rot @ ee))
    m = np.zeros((nv, nv))
    for (mass, inertia), j in zip(blocks, jacobians):
        mb = np.zeros((6, 6))
        mb[0:3, 0:3] = inertia
        mb[3:6, 3:6] = mass * np.eye(3)
        m += j.T @ mb @ j
    return m


def platform_speeds_map(layout, nv, beta, q):
    """MuJoCo's velocities from the platform twist t_a = [w, v_Cx, v_Cy] (section 10):
    the free joint's linear velocity R(beta) v_C, its angular velocity w k (platform axes),
    the joint rates Q t_a."""
    e = np.zeros((nv, 3))
    rot = rot_z(beta)
    e[0:3, 1:3] = rot[:, 0:2]
    e[5, 0] = 1.0
    q = np.asarray(q)
    for k, dof in enumerate(layout.qvel):
        e[dof, :] = q[k, :]
    return e


def eval_platform(vehicle, psi_rows):
    """`wmr eval --coordinates platform` on steering angles (zero twist): Q and I_P per row."""
    lines = "".join(json.dumps({"psi": list(p), "rates": [0.0, 0.0, 0.0]}) + "\n" for p in psi_rows)
    out = wmr("eval", vehicle, "--coordinates", "platform", stdin=lines)
    rows = [json.loads(line) for line in out.splitlines()]
    for row in rows:
        if "error" in row:
            raise RuntimeError(f"wmr eval, line {row['line']}: {row['error']}")
    return [(np.array(r["Q"]), np.array(r["I"])) for r in rows]


def read_run(folder):
    """timeseries.csv of a `wmr simulate` run as a dictionary of columns."""
    with open(Path(folder) / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    # An empty cell (a quantity not computed at that sample) reads as NaN.
    values = np.array([[float(c) if c else np.nan for c in row] for row in rows[1:]])
    names = rows[0]
    return {name: values[:, k] for k, name in enumerate(names)}


def yaw(quat):
    """Heading about the vertical of a unit quaternion (w, x, y, z)."""
    w, x, y, z = quat
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class Gains:
    """Joint-level PD gains: drive and steer stiffness (N m/rad) and damping (N m s/rad)."""

    def __init__(self, kp_drive=20.0, kd_drive=1.0, kp_steer=5.0, kd_steer=0.2):
        self.kp = (kp_drive, kp_steer)
        self.kd = (kd_drive, kd_steer)


def replay(model, run, layout, gains=None, settle=1.0):
    """Replays a `wmr simulate` run's joint torques x(t) (section 6) in MuJoCo.

    With `gains`, each motor adds joint-level PD on the run's inverse-kinematics joint
    angles and rates (feed-forward plus feedback); without, it is the open loop. The vehicle
    first settles onto its wheels for `settle` s holding the initial angles, then starts at
    the run's initial pose at rest. Returns the MuJoCo trajectory at the run's sample times:
    t, X, Y, beta, theta and psi (n columns each), and each wheel's slip speed, m/s (the
    horizontal speed of the wheel's material point at the ground).
    """
    data = mujoco.MjData(model)
    n = len(layout.units)
    t = run["t"]
    cols = lambda fmt: np.stack([run[fmt.format(i + 1)] for i in range(n)], axis=1)
    theta_ref, psi_ref = cols("theta_{}"), cols("psi_{}")
    dtheta_ref, dpsi_ref = cols("theta_dot_{}"), cols("psi_dot_{}")
    x_drive, x_steer = cols("tau_drive_{}"), cols("tau_steer_{}")
    dt = model.opt.timestep
    steps = int(round(t[-1] / dt))
    mid = (np.arange(steps) + 0.5) * dt
    at = lambda a: np.stack([np.interp(mid, t, a[:, i]) for i in range(n)], axis=1)
    ff = (at(x_drive), at(x_steer))
    ref = (at(theta_ref), at(psi_ref)) if gains else None
    dref = (at(dtheta_ref), at(dpsi_ref)) if gains else None
    drive_act = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{u}_drive") for u in layout.units]
    steer_act = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{u}_steer") for u in layout.units]

    def start():
        set_planar(model, data, layout, run["X"][0], run["Y"][0], run["beta"][0], psi_ref[0], theta_ref[0])

    start()
    hold = Gains()
    for _ in range(int(round(settle / dt))):
        for i in range(n):
            for kind, (joints, act, q0) in enumerate(
                ((layout.drive, drive_act, theta_ref[0]), (layout.steer, steer_act, psi_ref[0]))
            ):
                qa, va = joints[i]
                data.ctrl[act[i]] = hold.kp[kind] * (q0[i] - data.qpos[qa]) - hold.kd[kind] * data.qvel[va]
        mujoco.mj_step(model, data)
    z, quat = data.qpos[2], data.qpos[3:7].copy()
    start()
    data.qpos[2], data.qpos[3:7] = z, quat
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)

    out = {k: [] for k in ("t", "X", "Y", "beta", "theta", "psi", "slip")}
    every = int(round((t[1] - t[0]) / dt))
    velocity = np.zeros(6)

    def record(time):
        out["t"].append(time)
        out["X"].append(data.qpos[0])
        out["Y"].append(data.qpos[1])
        out["beta"].append(yaw(data.qpos[3:7]))
        out["theta"].append([data.qpos[a] for a, _ in layout.drive])
        out["psi"].append([data.qpos[a] for a, _ in layout.steer])
        # The contact point of each wheel: MuJoCo's, midway through the soft penetration.
        at_contact = {}
        for c in data.contact[: data.ncon]:
            for g in (c.geom1, c.geom2):
                at_contact[model.geom_bodyid[g]] = c.pos.copy()
        slip = []
        for b in layout.wheels:
            if b not in at_contact:
                slip.append(np.nan)  # the wheel is off the ground
                continue
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, velocity, 0)
            arm = at_contact[b] - data.xpos[b]
            point = velocity[3:6] + np.cross(velocity[0:3], arm)
            slip.append(np.hypot(point[0], point[1]))
        out["slip"].append(slip)

    record(0.0)
    for k in range(steps):
        for i in range(n):
            for kind, (joints, act) in enumerate(((layout.drive, drive_act), (layout.steer, steer_act))):
                u = ff[kind][k, i]
                if gains:
                    qa, va = joints[i]
                    u += gains.kp[kind] * (ref[kind][k, i] - data.qpos[qa])
                    u += gains.kd[kind] * (dref[kind][k, i] - data.qvel[va])
                data.ctrl[act[i]] = u
        mujoco.mj_step(model, data)
        if (k + 1) % every == 0:
            record((k + 1) * dt)
    result = {k: np.array(v) for k, v in out.items()}
    # Headings wrap at +-pi in MuJoCo's quaternion; the run's heading does not.
    result["beta"] = np.unwrap(result["beta"])
    return result


def errors(run, mj):
    """Largest deviations of a MuJoCo replay from the run: path (m), heading (rad), steering (rad)."""
    n = mj["psi"].shape[1]
    t = mj["t"]
    x, y, beta = (np.interp(t, run["t"], run[k]) for k in ("X", "Y", "beta"))
    psi = np.stack([np.interp(t, run["t"], run[f"psi_{i + 1}"]) for i in range(n)], axis=1)
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi
    return {
        "path": float(np.max(np.hypot(mj["X"] - x, mj["Y"] - y))),
        "heading": float(np.max(np.abs(mj["beta"] - beta))),
        "steering": float(np.max(np.abs(wrap(mj["psi"] - psi)))),
        "slip": float(np.nanmax(mj["slip"])),
        "off_ground": int(np.isnan(mj["slip"]).sum()),
    }
