//! The ground plane (docs/model.md §19): level, or inclined by `slope` and descending towards
//! `downhill`; gravity's in-plane part in the platform's axes at a heading, and its normal part.

use std::fmt;

use nalgebra::{Vector2, Vector3};
use wmr_model::{Model, ModelError};

/// Gravity, m/s^2 (docs/model.md §7).
pub const GRAVITY: f64 = 9.81;

/// The steepest slope a run accepts, degrees (exclusive): docs/model.md §19.
pub const SLOPE_LIMIT_DEG: f64 = 45.0;

/// The ground plane: inclination alpha and the downhill direction phi in the plane's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// alpha, rad, in [0, 45 deg).
    slope: f64,
    /// phi, rad: the direction (from the plane's x axis) the plane descends towards.
    downhill: f64,
}

/// Why a slope or downhill direction is refused (docs/model.md §19).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum GroundError {
    /// A value that is not a finite number.
    NonFinite {
        /// `slope` or `downhill`.
        what: &'static str,
        /// The value given, degrees.
        value: f64,
    },
    /// A slope below 0 or at least 45 degrees.
    Slope {
        /// The slope given, degrees.
        value: f64,
    },
}

impl fmt::Display for GroundError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GroundError::NonFinite { what, value } => {
                write!(f, "{what} must be a finite number of degrees, got {value}")
            }
            GroundError::Slope { value } => write!(
                f,
                "slope must be at least 0 and below {SLOPE_LIMIT_DEG} degrees, got {value}"
            ),
        }
    }
}

impl std::error::Error for GroundError {}

impl Default for Ground {
    fn default() -> Self {
        Ground::LEVEL
    }
}

impl Ground {
    /// Level ground: everything before docs/model.md §19.
    pub const LEVEL: Ground = Ground {
        slope: 0.0,
        downhill: 0.0,
    };

    /// A plane inclined by `slope` degrees, descending towards `downhill` degrees (§19).
    pub fn from_degrees(slope: f64, downhill: f64) -> Result<Ground, GroundError> {
        for (what, value) in [("slope", slope), ("downhill", downhill)] {
            if !value.is_finite() {
                return Err(GroundError::NonFinite { what, value });
            }
        }
        if !(0.0..SLOPE_LIMIT_DEG).contains(&slope) {
            return Err(GroundError::Slope { value: slope });
        }
        Ok(Ground {
            slope: slope.to_radians(),
            downhill: downhill.to_radians(),
        })
    }

    /// alpha, degrees.
    pub fn slope_degrees(&self) -> f64 {
        self.slope.to_degrees()
    }

    /// phi, degrees.
    pub fn downhill_degrees(&self) -> f64 {
        self.downhill.to_degrees()
    }

    /// alpha, rad.
    pub fn slope(&self) -> f64 {
        self.slope
    }

    /// phi, rad: the downhill direction in the plane's axes.
    pub fn downhill(&self) -> f64 {
        self.downhill
    }

    /// True on level ground (alpha = 0), where gravity does no work.
    pub fn is_level(&self) -> bool {
        self.slope == 0.0
    }

    /// `g cos alpha`, m/s^2: what section 12's vertical balance uses for g.
    pub fn normal_gravity(&self) -> f64 {
        if self.is_level() {
            GRAVITY
        } else {
            GRAVITY * self.slope.cos()
        }
    }

    /// Gravity's in-plane part in the plane's axes, `g sin alpha (cos phi, sin phi)`, m/s^2.
    pub fn in_plane(&self) -> [f64; 2] {
        let g = GRAVITY * self.slope.sin();
        [g * self.downhill.cos(), g * self.downhill.sin()]
    }

    /// g_B = R(beta)^T (g_p_x, g_p_y): the in-plane gravity in platform axes at heading beta,
    /// m/s^2; exactly [0, 0] on level ground.
    pub fn g_body(&self, beta: f64) -> [f64; 2] {
        if self.is_level() {
            return [0.0; 2];
        }
        let [gx, gy] = self.in_plane();
        let (s, c) = beta.sin_cos();
        [c * gx + s * gy, -s * gx + c * gy]
    }
}

/// gamma_P = Gamma_P g_B (docs/model.md §19), the platform generalized force of the in-plane
/// weight at steering psi; `None` for g_B = [0, 0], where it is zero and is left out so that
/// level-ground results stay exactly those without it.
pub fn platform_weight(
    model: &dyn Model,
    psi: &[f64],
    g_body: &[f64; 2],
) -> Result<Option<Vector3<f64>>, ModelError> {
    if *g_body == [0.0; 2] {
        return Ok(None);
    }
    Ok(Some(model.platform_gravity(psi)? * Vector2::from(*g_body)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_in_plane_part_turns_with_the_heading() {
        let g = Ground::from_degrees(10.0, 90.0).unwrap();
        let s = GRAVITY * 10f64.to_radians().sin();
        // Heading along +x, downhill +y: gravity pulls to the left (+j).
        let b = g.g_body(0.0);
        assert!(b[0].abs() < 1e-15 && (b[1] - s).abs() < 1e-15, "{b:?}");
        // Facing downhill it pulls forwards.
        let b = g.g_body(std::f64::consts::FRAC_PI_2);
        assert!((b[0] - s).abs() < 1e-15 && b[1].abs() < 1e-15, "{b:?}");
        assert!((g.normal_gravity() - GRAVITY * 10f64.to_radians().cos()).abs() < 1e-15);
    }

    #[test]
    fn bad_slopes_are_refused() {
        assert_eq!(
            Ground::from_degrees(45.0, 0.0),
            Err(GroundError::Slope { value: 45.0 })
        );
        assert!(Ground::from_degrees(-1.0, 0.0).is_err());
        assert!(Ground::from_degrees(f64::NAN, 0.0).is_err());
        assert!(Ground::from_degrees(10.0, f64::INFINITY).is_err());
        assert_eq!(
            Ground::from_degrees(0.0, 30.0).unwrap().g_body(1.0),
            [0.0; 2]
        );
    }
}
