//! The vehicle as a free-floating tree of rigid bodies, the common ground of every export
//! format (docs/model.md §22): a platform, and per unit a steering link on a vertical
//! hinge at A_i and a wheel on a hinge about its axle at the wheel centre O_i.

use wmr_derive::Vehicle;

/// Friction coefficient written for a wheel whose unit gives none.
pub const DEFAULT_FRICTION: f64 = 1.0;

/// A rigid body of the exported tree, its frame placed in its parent's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The body's name: `platform`, `<unit>_link` or `<unit>_wheel`.
    pub name: String,
    /// Index of the parent body in [`Tree::bodies`]; `None` for the platform.
    pub parent: Option<usize>,
    /// Origin of the body's frame in its parent's frame (axes parallel at zero joint angles), m.
    pub origin: [f64; 3],
    /// The hinge joining the body to its parent; `None` for the platform (free).
    pub hinge: Option<Hinge>,
    /// Mass, kg.
    pub mass: f64,
    /// Mass centre in the body's frame, m.
    pub centre: [f64; 3],
    /// Rotational inertia about the mass centre, body axes, kg m^2.
    pub inertia: [[f64; 3]; 3],
    /// What the body looks like, and for a wheel where it touches the ground.
    pub shape: Shape,
}

/// A hinge joint and its motor (docs/model.md §22).
#[derive(Debug, Clone, PartialEq)]
pub struct Hinge {
    /// The joint's name: `<unit>_steer` (psi_i) or `<unit>_drive` (theta_i).
    pub name: String,
    /// The joint axis in the body's frame: k for a steer, the axle e_i for a drive.
    pub axis: [f64; 3],
    /// Viscous damping, N m s.
    pub damping: f64,
    /// The motor's torque limit, N m; `None` when unlimited.
    pub torque_limit: Option<f64>,
    /// The joint's rate limit, rad/s; `None` when unlimited.
    pub rate_limit: Option<f64>,
}

/// The geometry a body carries.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// The platform: a thin plate over the steering axes, for looking at only.
    Plate {
        /// Centre of the plate in the body's frame, m.
        centre: [f64; 3],
        /// Half-extents along the body's axes, m.
        half: [f64; 3],
    },
    /// A steering link: a rod from the steering axis to the wheel centre, for looking at only.
    Rod {
        /// One end in the body's frame, m.
        from: [f64; 3],
        /// The other end in the body's frame, m.
        to: [f64; 3],
    },
    /// A wheel: a sphere of the wheel's radius about its centre, touching the ground at one
    /// point (a cylinder's tread would add a scrubbing torque the rolling model lacks).
    Sphere {
        /// r_i, m.
        radius: f64,
        /// mu_i of the contact.
        friction: f64,
    },
}

/// The tree of a vehicle and the values the export assumed where the file is silent.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// The vehicle's name.
    pub name: String,
    /// The bodies: the platform, then per unit its link and its wheel (docs/model.md §5 order).
    pub bodies: Vec<Body>,
    /// One line per value the vehicle file does not give and the export chose.
    pub assumed: Vec<String>,
}

/// Heights above the ground of the mass centres, with the export's choice where a file is silent.
#[derive(Debug, Clone, PartialEq)]
pub struct Heights {
    /// Platform mass centre: `platform.height`, else the largest wheel radius.
    pub platform: f64,
    /// Link mass centres: `unit[i].link.height`, else the unit's wheel radius.
    pub links: Vec<f64>,
}

impl Heights {
    /// The heights of `vehicle`'s mass centres (docs/model.md §7 and §22).
    pub fn of(vehicle: &Vehicle) -> Heights {
        let largest = vehicle.units.iter().map(|u| u.radius).fold(0.0, f64::max);
        Heights {
            platform: vehicle.platform.height.unwrap_or(largest),
            links: vehicle
                .units
                .iter()
                .map(|u| u.link.height.unwrap_or(u.radius))
                .collect(),
        }
    }
}

