//! The gravity maps of docs/model.md §19: on a slope the in-plane weight `m_b g_B` of every
//! body does work, and its generalized force is `gamma = Gamma g_B` (the paper's gamma in 28).

use crate::expr::{Graph, Id, Mat};
use crate::vehicle::Vehicle;

/// The bodies' masses in twist order: the platform, then per unit its link and its wheel.
fn body_masses(v: &Vehicle) -> Vec<f64> {
    let mut m = vec![v.platform.mass];
    for u in &v.units {
        m.extend([u.link.mass, u.wheel.mass]);
    }
    m
}

/// Gamma (3 x 2) of a twist map `t = T x` (docs/model.md §19): `sum_b m_b V_b^T`, V_b the two
/// rows of body b's twist that hold its mass centre's in-plane velocity (rows 6b+3, 6b+4).
/// Over T_P it is Gamma_P; over T = T_P Tp it is Gamma = Tp^T Gamma_P.
pub(super) fn gravity_map(g: &mut Graph, v: &Vehicle, t: &Mat) -> Mat {
    let masses = body_masses(v);
    let rows: Vec<Vec<Id>> = (0..t.cols())
        .map(|k| {
            (0..2)
                .map(|c| {
                    let terms: Vec<Id> = masses
                        .iter()
                        .enumerate()
                        .map(|(b, &m)| {
                            let m = g.constant(m);
                            g.mul(m, t.get(6 * b + 3 + c, k))
                        })
                        .collect();
                    g.sum(&terms)
                })
                .collect()
        })
        .collect();
    Mat::from_rows(&rows)
}

/// dGamma/dpsi (docs/model.md §13, §19), 6 x n: column j holds the entries of dGamma/dpsi_j
/// row by row, (0, 0), (0, 1), (1, 0), ..., (2, 1), for a Gamma over psi alone.
pub fn gravity_d_psi(g: &mut Graph, psi: &[Id], gravity: &Mat) -> Mat {
    let entries: Vec<Id> = (0..3)
        .flat_map(|k| (0..2).map(move |c| (k, c)))
        .map(|(k, c)| gravity.get(k, c))
        .collect();
    let flat = Mat::column(&entries);
    let cols: Vec<Vec<Id>> = psi
        .iter()
        .map(|&p| {
            super::jacobian::partial_of(g, p, &flat, &[])
                .entries()
                .to_vec()
        })
        .collect();
    Mat::from_rows(&cols).transpose()
}
