//! The generalized force of the in-plane weight on a slope (docs/model.md §19) and its
//! derivative with respect to the steering angles, by dual numbers from the bodies' mass
//! centres: `Gamma_P = sum_b m_b V_b^T`, V_b the map from t_a to body b's mass-centre velocity
//! `v_C + w k x p_b + (dp_b/dpsi_i) psi_dot_i` (psi_dot_i from E_P), and Gamma = Tp^T Gamma_P
//! from P_a^T Gamma = Gamma_P.

use nalgebra::{DMatrix, Vector3};
use num_dual::{Dual64, DualNum};
use wmr_derive::Vehicle;
use wmr_model::ModelError;

use super::platform::expansion;
use super::rates::Split;

/// Gamma_P (3 x 2, row k = the momentum of unit twist e_k per unit mass velocity) at psi.
fn platform_gravity<D: DualNum<f64> + Copy>(
    vehicle: &Vehicle,
    split: &Split,
    psi: &[D],
) -> DMatrix<D> {
    let e = expansion(vehicle, split, psi);
    let mut gamma = DMatrix::from_element(3, 2, D::zero());
    for k in 0..3 {
        let (w, vx, vy) = match k {
            0 => (1.0, 0.0, 0.0),
            1 => (0.0, 1.0, 0.0),
            _ => (0.0, 0.0, 1.0),
        };
        // A point p fixed in B moves with v_C + w k x p at beta = 0.
        let rigid = |p: [D; 2]| [p[1] * (-w) + vx, p[0] * w + vy];
        let c0 = vehicle.platform.mass_centre;
        let mut momentum =
            rigid([D::from(c0[0]), D::from(c0[1])]).map(|x| x * vehicle.platform.mass);
        for (i, (u, &p)) in vehicle.units.iter().zip(psi).enumerate() {
            let (s, c) = (p.sin(), p.cos());
            let psi_dot = e[(split.steer(i), k)];
            let [su, se] = u.link.mass_centre;
            let a = u.axis;
            // Link: a + s_u u + s_e e, its rate along psi s_u e - s_e u (u = (c, s), e = (-s, c)).
            let link = [c * su - s * se + a[0], s * su + c * se + a[1]];
            let d_link = [s * (-su) - c * se, c * su - s * se];
            // Wheel: a - d u, its rate along psi -d e.
            let wheel = [c * (-u.trail) + a[0], s * (-u.trail) + a[1]];
            let d_wheel = [s * u.trail, c * (-u.trail)];
            for (mass, at, along) in [(u.link.mass, link, d_link), (u.wheel.mass, wheel, d_wheel)] {
                let v = rigid(at);
                for x in 0..2 {
                    momentum[x] += (v[x] + along[x] * psi_dot) * mass;
                }
            }
        }
        gamma[(k, 0)] = momentum[0];
        gamma[(k, 1)] = momentum[1];
    }
    gamma
}

/// Gamma (joint coordinates) from Gamma_P: P_a^T Gamma = Gamma_P, P_a the rows of E_P of the
/// independent joints; `None` where P_a is singular.
fn joint_gravity<D: DualNum<f64> + Copy>(
    vehicle: &Vehicle,
    split: &Split,
    psi: &[D],
    rows: [usize; 3],
) -> Option<DMatrix<D>> {
    let e = expansion(vehicle, split, psi);
    let pa_t = DMatrix::from_fn(3, 3, |i, r| e[(rows[r], i)]);
    super::jacobian::solve(&pa_t, &platform_gravity(vehicle, split, psi))
}

/// gamma = Gamma g_B and d gamma / d psi (3 x n) at fixed g_B, in joint coordinates when
/// `independent` gives the canonical rows of the independent joints, else in platform ones.
pub fn gravity_jacobian(
    vehicle: &Vehicle,
    split: &Split,
    psi: &[f64],
    g_body: &[f64; 2],
    independent: Option<[usize; 3]>,
) -> Result<(Vector3<f64>, DMatrix<f64>), ModelError> {
    let n = psi.len();
    let at = |gamma: &DMatrix<Dual64>| {
        Vector3::from_fn(|k, _| gamma[(k, 0)] * g_body[0] + gamma[(k, 1)] * g_body[1])
    };
    let mut d_psi = DMatrix::zeros(3, n);
    let mut value = Vector3::zeros();
    for j in 0..n {
        let dual: Vec<Dual64> = psi
            .iter()
            .enumerate()
            .map(|(i, &p)| Dual64::new(p, if i == j { 1.0 } else { 0.0 }))
            .collect();
        let gamma = match independent {
            Some(rows) => {
                joint_gravity(vehicle, split, &dual, rows).ok_or(ModelError::IllConditioned {
                    cond: f64::INFINITY,
                    limit: super::COND_LIMIT,
                })?
            }
            None => platform_gravity(vehicle, split, &dual),
        };
        let g = at(&gamma);
        value = g.map(|x| x.re);
        for k in 0..3 {
            d_psi[(k, j)] = g[k].eps;
        }
    }
    Ok((value, d_psi))
}
