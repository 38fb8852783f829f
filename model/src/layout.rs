//! Joints, their canonical order and the independent/dependent split (section 3).

use std::fmt;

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

    /// Index in the canonical order `theta_1, psi_1, theta_2, psi_2, ...`.
    pub const fn canonical(self) -> usize {
        2 * self.unit
            + match self.kind {
                JointKind::Drive => 0,
                JointKind::Steer => 1,
            }
    }

    /// The joint at a canonical index.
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

/// The joints of a vehicle and the split into theta_dot_a and theta_dot_b (section 3).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Wheel-unit names, in unit order.
    pub unit_names: Vec<String>,
    /// theta_dot_a: the three independent joints, in the vehicle file's order.
    pub independent: [Joint; 3],
}

impl Layout {
    /// A layout from unit names and the independent set.
    pub fn new(unit_names: Vec<String>, independent: [Joint; 3]) -> Self {
        Layout {
            unit_names,
            independent,
        }
    }

    /// Number of wheel units n.
    pub fn units(&self) -> usize {
        self.unit_names.len()
    }

    /// Number of joints 2n.
    pub fn joints(&self) -> usize {
        2 * self.units()
    }

    /// The dependent joints of theta_dot_b in canonical order (2n-3 of them; `w` follows).
    pub fn dependent(&self) -> impl Iterator<Item = Joint> + '_ {
        (0..self.joints())
            .map(Joint::from_canonical)
            .filter(|j| !self.independent.contains(j))
    }

    /// Where a joint sits: `Ok(k)` for theta_dot_a[k], `Err(k)` for row k of G.
    pub fn position(&self, joint: Joint) -> Result<usize, usize> {
        match self.independent.iter().position(|j| *j == joint) {
            Some(k) => Ok(k),
            None => Err(self.dependent().position(|j| j == joint).unwrap_or(0)),
        }
    }
}
