//! The numeric reference path: MODEL sections 4 and 5 with nalgebra, LU and dual numbers.

use wmr_derive::Vehicle;
use wmr_model::{check_state, DynamicsTerms, Evaluation, Layout, Model, ModelError};

/// The numeric reference model of one vehicle, built from its parsed description.
pub struct Reference {
    name: String,
    layout: Layout,
}

impl Reference {
    /// A reference model of a parsed vehicle.
    pub fn new(vehicle: &Vehicle) -> Self {
        Reference {
            name: vehicle.name.clone(),
            layout: vehicle.layout(),
        }
    }
}

impl Model for Reference {
    fn name(&self) -> &str {
        &self.name
    }

    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn evaluate(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        _out: &mut Evaluation,
    ) -> Result<(), ModelError> {
        check_state(&self.layout, psi, rates)?;
        unimplemented!("reference evaluation")
    }

    fn dynamics(
        &self,
        psi: &[f64],
        rates: &[f64; 3],
        _out: &mut DynamicsTerms,
    ) -> Result<(), ModelError> {
        check_state(&self.layout, psi, rates)?;
        unimplemented!("reference dynamics")
    }
}
