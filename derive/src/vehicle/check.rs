//! Validation of a parsed vehicle file: every rule names its field and line.

use std::path::Path;

use toml::Spanned;

use crate::mechanics::rows::{joint_row, Numeric};

use super::raw::{Num, RawLink, RawUnit, RawVehicle};
use super::{line_of, Joint, Link, Platform, Vehicle, VehicleError, Wheel, WheelUnit};

/// Hadamard ratio below which the independent set counts as singular at a sampled configuration.
const SINGULAR_SET_RATIO: f64 = 1e-9;
/// Configurations sampled when testing whether an independent set is singular everywhere.
const SINGULAR_SET_SAMPLES: usize = 16;

struct Ctx<'a> {
    text: &'a str,
    file: &'a Path,
}

impl Ctx<'_> {
    fn err<T>(
        &self,
        field: &str,
        span: Option<std::ops::Range<usize>>,
        message: String,
    ) -> Result<T, VehicleError> {
        Err(VehicleError {
            file: self.file.to_path_buf(),
            field: field.to_string(),
            line: span.map(|s| line_of(self.text, s.start)),
            message,
        })
    }

    fn finite(&self, field: &str, x: &Num) -> Result<f64, VehicleError> {
        let v = *x.get_ref();
        if !v.is_finite() {
            return self.err(
                field,
                Some(x.span()),
                format!("must be a finite number, got {v}"),
            );
        }
        Ok(v)
    }

    fn positive(&self, field: &str, x: &Num) -> Result<f64, VehicleError> {
        let v = self.finite(field, x)?;
        if v <= 0.0 {
            return self.err(field, Some(x.span()), format!("must be > 0, got {v}"));
        }
        Ok(v)
    }

    fn non_negative(&self, field: &str, x: &Option<Num>) -> Result<f64, VehicleError> {
        let Some(x) = x else { return Ok(0.0) };
        let v = self.finite(field, x)?;
        if v < 0.0 {
            return self.err(field, Some(x.span()), format!("must be >= 0, got {v}"));
        }
        Ok(v)
    }

    fn optional_positive(&self, field: &str, x: &Option<Num>) -> Result<Option<f64>, VehicleError> {
        x.as_ref().map(|x| self.positive(field, x)).transpose()
    }

    fn pair(&self, field: &str, x: &Spanned<Vec<Num>>) -> Result<[f64; 2], VehicleError> {
        let v = x.get_ref();
        if v.len() != 2 {
            return self.err(
                field,
                Some(x.span()),
                format!("must hold 2 numbers (x, y), got {}", v.len()),
            );
        }
        Ok([
            self.finite(&format!("{field}[0]"), &v[0])?,
            self.finite(&format!("{field}[1]"), &v[1])?,
        ])
    }

    fn inertia(
        &self,
        field: &str,
        x: &Spanned<Vec<Vec<Num>>>,
    ) -> Result<[[f64; 3]; 3], VehicleError> {
        let rows = x.get_ref();
        if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
            return self.err(
                field,
                Some(x.span()),
                "must be a 3x3 matrix (three rows of three numbers)".into(),
            );
        }
        let mut m = [[0.0; 3]; 3];
        for (i, row) in rows.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                m[i][j] = self.finite(&format!("{field}[{i}][{j}]"), v)?;
            }
        }
        let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..3 {
            for j in 0..i {
                if (m[i][j] - m[j][i]).abs() > 1e-12 * scale {
                    return self.err(
                        field,
                        Some(x.span()),
                        format!(
                            "must be symmetric: entry [{i}][{j}] = {} but [{j}][{i}] = {}",
                            m[i][j], m[j][i]
                        ),
                    );
                }
            }
        }
        // Leading principal minors (Sylvester's criterion).
        let d1 = m[0][0];
        let d2 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let d3 = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        if d1 <= 0.0 || d2 <= 0.0 || d3 <= 0.0 {
            return self.err(
                field,
                Some(x.span()),
                format!("must be positive definite; leading principal minors are {d1:e}, {d2:e}, {d3:e}"),
            );
        }
        Ok(m)
    }
}

