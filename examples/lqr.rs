//! Time-varying LQR tracking of the paper manoeuvre (docs/model.md §8, §13).
//!
//! The reference is the inverse-kinematics path with its motor torques (38). Along it the
//! simulator's first-order system (pose, joint angles, theta_dot_a; 8 motor torques) is
//! linearised from the closed-form Jacobians (`wmr::sim::linear::system_jacobian`),
//! discretised over each sample interval (exact zero-order hold), and a Riccati recursion runs
//! backwards for the gains K_k. The closed loop `x = x_ref - K_k (y - y_ref)` then starts from
//! a disturbed pose and speeds, beside the open loop (`x = x_ref`) from the same start.
//!
//! `cargo run --release --example lqr`

use nalgebra::{DMatrix, DVector};
use wmr::manoeuvre::Manoeuvre;
use wmr::sim::coordinates::Coordinates;
use wmr::sim::linear::system_jacobian;
use wmr::sim::{simulate, Options};
use wmr_model::Model;

/// Sample interval of the reference and of the gains, s.
const DT: f64 = 0.05;
/// RK4 steps per sample interval.
const SUBSTEPS: usize = 4;

/// y_dot of the first-order system under motor torques x (17, 18, 33).
fn rate(model: &dyn Model, y: &DVector<f64>, x: &DVector<f64>) -> Option<DVector<f64>> {
    match system_jacobian(Coordinates::Joints, model, y.as_slice(), x.as_slice()) {
        Ok(l) => Some(l.y_dot),
        Err(e) => {
            eprintln!("{e}: {:?}", y.as_slice());
            None
        }
    }
}

/// One RK4 step of length h with x held.
fn rk4(model: &dyn Model, y: &DVector<f64>, x: &DVector<f64>, h: f64) -> Option<DVector<f64>> {
    let k1 = rate(model, y, x)?;
    let k2 = rate(model, &(y + &k1 * (h / 2.0)), x)?;
    let k3 = rate(model, &(y + &k2 * (h / 2.0)), x)?;
    let k4 = rate(model, &(y + &k3 * h), x)?;
    Some(y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0))
}

