//! Manoeuvres: the platform twist `t_a(t) = [w, v_Cx, v_Cy]` (13) in B components
//! over a duration, the initial pose (17, 18) and the initial steering angles.
//!
//! A manoeuvre file (TOML) gives each twist component as polynomial coefficients in
//! t (seconds), lowest power first:
//!
//! ```toml
//! description = "lane change at 0.5 m/s"
//! duration = 10.0                   # s
//! [twist]
//! w   = [0.0, 0.0, 0.1152, -0.04608] # rad/s: 0.1152 t^2 - 0.04608 t^3
//! v_x = [0.5]                        # m/s
//! v_y = []                           # m/s; an empty or missing list is 0
//! [initial]
//! pose = [0.0, 0.0, 0.0]             # X (m), Y (m), beta (rad); default 0
//! steering = "steady"                # or [psi_1, ..., psi_n] in rad
//! [ground]                           # optional (docs/model.md §19); default level
//! slope = 10.0                       # deg, 0 <= slope < 45
//! downhill = 90.0                    # deg: the direction it descends towards, from X
//! ```
//!
//! Or it gives the twist as samples (docs/model.md §21), cubic Hermite between them
//! ([`Samples`]): `[[sample]]` tables, each with all of `t`, `w`, `v_x`, `v_y`, `w_dot`,
//! `v_x_dot`, `v_y_dot`; at least two, the first at t = 0, t strictly increasing. The
//! duration is then the last sample's t: `duration` may be left out, and if given must
//! equal it. A file gives `[twist]` or `[[sample]]`, never both.
//!
//! ```toml
//! [[sample]]
//! t = 0.0
//! w = 0.0
//! v_x = 0.5
//! v_y = 0.0
//! w_dot = 0.1
//! v_x_dot = 0.0
//! v_y_dot = 0.0
//! [[sample]]
//! t = 2.0
//! w = 0.2
//! v_x = 0.5
//! v_y = 0.0
//! w_dot = 0.1
//! v_x_dot = 0.0
//! v_y_dot = 0.0
//! ```

mod bounds;
pub mod error;
pub mod ground;
pub mod polynomial;
pub mod sampled;

pub use error::InitialSteeringError;
pub use ground::Ground;

use std::f64::consts::PI;
use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;
use wmr_derive::{FileError, Vehicle};

pub use bounds::{LARGEST, LARGEST_ACCELERATION, LARGEST_RATE, MAX_COEFFICIENTS};
pub use sampled::{Sample, SampleError, Samples};

/// A polynomial `sum_k c_k t^k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Polynomial {
    /// Coefficients, lowest power first.
    pub coefficients: Vec<f64>,
}

impl Polynomial {
    /// The polynomial with these coefficients (lowest power first).
    pub fn new(coefficients: Vec<f64>) -> Self {
        Polynomial { coefficients }
    }

    /// Value at t (Horner).
    pub fn value(&self, t: f64) -> f64 {
        self.coefficients
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * t + c)
    }

    /// First derivative at t.
    pub fn derivative(&self, t: f64) -> f64 {
        self.coefficients
            .iter()
            .enumerate()
            .skip(1)
            .rev()
            .fold(0.0, |acc, (k, c)| acc * t + k as f64 * c)
    }
}

/// How a manoeuvre gives its twist history.
#[derive(Debug, Clone, PartialEq)]
pub enum Twist {
    /// w, v_Cx, v_Cy as polynomials in t (a `[twist]` table).
    Polynomials([Polynomial; 3]),
    /// Samples of the twist and its rate, cubic Hermite between them (`[[sample]]` tables,
    /// docs/model.md §21).
    Samples(Samples),
}

impl Twist {
    /// t_a(t) = [w, v_Cx, v_Cy].
    pub fn value(&self, t: f64) -> [f64; 3] {
        match self {
            Twist::Polynomials(p) => [p[0].value(t), p[1].value(t), p[2].value(t)],
            Twist::Samples(s) => s.value(t),
        }
    }

    /// t_a_dot(t).
    pub fn derivative(&self, t: f64) -> [f64; 3] {
        match self {
            Twist::Polynomials(p) => [p[0].derivative(t), p[1].derivative(t), p[2].derivative(t)],
            Twist::Samples(s) => s.derivative(t),
        }
    }