/// Checks every field of a parsed file and the independent set; `stem` is the default name.
pub fn validate(
    raw: RawVehicle,
    text: &str,
    file: &Path,
    stem: &str,
) -> Result<Vehicle, VehicleError> {
    let cx = Ctx { text, file };
    let name = raw.name.clone().unwrap_or_else(|| stem.to_string());
    if !is_identifier(&name) {
        return cx.err(
            "name",
            None,
            format!("`{name}` cannot name a generated module: use lower-case letters, digits and `_`, starting with a letter"),
        );
    }
    let p = &raw.platform;
    let platform = Platform {
        mass: cx.positive("platform.mass", &p.mass)?,
        mass_centre: cx.pair("platform.mass_centre", &p.mass_centre)?,
        inertia: cx.inertia("platform.inertia", &p.inertia)?,
    };
    let raw_units = raw.units.get_ref();
    if raw_units.len() < 2 {
        return cx.err(
            "unit",
            Some(raw.units.span()),
            format!(
                "a vehicle needs at least 2 wheel units, got {}",
                raw_units.len()
            ),
        );
    }
    let mut units = Vec::with_capacity(raw_units.len());
    for (i, u) in raw_units.iter().enumerate() {
        let unit = unit(&cx, i, u)?;
        if let Some(k) = units.iter().position(|v: &WheelUnit| v.name == unit.name) {
            return cx.err(
                &format!("unit[{i}].name"),
                Some(u.name.span()),
                format!("`{}` is already the name of unit[{k}]", unit.name),
            );
        }
        units.push(unit);
    }
    // Without an independent set the vehicle has platform coordinates only (docs/model.md §10).
    let independent = match &raw.independent {
        Some(list) => Some(independent_set(&cx, list, &units)?),
        None => None,
    };
    let vehicle = Vehicle {
        name,
        description: raw.description,
        platform,
        units,
        independent,
    };
    if let (Some(set), Some(list)) = (vehicle.independent, &raw.independent) {
        if best_ratio(&vehicle, &set) < SINGULAR_SET_RATIO {
            return cx.err(
                "independent",
                Some(list.span()),
            format!(
                "J_b is singular at every one of {SINGULAR_SET_SAMPLES} sampled configurations: \
                 these three rates cannot be chosen freely (they do not determine the platform twist)"
                ),
            );
        }
    }
    Ok(vehicle)
}

fn unit(cx: &Ctx, i: usize, u: &RawUnit) -> Result<WheelUnit, VehicleError> {
    let f = |s: &str| format!("unit[{i}].{s}");
    let name = u.name.get_ref().trim().to_string();
    if name.is_empty() {
        return cx.err(&f("name"), Some(u.name.span()), "must not be empty".into());
    }
    let trail = cx.finite(&f("trail"), &u.trail)?;
    if trail == 0.0 {
        return cx.err(
            &f("trail"),
            Some(u.trail.span()),
            "must not be 0: without a castor trail the steering rate drops out of the no-slip \
             constraints, so J_b (or Tp) is singular at every configuration"
                .into(),
        );
    }
    let RawLink {
        mass,
        mass_centre,
        inertia,
    } = &u.link;
    let link = Link {
        mass: cx.positive(&f("link.mass"), mass)?,
        mass_centre: cx.pair(&f("link.mass_centre"), mass_centre)?,
        inertia: cx.inertia(&f("link.inertia"), inertia)?,
    };
    let wheel = Wheel {
        mass: cx.positive(&f("wheel.mass"), &u.wheel.mass)?,
        axial_inertia: cx.positive(&f("wheel.axial_inertia"), &u.wheel.axial_inertia)?,
        diametral_inertia: cx
            .positive(&f("wheel.diametral_inertia"), &u.wheel.diametral_inertia)?,
    };
    Ok(WheelUnit {
        name,
        axis: cx.pair(&f("axis"), &u.axis)?,
        trail,
        radius: cx.positive(&f("radius"), &u.radius)?,
        link,
        wheel,
        drive_damping: cx.non_negative(&f("drive_damping"), &u.drive_damping)?,
        steer_damping: cx.non_negative(&f("steer_damping"), &u.steer_damping)?,
        drive_rate_limit: cx.optional_positive(&f("drive_rate_limit"), &u.drive_rate_limit)?,
        steer_rate_limit: cx.optional_positive(&f("steer_rate_limit"), &u.steer_rate_limit)?,
    })
}

