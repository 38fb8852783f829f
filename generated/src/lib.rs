//! The bundled vehicles, generated at build time from `vehicles/*.toml` by
//! `wmr-codegen`: one module per vehicle (`paper`, ...) with its closed-form
//! functions (`j_a`, `j_b`, `g`, `h`, `tp`, `tp_dot`, `t`, `t_dot`,
//! `generalized_inertia`, `c_matrix`, `c_rates`, `inertia_and_c_rates`,
//! `dynamics`, `evaluate_all`), its constants and a `Model` implementing
//! [`wmr_model::Model`].

#![allow(
    clippy::excessive_precision,
    clippy::unreadable_literal,
    clippy::too_many_lines
)]

include!(concat!(env!("OUT_DIR"), "/vehicles.rs"));
