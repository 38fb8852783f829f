//! Odometry along the bundled manoeuvres (docs/model.md §11): exact samples at 100 Hz,
//! the pose against the exact one (paper) or an accurate integration of (17, 18), and one
//! slipping drive encoder.

mod common;

use std::convert::Infallible;
use std::path::PathBuf;

use common::vehicle;
use wmr::controller::{Kinematics, Odometry};
use wmr::manoeuvre::Manoeuvre;
use wmr::sim::integrate::{dopri5, Flow, System, Tolerances};
use wmr_derive::Vehicle;

/// Samples per second.
const RATE: f64 = 100.0;

/// The pose (17, 18) and the steering angles, psi_dot from Q(psi) t_a.
struct Motion<'a> {
    manoeuvre: &'a Manoeuvre,
    kinematics: Kinematics,
    rates: Vec<f64>,
}

impl System for Motion<'_> {
    type Error = Infallible;

    fn dim(&self) -> usize {
        3 + self.kinematics.n()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Infallible> {
        let [w, vx, vy] = self.manoeuvre.twist(t);
        let (s, c) = y[2].sin_cos();
        dy[0] = vx * c - vy * s;
        dy[1] = vx * s + vy * c;
        dy[2] = w;
        let t_a = [w, vx, vy];
        self.kinematics
            .joint_rates(&y[3..], &t_a, &mut self.rates)
            .expect("finite state");
        for i in 0..self.kinematics.n() {
            dy[3 + i] = self.rates[2 * i + 1];
        }
        Ok(())
    }
}

/// One sample: time, exact pose, steering angles, exact joint rates.
struct Sample {
    t: f64,
    pose: [f64; 3],
    psi: Vec<f64>,
    rates: Vec<f64>,
}

/// Exact samples at 100 Hz over the whole manoeuvre (dopri5, rtol 1e-12, atol 1e-14).
fn samples(vehicle: &Vehicle, manoeuvre: &Manoeuvre) -> Vec<Sample> {
    let kinematics = Kinematics::new(vehicle);
    let n = vehicle.n();
    let psi0 = manoeuvre
        .initial_steering(vehicle)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut y0 = manoeuvre.pose.to_vec();
    y0.extend(&psi0);
    let count = (manoeuvre.duration * RATE).round() as usize;
    let times: Vec<f64> = (0..=count).map(|k| k as f64 / RATE).collect();
    let mut motion = Motion {
        manoeuvre,
        kinematics: kinematics.clone(),
        rates: vec![0.0; 2 * n],
    };
    let mut out = Vec::with_capacity(times.len());
    let outcome = dopri5(
        &mut motion,
        0.0,
        &y0,
        &times,
        Tolerances::new(1e-12, 1e-14),
        &mut |_, t, y| {
            let psi = y[3..].to_vec();
            let mut rates = vec![0.0; 2 * n];
            kinematics
                .joint_rates(&psi, &manoeuvre.twist(t), &mut rates)
                .unwrap();
            out.push(Sample {
                t,
                pose: [y[0], y[1], y[2]],
                psi,
                rates,
            });
            Flow::Continue
        },
    );
    assert!(outcome.halt.is_none());
    assert_eq!(out.len(), times.len());
    out
}

/// The paper manoeuvre's exact pose: on the circle of radius 1 about (0, 1), heading beta(t).
fn paper_pose(t: f64) -> [f64; 3] {
    use std::f64::consts::PI;
    let t_end: f64 = 60.0;
    let beta = 20.0 * PI / t_end.powi(3) * t.powi(3) - 30.0 * PI / t_end.powi(4) * t.powi(4)
        + 12.0 * PI / t_end.powi(5) * t.powi(5);
    [beta.sin(), 1.0 - beta.cos(), beta]
}

/// Position and heading errors of a pose.
fn errors(got: [f64; 3], want: [f64; 3]) -> (f64, f64) {
    (
        (got[0] - want[0]).hypot(got[1] - want[1]),
        (got[2] - want[2]).abs(),
    )
}

