//! The emitted C of the `paper` and `carrier6` vehicles (generated and compiled by this
//! crate's build script), declared for Rust: tests and benchmarks call it through FFI and
//! compare it with the Rust module. The arrays are row-major, as the C header documents.

/// The C return code of a singular or ill-conditioned state (`WMR_SINGULAR`).
pub const WMR_SINGULAR: i32 = 1;

/// The C return code of a platform step whose I_P is not positive definite (`WMR_NOT_SPD`).
pub const WMR_NOT_SPD: i32 = 2;

extern "C" {
    /// `wmr_paper_inertia_and_c_rates`: I (3x3) and C theta_dot_a (3) (28).
    pub fn wmr_paper_inertia_and_c_rates(
        psi: *const f64,
        rates: *const f64,
        inertia: *mut f64,
        c_rates: *mut f64,
    ) -> i32;
    /// `wmr_paper_inertia_and_c_rates_f32`: the float variant.
    pub fn wmr_paper_inertia_and_c_rates_f32(
        psi: *const f32,
        rates: *const f32,
        inertia: *mut f32,
        c_rates: *mut f32,
    ) -> i32;
    /// `wmr_paper_dynamics`: G (6x3), Tp (3x3), I (3x3), C theta_dot_a (3).
    pub fn wmr_paper_dynamics(
        psi: *const f64,
        rates: *const f64,
        g: *mut f64,
        tp: *mut f64,
        inertia: *mut f64,
        c_rates: *mut f64,
    ) -> i32;
    /// `wmr_paper_dynamics_f32`: the float variant.
    pub fn wmr_paper_dynamics_f32(
        psi: *const f32,
        rates: *const f32,
        g: *mut f32,
        tp: *mut f32,
        inertia: *mut f32,
        c_rates: *mut f32,
    ) -> i32;
    /// `wmr_paper_evaluate_all`: J_a, J_b, G, H, Tp, Tp_dot, T, T_dot, I, C, C theta_dot_a.
    pub fn wmr_paper_evaluate_all(
        psi: *const f64,
        rates: *const f64,
        j_a: *mut f64,
        j_b: *mut f64,
        g: *mut f64,
        h: *mut f64,
        tp: *mut f64,
        tp_dot: *mut f64,
        t: *mut f64,
        t_dot: *mut f64,
        inertia: *mut f64,
        c: *mut f64,
        c_rates: *mut f64,
    ) -> i32;
    /// `wmr_paper_platform_evaluate_all`: Q, T_P, T_P_dot, I_P, C_P, C_P t_a.
    pub fn wmr_paper_platform_evaluate_all(
        psi: *const f64,
        twist: *const f64,
        q: *mut f64,
        t: *mut f64,
        t_dot: *mut f64,
        inertia: *mut f64,
        c: *mut f64,
        c_rates: *mut f64,
    ) -> i32;
    /// `wmr_paper_platform_dynamics_f32`: Q (8x3), I_P (3x3), C_P t_a (3) in float.
    pub fn wmr_paper_platform_dynamics_f32(
        psi: *const f32,
        twist: *const f32,
        q: *mut f32,
        inertia: *mut f32,
        c_rates: *mut f32,
    ) -> i32;
    /// `wmr_paper_platform_step`: t_a_dot (3) of one platform-coordinate step.
    pub fn wmr_paper_platform_step(
        psi: *const f64,
        twist: *const f64,
        tau: *const f64,
        t_a_dot: *mut f64,
    ) -> i32;
    /// `wmr_paper_platform_step_f32`: the float variant.
    pub fn wmr_paper_platform_step_f32(
        psi: *const f32,
        twist: *const f32,
        tau: *const f32,
        t_a_dot: *mut f32,
    ) -> i32;
    /// `wmr_carrier6_platform_step`: as the paper's, with carrier6's joint damping.
    pub fn wmr_carrier6_platform_step(
        psi: *const f64,
        twist: *const f64,
        tau: *const f64,
        t_a_dot: *mut f64,
    ) -> i32;
    /// `wmr_carrier6_evaluate_all`: as the paper's, for six units.
    pub fn wmr_carrier6_evaluate_all(
        psi: *const f64,
        rates: *const f64,
        j_a: *mut f64,
        j_b: *mut f64,
        g: *mut f64,
        h: *mut f64,
        tp: *mut f64,
        tp_dot: *mut f64,
        t: *mut f64,
        t_dot: *mut f64,
        inertia: *mut f64,
        c: *mut f64,
        c_rates: *mut f64,
    ) -> i32;
}