    /// The polynomials, if the twist is given so.
    pub fn polynomials(&self) -> Option<&[Polynomial; 3]> {
        match self {
            Twist::Polynomials(p) => Some(p),
            Twist::Samples(_) => None,
        }
    }

    /// The samples, if the twist is given so.
    pub fn samples(&self) -> Option<&Samples> {
        match self {
            Twist::Samples(s) => Some(s),
            Twist::Polynomials(_) => None,
        }
    }

    /// True if the twist is zero throughout (every coefficient, or every sample's values
    /// and rates).
    pub fn is_zero(&self) -> bool {
        match self {
            Twist::Polynomials(p) => p.iter().all(|p| p.coefficients.iter().all(|c| *c == 0.0)),
            Twist::Samples(s) => s
                .samples()
                .iter()
                .all(|s| s.twist == [0.0; 3] && s.twist_dot == [0.0; 3]),
        }
    }
}

/// How the initial steering angles are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum InitialSteering {
    /// Every wheel centre moves along its own u_i at the start (docs/model.md §8).
    Steady,
    /// Given angles psi_1..psi_n, rad.
    Given(Vec<f64>),
}

/// A manoeuvre: a twist history (13) over `[0, duration]`, the initial pose and steering.
#[derive(Debug, Clone, PartialEq)]
pub struct Manoeuvre {
    /// A short name (the file stem, or `paper`).
    pub name: String,
    /// One line on what it is.
    pub description: String,
    /// Length, s.
    pub duration: f64,
    /// w(t), v_Cx(t), v_Cy(t) in B components (13): polynomials or samples.
    pub twist: Twist,
    /// X, Y (m), beta (rad) at t = 0 (17, 18).
    pub pose: [f64; 3],
    /// The steering angles at t = 0.
    pub steering: InitialSteering,
    /// The ground it is driven on (docs/model.md §19); level unless the file says otherwise.
    pub ground: Ground,
}

impl Manoeuvre {
    /// The paper's manoeuvre (docs/model.md §8): beta(t) a quintic from 0 to 2 pi in 60 s on a circle of R = 1 m.
    pub fn paper() -> Self {
        let t_end: f64 = 60.0;
        let a3 = 20.0 * PI / t_end.powi(3);
        let a4 = -30.0 * PI / t_end.powi(4);
        let a5 = 12.0 * PI / t_end.powi(5);
        let radius = 1.0;
        let w = vec![0.0, 0.0, 3.0 * a3, 4.0 * a4, 5.0 * a5];
        let v_x = w.iter().map(|c| radius * c).collect();
        Manoeuvre {
            name: "paper".into(),
            description: "Park et al. Figure 3: heading 0 to 2 pi by a quintic in 60 s on a circle of radius 1 m".into(),
            duration: t_end,
            twist: Twist::Polynomials([
                Polynomial::new(w),
                Polynomial::new(v_x),
                Polynomial::new(vec![]),
            ]),
            pose: [0.0, 0.0, 0.0],
            steering: InitialSteering::Steady,
            ground: Ground::LEVEL,
        }
    }

    /// A manoeuvre whose twist is given by samples (docs/model.md §21): the duration is the
    /// last sample's t, the ground level (set `ground` after if it is not). Checks the
    /// samples as a manoeuvre file's `[[sample]]` tables are checked, the pose and given
    /// steering angles as the file's `[initial]`.
    pub fn sampled(
        name: &str,
        description: &str,
        samples: Vec<Sample>,
        pose: [f64; 3],
        steering: InitialSteering,
    ) -> Result<Manoeuvre, SampleError> {
        let samples = Samples::new(samples)?;
        let whole = |key, message| SampleError {
            sample: None,
            key,
            message,
        };
        check_pose(&pose).map_err(|m| whole("initial.pose", m))?;
        if let InitialSteering::Given(angles) = &steering {
            check_angles(angles).map_err(|m| whole("initial.steering", m))?;
        }
        let duration = samples.duration();
        let twist = Twist::Samples(samples);
        if twist.is_zero() && steering == InitialSteering::Steady {
            return Err(whole("sample", ZERO_TWIST.into()));
        }
        Ok(Manoeuvre {
            name: name.to_string(),
            description: description.to_string(),
            duration,
            twist,
            pose,
            steering,
            ground: Ground::LEVEL,
        })
    }

