//! What the warm start of the traction split keeps of a wheel's past optima (docs/model.md
//! §12): its tight constraints and multipliers, and the optima before the last.

use super::real::SplitReal;

/// One wheel's constraints that are tight at the last optimum, with their multipliers.
#[derive(Debug, Clone, Copy)]
pub(super) struct Warm<T> {
    /// Whether the wheel's utilisation is the peak.
    pub(super) tight: bool,
    /// Its multiplier lambda_i.
    pub(super) lambda: T,
    /// Each motor's limit that is met: +1 the upper, -1 the lower, 0 none.
    pub(super) bound: [i8; 2],
    /// Their multipliers mu.
    pub(super) mu: [T; 2],
    /// The optima before the last one, newest first, and how many of them are known.
    pub(super) past: [Past<T>; 2],
    pub(super) depth: u8,
}

impl<T: SplitReal> Default for Warm<T> {
    fn default() -> Self {
        Warm {
            tight: false,
            lambda: T::ZERO,
            bound: [0; 2],
            mu: [T::ZERO; 2],
            past: [Past::default(); 2],
            depth: 0,
        }
    }
}

/// One optimum of a wheel's: its torques and multipliers.
#[derive(Debug, Clone, Copy)]
pub(super) struct Past<T> {
    pub(super) x: [T; 2],
    pub(super) lambda: T,
    pub(super) mu: [T; 2],
}

impl<T: SplitReal> Default for Past<T> {
    fn default() -> Self {
        Past {
            x: [T::ZERO; 2],
            lambda: T::ZERO,
            mu: [T::ZERO; 2],
        }
    }
}

impl<T: SplitReal> Past<T> {
    /// Every value combined with those of two other optima, `f(self, a, b)`.
    pub(super) fn zip(&self, a: &Self, b: &Self, f: impl Fn(T, T, T) -> T) -> Self {
        Past {
            x: [f(self.x[0], a.x[0], b.x[0]), f(self.x[1], a.x[1], b.x[1])],
            lambda: f(self.lambda, a.lambda, b.lambda),
            mu: [
                f(self.mu[0], a.mu[0], b.mu[0]),
                f(self.mu[1], a.mu[1], b.mu[1]),
            ],
        }
    }

    /// The next of evenly spaced optima on the line through the one before and this one.
    pub(super) fn line(&self, before: &Self) -> Self {
        self.zip(before, before, |v, b, _| v + (v - b))
    }

    /// The next on the parabola through the two before and this one: `3 (v - b) + c`.
    pub(super) fn parabola(&self, before: &Self, earlier: &Self) -> Self {
        self.zip(before, earlier, |v, b, c| T::of(3.0) * (v - b) + c)
    }
}
