//! Inverse kinematics (15-18): joint rates from the platform twist, and the ODE in
//! pose and joint angles that integrates them.

use nalgebra::{DMatrix, Matrix3, Vector3};
use wmr_model::{DynamicsTerms, Joint, Layout, Model};

use super::integrate::System;
use super::manoeuvre::Manoeuvre;
use super::SimError;

/// Where a joint's rate comes from: theta_dot_a[k] or row r of G (11).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The k-th independent rate.
    Independent(usize),
    /// Row r of G.
    Dependent(usize),
}

/// E, the 2n x 3 map from theta_dot_a to all joint rates in canonical order (section 5), from G (11).
#[derive(Debug, Clone, PartialEq)]
pub struct RateMap {
    units: usize,
    sources: Vec<Source>,
}

impl RateMap {
    /// The map of a layout: independent joints by position, dependent joints by row of G (11).
    pub fn new(layout: &Layout) -> Self {
        let dependent: Vec<Joint> = layout.dependent().collect();
        let sources = (0..layout.joints())
            .map(|c| {
                let j = Joint::from_canonical(c);
                match layout.independent.iter().position(|x| *x == j) {
                    Some(k) => Source::Independent(k),
                    None => Source::Dependent(
                        dependent
                            .iter()
                            .position(|x| *x == j)
                            .expect("a joint is independent or dependent"),
                    ),
                }
            })
            .collect();
        RateMap {
            units: layout.units(),
            sources,
        }
    }

    /// Number of wheel units n.
    pub fn units(&self) -> usize {
        self.units
    }

    /// The source of each joint, canonical order.
    pub fn sources(&self) -> &[Source] {
        &self.sources
    }

    /// Index of canonical joint c in an angle vector `[theta_1..theta_n, psi_1..psi_n]`.
    pub fn angle_index(&self, c: usize) -> usize {
        let j = Joint::from_canonical(c);
        match j.kind {
            wmr_model::JointKind::Drive => j.unit,
            wmr_model::JointKind::Steer => self.units + j.unit,
        }
    }

    /// All joint rates E theta_dot_a (section 5), canonical order, written into `out` (2n).
    pub fn joint_rates(&self, g: &DMatrix<f64>, rates: &[f64; 3], out: &mut [f64]) {
        for (o, s) in out.iter_mut().zip(&self.sources) {
            *o = match *s {
                Source::Independent(k) => rates[k],
                Source::Dependent(r) => {
                    g[(r, 0)] * rates[0] + g[(r, 1)] * rates[1] + g[(r, 2)] * rates[2]
                }
            };
        }
    }

    /// E^T y for y in canonical joint order (section 5; also B y of (37)).
    pub fn transpose_apply(&self, g: &DMatrix<f64>, y: &[f64]) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        for (v, s) in y.iter().zip(&self.sources) {
            match *s {
                Source::Independent(k) => out[k] += v,
                Source::Dependent(r) => {
                    for k in 0..3 {
                        out[k] += g[(r, k)] * v;
                    }
                }
            }
        }
        out
    }

    /// E as a matrix, 2n x 3 (section 5).
    pub fn matrix(&self, g: &DMatrix<f64>) -> DMatrix<f64> {
        let mut e = DMatrix::zeros(self.sources.len(), 3);
        for (c, s) in self.sources.iter().enumerate() {
            match *s {
                Source::Independent(k) => e[(c, k)] = 1.0,
                Source::Dependent(r) => {
                    for k in 0..3 {
                        e[(c, k)] = g[(r, k)];
                    }
                }
            }
        }
        e
    }

    /// The dissipation delta = -E^T D E theta_dot_a (section 5), with `joint_rates` = E theta_dot_a.
    pub fn dissipation(
        &self,
        g: &DMatrix<f64>,
        damping: &[f64],
        joint_rates: &[f64],
    ) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        for ((v, d), s) in joint_rates.iter().zip(damping).zip(&self.sources) {
            let f = -d * v;
            match *s {
                Source::Independent(k) => out[k] += f,
                Source::Dependent(r) => {
                    for k in 0..3 {
                        out[k] += g[(r, k)] * f;
                    }
                }
            }
        }
        out
    }
}

/// Solves `Tp x = b` (15, 16), or names Tp as singular.
pub fn solve_tp(tp: &Matrix3<f64>, b: &Vector3<f64>) -> Result<Vector3<f64>, SimError> {
    let scale = tp.row(0).norm() * tp.row(1).norm() * tp.row(2).norm();
    let det = tp.determinant();
    if !det.is_finite() || det.abs() <= wmr_model::SINGULAR_RATIO * scale {
        return Err(SimError::Singular {
            what: "Tp (13)",
            ratio: if scale > 0.0 { det.abs() / scale } else { 0.0 },
        });
    }
    tp.lu().solve(b).ok_or(SimError::Singular {
        what: "Tp (13)",
        ratio: 0.0,
    })
}

/// The pose rates (17, 18): `[X_dot, Y_dot, beta_dot]` from t_a = [w, v_Cx, v_Cy] and beta.
pub fn pose_rates(twist: &[f64; 3], beta: f64) -> [f64; 3] {
    let (s, c) = beta.sin_cos();
    [
        twist[1] * c - twist[2] * s,
        twist[1] * s + twist[2] * c,
        twist[0],
    ]
}

/// The inverse-kinematics ODE (15, 17, 18) in `[X, Y, beta, theta_1..theta_n, psi_1..psi_n]`:
/// theta_dot_a = Tp^-1 t_a, the other joint rates from G, the pose from the twist.
pub struct InverseKinematics<'a> {
    model: &'a dyn Model,
    manoeuvre: &'a Manoeuvre,
    map: RateMap,
    terms: DynamicsTerms,
    joint_rates: Vec<f64>,
}

impl<'a> InverseKinematics<'a> {
    /// The ODE of a manoeuvre on a model.
    pub fn new(model: &'a dyn Model, manoeuvre: &'a Manoeuvre) -> Self {
        let layout = model.layout();
        InverseKinematics {
            model,
            manoeuvre,
            map: RateMap::new(layout),
            terms: DynamicsTerms::new(layout.units()),
            joint_rates: vec![0.0; layout.joints()],
        }
    }

    /// theta_dot_a = Tp(psi)^-1 t_a (15); leaves G in the buffers.
    pub fn independent_rates(
        &mut self,
        twist: &[f64; 3],
        psi: &[f64],
    ) -> Result<[f64; 3], SimError> {
        self.model.dynamics(psi, &[0.0; 3], &mut self.terms)?;
        let r = solve_tp(&self.terms.tp, &Vector3::from(*twist))?;
        Ok([r[0], r[1], r[2]])
    }
}

impl System for InverseKinematics<'_> {
    type Error = SimError;

    fn dim(&self) -> usize {
        3 + 2 * self.map.units()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), SimError> {
        let n = self.map.units();
        let twist = self.manoeuvre.twist(t);
        let rates = self.independent_rates(&twist, &y[3 + n..3 + 2 * n])?;
        self.map
            .joint_rates(&self.terms.g, &rates, &mut self.joint_rates);
        dy[..3].copy_from_slice(&pose_rates(&twist, y[2]));
        for c in 0..2 * n {
            dy[3 + self.map.angle_index(c)] = self.joint_rates[c];
        }
        Ok(())
    }
}