    /// t_a(t) = [w, v_Cx, v_Cy] (13), B components.
    pub fn twist(&self, t: f64) -> [f64; 3] {
        self.twist.value(t)
    }

    /// t_a_dot(t), the derivative of the B components (16).
    pub fn twist_dot(&self, t: f64) -> [f64; 3] {
        self.twist.derivative(t)
    }

    /// The direction of the twist as t -> 0+: the lowest-order nonzero coefficients (of
    /// the polynomials, or of the first Hermite segment's cubics).
    ///
    /// A manoeuvre that starts at rest (like the paper's) still has a turning centre at
    /// t = 0 in the limit; this twist gives it.
    pub fn initial_twist_direction(&self) -> Option<[f64; 3]> {
        let twist = match &self.twist {
            Twist::Polynomials(p) => p,
            Twist::Samples(s) => return s.initial_direction(),
        };
        let order = twist
            .iter()
            .map(|p| p.coefficients.len())
            .max()
            .unwrap_or(0);
        (0..order).find_map(|k| {
            let c = [0, 1, 2].map(|j| twist[j].coefficients.get(k).copied().unwrap_or(0.0));
            (c != [0.0; 3]).then_some(c)
        })
    }

    /// The manoeuvre as a manoeuvre file that [`Manoeuvre::from_toml`] reads back to this
    /// manoeuvre exactly (given its name as the stem): numbers in Rust's shortest
    /// round-trip form, the ground's angles as the degrees that give its radians.
    pub fn to_toml(&self) -> String {
        let num = |x: f64| format!("{x:?}");
        let list = |xs: &[f64]| {
            let items: Vec<String> = xs.iter().map(|x| num(*x)).collect();
            format!("[{}]", items.join(", "))
        };
        let mut out = String::new();
        out.push_str(&format!(
            "description = {}\n",
            toml::Value::String(self.description.clone())
        ));
        out.push_str(&format!("duration = {}\n", num(self.duration)));
        match &self.twist {
            Twist::Polynomials(p) => {
                out.push_str("\n[twist]\n");
                for (key, p) in ["w", "v_x", "v_y"].iter().zip(p) {
                    out.push_str(&format!("{key} = {}\n", list(&p.coefficients)));
                }
            }
            Twist::Samples(samples) => {
                for s in samples.samples() {
                    out.push_str("\n[[sample]]\n");
                    for (key, v) in sampled::KEYS.iter().zip(s.values()) {
                        out.push_str(&format!("{key} = {}\n", num(v)));
                    }
                }
            }
        }
        out.push_str("\n[initial]\n");
        out.push_str(&format!("pose = {}\n", list(&self.pose)));
        match &self.steering {
            InitialSteering::Steady => out.push_str("steering = \"steady\"\n"),
            InitialSteering::Given(a) => out.push_str(&format!("steering = {}\n", list(a))),
        }
        if !self.ground.is_level() {
            out.push_str("\n[ground]\n");
            out.push_str(&format!(
                "slope = {}\n",
                num(degrees_of(self.ground.slope()))
            ));
            out.push_str(&format!(
                "downhill = {}\n",
                num(degrees_of(self.ground.downhill()))
            ));
        }
        out
    }

    /// The initial steering angles psi_i(0) for a vehicle (docs/model.md §8 when steady).
    pub fn initial_steering(&self, vehicle: &Vehicle) -> Result<Vec<f64>, InitialSteeringError> {
        match &self.steering {
            InitialSteering::Given(psi) if psi.len() != vehicle.n() => {
                Err(InitialSteeringError::Count {
                    manoeuvre: self.name.clone(),
                    got: psi.len(),
                    units: vehicle.n(),
                })
            }
            InitialSteering::Given(psi) => Ok(psi.clone()),
            InitialSteering::Steady => {
                let twist = self.initial_twist_direction().ok_or_else(|| {
                    InitialSteeringError::ZeroTwist {
                        manoeuvre: self.name.clone(),
                    }
                })?;
                let axes: Vec<[f64; 2]> = vehicle.units.iter().map(|u| u.axis).collect();
                let trails: Vec<f64> = vehicle.units.iter().map(|u| u.trail).collect();
                steady_steering(&axes, &trails, twist).map_err(|e| e.in_manoeuvre(&self.name))
            }
        }
    }

