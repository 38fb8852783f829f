//! Contact forces, normal loads and the traction split (docs/model.md §12): balances against
//! the numeric reference's body accelerations, an independent Newton-Euler computation per
//! body on the paper's manoeuvre, and the traction split's targets on every bundled manoeuvre.

mod common;

use std::path::{Path, PathBuf};

use common::{manoeuvre, paper_text, root, scratch, vehicle, wmr_command};
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector, Vector3};
use rand::Rng;
use wmr::loads::contact::{contacts, peak_utilisation, ContactModel, ContactSetupError, GRAVITY};
use wmr::loads::distribute::{b_matrix, minimum_norm, null_space_of, Distribution};
use wmr::loads::path::Finding;
use wmr::loads::traction::Traction;
use wmr::manoeuvre::Manoeuvre;
use wmr::output;
use wmr::reference::inertia::body_inertias;
use wmr::reference::Reference;
use wmr::sim::coordinates::Coordinates;
use wmr::sim::{simulate, Options, SetupError, Simulation};
use wmr_derive::Vehicle;

fn paper_with(from: &str, to: &str) -> Vehicle {
    let text = paper_text();
    assert!(text.contains(from), "{from}");
    Vehicle::from_toml(&text.replace(from, to), Path::new("paper.toml"), "paper").unwrap()
}

/// Every bundled manoeuvre: the paper's built-in one and `manoeuvres/*.toml`.
fn bundled_manoeuvres() -> Vec<Manoeuvre> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("manoeuvres"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    std::iter::once(Manoeuvre::paper())
        .chain(files.iter().map(|p| Manoeuvre::from_file(p).unwrap()))
        .collect()
}

fn run(v: &Vehicle, m: &Manoeuvre, distribution: Distribution) -> Simulation {
    let model = Reference::new(v);
    let opts = Options {
        distribution,
        stability_interval: 1e9,
        ..Options::default()
    };
    simulate(&model, v, m, &opts, &mut |_, _| {}).unwrap()
}

/// The mass centre of every body in B (x, y, height), body order of docs/model.md §5.
fn centres(v: &Vehicle, psi: &[f64]) -> Vec<Vector3<f64>> {
    let p = &v.platform;
    let mut out = vec![Vector3::new(
        p.mass_centre[0],
        p.mass_centre[1],
        p.height.unwrap(),
    )];
    for (u, &psi) in v.units.iter().zip(psi) {
        let (s, c) = psi.sin_cos();
        let [su, se] = u.link.mass_centre;
        out.push(Vector3::new(
            u.axis[0] + su * c - se * s,
            u.axis[1] + su * s + se * c,
            u.link.height.unwrap(),
        ));
        out.push(Vector3::new(
            u.axis[0] - u.trail * c,
            u.axis[1] - u.trail * s,
            u.radius,
        ));
    }
    out
}

/// One body's motion from stacked twists: angular velocity, angular acceleration, and the
/// acceleration of its mass centre.
struct BodyMotion {
    omega: Vector3<f64>,
    omega_dot: Vector3<f64>,
    acc: Vector3<f64>,
}

/// Every body's motion: `t = T r`, `t_dot = T r_dot + T_dot r` (docs/model.md §5, §10).
fn motions(
    t: &DMatrix<f64>,
    t_dot: &DMatrix<f64>,
    r: &[f64; 3],
    r_dot: &[f64; 3],
) -> Vec<BodyMotion> {
    let (r, r_dot) = (Vector3::from(*r), Vector3::from(*r_dot));
    let twist = t * r;
    let rate = t * r_dot + t_dot * r;
    (0..t.nrows() / 6)
        .map(|b| BodyMotion {
            omega: twist.fixed_rows::<3>(6 * b).into_owned(),
            omega_dot: rate.fixed_rows::<3>(6 * b).into_owned(),
            acc: rate.fixed_rows::<3>(6 * b + 3).into_owned(),
        })
        .collect()
}

/// The rate of angular momentum about the mass centre, `I omega_dot + omega x I omega`.
fn h_dot(inertia: &Matrix3<f64>, m: &BodyMotion) -> Vector3<f64> {
    inertia * m.omega_dot + m.omega.cross(&(inertia * m.omega))
}

