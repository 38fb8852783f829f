//! The bundled vehicles, generated at build time from `vehicles/*.toml` by
//! `wmr-codegen`: one module per vehicle (`paper`, ...) with its closed-form
//! functions (`j_a`, `j_b`, `g`, `h`, `tp`, `tp_dot`, `t`, `t_dot`,
//! `generalized_inertia`, `c_matrix`, `c_rates`, `inertia_and_c_rates`,
//! `dynamics`, `path_terms`, `evaluate_all`, and the Jacobians of the forward dynamics
//! `jacobian_terms`, `dynamics_jacobian`), its constants, a
//! `ClosedForm` type implementing `wmr_model::Model`, the platform-coordinate
//! functions in `platform`, and every function again in f32 in `f32`
//! (`paper::f32::dynamics`, `paper::f32::platform::accelerations`, docs/model.md §14).
//!
//! ```
//! let psi = [0.1, -0.2, 0.3, 0.0]; // steering angles, unit order
//! let rates = [1.0, 2.0, 0.5]; // theta_dot_a, in the vehicle file's order
//! let terms = wmr_generated::paper::dynamics(&psi, &rates).unwrap();
//! assert_eq!(terms.g.shape(), (6, 3));
//! assert!(terms.inertia.iter().all(|x| x.is_finite()));
//! ```

#![cfg_attr(not(feature = "std"), no_std)]
#![allow(
    clippy::excessive_precision,
    clippy::unreadable_literal,
    clippy::too_many_lines
)]

include!(concat!(env!("OUT_DIR"), "/vehicles.rs"));
