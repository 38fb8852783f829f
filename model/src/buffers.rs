//! Buffers a model writes into: sized once for a vehicle, reused without allocation.

use nalgebra::{DMatrix, Matrix3, Vector3};

/// Every matrix of the model at one state (eq. 10-31), as `wmr eval` reports them.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// J_a (10), (2n-2) x 3.
    pub j_a: DMatrix<f64>,
    /// J_b (10), (2n-2) x (2n-2).
    pub j_b: DMatrix<f64>,
    /// G = J_b^-1 J_a (11), (2n-2) x 3.
    pub g: DMatrix<f64>,
    /// H (12), 2 x 3: v_C = H theta_dot_a.
    pub h: DMatrix<f64>,
    /// Tp (13): t_a = [w, v_Cx, v_Cy] = Tp theta_dot_a.
    pub tp: Matrix3<f64>,
    /// Tp_dot (14).
    pub tp_dot: Matrix3<f64>,
    /// T (30), 6p x 3: the twist map.
    pub t: DMatrix<f64>,
    /// T_dot (31), 6p x 3.
    pub t_dot: DMatrix<f64>,
    /// I = T^T M T (28).
    pub inertia: Matrix3<f64>,
    /// C = -T^T (M T_dot + W M T) (28).
    pub c: Matrix3<f64>,
    /// C theta_dot_a.
    pub c_rates: Vector3<f64>,
}

impl Evaluation {
    /// Zeroed buffers for a vehicle of n wheel units.
    pub fn new(units: usize) -> Self {
        let m = 2 * units - 2;
        let p = 2 * units + 1;
        Evaluation {
            j_a: DMatrix::zeros(m, 3),
            j_b: DMatrix::zeros(m, m),
            g: DMatrix::zeros(m, 3),
            h: DMatrix::zeros(2, 3),
            tp: Matrix3::zeros(),
            tp_dot: Matrix3::zeros(),
            t: DMatrix::zeros(6 * p, 3),
            t_dot: DMatrix::zeros(6 * p, 3),
            inertia: Matrix3::zeros(),
            c: Matrix3::zeros(),
            c_rates: Vector3::zeros(),
        }
    }

    /// The number of wheel units these buffers are sized for.
    pub fn n(&self) -> usize {
        self.j_a.nrows() / 2 + 1
    }

    /// True when every buffer has the shape a vehicle of n units needs.
    pub fn fits(&self, units: usize) -> bool {
        let m = 2 * units - 2;
        let p = 2 * units + 1;
        self.j_a.shape() == (m, 3)
            && self.j_b.shape() == (m, m)
            && self.g.shape() == (m, 3)
            && self.h.shape() == (2, 3)
            && self.t.shape() == (6 * p, 3)
            && self.t_dot.shape() == (6 * p, 3)
    }
}

/// What one forward-dynamics step needs (eq. 11, 13, 28).
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsTerms {
    /// G (11), (2n-2) x 3: theta_dot_b = G theta_dot_a; its last row gives w.
    pub g: DMatrix<f64>,
    /// Tp (13): [w, v_Cx, v_Cy] = Tp theta_dot_a.
    pub tp: Matrix3<f64>,
    /// I (28).
    pub inertia: Matrix3<f64>,
    /// C theta_dot_a (28).
    pub c_rates: Vector3<f64>,
}

impl DynamicsTerms {
    /// Zeroed buffers for a vehicle of n wheel units.
    pub fn new(units: usize) -> Self {
        DynamicsTerms {
            g: DMatrix::zeros(2 * units - 2, 3),
            tp: Matrix3::zeros(),
            inertia: Matrix3::zeros(),
            c_rates: Vector3::zeros(),
        }
    }

    /// The number of wheel units these buffers are sized for.
    pub fn n(&self) -> usize {
        self.g.nrows() / 2 + 1
    }

    /// True when the buffers have the shape a vehicle of n units needs.
    pub fn fits(&self, units: usize) -> bool {
        self.g.shape() == (2 * units - 2, 3)
    }
}

/// What inverse dynamics (eq. 16, 32) needs at a path point (eq. 11, 13, 14, 28).
#[derive(Debug, Clone, PartialEq)]
pub struct PathTerms {
    /// G (11), (2n-2) x 3: theta_dot_b = G theta_dot_a; its last row gives w.
    pub g: DMatrix<f64>,
    /// Tp (13): [w, v_Cx, v_Cy] = Tp theta_dot_a.
    pub tp: Matrix3<f64>,
    /// Tp_dot (14): the derivative of Tp along the motion.
    pub tp_dot: Matrix3<f64>,
    /// I (28).
    pub inertia: Matrix3<f64>,
    /// C theta_dot_a (28).
    pub c_rates: Vector3<f64>,
}

