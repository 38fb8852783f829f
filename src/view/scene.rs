//! The geometry of one picture of the vehicle, in ground-frame (N) coordinates, shared by
//! the animation, the report and the vehicle drawing (docs/model.md §1-§2).
//!
//! Unit i has its steering axis A_i at a_i in B, its rolling direction
//! u_i = (cos psi_i, sin psi_i) in B and its wheel centre at O_i = A_i - d_i u_i. B turns by
//! beta from N and its origin C sits at (X, Y).

use wmr_derive::Vehicle;

/// A point in the plane, m.
pub type Point = [f64; 2];

/// The vehicle's shape in the platform frame B.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// The platform outline: the convex hull of the steering axes padded by half the
    /// largest wheel radius, counter-clockwise, in B.
    pub outline: Vec<Point>,
    /// The wheel units.
    pub units: Vec<UnitShape>,
    /// The platform's mass centre in B.
    pub mass_centre: Point,
}

/// One wheel unit's dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitShape {
    /// Its name.
    pub name: String,
    /// a_i in B, m.
    pub axis: Point,
    /// d_i, m.
    pub trail: f64,
    /// r_i, m.
    pub radius: f64,
}

/// The width of a drawn wheel relative to its radius.
pub const WHEEL_WIDTH: f64 = 0.4;

impl Shape {
    /// The shape of a vehicle.
    pub fn new(vehicle: &Vehicle) -> Shape {
        let units: Vec<UnitShape> = vehicle
            .units
            .iter()
            .map(|u| UnitShape {
                name: u.name.clone(),
                axis: u.axis,
                trail: u.trail,
                radius: u.radius,
            })
            .collect();
        let pad = 0.5 * units.iter().map(|u| u.radius).fold(0.0, f64::max);
        let corners: Vec<Point> = units
            .iter()
            .flat_map(|u| {
                let [x, y] = u.axis;
                [
                    [x - pad, y - pad],
                    [x + pad, y - pad],
                    [x + pad, y + pad],
                    [x - pad, y + pad],
                ]
            })
            .collect();
        Shape {
            outline: convex_hull(corners),
            units,
            mass_centre: vehicle.platform.mass_centre,
        }
    }

    /// How far the platform reaches ahead of C on its x axis, at least a wheel radius, m.
    pub fn front(&self) -> f64 {
        self.outline
            .iter()
            .map(|p| p[0])
            .chain(self.units.iter().map(|u| u.radius))
            .fold(0.0, f64::max)
    }

    /// The radius of a circle about C that holds the whole vehicle at any steering angle, m.
    pub fn reach(&self) -> f64 {
        let outline = self.outline.iter().map(|p| p[0].hypot(p[1]));
        let wheels = self.units.iter().map(|u| {
            u.axis[0].hypot(u.axis[1]) + u.trail.abs() + u.radius.hypot(WHEEL_WIDTH * u.radius)
        });
        outline.chain(wheels).fold(0.0, f64::max)
    }
}

/// The convex hull of points, counter-clockwise (Andrew's monotone chain).
pub fn convex_hull(mut points: Vec<Point>) -> Vec<Point> {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: Point, a: Point, b: Point| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<Point> = Vec::with_capacity(2 * points.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// A placed pose: maps B coordinates to N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// X, Y (m), beta (rad).
    pub pose: [f64; 3],
}

impl Placement {
    /// The N coordinates of a point given in B.
    pub fn to_ground(&self, p: Point) -> Point {
        let [x, y, beta] = self.pose;
        let (s, c) = beta.sin_cos();
        [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]]
    }
}

/// One wheel unit placed in N.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitFrame {
    /// The steering axis A_i.
    pub axis: Point,
    /// The wheel centre O_i.
    pub centre: Point,
    /// The wheel's rectangle, 2 r_i along u_i by 0.4 r_i along e_i.
    pub wheel: [Point; 4],
    /// The drive torque relative to that motor's peak over the run, in [0, 1].
    pub load: f64,
    /// Whether the split in use drives the wheel to a friction utilisation of 1 or more.
    pub slip: bool,
}

/// Everything drawn for one instant, in N coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Time, s.
    pub t: f64,
    /// C = (X, Y).
    pub c: Point,
    /// The platform outline.
    pub outline: Vec<Point>,
    /// The platform's mass centre.
    pub mass_centre: Point,
    /// The platform's front on its x axis (the heading from C), at least a wheel radius ahead.
    pub nose: Point,
    /// The wheel units.
    pub units: Vec<UnitFrame>,
    /// The instantaneous centre of rotation, when |w| is not tiny.
    pub icr: Option<Point>,
}