    /// Reads (at most `wmr_derive::vehicle::MAX_FILE_BYTES`) and checks a manoeuvre file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Manoeuvre, ManoeuvreError> {
        let path = path.as_ref();
        let text = wmr_derive::vehicle::read_text(path, wmr_derive::vehicle::MAX_FILE_BYTES)?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("manoeuvre");
        Self::from_toml(&text, path, stem)
    }

    /// Parses and checks manoeuvre text; `file` names it in errors, `stem` is its name.
    pub fn from_toml(text: &str, file: &Path, stem: &str) -> Result<Manoeuvre, ManoeuvreError> {
        let fail = Fail { file, text };
        let raw: RawManoeuvre = toml::from_str(text).map_err(|e| {
            let field = e
                .span()
                .map(|s| wmr_derive::field_at(text, s.start))
                .unwrap_or_default();
            fail.at(&field, e.span(), wmr_derive::toml_message(&e))
        })?;
        let given = match (raw.twist, raw.sample) {
            (Some(_), Some(samples)) => {
                let span = samples
                    .get_ref()
                    .first()
                    .map_or(samples.span(), Spanned::span);
                return Err(fail.at(
                    "sample",
                    Some(span),
                    "the twist is given both as [twist] polynomials and as [[sample]] \
                     tables; give one of them"
                        .into(),
                ));
            }
            (None, None) => {
                return Err(fail.at(
                    "twist",
                    None,
                    "missing: give the twist as [twist] polynomials or as [[sample]] tables".into(),
                ))
            }
            (Some(twist), None) => Given::Polynomials(twist),
            (None, Some(samples)) => Given::Samples(samples),
        };
        let (duration, twist, twist_span) = match given {
            Given::Polynomials(twist) => polynomial_twist(&fail, raw.duration, twist)?,
            Given::Samples(samples) => sampled_twist(&fail, raw.duration, samples)?,
        };
        let initial = raw.initial.unwrap_or_default();
        let pose = match initial.pose {
            None => [0.0; 3],
            Some(p) => {
                let span = p.span();
                let p = p.into_inner();
                check_pose(&p).map_err(|m| fail.at("initial.pose", Some(span), m))?;
                p
            }
        };
        let steering = match initial.steering {
            None => InitialSteering::Steady,
            Some(s) => {
                let span = Some(s.span());
                steering(s.into_inner()).map_err(|m| fail.at("initial.steering", span, m))?
            }
        };
        if twist.is_zero() && steering == InitialSteering::Steady {
            let field = match twist {
                Twist::Polynomials(_) => "twist",
                Twist::Samples(_) => "sample",
            };
            return Err(fail.at(field, Some(twist_span), ZERO_TWIST.into()));
        }
        let ground = match raw.ground {
            None => Ground::LEVEL,
            Some(g) => ground(&fail, g)?,
        };
        Ok(Manoeuvre {
            name: stem.to_string(),
            description: raw.description.unwrap_or_default(),
            duration,
            twist,
            pose,
            steering,
            ground,
        })
    }
}

/// Makes the errors of one manoeuvre file: the file, and its text for line numbers.
struct Fail<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Fail<'_> {
    /// The error of `field`, at `span` of the text where known.
    fn at(&self, field: &str, span: Option<Range<usize>>, message: String) -> ManoeuvreError {
        ManoeuvreError {
            file: self.file.to_path_buf(),
            field: field.to_string(),
            line: span.map(|s| wmr_derive::line_of(self.text, s.start)),
            message,
        }
    }
}

