//! The full joint-rate vector and its split into theta_dot_a and theta_dot_b (docs/model.md §3).

use nalgebra::{DMatrix, DVector};
use wmr_model::Layout;

/// Positions of theta_dot_a and theta_dot_b in the full rate vector
/// `q = [theta_dot_1, psi_dot_1, ..., theta_dot_n, psi_dot_n, w]` (docs/model.md §3, eq. 9).
#[derive(Debug, Clone, PartialEq)]
pub struct Split {
    /// Number of wheel units n.
    pub units: usize,
    /// Index in q of each entry of theta_dot_a, in the vehicle file's order; empty for a
    /// vehicle with platform coordinates only.
    pub independent: Vec<usize>,
    /// Index in q of each entry of theta_dot_b: the dependent joints in canonical order, then w.
    pub dependent: Vec<usize>,
}

impl Split {
    /// The split of a vehicle's joint layout (docs/model.md §3).
    pub fn new(layout: &Layout) -> Self {
        let units = layout.n();
        let mut dependent: Vec<usize> = layout.dependent().map(|j| j.canonical()).collect();
        dependent.push(2 * units);
        Split {
            units,
            independent: layout
                .independent()
                .map(|set| set.iter().map(|j| j.canonical()).collect())
                .unwrap_or_default(),
            dependent,
        }
    }

    /// Length of q: 2n joint rates and w (docs/model.md §3).
    pub fn q_len(&self) -> usize {
        2 * self.units + 1
    }

    /// Index of w in q (docs/model.md §3).
    pub fn yaw(&self) -> usize {
        2 * self.units
    }

    /// Index of psi_dot_i in q, i 0-based (docs/model.md §3).
    pub fn steer(&self, unit: usize) -> usize {
        2 * unit + 1
    }

    /// Index of theta_dot_i in q, i 0-based (docs/model.md §3).
    pub fn drive(&self, unit: usize) -> usize {
        2 * unit
    }

    /// E, (2n+1) x 3: `q = E theta_dot_a`, unit rows for theta_dot_a and the rows of G for theta_dot_b (11).
    pub fn expansion(&self, g: &DMatrix<f64>) -> DMatrix<f64> {
        let mut e = DMatrix::zeros(self.q_len(), 3);
        for (k, &row) in self.independent.iter().enumerate() {
            e[(row, k)] = 1.0;
        }
        for (k, &row) in self.dependent.iter().enumerate() {
            e.row_mut(row).copy_from(&g.row(k));
        }
        e
    }

    /// E_dot, (2n+1) x 3: zero rows for theta_dot_a and the rows of G_dot for theta_dot_b (14).
    pub fn expansion_dot(&self, g_dot: &DMatrix<f64>) -> DMatrix<f64> {
        let mut e = DMatrix::zeros(self.q_len(), 3);
        for (k, &row) in self.dependent.iter().enumerate() {
            e.row_mut(row).copy_from(&g_dot.row(k));
        }
        e
    }

    /// The full rate vector `q = E theta_dot_a` with theta_dot_b = G theta_dot_a (11).
    pub fn expand(&self, g: &DMatrix<f64>, rates: &[f64; 3]) -> DVector<f64> {
        self.expansion(g) * DVector::from_column_slice(rates)
    }

    /// The columns of a matrix over q that belong to theta_dot_a (signs unchanged; eq. 10, 29).
    pub fn columns_a<T: nalgebra::Scalar + Copy>(&self, m: &DMatrix<T>) -> DMatrix<T> {
        m.select_columns(self.independent.iter())
    }

    /// The columns of a matrix over q that belong to theta_dot_b (eq. 10, 29).
    pub fn columns_b<T: nalgebra::Scalar + Copy>(&self, m: &DMatrix<T>) -> DMatrix<T> {
        m.select_columns(self.dependent.iter())
    }
}
