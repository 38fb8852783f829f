//! The integrators of (33) on ODEs with known solutions: accuracy, order, dense output,
//! stopping, and errors from the right-hand side.

use wmr::sim::integrate::{dopri5, rk4, Flow, Halt, System, Tolerances};

/// The harmonic oscillator y'' = -y as a first-order system: y(t) = (cos t, -sin t).
struct Oscillator;

impl System for Oscillator {
    type Error = String;
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), String> {
        dy[0] = y[1];
        dy[1] = -y[0];
        Ok(())
    }
}

/// y' = -2 t y^2 with y(0) = 1: y(t) = 1 / (1 + t^2); non-autonomous and nonlinear.
struct Rational;

impl System for Rational {
    type Error = String;
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), String> {
        dy[0] = -2.0 * t * y[0] * y[0];
        Ok(())
    }
}

/// Fails once t passes a limit.
struct FailsAfter(f64);

impl System for FailsAfter {
    type Error = String;
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _y: &[f64], dy: &mut [f64]) -> Result<(), String> {
        if t > self.0 {
            return Err("past the limit".into());
        }
        dy[0] = 1.0;
        Ok(())
    }
}

fn times(end: f64, dt: f64) -> Vec<f64> {
    let n = (end / dt).round() as usize;
    (0..=n).map(|k| k as f64 * dt).collect()
}

