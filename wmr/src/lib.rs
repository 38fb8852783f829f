//! wmr: kinematics and dynamics of redundantly actuated wheeled mobile robots.
//!
//! The library that sits on top of the generated models: the numeric reference path
//! (`reference`), the choice of backend (`backend`), manoeuvre files (`manoeuvre`), the
//! simulator (`sim`), load analysis and traction (`loads`), the files of a run
//! (`output`), the planner (`plan`), export to
//! other engines' model formats (`export`), the
//! kinematics a controller calls every cycle and slip-robust odometry (`controller`), and
//! order-keeping parallel evaluation of many inputs (`parallel`). It depends on no
//! command-line, plotting or font crate: the `wmr` program (package `wmr-cli`) adds those.

#![warn(missing_docs)]

pub mod backend;
pub mod controller;
pub mod export;
pub mod loads;
pub mod manoeuvre;
pub mod output;
pub mod parallel;
pub mod plan;
pub mod reference;
pub mod sim;

pub use wmr_model::{DynamicsTerms, Evaluation, Joint, JointKind, Layout, Model, ModelError};