/// Contact forces and normal loads of every unit from the Newton-Euler equations of each
/// body, written here without the closed forms of docs/model.md §12: per unit the wheel's
/// and the link's horizontal force balances, the wheel's moments about its axle and about
/// the vertical, and the link's vertical moment, in the unknowns F_i (ground on wheel),
/// P_i (link on wheel at the axle), R_i (platform on link at A_i) and M_i (link on wheel,
/// vertical moment); the normal loads from the vertical force and the two horizontal
/// moments about the ground point under C with gravity and the d'Alembert forces at the
/// mass-centre heights, the minimum-norm solution by SVD. Returns (F_i in B, N_i).
fn newton_euler(
    v: &Vehicle,
    psi: &[f64],
    bodies: &[BodyMotion],
    x: &[f64],
    joint_rates: &[f64],
) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let inertias = body_inertias(v, 0.0, psi);
    let g = centres(v, psi);
    let k = Vector3::z();
    let flat = |p: Vector3<f64>| Vector3::new(p.x, p.y, 0.0);
    let mut forces = Vec::new();
    for (i, u) in v.units.iter().enumerate() {
        let (link, wheel) = (2 * i + 1, 2 * i + 2);
        let (s, c) = psi[i].sin_cos();
        let e = Vector3::new(-s, c, 0.0);
        let a = Vector3::new(u.axis[0], u.axis[1], 0.0);
        let x_drive = x[2 * i] - u.drive_damping * joint_rates[2 * i];
        let x_steer = x[2 * i + 1] - u.steer_damping * joint_rates[2 * i + 1];
        let (mw, ms) = (u.wheel.mass, u.link.mass);
        let hw = h_dot(&inertias[wheel].1, &bodies[wheel]);
        let hs = h_dot(&inertias[link].1, &bodies[link]);
        // Moment about a body's mass centre of a horizontal force applied at `at`.
        let moment =
            |at: Vector3<f64>, centre: Vector3<f64>, f: Vector3<f64>| (at - centre).cross(&f);
        let contact = flat(g[wheel]); // the ground point below the wheel centre
        let mut m = SMatrix::<f64, 7, 7>::zeros();
        let mut rhs = SVector::<f64, 7>::zeros();
        let unit_x = Vector3::x();
        let unit_y = Vector3::y();
        // Unknowns: 0, 1 F; 2, 3 P; 4, 5 R; 6 M.
        for (col, f) in [(0, unit_x), (1, unit_y)] {
            m[(0, col)] = f.x; // wheel, x: F + P = m_w a_w
            m[(1, col)] = f.y;
            m[(2, col)] = e.dot(&moment(contact, g[wheel], f)); // wheel about its axle
            m[(3, col)] = k.dot(&moment(contact, g[wheel], f)); // wheel about the vertical
        }
        for (col, f) in [(2, unit_x), (3, unit_y)] {
            m[(0, col)] = f.x;
            m[(1, col)] = f.y;
            // The axle force acts at the wheel centre: no moment on the wheel.
            m[(4, col)] = -f.x; // link: R - P = m_s a_s
            m[(5, col)] = -f.y;
            m[(6, col)] = k.dot(&moment(flat(g[wheel]), flat(g[link]), -f));
        }
        for (col, f) in [(4, unit_x), (5, unit_y)] {
            m[(4, col)] = f.x;
            m[(5, col)] = f.y;
            m[(6, col)] = k.dot(&moment(a, flat(g[link]), f));
        }
        m[(3, 6)] = 1.0;
        m[(6, 6)] = -1.0;
        rhs[0] = mw * bodies[wheel].acc.x;
        rhs[1] = mw * bodies[wheel].acc.y;
        rhs[2] = e.dot(&hw) - x_drive;
        rhs[3] = k.dot(&hw);
        rhs[4] = ms * bodies[link].acc.x;
        rhs[5] = ms * bodies[link].acc.y;
        rhs[6] = k.dot(&hs) - x_steer;
        let y = m.lu().solve(&rhs).expect("regular unit equations");
        forces.push(Vector3::new(y[0], y[1], 0.0));
    }
    // Normal loads: sum N_i = m g and sum p_i x N_i k + sum r_b x (-m_b g k - m_b a_b) = 0.
    let n = v.n();
    let mut a = DMatrix::zeros(3, n);
    for i in 0..n {
        let p = flat(g[2 * i + 2]);
        let m = p.cross(&k);
        a[(0, i)] = 1.0;
        a[(1, i)] = m.x;
        a[(2, i)] = m.y;
    }
    let mut rhs = DVector::zeros(3);
    for (b, (mass, _)) in inertias.iter().enumerate() {
        let load = -*mass * GRAVITY * k - *mass * flat(bodies[b].acc);
        let m = g[b].cross(&load);
        rhs[0] += mass * GRAVITY;
        rhs[1] -= m.x;
        rhs[2] -= m.y;
    }
    let normals = a.svd(true, true).solve(&rhs, 1e-14).unwrap();
    (forces, normals.iter().copied().collect())
}

#[test]
fn contact_forces_balance_the_momentum_rates_of_all_bodies() {
    contact_forces_balance_on(wmr::manoeuvre::Ground::LEVEL, 12);
}

/// On a slope (docs/model.md §19) the in-plane weight joins the d'Alembert forces: the contact
/// forces balance `m_b (acc_b - g_B)` and the normal loads carry `m g cos alpha`.
#[test]
fn contact_forces_balance_the_weight_and_momentum_rates_on_a_slope() {
    contact_forces_balance_on(
        wmr::manoeuvre::Ground::from_degrees(17.0, 120.0).unwrap(),
        14,
    );
}

