//! The [`Model`] of a generated vehicle module: the input checks, buffer shapes and errors of
//! every trait method, over the closed-form functions the module declares through
//! [`Expressions`] (docs/model.md §3, §10, §13, §16, §19).

use core::marker::PhantomData;

use nalgebra::{DMatrix, Matrix3, Matrix3x2, SMatrix, Vector3};

use crate::__private::check_state;
use crate::{
    gravity_force, AccelerationTerms, DynamicsJacobian, DynamicsTerms, Evaluation, ForwardJacobian,
    Joint, Layout, Model, ModelError, PathTerms, PlatformEvaluation, PlatformTerms,
};

/// The closed-form functions of one generated vehicle of `N` wheel units (docs/model.md §3,
/// §10): its constants, and each function's result written into the buffers of [`Model`].
/// Inputs are checked before any is called; buffers fit `N` units. The joint-coordinate
/// functions answer [`ModelError::NoIndependentSet`] unless a vehicle with an independent set
/// implements them.
pub trait Expressions<const N: usize> {
    /// The vehicle's name (docs/model.md §2).
    const NAME: &'static str;
    /// The wheel units' names, in unit order (docs/model.md §2).
    const UNIT_NAMES: [&'static str; N];
    /// theta_dot_a: the independent joints, in the vehicle file's order (docs/model.md §3).
    const INDEPENDENT: Option<[Joint; 3]>;

    /// J_a, J_b, G, H, Tp, Tp_dot, T, T_dot, I, C and C theta_dot_a (10-31) into `out`.
    fn evaluate(
        _psi: &[f64; N],
        _rates: &[f64; 3],
        _out: &mut Evaluation,
    ) -> Result<(), ModelError> {
        Err(ModelError::NoIndependentSet)
    }

    /// G (11), Tp (13), I and C theta_dot_a (28) into `out`.
    fn dynamics(
        _psi: &[f64; N],
        _rates: &[f64; 3],
        _out: &mut DynamicsTerms,
    ) -> Result<(), ModelError> {
        Err(ModelError::NoIndependentSet)
    }

    /// Tp (13, docs/model.md §4).
    fn tp(_psi: &[f64; N]) -> Result<Matrix3<f64>, ModelError> {
        Err(ModelError::NoIndependentSet)
    }

    /// G, Tp, Tp_dot, I and C theta_dot_a (11, 13, 14, 28) into `out`.
    fn path_terms(
        _psi: &[f64; N],
        _rates: &[f64; 3],
        _out: &mut PathTerms,
    ) -> Result<(), ModelError> {
        Err(ModelError::NoIndependentSet)
    }

    /// Gamma = Tp^T Gamma_P (docs/model.md §19).
    fn gravity(_psi: &[f64; N]) -> Result<Matrix3x2<f64>, ModelError> {
        Err(ModelError::NoIndependentSet)
    }

    /// Gamma and dGamma/dpsi, column j the entries of dGamma/dpsi_j row by row
    /// (docs/model.md §13, §19).
    fn gravity_jacobian(
        _psi: &[f64; N],
    ) -> Result<(Matrix3x2<f64>, SMatrix<f64, 6, N>), ModelError> {
        Err(ModelError::NoIndependentSet)
    }

    /// theta_ddot_a (33) and its Jacobians (docs/model.md §13).
    fn dynamics_jacobian(
        _psi: &[f64; N],
        _rates: &[f64; 3],
        _tau: &[f64; 3],
    ) -> Result<ForwardJacobian<N>, ModelError> {
        Err(ModelError::NoIndependentSet)
    }

    /// t_a, the joint rates, Q, I_P, C_P t_a, P_a and h (docs/model.md §16) into `out`.
    fn acceleration_terms(
        _psi: &[f64; N],
        _rates: &[f64; 3],
        _out: &mut AccelerationTerms,
    ) -> Result<(), ModelError> {
        Err(ModelError::NoIndependentSet)
    }

    /// Q, T_P, T_P_dot, I_P, C_P and C_P t_a at t_a = `twist` (docs/model.md §10) into `out`.
    fn platform_evaluate(psi: &[f64; N], twist: &[f64; 3], out: &mut PlatformEvaluation);

    /// Q, I_P and C_P t_a at t_a = `twist` (docs/model.md §10) into `out`.
    fn platform_dynamics(psi: &[f64; N], twist: &[f64; 3], out: &mut PlatformTerms);

    /// Gamma_P (docs/model.md §19).
    fn platform_gravity(psi: &[f64; N]) -> Matrix3x2<f64>;

    /// Gamma_P and dGamma_P/dpsi, column j the entries of dGamma_P/dpsi_j row by row
    /// (docs/model.md §13, §19).
    fn platform_gravity_jacobian(psi: &[f64; N]) -> (Matrix3x2<f64>, SMatrix<f64, 6, N>);

    /// t_a_dot and its Jacobians (docs/model.md §10, §13); `None` where I_P is not positive
    /// definite or a result is not finite.
    fn platform_dynamics_jacobian(
        psi: &[f64; N],
        twist: &[f64; 3],
        tau: &[f64; 3],
    ) -> Option<ForwardJacobian<N>>;
}

/// A generated vehicle's closed-form model (docs/model.md §3): the [`Model`] over the
/// functions `F` of `N` wheel units, with its joint layout.
#[derive(Debug, Clone)]
pub struct ClosedForm<F, const N: usize> {
    layout: Layout,
    functions: PhantomData<fn() -> F>,
}

impl<F: Expressions<N>, const N: usize> ClosedForm<F, N> {
    /// The model, with its joint layout (docs/model.md §3).
    pub fn new() -> Self {
        let names = F::UNIT_NAMES.iter().map(|s| s.to_string()).collect();
        ClosedForm {
            layout: Layout::new(names, F::INDEPENDENT),
            functions: PhantomData,
        }
    }

