//! The bounds every manoeuvre keeps over its duration, polynomial or sampled.

/// The largest magnitude of any number in a manoeuvre file (s, m, rad, m/s, rad/s and
/// their polynomial coefficients): nothing a vehicle does comes near it.
pub const LARGEST: f64 = 1e6;
/// The largest |w| (rad/s), |v_Cx| and |v_Cy| (m/s) a manoeuvre may reach over its
/// duration: 360 km/h, 16 turns a second.
pub const LARGEST_RATE: f64 = 100.0;
/// The largest rate of change of w (rad/s^2), v_Cx and v_Cy (m/s^2) over the duration:
/// some 100 g.
pub const LARGEST_ACCELERATION: f64 = 1000.0;
/// The most coefficients of one twist component (degree 15): the power basis on [0, T]
/// grows ill-conditioned with the degree, and no drivable motion needs more.
pub const MAX_COEFFICIENTS: usize = 16;
