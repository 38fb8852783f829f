//! The scalars of the traction split (docs/model.md §12): f64, or f32 on a controller without
//! a double unit, and a minimum and maximum on them.

use core::ops::{AddAssign, Neg};

use crate::solve::Real;

/// The scalars the split is solved in: f64, or f32 on a controller without a double unit.
pub trait SplitReal: Real + Neg<Output = Self> + AddAssign + core::fmt::Debug {
    /// The value nearest x.
    fn of(x: f64) -> Self;
    /// The square root of a non-negative number.
    fn root(self) -> Self;
    /// |self|.
    fn magnitude(self) -> Self;
    /// Positive infinity.
    const INFINITY: Self;
    /// Feasibility and gap tolerance of a solve (relative, and absolute below 1).
    const TOLERANCE: Self;
    /// Iterations of one program at most.
    const MAX_ITERATIONS: usize;
}

impl SplitReal for f64 {
    fn of(x: f64) -> f64 {
        x
    }
    fn root(self) -> f64 {
        #[cfg(feature = "std")]
        {
            self.sqrt()
        }
        #[cfg(not(feature = "std"))]
        {
            crate::sqrt::sqrt(self)
        }
    }
    fn magnitude(self) -> f64 {
        if self < 0.0 {
            -self
        } else {
            self
        }
    }
    const INFINITY: f64 = f64::INFINITY;
    /// 1e-10, as the reference solver (Clarabel) is set to in the tests.
    const TOLERANCE: f64 = 1e-10;
    const MAX_ITERATIONS: usize = 50;
}

impl SplitReal for f32 {
    fn of(x: f64) -> f32 {
        x as f32
    }
    fn root(self) -> f32 {
        #[cfg(feature = "std")]
        {
            self.sqrt()
        }
        #[cfg(not(feature = "std"))]
        {
            crate::sqrt::sqrt(self as f64) as f32
        }
    }
    fn magnitude(self) -> f32 {
        if self < 0.0 {
            -self
        } else {
            self
        }
    }
    const INFINITY: f32 = f32::INFINITY;
    /// 1e-5: some 80 ulps of 1, as close as the cones' `s^2 - |u|^2` allows in f32.
    const TOLERANCE: f32 = 1e-5;
    const MAX_ITERATIONS: usize = 50;
}

/// Min and max on a partial order (NaN-free operands).
pub(super) trait Order: Sized {
    fn min_of(self, other: Self) -> Self;
    fn max_of(self, other: Self) -> Self;
}

impl<T: SplitReal> Order for T {
    fn min_of(self, other: T) -> T {
        if other < self {
            other
        } else {
            self
        }
    }
    fn max_of(self, other: T) -> T {
        if other > self {
            other
        } else {
            self
        }
    }
}