impl PathTerms {
    /// Zeroed buffers for a vehicle of n wheel units.
    pub fn new(units: usize) -> Self {
        PathTerms {
            g: DMatrix::zeros(2 * units - 2, 3),
            tp: Matrix3::zeros(),
            tp_dot: Matrix3::zeros(),
            inertia: Matrix3::zeros(),
            c_rates: Vector3::zeros(),
        }
    }

    /// The number of wheel units these buffers are sized for.
    pub fn n(&self) -> usize {
        self.g.nrows() / 2 + 1
    }

    /// True when the buffers have the shape a vehicle of n units needs.
    pub fn fits(&self, units: usize) -> bool {
        self.g.shape() == (2 * units - 2, 3)
    }
}

/// Every platform-coordinate matrix at one state (docs/model.md §10), as `wmr eval
/// --coordinates platform` reports them; the rates are t_a = [w, v_Cx, v_Cy].
#[derive(Debug, Clone, PartialEq)]
pub struct PlatformEvaluation {
    /// Q (2n x 3): all joint rates in canonical order, q_dot = Q t_a.
    pub q: DMatrix<f64>,
    /// T_P (6p x 3): the stacked body twists t = T_P t_a.
    pub t: DMatrix<f64>,
    /// T_P_dot (6p x 3).
    pub t_dot: DMatrix<f64>,
    /// I_P = T_P^T M T_P (28).
    pub inertia: Matrix3<f64>,
    /// C_P = -T_P^T (M T_P_dot + W M T_P) (28).
    pub c: Matrix3<f64>,
    /// C_P t_a.
    pub c_rates: Vector3<f64>,
}

impl PlatformEvaluation {
    /// Zeroed buffers for a vehicle of n wheel units.
    pub fn new(units: usize) -> Self {
        let p = 2 * units + 1;
        PlatformEvaluation {
            q: DMatrix::zeros(2 * units, 3),
            t: DMatrix::zeros(6 * p, 3),
            t_dot: DMatrix::zeros(6 * p, 3),
            inertia: Matrix3::zeros(),
            c: Matrix3::zeros(),
            c_rates: Vector3::zeros(),
        }
    }

    /// The number of wheel units these buffers are sized for.
    pub fn n(&self) -> usize {
        self.q.nrows() / 2
    }

    /// True when every buffer has the shape a vehicle of n units needs.
    pub fn fits(&self, units: usize) -> bool {
        let p = 2 * units + 1;
        self.q.shape() == (2 * units, 3)
            && self.t.shape() == (6 * p, 3)
            && self.t_dot.shape() == (6 * p, 3)
    }
}

/// What one forward-dynamics step in platform coordinates needs (docs/model.md §10).
#[derive(Debug, Clone, PartialEq)]
pub struct PlatformTerms {
    /// Q (2n x 3): all joint rates in canonical order, q_dot = Q t_a.
    pub q: DMatrix<f64>,
    /// I_P (28), symmetric positive definite.
    pub inertia: Matrix3<f64>,
    /// C_P t_a (28).
    pub c_rates: Vector3<f64>,
}

impl PlatformTerms {
    /// Zeroed buffers for a vehicle of n wheel units.
    pub fn new(units: usize) -> Self {
        PlatformTerms {
            q: DMatrix::zeros(2 * units, 3),
            inertia: Matrix3::zeros(),
            c_rates: Vector3::zeros(),
        }
    }

    /// The number of wheel units these buffers are sized for.
    pub fn n(&self) -> usize {
        self.q.nrows() / 2
    }

    /// True when the buffers have the shape a vehicle of n units needs.
    pub fn fits(&self, units: usize) -> bool {
        self.q.shape() == (2 * units, 3)
    }
}

/// What the forward dynamics in joint coordinates needs through the platform terms
/// (docs/model.md §16).
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationTerms {
    /// t_a = Tp theta_dot_a (13).
    pub twist: Vector3<f64>,
    /// q_dot = Q t_a (2n): every joint rate, canonical order.
    pub joint_rates: Vec<f64>,
    /// Q (2n x 3).
    pub q: DMatrix<f64>,
    /// I_P (28), symmetric positive definite.
    pub platform_inertia: Matrix3<f64>,
    /// C_P t_a (28).
    pub c_rates: Vector3<f64>,
    /// P_a: theta_dot_a = P_a t_a (the rows of Q of the independent joints).
    pub pa: Matrix3<f64>,
    /// h = P_a_dot t_a.
    pub turning: Vector3<f64>,
}

impl AccelerationTerms {
    /// Zeroed buffers for a vehicle of n wheel units.
    pub fn new(units: usize) -> Self {
        AccelerationTerms {
            twist: Vector3::zeros(),
            joint_rates: vec![0.0; 2 * units],
            q: DMatrix::zeros(2 * units, 3),
            platform_inertia: Matrix3::zeros(),
            c_rates: Vector3::zeros(),
            pa: Matrix3::zeros(),
            turning: Vector3::zeros(),
        }
    }

