//! What a manoeuvre and a run's options mean, not only what they say: the twist and its
//! rate over the whole duration, the polynomial degree, a sample count of at least two,
//! gains, tolerances and castor trails that the integrator cannot follow, each refused
//! before any work with the file, line and field or the option named; and a run that
//! does give up names what dominates its step size.

mod common;

use std::path::Path;

use common::paper_text;
use wmr::manoeuvre::Manoeuvre;
use wmr::manoeuvre::{InitialSteering, Polynomial, Twist, MAX_COEFFICIENTS};
use wmr::reference::Reference;
use wmr::sim::error::{StepCause, Stop};
use wmr::sim::integrate::Integrator;
use wmr::sim::{simulate, Options, SetupError};
use wmr_derive::Vehicle;

fn parse(text: &str) -> Result<Manoeuvre, wmr_derive::FileError> {
    Manoeuvre::from_toml(text, Path::new("m.toml"), "m")
}

/// Every coefficient of this cubic is within the per-number bound (1e6), yet v_x reaches
/// 1e6 * 60^3 at the end; the error names the field, its line and where the bound is passed.
#[test]
fn a_twist_beyond_the_bound_over_the_duration_is_refused_with_its_line() {
    let e = parse(
        "description = \"fast\"\nduration = 60.0\n[twist]\nw = [0.1]\nv_x = [0.0, 0.0, 0.0, 1e6]\n",
    )
    .unwrap_err();
    assert_eq!(e.field, "twist.v_x");
    assert_eq!(e.line, Some(5));
    // 1e6 * 60^3 = 2.16e11 m/s at t = 60 s.
    assert!(e.message.contains("2.160e11 m/s at t = 60.0000 s"), "{e}");
    assert!(
        e.to_string().starts_with("m.toml:5: field `twist.v_x`"),
        "{e}"
    );
}

/// A quadratic whose peak lies inside the interval, not at an end: w = 400 t (1 - t) peaks
/// at 100 rad/s (the bound, `LARGEST_RATE`) at t = 0.5 s; 404 t (1 - t) peaks at 101 and
/// is refused there.
#[test]
fn an_interior_peak_counts() {
    assert!(parse("duration = 1.0\n[twist]\nw = [0.0, 400.0, -400.0]\n").is_ok());
    let e = parse("duration = 1.0\n[twist]\nw = [0.0, 404.0, -404.0]\n").unwrap_err();
    assert_eq!(e.field, "twist.w");
    assert!(e.message.contains("1.010e2 rad/s at t = 0.5000 s"), "{e}");
}

/// The rate of change is bounded too: v_x = 2000 t over 0.01 s stays below 20 m/s but
/// accelerates at 2000 m/s^2, twice `LARGEST_ACCELERATION`.
#[test]
fn an_acceleration_beyond_the_bound_is_refused() {
    let e = parse("duration = 0.01\n[twist]\nv_x = [0.0, 2000.0]\n").unwrap_err();
    assert_eq!(e.field, "twist.v_x");
    assert!(
        e.message.contains("rate of change reaches 2.000e3 m/s/s"),
        "{e}"
    );
    assert!(parse("duration = 0.01\n[twist]\nv_x = [0.0, 900.0]\n").is_ok());
}

/// A degree-158 polynomial with small coefficients is refused by its degree, at once.
#[test]
fn the_degree_is_bounded() {
    let coefficients: Vec<String> = (0..159).map(|_| "1e-3".to_string()).collect();
    let text = format!(
        "duration = 1.0\n[twist]\nv_x = [{}]\n",
        coefficients.join(", ")
    );
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "twist.v_x");
    assert_eq!(e.line, Some(3));
    assert!(e.message.contains("159 coefficients (degree 158)"), "{e}");
    let ok: Vec<String> = (0..MAX_COEFFICIENTS).map(|_| "1e-3".into()).collect();
    assert!(parse(&format!(
        "duration = 1.0\n[twist]\nv_x = [{}]\n",
        ok.join(", ")
    ))
    .is_ok());
}

/// Errors after parsing carry the line of their key.
#[test]
fn checked_fields_carry_their_line() {
    let cases = [
        ("\nduration = -1.0\n[twist]\nw = [0.1]\n", "duration", 2),
        (
            "duration = 1.0\n[twist]\nw = [0.1]\n[initial]\nsteering = \"straight\"\n",
            "initial.steering",
            5,
        ),
        (
            "duration = 1.0\n[twist]\nw = [0.1]\n[initial]\n\npose = [0.0, 1e300, 0.0]\n",
            "initial.pose",
            6,
        ),
        ("duration = 1.0\n\n[twist]\nw = []\n", "twist", 3),
    ];
    for (text, field, line) in cases {
        let e = parse(text).unwrap_err();
        assert_eq!((e.field.as_str(), e.line), (field, Some(line)), "{e}");
    }
}

/// Every bundled manoeuvre is within the bounds.
#[test]
fn the_bundled_manoeuvres_are_within_the_bounds() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("manoeuvres");
    let mut count = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            Manoeuvre::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            count += 1;
        }
    }
    assert!(count >= 5);
}