fn contact_forces_balance_on(ground: wmr::manoeuvre::Ground, seed: u64) {
    for v in common::vehicles() {
        let reference = Reference::new(&v);
        let model = ContactModel::new(&v).unwrap();
        let mut rng = common::rng(&v.name, seed);
        let inertias_at = |psi: &[f64]| body_inertias(&v, 0.0, psi);
        let mut worst = [0.0f64; 4];
        for _ in 0..200 {
            let psi: Vec<f64> = (0..v.n()).map(|_| rng.gen_range(-3.1..3.1)).collect();
            let t_a = [0, 1, 2].map(|_| rng.gen_range(-2.0..2.0));
            let t_a_dot = [0, 1, 2].map(|_| rng.gen_range(-3.0..3.0));
            let s = reference.platform_state(&psi, &t_a).unwrap();
            let damping = DMatrix::from_diagonal(&DVector::from_vec(wmr::sim::damping(&v)));
            let rates = &s.q * Vector3::from(t_a);
            // Q^T x = I_P t_a_dot - C_P t_a + Q^T D Q t_a (docs/model.md §10).
            let beta = rng.gen_range(-3.1..3.1);
            let g_b = ground.g_body(beta);
            let gamma = wmr_model::Model::platform_gravity(&reference, &psi).unwrap()
                * nalgebra::Vector2::from(g_b);
            let g_b = Vector3::new(g_b[0], g_b[1], 0.0);
            let tau = s.inertia * Vector3::from(t_a_dot) - s.c_rates
                + s.q.transpose() * (&damping * &rates)
                - gamma;
            let mut x = minimum_norm(&s.q.transpose(), &tau).unwrap();
            let null = null_space_of(&s.q.transpose()).unwrap();
            x += &null * DVector::from_fn(null.ncols(), |_, _| rng.gen_range(-1.0..1.0));
            let units = model
                .units_on_slope(&psi, &t_a, &t_a_dot, &ground, beta)
                .unwrap();
            let c = contacts(&units, x.as_slice());
            let bodies = motions(&s.t, &s.t_dot, &t_a, &t_a_dot);
            let inertias = inertias_at(&psi);
            let g = centres(&v, &psi);
            let (mut force, mut moment) = (Vector3::zeros(), 0.0);
            let (mut momentum_rate, mut angular_rate, mut scale) = (Vector3::zeros(), 0.0, 0.0f64);
            for (i, ci) in c.iter().enumerate() {
                let (sn, cs) = psi[i].sin_cos();
                let f = Vector3::new(
                    ci.f_long * cs - ci.f_lat * sn,
                    ci.f_long * sn + ci.f_lat * cs,
                    0.0,
                );
                let at = Vector3::new(units[i].centre[0], units[i].centre[1], 0.0);
                force += f;
                moment += at.cross(&f).z;
                scale = scale.max(f.norm());
            }
            for (b, (mass, inertia)) in inertias.iter().enumerate() {
                let p = *mass * (Vector3::new(bodies[b].acc.x, bodies[b].acc.y, 0.0) - g_b);
                momentum_rate += p;
                angular_rate +=
                    h_dot(inertia, &bodies[b]).z + Vector3::new(g[b].x, g[b].y, 0.0).cross(&p).z;
                scale = scale.max(p.norm());
            }
            // Round-off: some 30 operations on numbers of the size of the largest force.
            let tol = 1e-11 * scale.max(1.0);
            worst[0] = worst[0].max((force - momentum_rate).norm() / scale.max(1.0));
            worst[1] = worst[1].max((moment - angular_rate).abs() / scale.max(1.0));
            assert!(
                (force - momentum_rate).norm() <= tol,
                "{}: {force} vs {momentum_rate}",
                v.name
            );
            assert!(
                (moment - angular_rate).abs() <= tol,
                "{}: {moment} vs {angular_rate}",
                v.name
            );
            // The wheel-spin and steering-axis equations (§12) with the reference's accelerations.
            for (i, u) in v.units.iter().enumerate() {
                let (link, wheel) = (2 * i + 1, 2 * i + 2);
                let (sn, cs) = psi[i].sin_cos();
                let e = Vector3::new(-sn, cs, 0.0);
                let theta_ddot = e.dot(&bodies[wheel].omega_dot);
                let spin = u.wheel.axial_inertia * theta_ddot
                    - (x[2 * i] - u.drive_damping * rates[2 * i] - u.radius * c[i].f_long);
                let a = Vector3::new(u.axis[0], u.axis[1], 0.0);
                let about_a: f64 = [link, wheel]
                    .iter()
                    .map(|&b| (g[b] - a).cross(&(inertias[b].0 * (bodies[b].acc - g_b))).z)
                    .sum();
                let steer = (u.link.inertia[2][2] + u.wheel.diametral_inertia)
                    * bodies[link].omega_dot.z
                    + about_a
                    - (x[2 * i + 1] - u.steer_damping * rates[2 * i + 1] - u.trail * c[i].f_lat);
                worst[2] = worst[2].max(spin.abs());
                worst[3] = worst[3].max(steer.abs());
                // Torques of order 1 N m: round-off of a few operations.
                assert!(
                    spin.abs() <= 1e-11 * scale.max(1.0),
                    "{}: spin {spin:e}",
                    v.name
                );
                assert!(
                    steer.abs() <= 1e-11 * scale.max(1.0),
                    "{}: steer {steer:e}",
                    v.name
                );
            }
            let total: f64 = c.iter().map(|c| c.normal).sum();
            let weight = ground.normal_gravity() * inertias.iter().map(|b| b.0).sum::<f64>();
            assert!(
                (total - weight).abs() <= 1e-12 * weight,
                "{}: {total} vs {weight}",
                v.name
            );
        }
        println!(
            "{}: worst force, moment, spin, steer residuals {worst:?}",
            v.name
        );
    }
}