/// Runs odometry over the samples, `corrupt(t, rates)` changing the measured rates and
/// `each(t, slipping units)` seeing every output; the final pose.
fn run(
    odometry: &mut Odometry,
    samples: &[Sample],
    mut corrupt: impl FnMut(f64, &mut [f64]),
    mut each: impl FnMut(f64, &[usize]),
) -> [f64; 3] {
    let mut previous = 0.0;
    let mut rates = Vec::new();
    for s in samples {
        rates.clone_from(&s.rates);
        corrupt(s.t, &mut rates);
        let out = odometry.update(s.t - previous, &s.psi, &rates).unwrap();
        assert!((out.t - s.t).abs() < 1e-9);
        let slip: Vec<usize> = out.slip().collect();
        each(s.t, &slip);
        previous = s.t;
    }
    odometry.pose()
}

#[test]
fn the_paper_manoeuvre_ends_on_the_exact_pose() {
    let m = Manoeuvre::paper();
    for name in wmr_generated::NAMES {
        let v = vehicle(name);
        let samples = samples(&v, &m);
        let end = samples.last().unwrap();
        // The integrated pose is the exact one, so the samples are exact.
        let (dp, db) = errors(end.pose, paper_pose(end.t));
        assert!(dp < 1e-9 && db < 1e-9, "{name}: integration {dp:e} {db:e}");
        let mut odo = Odometry::new(&v);
        let mut k = 0;
        let pose = run(
            &mut odo,
            &samples,
            |_, _| {},
            |t, slip| {
                assert!(slip.is_empty(), "{name}: t = {t}: {slip:?}");
                k += 1;
            },
        );
        let (dp, db) = errors(pose, paper_pose(60.0));
        println!(
            "paper manoeuvre, {name}: final pose error {dp:.2e} m, {db:.2e} rad ({k} samples)"
        );
        assert!(dp < 1e-6 && db < 1e-6, "{name}: {dp:e} m, {db:e} rad");
    }
}

fn manoeuvre_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("manoeuvres");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    files
}

#[test]
fn the_bundled_manoeuvres_end_within_1e_5_of_the_integrated_pose() {
    for file in manoeuvre_files() {
        let m = Manoeuvre::from_file(&file).unwrap_or_else(|e| panic!("{e}"));
        for name in wmr_generated::NAMES {
            let v = vehicle(name);
            let samples = samples(&v, &m);
            let mut odo = Odometry::new(&v).with_pose(m.pose).unwrap();
            let pose = run(
                &mut odo,
                &samples,
                |_, _| {},
                |t, slip| {
                    assert!(slip.is_empty(), "{}/{name}: t = {t}: {slip:?}", m.name);
                },
            );
            let (dp, db) = errors(pose, samples.last().unwrap().pose);
            println!(
                "{} manoeuvre, {name}: final pose error {dp:.2e} m, {db:.2e} rad",
                m.name
            );
            assert!(
                dp < 1e-5 && db < 1e-5,
                "{}/{name}: {dp:e} m, {db:e} rad",
                m.name
            );
        }
    }
}

#[test]
fn one_slipping_drive_encoder_is_flagged_alone_and_excluded() {
    let m = Manoeuvre::paper();
    let window = 20.0..25.0;
    for name in wmr_generated::NAMES {
        let v = vehicle(name);
        let samples = samples(&v, &m);
        let slipping = 1; // 0-based: the second unit's drive encoder
        let corrupt = |t: f64, rates: &mut [f64]| {
            if window.contains(&t) {
                rates[2 * slipping] += 0.5;
            }
        };
        let mut flagged = 0;
        let mut odo = Odometry::new(&v);
        let pose = run(&mut odo, &samples, corrupt, |t, slip| {
            if window.contains(&t) {
                assert_eq!(slip, [slipping + 1], "{name}: t = {t}");
                flagged += 1;
            } else {
                assert!(slip.is_empty(), "{name}: t = {t}: {slip:?}");
            }
        });
        assert_eq!(flagged, 500);
        let (dp, db) = errors(pose, paper_pose(60.0));
        let mut plain = Odometry::new(&v).with_exclusion(false);
        let plain_pose = run(&mut plain, &samples, corrupt, |_, _| {});
        let (pp, pb) = errors(plain_pose, paper_pose(60.0));
        println!(
            "slip of unit {} for 5 s, {name}: with exclusion {dp:.2e} m, {db:.2e} rad; \
             plain fit {pp:.2e} m, {pb:.2e} rad",
            slipping + 1
        );
        assert!(dp < 1e-6 && db < 1e-6, "{name}: {dp:e} m, {db:e} rad");
        assert!(pp > 100.0 * dp.max(1e-9), "{name}: plain fit {pp:e} m");
    }
}
