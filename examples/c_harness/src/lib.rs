//! The emitted C of the `paper` and `carrier6` vehicles (generated and compiled by this
//! crate's build script), declared for Rust: tests and benchmarks call it through FFI and
//! compare it with the Rust module. The arrays are row-major, as the C header documents.

/// The C return code of a singular or ill-conditioned state (`WMR_SINGULAR`).
pub const WMR_SINGULAR: i32 = 1;

/// The C return code of platform accelerations whose I_P is not positive definite (`WMR_NOT_SPD`).
pub const WMR_NOT_SPD: i32 = 2;

/// Declares the C functions of one argument list: each variant `name: scalar;` takes the
/// inputs as `*const scalar` and the outputs as `*mut scalar`, in that order, and returns
/// the C return code.
macro_rules! c_functions {
    ($(($($input:ident),+ => $($output:ident),+) { $($variants:tt)+ })+) => {
        $(c_functions!(@variants ($($input),+ => $($output),+) $($variants)+);)+
    };
    (@variants $args:tt $(#[$doc:meta])* $name:ident: $t:ty; $($rest:tt)*) => {
        c_functions!(@one $args $(#[$doc])* $name: $t);
        c_functions!(@variants $args $($rest)*);
    };
    (@variants $args:tt) => {};
    (@one ($($input:ident),+ => $($output:ident),+) $(#[$doc:meta])* $name:ident: $t:ty) => {
        extern "C" {
            $(#[$doc])*
            pub fn $name($($input: *const $t,)+ $($output: *mut $t),+) -> i32;
        }
    };
}

c_functions! {
    (psi, rates => inertia, c_rates) {
        /// `wmr_paper_inertia_and_c_rates`: I (3x3) and C theta_dot_a (3) (28).
        wmr_paper_inertia_and_c_rates: f64;
        /// `wmr_paper_inertia_and_c_rates_f32`: the float variant.
        wmr_paper_inertia_and_c_rates_f32: f32;
    }
    (psi, rates => g, tp, inertia, c_rates) {
        /// `wmr_paper_dynamics`: G (6x3), Tp (3x3), I (3x3), C theta_dot_a (3).
        wmr_paper_dynamics: f64;
        /// `wmr_paper_dynamics_f32`: the float variant.
        wmr_paper_dynamics_f32: f32;
    }
    (psi, rates => j_a, j_b, g, h, tp, tp_dot, t, t_dot, inertia, c, c_rates) {
        /// `wmr_paper_evaluate_all`: J_a, J_b, G, H, Tp, Tp_dot, T, T_dot, I, C, C theta_dot_a.
        wmr_paper_evaluate_all: f64;
        /// `wmr_carrier6_evaluate_all`: as the paper's, for six units.
        wmr_carrier6_evaluate_all: f64;
    }
    (psi, twist => q, t, t_dot, inertia, c, c_rates) {
        /// `wmr_paper_platform_evaluate_all`: Q, T_P, T_P_dot, I_P, C_P, C_P t_a.
        wmr_paper_platform_evaluate_all: f64;
    }
    (psi, twist => q, inertia, c_rates) {
        /// `wmr_paper_platform_dynamics_f32`: Q (8x3), I_P (3x3), C_P t_a (3) in float.
        wmr_paper_platform_dynamics_f32: f32;
    }
    (psi, twist, tau => t_a_dot) {
        /// `wmr_paper_platform_accelerations`: t_a_dot (3), the platform-coordinate forward dynamics.
        wmr_paper_platform_accelerations: f64;
        /// `wmr_paper_platform_accelerations_f32`: the float variant.
        wmr_paper_platform_accelerations_f32: f32;
        /// `wmr_carrier6_platform_accelerations`: as the paper's, with carrier6's joint damping.
        wmr_carrier6_platform_accelerations: f64;
    }
    (psi => gravity, gravity_d_psi) {
        /// `wmr_paper_gravity_jacobian`: Gamma (3x2) and dGamma/dpsi (6x4) (docs/model.md §19).
        wmr_paper_gravity_jacobian: f64;
        /// `wmr_paper_platform_gravity_jacobian`: Gamma_P (3x2) and dGamma_P/dpsi (6x4).
        wmr_paper_platform_gravity_jacobian: f64;
    }
    (psi, rates, tau => theta_ddot_a) {
        /// `wmr_paper_accelerations`: theta_ddot_a (3), the joint-coordinate forward dynamics (docs/model.md §16).
        wmr_paper_accelerations: f64;
        /// `wmr_carrier6_accelerations`: as the paper's, with carrier6's joint damping.
        wmr_carrier6_accelerations: f64;
    }
}
