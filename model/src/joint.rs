//! Joints and their canonical order (docs/model.md §3); needs nothing beyond `core`.

use core::fmt;

/// The two joints of a wheel unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum JointKind {
    /// The wheel's spin joint, angle `theta_i`.
    Drive,
    /// The steering joint, angle `psi_i`.
    Steer,
}

/// One actuated joint: a wheel unit (0-based) and which of its two joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Joint {
    /// 0-based wheel-unit index.
    pub unit: usize,
    /// Drive or steer.
    pub kind: JointKind,
}

impl Joint {
    /// The drive joint of a unit.
    pub const fn drive(unit: usize) -> Self {
        Joint {
            unit,
            kind: JointKind::Drive,
        }
    }

    /// The steering joint of a unit.
    pub const fn steer(unit: usize) -> Self {
        Joint {
            unit,
            kind: JointKind::Steer,
        }
    }

    /// Index in the canonical order `theta_1, psi_1, theta_2, psi_2, ...` (docs/model.md §3).
    pub const fn canonical(self) -> usize {
        2 * self.unit
            + match self.kind {
                JointKind::Drive => 0,
                JointKind::Steer => 1,
            }
    }

    /// The joint at a canonical index (docs/model.md §3).
    pub const fn from_canonical(index: usize) -> Self {
        Joint {
            unit: index / 2,
            kind: if index.is_multiple_of(2) {
                JointKind::Drive
            } else {
                JointKind::Steer
            },
        }
    }

    /// Index of the joint's angle in `[theta_1..theta_n, psi_1..psi_n]` for n units.
    pub const fn angle_index(self, units: usize) -> usize {
        match self.kind {
            JointKind::Drive => self.unit,
            JointKind::Steer => units + self.unit,
        }
    }
}

impl fmt::Display for Joint {
    /// `theta_<k>` or `psi_<k>`, k 1-based as in the paper.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            JointKind::Drive => write!(f, "theta_{}", self.unit + 1),
            JointKind::Steer => write!(f, "psi_{}", self.unit + 1),
        }
    }
}
