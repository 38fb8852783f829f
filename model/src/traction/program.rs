//! The traction split's cone program (docs/model.md §12): a sample's data, how a solve ends,
//! the per-wheel workspace and the layout of the dense one.

// Rows, motors and cone components index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use super::real::{Order, SplitReal};
use super::warm::Warm;

/// One wheel unit's data in a sample's program: its two motors (drive, then steer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheel<T> {
    /// The columns of B (rows of Q, docs/model.md §10) of the drive and the steer motor.
    pub columns: [[T; 3]; 2],
    /// The start: the minimum-norm split's two torques, N m (`B x_mn = tau`).
    pub start: [T; 2],
    /// The motors' torque limits, N m (infinite where a motor has none).
    pub limits: [T; 2],
    /// sigma: `1 / (r_i mu_i N_i)` and `1 / (d_i mu_i N_i)`, 1 / (N m).
    pub scale: [T; 2],
    /// The torques at which the force components vanish, N m (docs/model.md §12).
    pub offset: [T; 2],
    /// Whether the wheel is on the ground (`N_i > 0`); a wheel off it has no cone.
    pub on_ground: bool,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SplitStatus<T> {
    /// The optimum within the motor limits.
    Optimal,
    /// No split meets the motor limits; the one returned exceeds them by at most `excess`
    /// and has the least utilisation among those that do.
    Infeasible {
        /// The least excess t over every limit, N m.
        excess: T,
    },
    /// [`SplitReal::MAX_ITERATIONS`] were not enough; x is the best iterate.
    IterationLimit,
}

/// Why a program could not be solved at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SplitError {
    /// The workspaces' lengths do not match the number of wheels (see [`dense_len`]).
    Shape,
    /// A value is NaN or infinite (limits may be infinite), or a limit is negative.
    NonFinite,
    /// No wheel is on the ground: the utilisation has no minimum.
    NoContact,
    /// B lacks full rank, or a Newton system is singular (a force bounded by nothing).
    Singular,
}

impl core::fmt::Display for SplitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            SplitError::Shape => "the split's workspaces do not fit the number of wheels",
            SplitError::NonFinite => "the cone program's data are not finite",
            SplitError::NoContact => "no wheel is on the ground",
            SplitError::Singular => "the cone program's Newton system is singular",
        })
    }
}

/// The result of one solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitSolution<T> {
    /// How the solve ended.
    pub status: SplitStatus<T>,
    /// The largest utilisation at the returned x, over the wheels on the ground.
    pub util: T,
    /// Interior-point iterations over both programs.
    pub iterations: usize,
    /// The last program's duality gap `s^T z` at the returned iterate (the complementarity
    /// of the tight constraints' multipliers where `warm`).
    pub gap: T,
    /// Whether the previous sample's tight constraints gave this optimum (Newton's method on
    /// their optimality conditions, see [`solve_split_warm`](super::solve_split_warm)) rather than the interior-point
    /// method.
    pub warm: bool,
}

/// Rows of a wheel's constraints: 0..3 its cone `(s, u_drive, u_steer)`, then the upper and
/// lower limit of the drive (3, 4) and of the steer motor (5, 6).
pub(super) const ROWS: usize = 7;

/// The length of the dense workspace of [`solve_split`](super::solve_split) for n wheels: the null-space basis
/// (2n x k), the Newton matrix and its factor ((k + 1)^2 each), four vectors of k + 1, the
/// QR's reflectors (3 x 2n) and the warm start's augmented system (p x (p + 1), p = k + 1 + 3n
/// at most), with k = 2n - 3.
pub const fn dense_len(n: usize) -> usize {
    let m = 2 * n;
    let k = m.saturating_sub(3);
    let v = k + 1;
    let p = v + 3 * n;
    m * k + 2 * v * v + 4 * v + m * 3 + p * (p + 1)
}