#[test]
fn normal_loads_at_rest_are_the_static_ones() {
    for v in common::vehicles() {
        let model = ContactModel::new(&v).unwrap();
        let mut rng = common::rng(&v.name, 13);
        for _ in 0..50 {
            let psi: Vec<f64> = (0..v.n()).map(|_| rng.gen_range(-3.1..3.1)).collect();
            let units = model.units(&psi, &[0.0; 3], &[0.0; 3]).unwrap();
            let rest: Vec<_> = (0..2 * v.n() + 1)
                .map(|_| BodyMotion {
                    omega: Vector3::zeros(),
                    omega_dot: Vector3::zeros(),
                    acc: Vector3::zeros(),
                })
                .collect();
            let (_, expected) = newton_euler(
                &v,
                &psi,
                &rest,
                &vec![0.0; 2 * v.n()],
                &vec![0.0; 2 * v.n()],
            );
            let weight: f64 = expected.iter().sum();
            for (u, e) in units.iter().zip(&expected) {
                // The same 3 x 3 solve by two factorisations: round-off of the weight.
                assert!(
                    (u.normal - e).abs() <= 1e-12 * weight,
                    "{}: {} vs {e}",
                    v.name,
                    u.normal
                );
            }
            let c = contacts(&units, &vec![0.0; 2 * v.n()]);
            assert!(
                c.iter().all(|c| c.util == 0.0),
                "{}: no force at rest",
                v.name
            );
        }
    }
}

#[test]
fn paper_manoeuvre_contacts_agree_with_newton_euler_of_each_body() {
    let v = vehicle("paper");
    let sim = run(&v, &Manoeuvre::paper(), Distribution::MinimumNorm);
    assert_eq!(sim.coordinates, Coordinates::Joints);
    let contact = sim
        .contact
        .as_ref()
        .expect("the paper vehicle has the traction keys");
    let reference = Reference::new(&v);
    let n = v.n();
    // The run's largest contact force and normal load: the scales of the comparison.
    let f_scale = contact
        .contacts
        .iter()
        .flatten()
        .map(|c| c.f_long.hypot(c.f_lat))
        .fold(0.0, f64::max);
    let n_scale = contact
        .contacts
        .iter()
        .flatten()
        .map(|c| c.normal)
        .fold(0.0, f64::max);
    let mut worst = [0.0f64; 3];
    for (s, c) in sim.samples.iter().zip(&contact.contacts) {
        let psi = &s.angles[n..];
        let state = reference.state(psi, &s.point.rates).unwrap();
        let bodies = motions(
            &state.t,
            &state.t_dot,
            &s.point.rates,
            &s.point.accelerations,
        );
        let joint_rates: Vec<f64> = (0..n).flat_map(|i| [s.rates[i], s.rates[n + i]]).collect();
        let (forces, normals) = newton_euler(&v, psi, &bodies, &s.split, &joint_rates);
        for i in 0..n {
            let (sn, cs) = psi[i].sin_cos();
            let (f_long, f_lat) = (
                forces[i].x * cs + forces[i].y * sn,
                -forces[i].x * sn + forces[i].y * cs,
            );
            let util = f_long.hypot(f_lat) / (0.6 * normals[i]);
            worst[0] = worst[0]
                .max((f_long - c[i].f_long).abs().max((f_lat - c[i].f_lat).abs()) / f_scale);
            worst[1] = worst[1].max((normals[i] - c[i].normal).abs() / n_scale);
            worst[2] = worst[2].max((util - c[i].util).abs() / util.max(1e-300));
        }
    }
    println!(
        "paper manoeuvre: relative differences f {:.1e}, N {:.1e}, util {:.1e}",
        worst[0], worst[1], worst[2]
    );
    // docs/model.md §12 target: 1e-8 relative (forces relative to the run's largest force,
    // the utilisation relative to itself).
    assert!(worst.iter().all(|w| *w <= 1e-8), "{worst:?}");
    assert!(f_scale > 0.0 && n_scale > 0.0);
}