    /// The checked steering angles of a state (length n, every input finite).
    #[inline(always)]
    fn angles(&self, psi: &[f64], rates: &[f64; 3]) -> Result<[f64; N], ModelError> {
        check_state(&self.layout, psi, rates)?;
        let mut a = [0.0; N];
        a.copy_from_slice(psi);
        Ok(a)
    }

    /// The checked angles of a Jacobian's state, with tau finite and `out` of n units.
    #[inline(always)]
    fn jacobian_state(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        tau: &[f64; 3],
        out: &DynamicsJacobian,
    ) -> Result<[f64; N], ModelError> {
        let psi = self.angles(psi, rates)?;
        if let Some(index) = tau.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite { what: "tau", index });
        }
        fits::<N>(out.fits(N), "dynamics Jacobian buffer (units)", out.n())?;
        Ok(psi)
    }
}

impl<F: Expressions<N>, const N: usize> Default for ClosedForm<F, N> {
    /// The same as [`ClosedForm::new`].
    fn default() -> Self {
        Self::new()
    }
}

/// `Length` unless a buffer fits the vehicle's units.
#[inline(always)]
fn fits<const N: usize>(fits: bool, what: &'static str, got: usize) -> Result<(), ModelError> {
    if fits {
        Ok(())
    } else {
        Err(ModelError::Length {
            what,
            expected: N,
            got,
        })
    }
}

/// A forward Jacobian of fixed size into the buffer.
#[inline(always)]
fn copy_jacobian<const N: usize>(j: &ForwardJacobian<N>, out: &mut DynamicsJacobian) {
    out.qdd = j.qdd;
    out.dqdd_dpsi
        .as_mut_slice()
        .copy_from_slice(j.dqdd_dpsi.as_slice());
    out.dqdd_drates = j.dqdd_drates;
    out.dqdd_dtau = j.dqdd_dtau;
}

impl<F: Expressions<N>, const N: usize> Model for ClosedForm<F, N> {
    fn name(&self) -> &str {
        F::NAME
    }

    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn evaluate(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut Evaluation,
    ) -> Result<(), ModelError> {
        let psi = self.angles(psi, rates)?;
        fits::<N>(out.fits(N), "evaluation buffer (units)", out.n())?;
        F::evaluate(&psi, rates, out)
    }