/// One wheel's iterate and the pieces of its Newton system: the per-wheel workspace of
/// [`solve_split`](super::solve_split).
#[derive(Debug, Clone, Copy)]
pub struct WheelWork<T> {
    pub(super) x: [T; 2],
    pub(super) s: [T; ROWS],
    pub(super) z: [T; ROWS],
    pub(super) active: [bool; ROWS],
    /// The cone's Nesterov-Todd scaling: w-bar and eta, and W^-2 (00, 01, 02, 11, 12, 22).
    pub(super) w: [T; 3],
    pub(super) eta: T,
    pub(super) m: [T; 6],
    /// sqrt(s / z) of each limit row.
    pub(super) lp_w: [T; ROWS],
    /// z / s of each limit row (its W^-2) and 1 / sqrt(s / z).
    pub(super) lp_weight: [T; ROWS],
    pub(super) lp_inv: [T; ROWS],
    pub(super) lambda: [T; ROWS],
    /// The block D (00, 01, 11) of `G^T W^-2 G` in x and its border u to v.
    pub(super) d: [T; 3],
    pub(super) u: [T; 2],
    /// The dual residual's x part, and a Newton right-hand side's x part.
    pub(super) rx: [T; 2],
    pub(super) r1: [T; 2],
    pub(super) dx: [T; 2],
    /// x at the best iterate so far.
    pub(super) best: [T; 2],
    pub(super) rz: [T; ROWS],
    /// The Newton right-hand side's per-row part g.
    pub(super) g: [T; ROWS],
    pub(super) ds: [T; ROWS],
    pub(super) dz: [T; ROWS],
    pub(super) dsa: [T; ROWS],
    pub(super) dza: [T; ROWS],
    /// The wheel's tight constraints at the last optimum and their multipliers.
    pub(super) warm: Warm<T>,
}

impl<T: SplitReal> Default for WheelWork<T> {
    fn default() -> Self {
        let z = T::ZERO;
        WheelWork {
            x: [z; 2],
            s: [z; ROWS],
            z: [z; ROWS],
            active: [false; ROWS],
            w: [z; 3],
            eta: z,
            m: [z; 6],
            lp_w: [z; ROWS],
            lp_weight: [z; ROWS],
            lp_inv: [z; ROWS],
            lambda: [z; ROWS],
            d: [z; 3],
            u: [z; 2],
            rx: [z; 2],
            r1: [z; 2],
            dx: [z; 2],
            best: [z; 2],
            rz: [z; ROWS],
            g: [z; ROWS],
            ds: [z; ROWS],
            dz: [z; ROWS],
            dsa: [z; ROWS],
            dza: [z; ROWS],
            warm: Warm::default(),
        }
    }
}

impl<T: SplitReal> WheelWork<T> {
    /// The wheel's two torques (drive, steer) at the end of a solve, N m.
    pub fn torques(&self) -> [T; 2] {
        self.x
    }
}

/// Where the dense workspace's parts start: N (m x k, row-major by motor), H and its
/// Cholesky factor ((k + 1)^2, row-major), four vectors of k + 1, the QR's reflectors (3 x m).
#[derive(Clone, Copy)]
pub(super) struct Dense {
    pub(super) m: usize,
    pub(super) k: usize,
}

impl Dense {
    pub(super) fn v(self) -> usize {
        self.k + 1
    }
    pub(super) fn h(self) -> usize {
        self.m * self.k
    }
    pub(super) fn l(self) -> usize {
        self.h() + self.v() * self.v()
    }
    pub(super) fn vector(self, which: usize) -> usize {
        self.l() + self.v() * self.v() + which * self.v()
    }
    pub(super) fn reflectors(self) -> usize {
        self.vector(4)
    }
    /// The warm start's augmented system, after the reflectors.
    pub(super) fn kkt(self) -> usize {
        self.reflectors() + 3 * self.m
    }
}

/// The right-hand side, the solution, the refinement's residual and a scratch vector.
pub(super) const RHS: usize = 0;

pub(super) const SOL: usize = 1;

pub(super) const RES: usize = 2;

/// wheel i's cone point `(v, sigma (x - o))`.
pub(super) fn cone_point<T: SplitReal>(w: &Wheel<T>, x: &[T; 2], v: T) -> [T; 3] {
    [
        v,
        w.scale[0] * (x[0] - w.offset[0]),
        w.scale[1] * (x[1] - w.offset[1]),
    ]
}

/// The largest utilisation `max |sigma (x - o)|` over the wheels on the ground.
pub(super) fn peak<T: SplitReal>(wheels: &[Wheel<T>], work: &[WheelWork<T>]) -> T {
    wheels
        .iter()
        .zip(work)
        .filter(|(w, _)| w.on_ground)
        .map(|(w, wk)| {
            let p = cone_point(w, &wk.x, T::ZERO);
            (p[1] * p[1] + p[2] * p[2]).root()
        })
        .fold(T::ZERO, |a, b| a.max_of(b))
}
