//! Arithmetic-operation counts of generated code.

use std::fmt;
use std::ops::AddAssign;

/// Operations of a generated function: each `sin_cos` counts once.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Ops {
    /// Additions, subtractions and negations.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Square roots (only on error paths, which are not counted, so 0 in practice).
    pub sqrt: usize,
    /// `sin_cos` calls.
    pub sin_cos: usize,
}

impl Ops {
    /// All arithmetic operations (add/sub/neg, mul, div, sqrt, sin_cos).
    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.sqrt + self.sin_cos
    }
}

impl AddAssign for Ops {
    fn add_assign(&mut self, o: Ops) {
        self.add += o.add;
        self.mul += o.mul;
        self.div += o.div;
        self.sqrt += o.sqrt;
        self.sin_cos += o.sin_cos;
    }
}

impl fmt::Display for Ops {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} add/sub, {} mul, {} div, {} sqrt, {} sin_cos ({} in all)",
            self.add,
            self.mul,
            self.div,
            self.sqrt,
            self.sin_cos,
            self.total()
        )
    }
}
