//! The parts of a vehicle: platform, wheel units with their links and wheels, and the
//! independent joints; what follows from them (joint layout, damping, torque limits).

use wmr_model::Joint;

/// The platform: mass, mass centre c_0 (in B) and inertia I_0 about it (B axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Platform {
    /// m_0, kg.
    pub mass: f64,
    /// c_0 = (x, y) in B, m.
    pub mass_centre: [f64; 2],
    /// I_0 about the mass centre, B axes, kg m^2.
    pub inertia: [[f64; 3]; 3],
    /// Height of the mass centre above the ground, m (docs/model.md §12); `None` when not given.
    pub height: Option<f64>,
}

/// A steering link: mass, mass centre `A_i + s_u u_i + s_e e_i`, inertia in axes (u_i, e_i, k).
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// m_s, kg.
    pub mass: f64,
    /// (s_u, s_e), m.
    pub mass_centre: [f64; 2],
    /// I_s about the mass centre, axes (u_i, e_i, k), kg m^2.
    pub inertia: [[f64; 3]; 3],
    /// Height of the mass centre above the ground, m (docs/model.md §12); `None` when not given.
    pub height: Option<f64>,
}

/// An axisymmetric wheel: mass and inertias about its centre O_i.
#[derive(Debug, Clone, PartialEq)]
pub struct Wheel {
    /// m_w, kg.
    pub mass: f64,
    /// About the axle e_i, kg m^2.
    pub axial_inertia: f64,
    /// About any diameter, kg m^2.
    pub diametral_inertia: f64,
}

/// One steered and driven wheel unit (docs/model.md §2).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelUnit {
    /// The unit's name.
    pub name: String,
    /// a_i: where the steering axis meets the platform, in B, m.
    pub axis: [f64; 2],
    /// d_i: castor trail, O_i = A_i - d_i u_i, m; never 0.
    pub trail: f64,
    /// r_i: wheel radius, m.
    pub radius: f64,
    /// The steering link.
    pub link: Link,
    /// The wheel.
    pub wheel: Wheel,
    /// Viscous damping of the drive joint, N m s.
    pub drive_damping: f64,
    /// Viscous damping of the steering joint, N m s.
    pub steer_damping: f64,
    /// Largest drive rate |theta_dot_i| a controller may command, rad/s; `None` when unlimited.
    pub drive_rate_limit: Option<f64>,
    /// Largest steering rate |psi_dot_i| a controller may command, rad/s; `None` when unlimited.
    pub steer_rate_limit: Option<f64>,
    /// Friction coefficient mu_i of the wheel on the ground (docs/model.md §12); `None` when not given.
    pub friction: Option<f64>,
    /// Largest drive torque |x_drive_i| of the motor, N m (docs/model.md §12); `None` when unlimited.
    pub drive_torque_limit: Option<f64>,
    /// Largest steering torque |x_steer_i| of the motor, N m (docs/model.md §12); `None` when unlimited.
    pub steer_torque_limit: Option<f64>,
}

/// A validated vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// The vehicle's name: the file's stem unless the file sets `name`.
    pub name: String,
    /// One line on what the vehicle is.
    pub description: String,
    /// The platform.
    pub platform: Platform,
    /// The wheel units, n >= 2.
    pub units: Vec<WheelUnit>,
    /// theta_dot_a, in the file's order.
    pub independent: Option<[Joint; 3]>,
}

impl Vehicle {
    /// Number of wheel units n.
    pub fn n(&self) -> usize {
        self.units.len()
    }

    /// The first key that contact-force and normal-load analysis (docs/model.md §12) needs and
    /// this vehicle lacks, as its field path (`platform.height`, `unit[2].friction`, ...).
    pub fn missing_traction_key(&self) -> Option<String> {
        if self.platform.height.is_none() {
            return Some("platform.height".into());
        }
        self.units.iter().enumerate().find_map(|(i, u)| {
            if u.link.height.is_none() {
                Some(format!("unit[{i}].link.height"))
            } else if u.friction.is_none() {
                Some(format!("unit[{i}].friction"))
            } else {
                None
            }
        })
    }

    /// The motor torque limits in canonical joint order (drive, steer, unit by unit), N m;
    /// `None` for a motor without one (docs/model.md §12).
    pub fn torque_limits(&self) -> Vec<Option<f64>> {
        self.units
            .iter()
            .flat_map(|u| [u.drive_torque_limit, u.steer_torque_limit])
            .collect()
    }

    /// The joint rate limits in canonical joint order (drive, steer, unit by unit), rad/s;
    /// `None` for a joint without one.
    pub fn rate_limits(&self) -> Vec<Option<f64>> {
        self.units
            .iter()
            .flat_map(|u| [u.drive_rate_limit, u.steer_rate_limit])
            .collect()
    }

    /// The viscous damping of every joint in canonical order (drive, steer, unit by unit),
    /// N m s (docs/model.md §5).
    pub fn damping(&self) -> Vec<f64> {
        self.units
            .iter()
            .flat_map(|u| [u.drive_damping, u.steer_damping])
            .collect()
    }

    /// The joints with non-zero damping: canonical index and coefficient, N m s.
    pub fn damped_joints(&self) -> Vec<(usize, f64)> {
        let damping = self.damping().into_iter().enumerate();
        damping.filter(|&(_, d)| d != 0.0).collect()
    }

    /// The runtime joint layout of this vehicle.
    pub fn layout(&self) -> wmr_model::Layout {
        wmr_model::Layout::new(
            self.units.iter().map(|u| u.name.clone()).collect(),
            self.independent,
        )
    }
}