/// The B of a sample in the coordinates of the run (docs/model.md §6, §10).
fn b_of(sim: &Simulation, reference: &Reference, k: usize) -> DMatrix<f64> {
    let s = &sim.samples[k];
    let psi = &s.angles[sim.units..];
    match sim.coordinates {
        Coordinates::Joints => {
            let g = reference.state(psi, &s.point.rates).unwrap().g;
            b_matrix(&reference.vehicle().layout(), &g)
        }
        Coordinates::Platform => reference
            .platform_state(psi, &s.point.rates)
            .unwrap()
            .q
            .transpose(),
    }
}

#[test]
fn traction_split_meets_its_targets_on_every_bundled_manoeuvre() {
    let v = vehicle("paper");
    let reference = Reference::new(&v);
    let limits: Vec<f64> = v.torque_limits().iter().map(|l| l.unwrap()).collect();
    for m in bundled_manoeuvres() {
        let sim = run(&v, &m, Distribution::Traction);
        let contact = sim.contact.as_ref().unwrap();
        let mn = contact.minimum_norm.as_ref().unwrap();
        let (mn_x, mn_c) = (&mn.splits, &mn.contacts);
        let tau_scale = sim
            .samples
            .iter()
            .flat_map(|s| s.point.tau)
            .fold(0.0f64, |a, t| a.max(t.abs()));
        let mut improved = 0;
        for (k, s) in sim.samples.iter().enumerate() {
            let b = b_of(&sim, &reference, k);
            let residual = &b * DVector::from_column_slice(&s.split) - Vector3::from(s.point.tau);
            // docs/model.md §12 targets: B x = tau to 1e-9 of the run's largest |tau|.
            assert!(
                residual.amax() <= 1e-9 * tau_scale,
                "{} t = {}: {:e}",
                m.name,
                s.t,
                residual.amax()
            );
            for (x, l) in s.split.iter().zip(&limits) {
                assert!(
                    x.abs() <= l + 1e-9,
                    "{} t = {}: {x} beyond {l}",
                    m.name,
                    s.t
                );
            }
            let within = mn_x[k].iter().zip(&limits).all(|(x, l)| x.abs() <= *l);
            let (ours, theirs) = (
                peak_utilisation(&contact.contacts[k]),
                peak_utilisation(&mn_c[k]),
            );
            if within {
                assert!(
                    ours <= theirs + 1e-7,
                    "{} t = {}: {ours} vs {theirs}",
                    m.name,
                    s.t
                );
            }
            improved += usize::from(ours < theirs - 1e-9);
        }
        assert!(
            contact.max_gap <= 1e-8,
            "{}: duality gap {:e}",
            m.name,
            contact.max_gap
        );
        assert!(
            contact.findings.is_empty(),
            "{}: {:?}",
            m.name,
            contact.findings
        );
        println!(
            "{}: {} samples, traction lowers the peak at {improved}",
            m.name,
            sim.samples.len()
        );
    }
}

#[test]
fn the_accelerating_turn_slips_with_the_minimum_norm_split_and_not_with_traction() {
    let v = vehicle("paper");
    let sim = run(&v, &manoeuvre("accelerating_turn"), Distribution::Traction);
    let contact = sim.contact.as_ref().unwrap();
    let peak = |c: &[Vec<wmr::loads::contact::Contact>]| {
        c.iter().map(|c| peak_utilisation(c)).fold(0.0, f64::max)
    };
    let (mn, ours) = (
        peak(&contact.minimum_norm.as_ref().unwrap().contacts),
        peak(&contact.contacts),
    );
    println!("accelerating turn: peak util minimum-norm {mn:.4}, traction {ours:.4}");
    assert!(mn >= 1.0 && ours < 1.0, "{mn} {ours}");
}

/// The largest utilisation of x = x_mn + N z, infinite where a limit is exceeded.
fn objective(
    units: &[wmr::loads::contact::UnitContact],
    x_mn: &DVector<f64>,
    null: &DMatrix<f64>,
    limits: &[f64],
    z: &[f64],
) -> f64 {
    let x = x_mn + null * DVector::from_column_slice(z);
    if x.iter().zip(limits).any(|(x, l)| x.abs() > *l) {
        return f64::INFINITY;
    }
    peak_utilisation(&contacts(units, x.as_slice()))
}

