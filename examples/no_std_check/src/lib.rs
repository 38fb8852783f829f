//! A `#![no_std]` crate without an allocator that calls the generated models. It defines
//! its own `#[panic_handler]`, so rustc refuses to build it (a duplicate `panic_impl` lang
//! item) if anything in its dependency graph links `std`: building it proves that
//! `wmr-generated` without default features, and `wmr-model` beneath it, need only `core`.

#![no_std]

use wmr_generated::paper;
use wmr_model::traction::{dense_len, solve_split, Wheel, WheelWork};

/// The platform-coordinate forward dynamics of the paper vehicle (docs/model.md §10): t_a_dot for a
/// state and a platform generalized force; `None` only where I_P is not positive definite.
pub fn platform_accelerations(
    psi: &[f64; 4],
    twist: &[f64; 3],
    tau: &[f64; 3],
) -> Option<[f64; 3]> {
    let a = paper::platform::accelerations(psi, twist, tau)?;
    Some([a[0], a[1], a[2]])
}

/// I and C theta_dot_a in joint coordinates (28), or `None` where J_b is singular.
pub fn joint_inertia_and_c_rates(psi: &[f64; 4], rates: &[f64; 3]) -> Option<[f64; 12]> {
    let (i, c) = paper::inertia_and_c_rates(psi, rates).ok()?;
    let mut out = [0.0; 12];
    out[..9].copy_from_slice(i.as_slice());
    out[9..].copy_from_slice(c.as_slice());
    Some(out)
}

/// The forward dynamics in joint coordinates through the platform terms (33, docs/model.md §16);
/// `None` where J_b is singular.
pub fn joint_accelerations(psi: &[f64; 4], rates: &[f64; 3], tau: &[f64; 3]) -> Option<[f64; 3]> {
    let a = paper::accelerations(psi, rates, tau).ok()?;
    Some([a[0], a[1], a[2]])
}

/// The same for four states in one call (`batch`, one state per vector lane).
pub fn joint_accelerations_batch(
    psi: &[[f64; 4]; 4],
    rates: &[[f64; 3]; 4],
    tau: &[[f64; 3]; 4],
) -> [Option<[f64; 3]>; 4] {
    paper::batch::accelerations(psi, rates, tau).map(|a| a.map(|a| [a[0], a[1], a[2]]))
}

/// The same accelerations in f32 (docs/model.md §14), as a single-precision controller calls it.
pub fn platform_accelerations_f32(
    psi: &[f32; 4],
    twist: &[f32; 3],
    tau: &[f32; 3],
) -> Option<[f32; 3]> {
    let a = paper::f32::platform::accelerations(psi, twist, tau)?;
    Some([a[0], a[1], a[2]])
}

/// The traction split's cone program (docs/model.md §12) for the paper vehicle's four
/// wheels, in f64: the largest utilisation of the optimal split and the split itself, or
/// `None` where the program has no solution (no wheel on the ground, say).
pub fn traction_split(wheels: &[Wheel<f64>; 4]) -> Option<(f64, [[f64; 2]; 4])> {
    let mut work = [WheelWork::default(); 4];
    let mut dense = [0.0; dense_len(4)];
    let s = solve_split(wheels, &mut work, &mut dense).ok()?;
    Some((s.util, work.map(|w| w.torques())))
}

/// The same in f32, as a single-precision controller solves it.
pub fn traction_split_f32(wheels: &[Wheel<f32>; 4]) -> Option<(f32, [[f32; 2]; 4])> {
    let mut work = [WheelWork::default(); 4];
    let mut dense = [0.0f32; dense_len(4)];
    let s = solve_split(wheels, &mut work, &mut dense).ok()?;
    Some((s.util, work.map(|w| w.torques())))
}

/// A controller's traction split, sample after sample, in f32: the generated module's
/// splitter, kept between calls (the last optimum starts the next program, docs/model.md §12).
pub use paper::f32::platform::TractionSplitter;

/// This sample's largest utilisation and split, from the last sample's optimum.
pub fn traction_split_along(
    splitter: &mut TractionSplitter,
    wheels: &[Wheel<f32>; 4],
) -> Option<(f32, [[f32; 2]; 4])> {
    let s = splitter.split(wheels).ok()?;
    Some((s.util, splitter.torques()))
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