/// A twist given as `[twist]` polynomials (docs/model.md §8): the duration it needs, the
/// twist, and the table's span.
fn polynomial_twist(
    fail: &Fail,
    duration: Option<Spanned<f64>>,
    twist: Spanned<RawTwist>,
) -> Result<(f64, Twist, Range<usize>), ManoeuvreError> {
    let Some(duration) = duration else {
        return Err(fail.at(
            "duration",
            None,
            "missing: the manoeuvre's length in s (a [twist] of polynomials needs it)".into(),
        ));
    };
    let duration_span = Some(duration.span());
    let duration = duration.into_inner();
    check_duration(duration).map_err(|m| fail.at("duration", duration_span, m))?;
    let twist_span = twist.span();
    let raw_twist = twist.into_inner();
    let mut twist = Vec::with_capacity(3);
    for (name, unit, c) in [
        ("twist.w", "rad/s", raw_twist.w),
        ("twist.v_x", "m/s", raw_twist.v_x),
        ("twist.v_y", "m/s", raw_twist.v_y),
    ] {
        let span = c.as_ref().map(|c| c.span());
        let c = c.map(Spanned::into_inner).unwrap_or_default();
        check_component(&c, unit, duration).map_err(|m| fail.at(name, span, m))?;
        twist.push(Polynomial::new(c));
    }
    let twist: [Polynomial; 3] = twist.try_into().expect("three twist components");
    Ok((duration, Twist::Polynomials(twist), twist_span))
}

/// A twist given as `[[sample]]` tables (docs/model.md §21): the duration (the last sample's
/// t, which a given duration must equal), the twist, and the first table's span.
fn sampled_twist(
    fail: &Fail,
    duration: Option<Spanned<f64>>,
    samples: Spanned<Vec<Spanned<RawSample>>>,
) -> Result<(f64, Twist, Range<usize>), ManoeuvreError> {
    let samples_span = samples.span();
    let raw_samples = samples.into_inner();
    let mut spans = Vec::with_capacity(raw_samples.len());
    let mut list = Vec::with_capacity(raw_samples.len());
    for (k, raw_sample) in raw_samples.into_iter().enumerate() {
        let table_span = raw_sample.span();
        let values = raw_sample.into_inner().values();
        let mut numbers = [0.0; 7];
        let mut key_spans: [Option<Range<usize>>; 7] = Default::default();
        for (i, (key, v)) in sampled::KEYS.iter().zip(values).enumerate() {
            let Some(v) = v else {
                return Err(fail.at(
                    &format!("sample[{k}].{key}"),
                    Some(table_span),
                    format!("missing: every [[sample]] gives {}", KEY_LIST),
                ));
            };
            key_spans[i] = Some(v.span());
            numbers[i] = v.into_inner();
        }
        let [t, w, vx, vy, wd, vxd, vyd] = numbers;
        list.push(Sample::new(t, [w, vx, vy], [wd, vxd, vyd]));
        spans.push((table_span, key_spans));
    }
    let samples = Samples::new(list).map_err(|e| {
        // A sample's key where it is given, else its table; the first table (or the key
        // `sample`) for the samples as a whole.
        let span = match e.sample {
            None => spans.first().map_or(samples_span.clone(), |s| s.0.clone()),
            Some(k) => {
                let (table, keys) = &spans[k];
                sampled::KEYS
                    .iter()
                    .position(|key| *key == e.key)
                    .and_then(|i| keys[i].clone())
                    .unwrap_or_else(|| table.clone())
            }
        };
        fail.at(&e.field(), Some(span), e.message.clone())
    })?;
    let last = samples.duration();
    if let Some(duration) = duration {
        let span = Some(duration.span());
        let duration = duration.into_inner();
        if duration != last {
            return Err(fail.at(
                "duration",
                span,
                format!(
                    "{duration} s, but the last sample is at t = {last} s: with [[sample]] \
                     tables the duration is the last sample's t; leave it out or make the two \
                     equal"
                ),
            ));
        }
    }
    let span = spans[0].0.clone();
    Ok((last, Twist::Samples(samples), span))
}