/// The optimality condition of min_z max_i util_i(z) where no motor is at its limit:
/// 0 lies in the convex hull of the gradients `M_i^T F_i / (|F_i| mu_i N_i)` of the wheels
/// whose utilisation is the maximum (within 1e-6). Returns the distance of the hull from 0
/// relative to the largest gradient, found over every subset of the active wheels.
fn stationarity(
    units: &[wmr::loads::contact::UnitContact],
    null: &DMatrix<f64>,
    x: &[f64],
    peak: f64,
) -> f64 {
    let c = contacts(units, x);
    let gradients: Vec<DVector<f64>> = units
        .iter()
        .zip(&c)
        .enumerate()
        .filter(|(_, (_, c))| c.util >= peak - 1e-6)
        .map(|(i, (u, c))| {
            let norm = c.f_long.hypot(c.f_lat);
            let d_long = null.row(2 * i).transpose() / u.radius;
            let d_lat = null.row(2 * i + 1).transpose() / u.trail;
            (d_long * c.f_long + d_lat * c.f_lat) / (norm * u.mu * u.normal)
        })
        .collect();
    let scale = gradients.iter().map(|g| g.norm()).fold(0.0, f64::max);
    let mut closest = f64::INFINITY;
    for mask in 1u32..(1 << gradients.len()) {
        let chosen: Vec<&DVector<f64>> = (0..gradients.len())
            .filter(|k| mask & (1 << k) != 0)
            .map(|k| &gradients[k])
            .collect();
        let m = chosen.len();
        // min |G l| subject to sum l = 1: [G^T G, 1; 1^T, 0] [l; nu] = [0; 1].
        let mut kkt = DMatrix::zeros(m + 1, m + 1);
        for a in 0..m {
            for b in 0..m {
                kkt[(a, b)] = chosen[a].dot(chosen[b]);
            }
            kkt[(a, m)] = 1.0;
            kkt[(m, a)] = 1.0;
        }
        let mut rhs = DVector::zeros(m + 1);
        rhs[m] = 1.0;
        let Some(sol) = kkt.lu().solve(&rhs) else {
            continue;
        };
        if (0..m).any(|a| sol[a] < -1e-12) {
            continue;
        }
        let point = chosen
            .iter()
            .enumerate()
            .fold(DVector::zeros(null.ncols()), |p, (a, g)| p + *g * sol[a]);
        closest = closest.min(point.norm());
    }
    closest / scale
}

#[test]
fn traction_split_is_optimal_against_a_fine_search_for_the_tricycle() {
    // n = 3: a 3-dimensional null space, searched on a grid refined around its best point.
    let v = vehicle("tricycle");
    let reference = Reference::new(&v);
    let model = ContactModel::new(&v).unwrap();
    let limits: Vec<f64> = v.torque_limits().iter().map(|l| l.unwrap()).collect();
    let mut rng = common::rng("tricycle", 14);
    let mut traction = Traction::new(&v.torque_limits());
    let mut checked = 0;
    while checked < 6 {
        let psi: Vec<f64> = (0..3).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let t_a = [
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-2.0..2.0),
            rng.gen_range(-1.0..1.0),
        ];
        let t_a_dot = [
            rng.gen_range(-2.0..2.0),
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-3.0..3.0),
        ];
        let s = reference.platform_state(&psi, &t_a).unwrap();
        let tau = s.inertia * Vector3::from(t_a_dot) - s.c_rates;
        let x_mn = minimum_norm(&s.q.transpose(), &tau).unwrap();
        let Some(units) = model.units(&psi, &t_a, &t_a_dot) else {
            continue;
        };
        if units.iter().any(|u| u.normal <= 0.0)
            || x_mn.iter().zip(&limits).any(|(x, l)| x.abs() > *l)
        {
            continue;
        }
        let q = &s.q;
        let split = traction.split(&units, q, x_mn.as_slice());
        if split.x.iter().zip(&limits).any(|(x, l)| x.abs() > l - 1e-6) {
            continue; // a motor at its limit: the stationarity test below does not apply
        }
        let ours = peak_utilisation(&contacts(&units, &split.x));
        let null = null_space_of(&q.transpose()).unwrap();
        // A grid of 21^3 points over a cube of half-width 4 N m, then a random search
        // (Luus-Jaakola) around the best point: 500 points per round in a cube that
        // shrinks by 0.95 after every round without improvement, 400 rounds; the random
        // directions find the narrow descent cones along the kinks of the max.
        let f = |z: &[f64]| objective(&units, &x_mn, &null, &limits, z);
        let (mut best, mut best_z) = (f(&[0.0; 3]), [0.0; 3]);
        let h = 0.4;
        for i in -10..=10 {
            for j in -10..=10 {
                for k in -10..=10 {
                    let z = [i as f64 * h, j as f64 * h, k as f64 * h];
                    let value = f(&z);
                    if value < best {
                        (best, best_z) = (value, z);
                    }
                }
            }
        }
        let mut half = h;
        for _ in 0..400 {
            let mut moved = false;
            for _ in 0..500 {
                let z = best_z.map(|c| c + rng.gen_range(-half..=half));
                let value = f(&z);
                if value < best {
                    (best, best_z, moved) = (value, z, true);
                }
            }
            if !moved {
                half *= 0.95;
            }
        }
        let certificate = stationarity(&units, &null, &split.x, ours);
        println!(
            "tricycle: traction {ours:.10}, fine search {best:.10}, gap {:e}, stationarity {certificate:e}",
            split.gap
        );
        // The search never beats the solver (beyond its 1e-10 tolerances) and comes within
        // 1e-4 of it (its resolution along the kinks of the max); the optimum is stationary:
        // the hull of the active gradients passes within 1e-4 (relative) of 0, where a
        // point off the optimum keeps a distance of the order of the gradients themselves
        // (the solver's 1e-10 gap leaves z uncertain to about 1e-5 along the kinks).
        assert!(best >= ours - 1e-9, "{best} < {ours}");
        assert!(best - ours <= 1e-4, "{best} vs {ours}");
        assert!(certificate <= 1e-4, "{certificate:e}");
        assert!(split.gap.abs() <= 1e-8, "{:e}", split.gap);
        checked += 1;
    }
}

