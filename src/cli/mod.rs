//! The subcommands of the `wmr` program.

pub mod choice;
pub mod derive;
pub mod draw;
pub mod eval;
pub mod export;
pub mod odometry;
pub mod plan;
pub mod print;
pub mod signals;
pub mod simulate;
pub mod stream;
