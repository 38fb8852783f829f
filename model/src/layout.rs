//! Joints, their canonical order and the independent/dependent split (docs/model.md §3), and the
//! one map from canonical joint order to theta_dot_a and the rows of G: E (docs/model.md §5).

use nalgebra::{DMatrix, Vector3};

use crate::Joint;

/// Where a joint's rate comes from (eq. 9, 11): `theta_dot_a[k]`, or row r of G.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateSource {
    /// The k-th independent rate, `theta_dot_a[k]`.
    Independent(usize),
    /// Row r of G (11): the r-th dependent joint of theta_dot_b.
    Dependent(usize),
}

/// The joints of a vehicle and the split into theta_dot_a and theta_dot_b (docs/model.md §3).
///
/// This is the one place that maps canonical joint order to theta_dot_a and to the
/// rows of G, and so to E, the 2n x 3 map from theta_dot_a to all joint rates
/// (docs/model.md §5): row c of E is a unit row for an independent joint and row r of G
/// for a dependent one.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    unit_names: Vec<String>,
    independent: Option<[Joint; 3]>,
    sources: Vec<RateSource>,
}

impl Layout {
    /// A layout from unit names and the independent set (three distinct joints of the
    /// units), or `None` for a vehicle with platform coordinates only.
    pub fn new(unit_names: Vec<String>, independent: Option<[Joint; 3]>) -> Self {
        let Some(set) = independent else {
            return Layout {
                unit_names,
                independent,
                sources: Vec::new(),
            };
        };
        let joints = 2 * unit_names.len();
        let mut dependent = 0;
        let sources = (0..joints)
            .map(|c| {
                let j = Joint::from_canonical(c);
                match set.iter().position(|x| *x == j) {
                    Some(k) => RateSource::Independent(k),
                    None => {
                        dependent += 1;
                        RateSource::Dependent(dependent - 1)
                    }
                }
            })
            .collect();
        Layout {
            unit_names,
            independent,
            sources,
        }
    }

    /// Number of wheel units n.
    pub fn n(&self) -> usize {
        self.unit_names.len()
    }

    /// Number of joints 2n.
    pub fn joints(&self) -> usize {
        2 * self.n()
    }

    /// The wheel units' names, in unit order.
    pub fn unit_names(&self) -> &[String] {
        &self.unit_names
    }

    /// theta_dot_a: the three independent joints, in the vehicle file's order (docs/model.md §3);
    /// `None` for a vehicle with platform coordinates only.
    pub fn independent(&self) -> Option<&[Joint; 3]> {
        self.independent.as_ref()
    }