#[test]
fn samples_beyond_the_motor_limits_are_reported_and_the_run_goes_on() {
    // Drive limits of 0.1 N m: no split gives the accelerating turn's torques.
    let v = paper_with("drive_torque_limit = 2.0", "drive_torque_limit = 0.1");
    let sim = run(&v, &manoeuvre("accelerating_turn"), Distribution::Traction);
    assert!(sim.failure().is_none());
    let contact = sim.contact.as_ref().unwrap();
    let mn_x = &contact.minimum_norm.as_ref().unwrap().splits;
    let limits: Vec<f64> = v.torque_limits().iter().map(|l| l.unwrap()).collect();
    let excess = |x: &[f64]| {
        x.iter()
            .zip(&limits)
            .map(|(x, l)| x.abs() - l)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut infeasible = 0;
    for f in &contact.findings {
        let Finding::Infeasible { motor, excess: by } = f.finding else {
            panic!("{f:?}");
        };
        let k = sim.samples.iter().position(|s| s.t == f.t).unwrap();
        let x = &sim.samples[k].split;
        // The reported motor and amount are those of the split used, and that split
        // exceeds the limits no more than the minimum-norm one.
        assert!(
            (excess(x) - by).abs() <= 1e-12 && (x[motor].abs() - limits[motor] - by).abs() <= 1e-12
        );
        assert!(
            by <= excess(&mn_x[k]) + 1e-9,
            "t = {}: {by} vs {}",
            f.t,
            excess(&mn_x[k])
        );
        infeasible += 1;
    }
    assert!(infeasible > 0);
    let summary = serde_json::to_value(output::summary(&sim, "reference")).unwrap();
    let reported = &summary["traction"]["infeasible"];
    assert!(!reported.as_array().unwrap().is_empty(), "{reported}");
    assert!(reported[0]["name"]
        .as_str()
        .unwrap()
        .starts_with("tau_drive_"));
}

#[test]
fn minimum_norm_limit_exceedances_are_flagged_by_motor() {
    let v = paper_with("drive_torque_limit = 2.0", "drive_torque_limit = 0.3");
    let sim = run(
        &v,
        &manoeuvre("accelerating_turn"),
        Distribution::MinimumNorm,
    );
    let contact = sim.contact.as_ref().unwrap();
    let flagged: Vec<usize> = contact
        .findings
        .iter()
        .map(|f| match f.finding {
            Finding::LimitExceeded { motor, excess } => {
                let k = sim.samples.iter().position(|s| s.t == f.t).unwrap();
                assert!((sim.samples[k].split[motor].abs() - 0.3 - excess).abs() <= 1e-15);
                motor
            }
            other => panic!("{other:?}"),
        })
        .collect();
    // Every sample and motor beyond 0.3 N m is flagged, and nothing else.
    let expected: usize = sim
        .samples
        .iter()
        .map(|s| s.split.iter().step_by(2).filter(|x| x.abs() > 0.3).count())
        .sum();
    assert_eq!(flagged.len(), expected);
    assert!(expected > 0);
    let summary = serde_json::to_value(output::summary(&sim, "reference")).unwrap();
    let names: Vec<&str> = summary["traction"]["limit_exceeded"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["name"].as_str().unwrap())
        .collect();
    assert!(
        names.iter().all(|n| n.starts_with("tau_drive_")),
        "{names:?}"
    );
}

#[test]
fn traction_on_a_vehicle_without_friction_names_the_key() {
    let v = paper_with("friction = 0.6\n", "");
    let model = Reference::new(&v);
    let opts = Options {
        distribution: Distribution::Traction,
        ..Options::default()
    };
    let e = simulate(&model, &v, &Manoeuvre::paper(), &opts, &mut |_, _| {}).unwrap_err();
    assert_eq!(
        e,
        SetupError::Contact(ContactSetupError::MissingKey {
            vehicle: "paper".into(),
            key: "unit[0].friction".into()
        })
    );
    assert!(e.to_string().contains("`unit[0].friction`"), "{e}");
    // The minimum-norm split needs no contact analysis: the run has none.
    let sim = run(&v, &manoeuvre("lane_change"), Distribution::MinimumNorm);
    assert!(sim.contact.is_none());
}

#[test]
fn the_csv_has_a_number_in_every_contact_cell() {
    let v = vehicle("paper");
    let sim = run(&v, &manoeuvre("lane_change"), Distribution::Traction);
    let text = output::csv(&sim);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let columns: Vec<usize> = ["f_long", "f_lat", "normal", "util"]
        .iter()
        .flat_map(|q| (1..=4).map(move |i| format!("{q}_{i}")))
        .map(|name| {
            header
                .iter()
                .position(|h| *h == name)
                .unwrap_or_else(|| panic!("{name}"))
        })
        .collect();
    let contact = sim.contact.as_ref().unwrap();
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        for (c, &col) in columns.iter().enumerate() {
            let value: f64 = cells[col]
                .parse()
                .unwrap_or_else(|_| panic!("{}", cells[col]));
            let expected = contact.contacts[k][c % 4];
            let expected = [
                expected.f_long,
                expected.f_lat,
                expected.normal,
                expected.util,
            ][c / 4];
            assert_eq!(value, expected);
        }
    }
}

