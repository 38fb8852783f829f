//! The mass matrix M (20) and the angular-velocity matrix W (22) of the stacked bodies.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6};
use wmr_derive::Vehicle;

use super::twists::bodies;

/// `R_z(angle) I R_z(angle)^T`: an inertia given in axes rotated by `angle` about k, in N axes (docs/model.md §5).
pub fn rotated(angle: f64, inertia: &Matrix3<f64>) -> Matrix3<f64> {
    let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), angle);
    r.matrix() * inertia * r.matrix().transpose()
}

/// Mass and rotational inertia about the mass centre (N axes at heading beta) of every body, in body order (docs/model.md §5).
pub fn body_inertias(vehicle: &Vehicle, beta: f64, psi: &[f64]) -> Vec<(f64, Matrix3<f64>)> {
    let mut out = Vec::with_capacity(bodies(vehicle));
    let p = &vehicle.platform;
    out.push((p.mass, rotated(beta, &Matrix3::from(p.inertia).transpose())));
    for (unit, &psi) in vehicle.units.iter().zip(psi) {
        let link = Matrix3::from(unit.link.inertia).transpose();
        out.push((unit.link.mass, rotated(beta + psi, &link)));
        let w = &unit.wheel;
        let wheel = Matrix3::from_diagonal(&nalgebra::Vector3::new(
            w.diametral_inertia,
            w.axial_inertia,
            w.diametral_inertia,
        ));
        out.push((w.mass, rotated(beta + psi, &wheel)));
    }
    out
}

/// A 6p x 6p block-diagonal matrix (M of (20), W of (22)) kept as its 6 x 6 blocks: a
/// vehicle of n units has 2n + 1 bodies, and the dense matrix would be (12n + 6)^2.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockDiagonal {
    /// The diagonal blocks, in body order.
    pub blocks: Vec<Matrix6<f64>>,
}

impl BlockDiagonal {
    /// `B X` block by block, for X with 6p rows.
    pub fn mul(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(x.nrows(), x.ncols());
        for (k, block) in self.blocks.iter().enumerate() {
            out.rows_mut(6 * k, 6)
                .copy_from(&(block * x.rows(6 * k, 6)));
        }
        out
    }

    /// The dense 6p x 6p matrix.
    pub fn to_dense(&self) -> DMatrix<f64> {
        let p = self.blocks.len();
        let mut m = DMatrix::zeros(6 * p, 6 * p);
        for (b, block) in self.blocks.iter().enumerate() {
            m.view_mut((6 * b, 6 * b), (6, 6)).copy_from(block);
        }
        m
    }
}

/// M (20) as blocks: `M_b = diag(I_b^N, m_b 1_3)`, N components at heading beta.
pub fn mass_blocks(vehicle: &Vehicle, beta: f64, psi: &[f64]) -> BlockDiagonal {
    let blocks = body_inertias(vehicle, beta, psi)
        .iter()
        .map(|(mass, inertia)| {
            let mut b = Matrix6::zeros();
            b.fixed_view_mut::<3, 3>(0, 0).copy_from(inertia);
            for x in 3..6 {
                b[(x, x)] = *mass;
            }
            b
        })
        .collect();
    BlockDiagonal { blocks }
}

/// W (22) as blocks: `W_b = diag([omega_b]x, 0_3)`, from the stacked twist t.
pub fn angular_velocity_blocks(t: &DVector<f64>) -> BlockDiagonal {
    let blocks = (0..t.len() / 6)
        .map(|b| {
            let omega = t.fixed_rows::<3>(6 * b).into_owned();
            let mut w = Matrix6::zeros();
            w.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&omega.cross_matrix());
            w
        })
        .collect();
    BlockDiagonal { blocks }
}

/// M (20): `blockdiag(M_b)`, `M_b = diag(I_b^N, m_b 1_3)`, 6p x 6p, N components at heading beta.
pub fn mass_matrix(vehicle: &Vehicle, beta: f64, psi: &[f64]) -> DMatrix<f64> {
    mass_blocks(vehicle, beta, psi).to_dense()
}

/// W (22): `blockdiag(W_b)`, `W_b = diag([omega_b]x, 0_3)`, from the stacked twist t.
pub fn angular_velocity_matrix(t: &DVector<f64>) -> DMatrix<f64> {
    angular_velocity_blocks(t).to_dense()
}

/// Gamma (docs/model.md §19), 3 x 2, of a twist map `t = T x` (6p x 3, N components at
/// beta = 0): `sum_b m_b V_b^T`, V_b the rows of body b's mass-centre velocity in the plane.
/// Over T_P it is Gamma_P, over T it is Gamma = Tp^T Gamma_P.
pub fn gravity_map(vehicle: &Vehicle, t: &DMatrix<f64>) -> nalgebra::Matrix3x2<f64> {
    let masses = body_inertias(vehicle, 0.0, &vec![0.0; vehicle.n()]);
    nalgebra::Matrix3x2::from_fn(|k, c| {
        masses
            .iter()
            .enumerate()
            .map(|(b, (m, _))| m * t[(6 * b + 3 + c, k)])
            .sum()
    })
}