    /// The number of wheel units these buffers are sized for.
    pub fn n(&self) -> usize {
        self.q.nrows() / 2
    }

    /// True when the buffers have the shape a vehicle of n units needs.
    pub fn fits(&self, units: usize) -> bool {
        self.q.shape() == (2 * units, 3) && self.joint_rates.len() == 2 * units
    }

    /// theta_ddot_a (33) from these terms, per-joint damping (canonical order; empty for
    /// none) and tau: [`damped_force`], then [`joint_accelerations`](crate::joint_accelerations).
    pub fn accelerations(&self, damping: &[f64], tau: &[f64; 3]) -> Option<Vector3<f64>> {
        self.accelerations_with_force(damping, tau, &self.c_rates)
    }

    /// [`accelerations`](Self::accelerations) on a slope (docs/model.md §19): gamma_P = Gamma_P g_B joins C_P t_a.
    pub fn accelerations_on_slope(
        &self,
        damping: &[f64],
        tau: &[f64; 3],
        gamma: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        self.accelerations_with_force(damping, tau, &(self.c_rates + gamma))
    }

    /// The accelerations with `c` in place of C_P t_a.
    fn accelerations_with_force(
        &self,
        damping: &[f64],
        tau: &[f64; 3],
        c: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        let force = damped_force([c[0], c[1], c[2]], damping, &self.joint_rates, |j, k| {
            self.q[(j, k)]
        });
        crate::joint_accelerations(
            &self.platform_inertia,
            &Vector3::from(force),
            &self.pa,
            &self.turning,
            tau,
        )
    }
}

/// C_P t_a - Q^T D q_dot (docs/model.md §10): the platform force of the joints' viscous
/// damping joined to `c_rates`, one joint of non-zero damping at a time, `q(j, k)` the entries
/// of Q; `damping` may be empty (none).
#[inline(always)]
pub fn damped_force(
    c_rates: [f64; 3],
    damping: &[f64],
    joint_rates: &[f64],
    q: impl Fn(usize, usize) -> f64,
) -> [f64; 3] {
    let mut force = c_rates;
    for (j, (&d, &v)) in damping.iter().zip(joint_rates).enumerate() {
        if d != 0.0 {
            let torque = d * v;
            for (k, f) in force.iter_mut().enumerate() {
                *f -= q(j, k) * torque;
            }
        }
    }
    force
}

/// The forward dynamics and its Jacobians at one state (docs/model.md §13), in joint or
/// platform coordinates: qdd (theta_ddot_a or t_a_dot) and its derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsJacobian {
    /// qdd = I^-1 (C rates + tau + delta) (33).
    pub qdd: Vector3<f64>,
    /// dqdd/dpsi, 3 x n.
    pub dqdd_dpsi: DMatrix<f64>,
    /// dqdd/drates.
    pub dqdd_drates: Matrix3<f64>,
    /// dqdd/dtau = I^-1.
    pub dqdd_dtau: Matrix3<f64>,
}

impl DynamicsJacobian {
    /// Zeroed buffers for a vehicle of n wheel units.
    pub fn new(units: usize) -> Self {
        DynamicsJacobian {
            qdd: Vector3::zeros(),
            dqdd_dpsi: DMatrix::zeros(3, units),
            dqdd_drates: Matrix3::zeros(),
            dqdd_dtau: Matrix3::zeros(),
        }
    }

    /// The number of wheel units these buffers are sized for.
    pub fn n(&self) -> usize {
        self.dqdd_dpsi.ncols()
    }

    /// True when the buffers have the shape a vehicle of n units needs.
    pub fn fits(&self, units: usize) -> bool {
        self.dqdd_dpsi.shape() == (3, units)
    }
}

/// gamma = Gamma g_B and d gamma / d psi (3 x n) from Gamma (3 x 2) and dGamma/dpsi (6 x n,
/// column j the entries of dGamma/dpsi_j row by row, as `d_psi` column-major) at g_B
/// (docs/model.md §19).
pub fn gravity_force(
    gravity: &nalgebra::Matrix3x2<f64>,
    d_psi: &[f64],
    g_body: &[f64; 2],
) -> (Vector3<f64>, DMatrix<f64>) {
    let n = d_psi.len() / 6;
    let gamma = gravity * nalgebra::Vector2::from(*g_body);
    let d = DMatrix::from_fn(3, n, |k, j| {
        d_psi[6 * j + 2 * k] * g_body[0] + d_psi[6 * j + 2 * k + 1] * g_body[1]
    });
    (gamma, d)
}
