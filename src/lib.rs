//! wmr: kinematics and dynamics of redundantly actuated wheeled mobile robots.
//!
//! The root crate holds what sits on top of the generated models: the numeric
//! reference path (`reference`), the choice of backend (`backend`), the
//! simulator (`sim`), pictures of a run (`view`), the kinematics a
//! controller calls every cycle and slip-robust odometry (`controller`), order-keeping
//! parallel evaluation of many inputs (`parallel`), and the command-line program's
//! subcommands (`cli`).

#![warn(missing_docs)]

pub mod backend;
pub mod controller;
pub mod parallel;
pub mod reference;
pub mod sim;
pub mod view;

pub use wmr_model::{DynamicsTerms, Evaluation, Joint, JointKind, Layout, Model, ModelError};