/// The `[ground]` table (docs/model.md §19): a slope and its downhill heading, degrees.
fn ground(fail: &Fail, g: RawGround) -> Result<Ground, ManoeuvreError> {
    let value = |v: Option<Spanned<f64>>| v.map_or((0.0, None), |v| (*v.get_ref(), Some(v.span())));
    let ((slope, slope_span), (downhill, downhill_span)) = (value(g.slope), value(g.downhill));
    Ground::from_degrees(slope, downhill).map_err(|e| {
        let (field, span) = match e {
            ground::GroundError::NonFinite {
                what: "downhill", ..
            } => ("ground.downhill", downhill_span),
            _ => ("ground.slope", slope_span),
        };
        fail.at(field, span, e.to_string())
    })
}

/// What a manoeuvre that never moves lacks.
const ZERO_TWIST: &str =
    "every component is zero: steady initial steering is undefined; give initial.steering";

/// The keys every `[[sample]]` table gives, for messages.
const KEY_LIST: &str = "t, w, v_x, v_y, w_dot, v_x_dot and v_y_dot";

/// A `[twist]` table or `[[sample]]` tables, as read.
enum Given {
    Polynomials(Spanned<RawTwist>),
    Samples(Spanned<Vec<Spanned<RawSample>>>),
}

/// A positive duration of at most `LARGEST` s.
fn check_duration(duration: f64) -> Result<(), String> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(format!(
            "must be a positive number of seconds, got {duration}"
        ));
    }
    if duration > LARGEST {
        return Err(format!(
            "{duration:e} s is longer than any manoeuvre; at most {LARGEST:e} s"
        ));
    }
    Ok(())
}

/// An initial pose of finite numbers of at most `LARGEST`.
fn check_pose(p: &[f64; 3]) -> Result<(), String> {
    match p.iter().position(|x| !x.is_finite() || x.abs() > LARGEST) {
        Some(k) => Err(format!(
            "entry {k} is not a finite number of at most {LARGEST:e} in magnitude"
        )),
        None => Ok(()),
    }
}

/// Given steering angles: finite and of at most `LARGEST` rad.
fn check_angles(a: &[f64]) -> Result<(), String> {
    match a.iter().position(|x| !x.is_finite() || x.abs() > LARGEST) {
        Some(k) => Err(format!(
            "angle {k} is not a finite number of at most {LARGEST:e} rad"
        )),
        None => Ok(()),
    }
}

/// The degrees that give exactly these radians by `f64::to_radians` (the nearest such
/// to `rad.to_degrees()`), so that a ground written in degrees reads back the same.
fn degrees_of(rad: f64) -> f64 {
    let d = rad.to_degrees();
    let (mut below, mut above) = (d, d);
    for _ in 0..64 {
        if below.to_radians() == rad {
            return below;
        }
        if above.to_radians() == rad {
            return above;
        }
        below = below.next_down();
        above = above.next_up();
    }
    d
}

/// Checks one twist component's coefficients, degree and magnitudes over `[0, duration]`.
fn check_component(c: &[f64], unit: &str, duration: f64) -> Result<(), String> {
    if let Some(k) = c.iter().position(|x| !x.is_finite()) {
        return Err(format!("coefficient {k} is not a finite number"));
    }
    if let Some(k) = c.iter().position(|x| x.abs() > LARGEST) {
        return Err(format!(
            "coefficient {k} = {:e} is far outside any vehicle's motion (SI units); \
             at most {LARGEST:e} in magnitude",
            c[k]
        ));
    }
    if c.len() > MAX_COEFFICIENTS {
        return Err(format!(
            "{} coefficients (degree {}); at most {MAX_COEFFICIENTS} (degree {}): \
             beyond that the power basis over the duration loses the digits the \
             simulation needs; split the manoeuvre or fit a lower degree",
            c.len(),
            c.len() - 1,
            MAX_COEFFICIENTS - 1
        ));
    }
    let rate = polynomial::peak(c, duration);
    if rate.value > LARGEST_RATE {
        return Err(format!(
            "reaches {:.3e} {unit} at t = {:.4} s; at most {LARGEST_RATE} {unit} over the \
             manoeuvre's duration",
            rate.value, rate.t
        ));
    }
    let acceleration = polynomial::peak(&polynomial::derivative(c), duration);
    if acceleration.value > LARGEST_ACCELERATION {
        return Err(format!(
            "its rate of change reaches {:.3e} {unit}/s at t = {:.4} s; at most \
             {LARGEST_ACCELERATION} {unit}/s over the manoeuvre's duration",
            acceleration.value, acceleration.t
        ));
    }
    Ok(())
}