/// Largest error against (cos t, -sin t) over the samples.
fn oscillator_error(samples: &[(f64, Vec<f64>)]) -> f64 {
    samples
        .iter()
        .map(|(t, y)| (y[0] - t.cos()).abs().max((y[1] + t.sin()).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn dopri5_meets_its_tolerance_on_the_oscillator() {
    // Over 10 periods at rtol 1e-10, the global error stays within a few hundred local
    // tolerances (error accumulates over ~10^3 steps): 1e-7 is a safe bound.
    let ts = times(20.0 * std::f64::consts::PI, 0.1);
    let mut samples = Vec::new();
    let out = dopri5(
        &mut Oscillator,
        0.0,
        &[1.0, 0.0],
        &ts,
        Tolerances::new(1e-10, 1e-12),
        &mut |_, t, y| {
            samples.push((t, y.to_vec()));
            Flow::Continue
        },
    );
    assert!(out.halt.is_none());
    assert_eq!(samples.len(), ts.len());
    let err = oscillator_error(&samples);
    assert!(err < 1e-7, "error {err:e}");
    // FSAL: six evaluations per step, plus the two of the initial step choice.
    assert_eq!(
        out.stats.evaluations,
        6 * (out.stats.steps + out.stats.rejected) + 2
    );
}

#[test]
fn dopri5_converges_at_fifth_order() {
    // Error against steps: err ~ N^-5, so ln(err) / ln(N) between rtol 1e-6 and 1e-10
    // should have slope near -5 (4 to 6.5 leaves room for the step control's rounding).
    let run = |rtol: f64| {
        let mut last = 0.0;
        let out = dopri5(
            &mut Rational,
            0.0,
            &[1.0],
            &[0.0, 10.0],
            Tolerances::new(rtol, rtol * 1e-3),
            &mut |_, _, y| {
                last = y[0];
                Flow::Continue
            },
        );
        ((last - 1.0 / 101.0).abs(), out.stats.steps as f64)
    };
    let (e1, n1) = run(1e-6);
    let (e2, n2) = run(1e-10);
    let order = (e1 / e2).ln() / (n2 / n1).ln();
    assert!(
        e2 < e1 && (4.0..6.5).contains(&order),
        "order {order}, errors {e1:e} {e2:e}, steps {n1} {n2}"
    );
}

#[test]
fn dense_output_is_as_accurate_as_the_steps() {
    // Samples every 1 ms while steps are ~0.1 s long: the 4th-order interpolant's error is
    // of the order of the local tolerance, so the same 1e-7 bound as at step ends holds.
    let ts = times(10.0, 0.001);
    let mut samples = Vec::new();
    let out = dopri5(
        &mut Oscillator,
        0.0,
        &[1.0, 0.0],
        &ts,
        Tolerances::new(1e-10, 1e-12),
        &mut |_, t, y| {
            samples.push((t, y.to_vec()));
            Flow::Continue
        },
    );
    assert!(out.stats.steps * 20 < ts.len(), "steps {}", out.stats.steps);
    let err = oscillator_error(&samples);
    assert!(err < 1e-8, "dense output error {err:e}");
}

#[test]
fn rk4_converges_at_fourth_order() {
    // Halving the step divides the error by 2^4 = 16; 13 to 19 allows the O(h^5) remainder.
    let run = |step: f64| {
        let mut samples = Vec::new();
        let out = rk4(
            &mut Oscillator,
            0.0,
            &[1.0, 0.0],
            &times(10.0, 0.5),
            step,
            &mut |_, t, y| {
                samples.push((t, y.to_vec()));
                Flow::Continue
            },
        );
        assert!(out.halt.is_none());
        assert_eq!(out.stats.evaluations, 4 * out.stats.steps);
        oscillator_error(&samples)
    };
    let (e1, e2) = (run(0.05), run(0.025));
    let ratio = e1 / e2;
    assert!(
        (13.0..19.0).contains(&ratio),
        "ratio {ratio}, errors {e1:e} {e2:e}"
    );
}

#[test]
fn rk4_lands_on_every_sample_time() {
    // A step that does not divide the sample interval: steps are shortened to land on it.
    let ts = times(1.0, 0.1);
    let mut seen = Vec::new();
    let out = rk4(
        &mut FailsAfter(10.0),
        0.0,
        &[0.0],
        &ts,
        0.03,
        &mut |_, t, y| {
            seen.push((t, y[0]));
            Flow::Continue
        },
    );
    assert_eq!(out.stats.steps, 4 * 10);
    for (t, y) in seen {
        assert!((y - t).abs() < 1e-14, "y({t}) = {y}");
    }
}

#[test]
fn the_observer_can_stop_a_run() {
    let ts = times(10.0, 0.1);
    let mut count = 0;
    let out = dopri5(
        &mut Oscillator,
        0.0,
        &[1.0, 0.0],
        &ts,
        Tolerances::new(1e-8, 1e-10),
        &mut |k, _, _| {
            count += 1;
            if k == 25 {
                Flow::Stop
            } else {
                Flow::Continue
            }
        },
    );
    assert_eq!(out.halt, Some(Halt::Observer(25)));
    assert_eq!(count, 26);
}

#[test]
fn a_failing_right_hand_side_ends_the_run_with_its_time_and_error() {
    let ts = times(2.0, 0.1);
    let mut reached = Vec::new();
    let out = dopri5(
        &mut FailsAfter(1.0),
        0.0,
        &[0.0],
        &ts,
        // y' = 1 is solved exactly in one step; h_max keeps the steps short.
        Tolerances {
            h_max: 0.05,
            ..Tolerances::new(1e-8, 1e-10)
        },
        &mut |_, t, _| {
            reached.push(t);
            Flow::Continue
        },
    );
    match out.halt {
        Some(Halt::System { t, error }) => {
            assert!(t > 1.0 && t <= 1.05 + 1e-12, "failed at {t}");
            assert_eq!(error, "past the limit");
        }
        other => panic!("expected a system error, got {other:?}"),
    }
    // The samples before the failure were delivered.
    assert!(reached.len() >= 5 && *reached.last().unwrap() <= 1.0 + 1e-12);
    let out = rk4(
        &mut FailsAfter(1.0),
        0.0,
        &[0.0],
        &ts,
        0.01,
        &mut |_, _, _| Flow::Continue,
    );
    assert!(matches!(out.halt, Some(Halt::System { t, .. }) if t > 1.0 && t < 1.02));
}