/// The time-varying LQR gains K_k of the discrete models (A_d, B_d): the Riccati recursion
/// backwards from P_N = Q.
fn riccati(
    models: &[(DMatrix<f64>, DMatrix<f64>)],
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Vec<DMatrix<f64>>, Box<dyn std::error::Error>> {
    let mut p = q.clone();
    let mut gains = Vec::with_capacity(models.len());
    for (a, b) in models.iter().rev() {
        let bt_p = b.transpose() * &p;
        let k_gain = (r + &bt_p * b)
            .cholesky()
            .ok_or("R + B^T P B is positive definite")?
            .solve(&(&bt_p * a));
        p = q + a.transpose() * &p * (a - b * &k_gain);
        p = (&p + p.transpose()) * 0.5;
        gains.push(k_gain);
    }
    gains.reverse();
    Ok(gains)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let vehicle = wmr::backend::vehicle("paper")?;
    let model = wmr_generated::model("paper").ok_or("the paper vehicle is bundled")?;
    let model = model.as_ref();
    let manoeuvre = Manoeuvre::paper();
    let opts = Options {
        dt: DT,
        stability_interval: 0.0,
        ..Options::default()
    };
    let sim = simulate(model, &vehicle, &manoeuvre, &opts, &mut |_, _| {})?;
    let n = vehicle.n();
    let reference: Vec<(DVector<f64>, DVector<f64>)> = sim
        .samples
        .iter()
        .map(|s| {
            let mut y = s.pose.to_vec();
            y.extend_from_slice(&s.angles);
            y.extend_from_slice(&s.point.rates);
            (DVector::from_vec(y), DVector::from_column_slice(&s.split))
        })
        .collect();
    let dim = reference[0].0.len();
    let inputs = 2 * n;

    // Discrete linearisations y_{k+1} - y_ref = A_d (y_k - y_ref) + B_d (x_k - x_ref), torques
    // held over the interval: exp([[A, B], [0, 0]] DT) = [[A_d, B_d], [0, 1]].
    let mut models = vec![];
    let mut fastest: f64 = 0.0;
    for (y, x) in &reference {
        let lin = system_jacobian(Coordinates::Joints, model, y.as_slice(), x.as_slice())?;
        fastest = fastest.max(lin.a.amax());
        let mut m = DMatrix::<f64>::zeros(dim + inputs, dim + inputs);
        m.view_mut((0, 0), (dim, dim)).copy_from(&lin.a);
        m.view_mut((0, dim), (dim, inputs)).copy_from(&lin.b);
        let e = (m * DT).exp();
        models.push((
            e.view((0, 0), (dim, dim)).into_owned(),
            e.view((0, dim), (dim, inputs)).into_owned(),
        ));
    }
    println!(
        "{} linearisations, largest |A| entry {fastest:.1} 1/s",
        models.len()
    );

    // Weights: position and heading, steering angles, speeds; the wheel spin angles are free.
    let mut q = DMatrix::<f64>::zeros(dim, dim);
    for i in 0..3 {
        q[(i, i)] = 100.0;
    }
    for i in 0..n {
        q[(3 + n + i, 3 + n + i)] = 10.0;
    }
    for i in 0..3 {
        q[(3 + 2 * n + i, 3 + 2 * n + i)] = 1.0;
    }
    let r = DMatrix::<f64>::identity(inputs, inputs) * 0.1;

    let gains = riccati(&models, &q, &r)?;

    // Closed and open loop from a disturbed start: 5 cm, -5 cm, 0.05 rad, speeds +10 %.
    let mut start = reference[0].0.clone();
    start[0] += 0.05;
    start[1] -= 0.05;
    start[2] += 0.05;
    for i in 0..3 {
        start[3 + 2 * n + i] += 0.1 * start[3 + 2 * n + i].abs().max(0.1);
    }
    let error = |y: &DVector<f64>, k: usize| {
        let e = y - &reference[k].0;
        ((e[0] * e[0] + e[1] * e[1]).sqrt(), e[2].abs())
    };
    let (mut closed, mut open) = (Some(start.clone()), Some(start));
    let h = DT / SUBSTEPS as f64;
    println!("   t [s]   closed loop: position [m]  heading [rad]   open loop: position [m]  heading [rad]");
    let mut worst_late: f64 = 0.0;
    for k in 0..reference.len() {
        let t = sim.samples[k].t;
        if (t / 5.0 - (t / 5.0).round()).abs() < 1e-9 {
            let show = |y: &Option<DVector<f64>>| match y {
                Some(y) => {
                    let (p, b) = error(y, k);
                    format!("{p:>12.3e}  {b:>12.3e}")
                }
                None => format!("{:>26}", "diverged"),
            };
            println!("{t:>8.1}   {}        {}", show(&closed), show(&open));
        }
        if let Some(y) = &closed {
            if t >= 30.0 {
                worst_late = worst_late.max(error(y, k).0);
            }
        }
        if k + 1 == reference.len() {
            break;
        }
        let (y_ref, x_ref) = &reference[k];
        closed = closed.and_then(|y| {
            let x = x_ref - &gains[k] * (&y - y_ref);
            (0..SUBSTEPS).try_fold(y, |y, _| rk4(model, &y, &x, h))
        });
        // The open loop is unstable (growth rates up to 2.6 1/s): stop it beyond 1 m.
        open = open
            .and_then(|y| (0..SUBSTEPS).try_fold(y, |y, _| rk4(model, &y, x_ref, h)))
            .filter(|y| error(y, k + 1).0 < 1.0);
    }
    println!("closed loop, largest position error after 30 s: {worst_late:.3e} m");
    Ok(())
}