/// The mass centre of every body in B at zero heading, heights included, in body order
/// (docs/model.md §5: `C + c_0`, `A_i + s_iu u_i + s_ie e_i`, `O_i = A_i - d_i u_i`).
pub fn mass_centres(vehicle: &Vehicle, psi: &[f64]) -> Vec<[f64; 3]> {
    let heights = Heights::of(vehicle);
    let c = vehicle.platform.mass_centre;
    let mut out = vec![[c[0], c[1], heights.platform]];
    for ((unit, &psi), &h) in vehicle.units.iter().zip(psi).zip(&heights.links) {
        let (s, co) = psi.sin_cos();
        let (u, e) = ([co, s], [-s, co]);
        let [su, se] = unit.link.mass_centre;
        let a = unit.axis;
        out.push([
            a[0] + su * u[0] + se * e[0],
            a[1] + su * u[1] + se * e[1],
            h,
        ]);
        out.push([
            a[0] - unit.trail * u[0],
            a[1] - unit.trail * u[1],
            unit.radius,
        ]);
    }
    out
}

/// The free-floating tree of `vehicle` (docs/model.md §22). The platform's frame is B with
/// its origin at C on the ground; a link's frame has its origin where the steering axis meets
/// the ground, axes (u_i, e_i, k); a wheel's frame is at O_i, axes as its link's.
pub fn tree(vehicle: &Vehicle) -> Tree {
    let heights = Heights::of(vehicle);
    let mut assumed = Vec::new();
    if vehicle.platform.height.is_none() {
        assumed.push(format!(
            "platform.height not given: the platform's mass centre is placed {} m above the ground",
            heights.platform
        ));
    }
    let p = &vehicle.platform;
    let mut bodies = vec![Body {
        name: "platform".into(),
        parent: None,
        origin: [0.0; 3],
        hinge: None,
        mass: p.mass,
        centre: [p.mass_centre[0], p.mass_centre[1], heights.platform],
        inertia: p.inertia,
        shape: plate(vehicle, heights.platform),
    }];
    for (i, (unit, &h)) in vehicle.units.iter().zip(&heights.links).enumerate() {
        if unit.link.height.is_none() {
            assumed.push(format!(
                "unit[{i}].link.height not given: the link's mass centre is placed at the axle, {h} m"
            ));
        }
        if unit.friction.is_none() {
            assumed.push(format!(
                "unit[{i}].friction not given: the wheel's contact uses mu = {DEFAULT_FRICTION}"
            ));
        }
        let r = unit.radius;
        let [su, se] = unit.link.mass_centre;
        let link = bodies.len();
        bodies.push(Body {
            name: format!("{}_link", unit.name),
            parent: Some(0),
            origin: [unit.axis[0], unit.axis[1], 0.0],
            hinge: Some(Hinge {
                name: format!("{}_steer", unit.name),
                axis: [0.0, 0.0, 1.0],
                damping: unit.steer_damping,
                torque_limit: unit.steer_torque_limit,
                rate_limit: unit.steer_rate_limit,
            }),
            mass: unit.link.mass,
            centre: [su, se, h],
            inertia: unit.link.inertia,
            shape: Shape::Rod {
                from: [0.0, 0.0, heights.platform],
                to: [-unit.trail, 0.0, r],
            },
        });
        let w = &unit.wheel;
        bodies.push(Body {
            name: format!("{}_wheel", unit.name),
            parent: Some(link),
            origin: [-unit.trail, 0.0, r],
            hinge: Some(Hinge {
                name: format!("{}_drive", unit.name),
                axis: [0.0, 1.0, 0.0],
                damping: unit.drive_damping,
                torque_limit: unit.drive_torque_limit,
                rate_limit: unit.drive_rate_limit,
            }),
            mass: w.mass,
            centre: [0.0; 3],
            inertia: [
                [w.diametral_inertia, 0.0, 0.0],
                [0.0, w.axial_inertia, 0.0],
                [0.0, 0.0, w.diametral_inertia],
            ],
            shape: Shape::Sphere {
                radius: r,
                friction: unit.friction.unwrap_or(DEFAULT_FRICTION),
            },
        });
    }
    Tree {
        name: vehicle.name.clone(),
        bodies,
        assumed,
    }
}

/// A thin plate over the bounding box of the steering axes, at the platform's height.
fn plate(vehicle: &Vehicle, height: f64) -> Shape {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for unit in &vehicle.units {
        for k in 0..2 {
            lo[k] = lo[k].min(unit.axis[k]);
            hi[k] = hi[k].max(unit.axis[k]);
        }
    }
    let half = |k: usize| ((hi[k] - lo[k]) / 2.0).max(0.02);
    Shape::Plate {
        centre: [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, height],
        half: [half(0), half(1), 0.01],
    }
}