    /// The dependent joints of theta_dot_b in canonical order (2n-3 of them; `w` follows).
    pub fn dependent(&self) -> impl Iterator<Item = Joint> + '_ {
        self.sources
            .iter()
            .enumerate()
            .filter(|(_, s)| matches!(s, RateSource::Dependent(_)))
            .map(|(c, _)| Joint::from_canonical(c))
    }

    /// Where each joint's rate comes from, canonical order (eq. 9, 11).
    #[inline]
    pub fn sources(&self) -> &[RateSource] {
        &self.sources
    }

    /// Where one joint's rate comes from (eq. 9, 11).
    #[inline]
    pub fn source(&self, joint: Joint) -> RateSource {
        self.sources[joint.canonical()]
    }

    /// Row c of E (docs/model.md §5), from G (11): the coefficients of joint c's rate in theta_dot_a.
    #[inline]
    pub fn e_row(&self, g: &DMatrix<f64>, c: usize) -> [f64; 3] {
        match self.sources[c] {
            RateSource::Independent(k) => {
                let mut row = [0.0; 3];
                row[k] = 1.0;
                row
            }
            RateSource::Dependent(r) => [g[(r, 0)], g[(r, 1)], g[(r, 2)]],
        }
    }

    /// All joint rates E theta_dot_a (section 5), canonical order, written into `out` (2n).
    #[inline]
    pub fn joint_rates(&self, g: &DMatrix<f64>, rates: &[f64; 3], out: &mut [f64]) {
        // G's three columns as slices (column-major storage): one bounds check per entry.
        let (c0, rest) = g.as_slice().split_at(g.nrows());
        let (c1, c2) = rest.split_at(g.nrows());
        for (o, s) in out.iter_mut().zip(&self.sources) {
            *o = match *s {
                RateSource::Independent(k) => rates[k],
                RateSource::Dependent(r) => c0[r] * rates[0] + c1[r] * rates[1] + c2[r] * rates[2],
            };
        }
    }

    /// E^T y for y in canonical joint order (section 5; also B y of (37)).
    #[inline]
    pub fn e_transpose(&self, g: &DMatrix<f64>, y: &[f64]) -> Vector3<f64> {
        self.e_transpose_of(g, |c| y[c])
    }

    #[inline]
    fn e_transpose_of(&self, g: &DMatrix<f64>, y: impl Fn(usize) -> f64) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        for (c, s) in self.sources.iter().enumerate() {
            let v = y(c);
            match *s {
                RateSource::Independent(k) => out[k] += v,
                RateSource::Dependent(r) => {
                    for k in 0..3 {
                        out[k] += g[(r, k)] * v;
                    }
                }
            }
        }
        out
    }

    /// E as a matrix, 2n x 3 (docs/model.md §5), from G (11).
    pub fn e_matrix(&self, g: &DMatrix<f64>) -> DMatrix<f64> {
        let mut e = DMatrix::zeros(self.joints(), 3);
        for c in 0..self.joints() {
            for (k, x) in self.e_row(g, c).into_iter().enumerate() {
                e[(c, k)] = x;
            }
        }
        e
    }

    /// The dissipation delta = -E^T D E theta_dot_a (docs/model.md §5), `joint_rates` = E theta_dot_a,
    /// `damping` the diagonal of D in canonical order.
    #[inline]
    pub fn dissipation(
        &self,
        g: &DMatrix<f64>,
        damping: &[f64],
        joint_rates: &[f64],
    ) -> Vector3<f64> {
        -self.e_transpose_of(g, |c| damping[c] * joint_rates[c])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Layout {
        let names = ["rl", "rr", "fl", "fr"].map(String::from).to_vec();
        Layout::new(
            names,
            Some([Joint::drive(0), Joint::drive(1), Joint::steer(2)]),
        )
    }

    #[test]
    fn sources_follow_the_canonical_order() {
        let l = paper();
        use RateSource::*;
        assert_eq!(
            l.sources(),
            &[
                Independent(0),
                Dependent(0),
                Independent(1),
                Dependent(1),
                Dependent(2),
                Independent(2),
                Dependent(3),
                Dependent(4)
            ]
        );
        let dep: Vec<String> = l.dependent().map(|j| j.to_string()).collect();
        assert_eq!(dep, ["psi_1", "psi_2", "theta_3", "theta_4", "psi_4"]);
    }

    #[test]
    fn e_and_its_transpose_agree() {
        let l = paper();
        let g = DMatrix::from_fn(6, 3, |r, c| (r * 3 + c) as f64 * 0.37 - 1.0);
        let e = l.e_matrix(&g);
        let rates = [0.3, -1.2, 2.0];
        let mut q = [0.0; 8];
        l.joint_rates(&g, &rates, &mut q);
        let direct = &e * Vector3::from(rates);
        for c in 0..8 {
            assert!((q[c] - direct[c]).abs() < 1e-15);
        }
        let y = [1.0, -2.0, 0.5, 3.0, -1.0, 0.25, 2.0, -0.75];
        let et = l.e_transpose(&g, &y);
        let direct = e.transpose() * nalgebra::DVector::from_column_slice(&y);
        for k in 0..3 {
            assert!((et[k] - direct[k]).abs() < 1e-14);
        }
        let damping = [0.1, 0.2, 0.0, 0.4, 0.5, 0.6, 0.7, 0.8];
        let delta = l.dissipation(&g, &damping, &q);
        let dq: Vec<f64> = q.iter().zip(&damping).map(|(v, d)| -d * v).collect();
        let direct = e.transpose() * nalgebra::DVector::from_vec(dq);
        for k in 0..3 {
            assert!((delta[k] - direct[k]).abs() < 1e-14);
        }
    }
}