    fn dynamics(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut DynamicsTerms,
    ) -> Result<(), ModelError> {
        let psi = self.angles(psi, rates)?;
        fits::<N>(out.fits(N), "dynamics buffer (units)", out.n())?;
        F::dynamics(&psi, rates, out)
    }

    fn tp(&self, psi: &[f64], _scratch: &mut DynamicsTerms) -> Result<Matrix3<f64>, ModelError> {
        F::tp(&self.angles(psi, &[0.0; 3])?)
    }

    fn path_terms(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut PathTerms,
    ) -> Result<(), ModelError> {
        let psi = self.angles(psi, rates)?;
        fits::<N>(out.fits(N), "path-terms buffer (units)", out.n())?;
        F::path_terms(&psi, rates, out)
    }

    fn platform_evaluate(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        out: &mut PlatformEvaluation,
    ) -> Result<(), ModelError> {
        let psi = self.angles(psi, twist)?;
        fits::<N>(out.fits(N), "platform evaluation buffer (units)", out.n())?;
        F::platform_evaluate(&psi, twist, out);
        Ok(())
    }

    fn platform_gravity(&self, psi: &[f64]) -> Result<Matrix3x2<f64>, ModelError> {
        Ok(F::platform_gravity(&self.angles(psi, &[0.0; 3])?))
    }

    fn gravity(&self, psi: &[f64]) -> Result<Matrix3x2<f64>, ModelError> {
        F::gravity(&self.angles(psi, &[0.0; 3])?)
    }

    fn gravity_jacobian(
        &self,
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<(Vector3<f64>, DMatrix<f64>), ModelError> {
        let (gravity, d_psi) = F::gravity_jacobian(&self.angles(psi, &[0.0; 3])?)?;
        Ok(gravity_force(&gravity, d_psi.as_slice(), g_body))
    }

    fn platform_gravity_jacobian(
        &self,
        psi: &[f64],
        g_body: &[f64; 2],
    ) -> Result<(Vector3<f64>, DMatrix<f64>), ModelError> {
        let (gravity, d_psi) = F::platform_gravity_jacobian(&self.angles(psi, &[0.0; 3])?);
        Ok(gravity_force(&gravity, d_psi.as_slice(), g_body))
    }

    fn platform_dynamics(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        out: &mut PlatformTerms,
    ) -> Result<(), ModelError> {
        let psi = self.angles(psi, twist)?;
        fits::<N>(out.fits(N), "platform dynamics buffer (units)", out.n())?;
        F::platform_dynamics(&psi, twist, out);
        Ok(())
    }

    fn dynamics_jacobian(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        tau: &[f64; 3],
        out: &mut DynamicsJacobian,
    ) -> Result<(), ModelError> {
        let psi = self.jacobian_state(psi, rates, tau, out)?;
        let j = F::dynamics_jacobian(&psi, rates, tau)?;
        copy_jacobian(&j, out);
        Ok(())
    }

    fn acceleration_terms(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        out: &mut AccelerationTerms,
    ) -> Result<(), ModelError> {
        let psi = self.angles(psi, rates)?;
        fits::<N>(out.fits(N), "acceleration-terms buffer (units)", out.n())?;
        F::acceleration_terms(&psi, rates, out)
    }

    fn platform_dynamics_jacobian(
        &self,
        psi: &[f64],
        twist: &[f64; 3],
        tau: &[f64; 3],
        out: &mut DynamicsJacobian,
    ) -> Result<(), ModelError> {
        let psi = self.jacobian_state(psi, twist, tau, out)?;
        let j = F::platform_dynamics_jacobian(&psi, twist, tau).ok_or(ModelError::NonFinite {
            what: "result",
            index: 0,
        })?;
        copy_jacobian(&j, out);
        Ok(())
    }
}