/// The initial steering of a manoeuvre file's `initial.steering`.
fn steering(raw: RawSteering) -> Result<InitialSteering, String> {
    match raw {
        RawSteering::Word(w) if w == "steady" => Ok(InitialSteering::Steady),
        RawSteering::Word(w) => Err(format!(
            "must be \"steady\" or a list of angles in rad, got \"{w}\""
        )),
        RawSteering::Angles(a) => check_angles(&a).map(|()| InitialSteering::Given(a)),
    }
}

/// Steady steering for a twist (docs/model.md §8): every wheel centre O_i moves along +u_i,
/// `psi_i = gamma_i - asin(d_i / rho_i)` about the instantaneous centre P.
///
/// With `q_i = a_i - P`, `gamma_i = atan2(q_iy, q_ix) + pi/2` for w > 0 (the paper's case);
/// for w < 0 the mirror solution `atan2(q_iy, q_ix) - pi/2 + asin(d_i / rho_i)` keeps the
/// wheel rolling forwards; for w = 0 every wheel points along v_C.
pub fn steady_steering(
    axes: &[[f64; 2]],
    trails: &[f64],
    twist: [f64; 3],
) -> Result<Vec<f64>, InitialSteeringError> {
    let [w, vx, vy] = twist;
    let speed = vx.hypot(vy);
    let scale = axes.iter().map(|a| a[0].hypot(a[1])).fold(1.0, f64::max);
    if w == 0.0 || speed > 1e12 * w.abs() * scale {
        if speed == 0.0 {
            return Err(InitialSteeringError::ZeroTwist {
                manoeuvre: String::new(),
            });
        }
        return Ok(vec![vy.atan2(vx); axes.len()]);
    }
    // The instantaneous centre: v_C + w k x (P - C) = 0.
    let p = [-vy / w, vx / w];
    axes.iter()
        .zip(trails)
        .enumerate()
        .map(|(i, (a, d))| {
            let q = [a[0] - p[0], a[1] - p[1]];
            let rho = q[0].hypot(q[1]);
            if rho <= d.abs() {
                return Err(InitialSteeringError::CentreInsideTrail {
                    manoeuvre: String::new(),
                    centre: p,
                    unit: i + 1,
                });
            }
            let angle = q[1].atan2(q[0]);
            let off = PI / 2.0 - (d / rho).asin();
            Ok(if w > 0.0 { angle + off } else { angle - off })
        })
        .collect()
}

/// A manoeuvre file that cannot be used: which file, which field, which line, what is wrong.
pub type ManoeuvreError = FileError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManoeuvre {
    description: Option<String>,
    duration: Option<Spanned<f64>>,
    twist: Option<Spanned<RawTwist>>,
    sample: Option<Spanned<Vec<Spanned<RawSample>>>>,
    initial: Option<RawInitial>,
    ground: Option<RawGround>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGround {
    slope: Option<Spanned<f64>>,
    downhill: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTwist {
    w: Option<Spanned<Vec<f64>>>,
    v_x: Option<Spanned<Vec<f64>>>,
    v_y: Option<Spanned<Vec<f64>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSample {
    t: Option<Spanned<f64>>,
    w: Option<Spanned<f64>>,
    v_x: Option<Spanned<f64>>,
    v_y: Option<Spanned<f64>>,
    w_dot: Option<Spanned<f64>>,
    v_x_dot: Option<Spanned<f64>>,
    v_y_dot: Option<Spanned<f64>>,
}

impl RawSample {
    /// The values in the order of `sampled::KEYS`.
    fn values(self) -> [Option<Spanned<f64>>; 7] {
        [
            self.t,
            self.w,
            self.v_x,
            self.v_y,
            self.w_dot,
            self.v_x_dot,
            self.v_y_dot,
        ]
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawInitial {
    pose: Option<Spanned<[f64; 3]>>,
    steering: Option<Spanned<RawSteering>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawSteering {
    Word(String),
    Angles(Vec<f64>),
}