#[test]
fn the_command_reports_infeasible_samples_and_exits_0() {
    let dir = scratch("traction_cli");
    let text = paper_text();
    let file = dir.join("weak.toml");
    std::fs::write(
        &file,
        text.replace("drive_torque_limit = 2.0", "drive_torque_limit = 0.1"),
    )
    .unwrap();
    let out = dir.join("out");
    let turn = root().join("manoeuvres/accelerating_turn.toml");
    let run = |vehicle: &Path, distribution: &str| {
        wmr_command()
            .args([
                "simulate",
                vehicle.to_str().unwrap(),
                "--backend",
                "reference",
            ])
            .args([
                "--manoeuvre",
                turn.to_str().unwrap(),
                "--distribution",
                distribution,
            ])
            .args([
                "--out",
                out.to_str().unwrap(),
                "--no-animation",
                "--no-report",
            ])
            .output()
            .unwrap()
    };
    let o = run(&file, "traction");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("no split meets the motor limits"),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["traction"]["distribution"], "traction");
    assert!(!summary["traction"]["infeasible"]
        .as_array()
        .unwrap()
        .is_empty());
    assert!(summary["traction"]["minimum_norm"]["peak_utilisation"]["unit_1"]["value"].is_number());
    for f in ["traction.png", "traction.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // The weighted split (docs/model.md §6, weights = limit^2): the drive motors at 0.1 N m
    // get 1/100 the share of the steering motors' 1 N m, so they exceed their limits.
    let o = run(&file, "weighted");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("weighted split: tau_drive_"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["traction"]["distribution"], "weighted");
    assert!(summary["traction"].get("minimum_norm").is_none());
    // A vehicle file without friction coefficients: the key is named, nothing is written.
    let bare = dir.join("bare.toml");
    std::fs::write(&bare, text.replace("friction = 0.6\n", "")).unwrap();
    let o = run(&bare, "traction");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(stderr.contains("`unit[0].friction`"), "{stderr}");
}

/// A run whose split predicts slip says so on standard error and in the report: the
/// accelerating turn's minimum-norm split reaches utilisation 1.03 (unit 1) and 1.09
/// (unit 3), first at t = 3 s, also in summary.json; the traction split keeps every wheel
/// below 1, and warns only of the minimum-norm split it is compared with.
#[test]
fn predicted_slip_is_reported_on_stderr_and_in_the_report() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("wmr-slip-{}", std::process::id()));
    let run = |distribution: &str| {
        let o = wmr_command()
            .args([
                "simulate",
                "paper",
                "--no-plots",
                "--no-animation",
                "--force",
            ])
            .arg("--manoeuvre")
            .arg(root.join("manoeuvres/accelerating_turn.toml"))
            .args(["--distribution", distribution, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let report = std::fs::read_to_string(out.join("report.html")).unwrap();
        (String::from_utf8_lossy(&o.stderr).into_owned(), report)
    };
    let (stderr, report) = run("minimum-norm");
    for unit in ["unit 1", "unit 3"] {
        let line = format!("{unit} slips with the minimum-norm split: friction utilisation at least 1 from t = 3.00 s (1 sample), peak");
        assert!(stderr.contains(&format!("warning: {line}")), "{stderr}");
        assert!(report.contains(&line), "the report warns of {unit}");
    }
    assert!(!stderr.contains("unit 2 slips") && !stderr.contains("unit 4 slips"));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let slip = summary["traction"]["slip"].as_array().unwrap();
    let units: Vec<&str> = slip.iter().map(|w| w["unit"].as_str().unwrap()).collect();
    assert_eq!(units, ["unit_1", "unit_3"]);
    assert!(slip
        .iter()
        .all(|w| w["in_use"] == true && w["first_s"] == 3.0));
    assert!((slip[1]["peak"].as_f64().unwrap() - 1.085).abs() < 1e-3);
    // The traction split slips no wheel; the minimum-norm split it is compared with would.
    let (stderr, report) = run("traction");
    assert!(!stderr.contains(" slips "), "{stderr}");
    assert!(stderr.contains("warning: unit 3 would slip with the minimum-norm split"));
    assert!(report.contains("unit 3 would slip with the minimum-norm split"));
    let _ = std::fs::remove_dir_all(&out);
}