fn run(
    vehicle_text: &str,
    m: &Manoeuvre,
    opts: Options,
) -> Result<wmr::sim::run::Simulation, SetupError> {
    let v = Vehicle::from_toml(vehicle_text, Path::new("v.toml"), "v").unwrap();
    let model = Reference::new(&v);
    simulate(&model, &v, m, &opts, &mut |_, _| {})
}

#[test]
fn a_dt_leaving_one_sample_is_refused() {
    let e = run(
        &paper_text(),
        &Manoeuvre::paper(),
        Options {
            dt: 1e6,
            ..Options::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, SetupError::TooFewSamples { .. }), "{e}");
    assert!(e.to_string().contains("fewer than two samples"), "{e}");
    // dt equal to the duration gives two samples, t = 0 and t = 60 s.
    assert!(!matches!(
        run(
            &paper_text(),
            &Manoeuvre::paper(),
            Options {
                dt: 60.0,
                ..Options::default()
            }
        ),
        Err(SetupError::TooFewSamples { .. })
    ));
}

/// kp = 1e12 gives the error dynamics a mode of 1e6 1/s: 2e7 stable Dormand-Prince steps
/// over 60 s against 1e5 allowed; RK4 at 5 ms is unstable on kp = 1e6 (mode 1e3 1/s,
/// h lambda = 5 > 2.7).
#[test]
fn gains_the_integrator_cannot_follow_are_refused_before_any_work() {
    let e = run(
        &paper_text(),
        &Manoeuvre::paper(),
        Options {
            kp: 1e12,
            ..Options::default()
        },
    )
    .unwrap_err();
    match e {
        SetupError::StiffGains { rate, steps, .. } => {
            assert!((rate - 1e6).abs() < 1.0);
            assert!((steps - 2e7).abs() < 1.0);
        }
        other => panic!("{other}"),
    }
    let e = run(
        &paper_text(),
        &Manoeuvre::paper(),
        Options {
            kd: 1e300,
            ..Options::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("mode of 1.000e300 1/s"), "{e}");
    let e = run(
        &paper_text(),
        &Manoeuvre::paper(),
        Options {
            kp: 1e6,
            integrator: Integrator::Rk4,
            ..Options::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            SetupError::StiffGains {
                rk4_step: Some(_),
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn tolerances_below_round_off_are_refused() {
    for (rtol, atol, name) in [
        (1e-300, 1e-11, "rtol"),
        (1e-10, 1e-300, "atol"),
        (0.5, 1e-11, "rtol"),
    ] {
        let e = run(
            &paper_text(),
            &Manoeuvre::paper(),
            Options {
                rtol,
                atol,
                ..Options::default()
            },
        )
        .unwrap_err();
        match e {
            SetupError::Option { name: n, .. } => assert_eq!(n, name, "{e}"),
            other => panic!("{other}"),
        }
    }
}

fn with_trail(trail: f64) -> String {
    paper_text()
        .replace("trail = 0.05", &format!("trail = {trail}"))
        .lines()
        .filter(|l| !l.starts_with("independent"))
        .map(|l| format!("{l}\n"))
        .collect()
}

/// 0.5 m/s for 2 s, turning ever faster (w = 0.25 t rad/s): about 1.3 m of wheel path.
fn tightening() -> Manoeuvre {
    Manoeuvre {
        name: "tightening".into(),
        description: String::new(),
        duration: 2.0,
        twist: Twist::Polynomials([
            Polynomial::new(vec![0.0, 0.25]),
            Polynomial::new(vec![0.5]),
            Polynomial::new(vec![]),
        ]),
        pose: [0.0; 3],
        steering: InitialSteering::Steady,
        ground: wmr::manoeuvre::Ground::LEVEL,
    }
}

/// A 10 micrometre trail on the paper's 60 s manoeuvre: its steering relaxes at some
/// 3e4 1/s, about 3.3e5 steps against 1e5 allowed; refused before any work.
#[test]
fn a_trail_the_integrator_cannot_follow_is_refused_before_any_work() {
    let e = run(&with_trail(1e-5), &Manoeuvre::paper(), Options::default()).unwrap_err();
    match &e {
        SetupError::StiffTrail { unit, steps, .. } => {
            assert_eq!(*unit, 1);
            assert!(*steps > 1.5e5, "{e}");
        }
        other => panic!("{other}"),
    }
}

/// The same trail on a 2 s run with a step budget just inside the estimate (4.3e4 steps;
/// 3e4 allowed, refused only above 4.5e4): the run starts, gives up, and names the trail,
/// not the conditioning of J_b.
#[test]
fn a_run_that_gives_up_names_what_dominates() {
    let sim = run(
        &with_trail(1e-5),
        &tightening(),
        Options {
            max_steps: 30_000,
            dt: 0.1,
            ..Options::default()
        },
    )
    .unwrap();
    let stop = sim.ik_halt.expect("the inverse kinematics gives up");
    match &stop {
        Stop::StepFailure {
            cause: StepCause::Trail { trail, rate, .. },
            ..
        } => {
            assert_eq!(*trail, 1e-5);
            // wheel speed / trail: from 0.5 / 1e-5 at the start to (0.5 + 0.5 * 0.566) / 1e-5.
            assert!((5e4..=7.9e4).contains(rate), "{stop}");
        }
        other => panic!("{other}"),
    }
    assert!(
        stop.to_string()
            .contains("castor trail of 1.000e-5 m dominates"),
        "{stop}"
    );
}