/// |w| below which the instantaneous centre is not drawn, rad/s.
pub const TINY_W: f64 = 1e-3;

impl Frame {
    /// The vehicle at a pose with steering angles psi_1..psi_n, drive loads in [0, 1] and the
    /// platform twist [w, v_Cx, v_Cy] in B.
    pub fn new(
        shape: &Shape,
        t: f64,
        pose: [f64; 3],
        psi: &[f64],
        loads: &[f64],
        twist: [f64; 3],
    ) -> Frame {
        let place = Placement { pose };
        let units = shape
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let psi_i = psi.get(i).copied().unwrap_or(0.0);
                let (s, c) = psi_i.sin_cos();
                let (uu, e) = ([c, s], [-s, c]);
                let o = [u.axis[0] - u.trail * uu[0], u.axis[1] - u.trail * uu[1]];
                let (l, w) = (u.radius, 0.5 * WHEEL_WIDTH * u.radius);
                let corner = |a: f64, b: f64| {
                    place.to_ground([o[0] + a * uu[0] + b * e[0], o[1] + a * uu[1] + b * e[1]])
                };
                UnitFrame {
                    axis: place.to_ground(u.axis),
                    centre: place.to_ground(o),
                    wheel: [corner(-l, -w), corner(l, -w), corner(l, w), corner(-l, w)],
                    load: loads.get(i).copied().unwrap_or(0.0).clamp(0.0, 1.0),
                    slip: false,
                }
            })
            .collect();
        let [w, vx, vy] = twist;
        let icr = (w.abs() > TINY_W).then(|| {
            // P - C = k x v_C / w (v_C + w k x (P - C) = 0), v_C turned into N.
            let (s, c) = pose[2].sin_cos();
            let v = [c * vx - s * vy, s * vx + c * vy];
            [pose[0] - v[1] / w, pose[1] + v[0] / w]
        });
        Frame {
            t,
            c: [pose[0], pose[1]],
            outline: shape.outline.iter().map(|&p| place.to_ground(p)).collect(),
            mass_centre: place.to_ground(shape.mass_centre),
            nose: place.to_ground([shape.front(), 0.0]),
            units,
            icr,
        }
    }
}

/// An axis-aligned box in N, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower-left corner.
    pub min: Point,
    /// Upper-right corner.
    pub max: Point,
}

impl Bounds {
    /// The box around points, each grown by a margin.
    pub fn around(points: impl IntoIterator<Item = Point>, margin: f64) -> Bounds {
        let mut b = Bounds {
            min: [f64::INFINITY; 2],
            max: [f64::NEG_INFINITY; 2],
        };
        for p in points {
            b.min = [b.min[0].min(p[0] - margin), b.min[1].min(p[1] - margin)];
            b.max = [b.max[0].max(p[0] + margin), b.max[1].max(p[1] + margin)];
        }
        if !b.min[0].is_finite() {
            b = Bounds {
                min: [-margin; 2],
                max: [margin; 2],
            };
        }
        b
    }

    /// Grown to the aspect ratio width : height about its centre.
    pub fn with_aspect(self, width: f64, height: f64) -> Bounds {
        let (w, h) = (self.max[0] - self.min[0], self.max[1] - self.min[1]);
        let scale = (w / width).max(h / height);
        let (w2, h2) = (0.5 * scale * width, 0.5 * scale * height);
        let c = [
            0.5 * (self.min[0] + self.max[0]),
            0.5 * (self.min[1] + self.max[1]),
        ];
        Bounds {
            min: [c[0] - w2, c[1] - h2],
            max: [c[0] + w2, c[1] + h2],
        }
    }

    /// Whether a point lies inside.
    pub fn contains(&self, p: Point) -> bool {
        (self.min[0]..=self.max[0]).contains(&p[0]) && (self.min[1]..=self.max[1]).contains(&p[1])
    }
}

/// A grid spacing of 1, 2 or 5 times a power of ten giving about `lines` lines over a length.
pub fn grid_step(length: f64, lines: f64) -> f64 {
    let raw = (length / lines).max(1e-9);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p)
}

/// The fixed colour ramp of drive load, 0 (blue) through green and yellow to 1 (red).
pub fn load_colour(load: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [51.0, 102.0, 255.0],
        [0.0, 204.0, 204.0],
        [102.0, 204.0, 0.0],
        [255.0, 204.0, 0.0],
        [255.0, 0.0, 0.0],
    ];
    let x = load.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - k as f64;
    [0, 1, 2].map(|j| (STOPS[k][j] + f * (STOPS[k + 1][j] - STOPS[k][j])).round() as u8)
}