fn independent_set(
    cx: &Ctx,
    spanned: &Spanned<Vec<Spanned<String>>>,
    units: &[WheelUnit],
) -> Result<[Joint; 3], VehicleError> {
    let list = spanned.get_ref();
    if list.len() != 3 {
        return cx.err(
            "independent",
            Some(spanned.span()),
            format!(
                "must name exactly 3 joints (the vehicle has 3 degrees of freedom), got {}",
                list.len()
            ),
        );
    }
    let mut joints = [Joint::drive(0); 3];
    for (k, s) in list.iter().enumerate() {
        let field = format!("independent[{k}]");
        let Some(j) = parse_joint(s.get_ref(), units) else {
            return cx.err(
                &field,
                Some(s.span()),
                format!(
                    "`{}` is no joint of this vehicle: write `theta_<k>` or `psi_<k>` with k in 1..={}, \
                     or `<unit name>.drive` / `<unit name>.steer`",
                    s.get_ref(),
                    units.len()
                ),
            );
        };
        if joints[..k].contains(&j) {
            return cx.err(
                &field,
                Some(s.span()),
                format!("`{}` is listed twice", s.get_ref()),
            );
        }
        joints[k] = j;
    }
    Ok(joints)
}

/// `theta_3`, `psi_1`, `front_left.drive` or `front_left.steer`.
fn parse_joint(s: &str, units: &[WheelUnit]) -> Option<Joint> {
    let s = s.trim();
    let by_index = |rest: &str| -> Option<usize> {
        let k: usize = rest.parse().ok()?;
        (1..=units.len()).contains(&k).then(|| k - 1)
    };
    if let Some(rest) = s.strip_prefix("theta_") {
        return by_index(rest).map(Joint::drive);
    }
    if let Some(rest) = s.strip_prefix("psi_") {
        return by_index(rest).map(Joint::steer);
    }
    let (unit, kind) = s.rsplit_once('.')?;
    let i = units.iter().position(|u| u.name == unit)?;
    match kind {
        "drive" => Some(Joint::drive(i)),
        "steer" => Some(Joint::steer(i)),
        _ => None,
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// Largest Hadamard ratio |det P_a| / prod |rows| over deterministic sample configurations.
fn best_ratio(v: &Vehicle, set: &[Joint; 3]) -> f64 {
    // A fixed low-discrepancy sequence keeps validation deterministic.
    let mut x = 0.5f64;
    let mut best = 0.0f64;
    for _ in 0..SINGULAR_SET_SAMPLES {
        let psi: Vec<f64> = v
            .units
            .iter()
            .map(|_| {
                x = (x + 0.618_033_988_749_895) % 1.0;
                (2.0 * x - 1.0) * std::f64::consts::PI
            })
            .collect();
        let rows = set.map(|j| {
            let (s, c) = psi[j.unit].sin_cos();
            joint_row(&mut Numeric, &v.units[j.unit], c, s, j.kind)
        });
        let det = rows[0][0] * (rows[1][1] * rows[2][2] - rows[1][2] * rows[2][1])
            - rows[0][1] * (rows[1][0] * rows[2][2] - rows[1][2] * rows[2][0])
            + rows[0][2] * (rows[1][0] * rows[2][1] - rows[1][1] * rows[2][0]);
        let norms: f64 = rows
            .iter()
            .map(|r| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt())
            .product();
        best = best.max(det.abs() / norms);
    }
    best
}
