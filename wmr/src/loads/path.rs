//! Contact forces, normal loads and utilisation along a simulated path, the traction split
//! where it is asked for, and what the run found about slip, lift-off and motor limits
//! (docs/model.md §12).

use std::time::Instant;

use wmr_derive::Vehicle;
use wmr_model::{Model, PlatformTerms};

use crate::loads::contact::{contacts, Contact, ContactModel, ContactSetupError};
use crate::loads::distribute::Distribution;
use crate::loads::traction::{Outcome, Traction, TractionSplit};
use crate::manoeuvre::Manoeuvre;
use crate::sim::sample::Sample;

/// What a sample showed (docs/model.md §12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Finding {
    /// The split in use asks a motor for more than its limit.
    LimitExceeded {
        /// Canonical joint index.
        motor: usize,
        /// |x_j| - limit_j, N m.
        excess: f64,
    },
    /// No split meets the limits (traction): the one used exceeds them least.
    Infeasible {
        /// The motor exceeding its limit most, canonical joint index.
        motor: usize,
        /// By how much, N m.
        excess: f64,
    },
    /// A wheel's normal load is not positive: it lifts off.
    LiftOff {
        /// Unit index.
        unit: usize,
        /// N_i, N.
        normal: f64,
    },
    /// The cone solver did not converge (traction): the minimum-norm split is used.
    NotSolved,
    /// The wheel centres are on one line: the normal loads are undetermined.
    Undetermined,
}

/// A finding and its sample time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noted {
    /// Sample time, s.
    pub t: f64,
    /// What.
    pub finding: Finding,
}

/// The minimum-norm split along a traction run, for comparison.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MinimumNormRun {
    /// Per sample: the joint torques, canonical order, N m.
    pub splits: Vec<Vec<f64>>,
    /// Per sample, per unit: their contacts.
    pub contacts: Vec<Vec<Contact>>,
}

/// Contact figures along a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactRun {
    /// Per sample, per unit: the contact of the distribution in use.
    pub contacts: Vec<Vec<Contact>>,
    /// For the traction split: the minimum-norm splits and their contacts, for comparison.
    pub minimum_norm: Option<MinimumNormRun>,
    /// Motor limits, canonical order (`None` = unlimited), N m.
    pub limits: Vec<Option<f64>>,
    /// Findings, in time order.
    pub findings: Vec<Noted>,
    /// Largest duality gap of the cone programs solved (traction), 0 otherwise.
    pub max_gap: f64,
    /// Wall time, s.
    pub seconds: f64,
}

/// The contact model a run needs: required for the traction split (an error names the
/// missing key), used for the others when the vehicle file has the keys.
pub fn model_for(
    vehicle: &Vehicle,
    distribution: &Distribution,
) -> Result<Option<ContactModel>, ContactSetupError> {
    match ContactModel::new(vehicle) {
        Ok(m) => Ok(Some(m)),
        Err(e) if *distribution == Distribution::Traction => Err(e),
        Err(_) => Ok(None),
    }
}

/// The motors of x beyond their limits.
fn exceedances<'a>(x: &'a [f64], limits: &'a [Option<f64>]) -> impl Iterator<Item = Finding> + 'a {
    x.iter()
        .zip(limits)
        .enumerate()
        .filter_map(|(motor, (v, l))| {
            l.filter(|l| v.abs() > *l).map(|l| Finding::LimitExceeded {
                motor,
                excess: v.abs() - l,
            })
        })
}

/// Contacts along the samples; for [`Distribution::Traction`] the samples' splits (the
/// minimum-norm ones on entry) are replaced by the traction split, with Q (docs/model.md
/// §10) from the model that ran the simulation.
pub fn analyse(
    dynamics: &dyn Model,
    model: &ContactModel,
    vehicle: &Vehicle,
    manoeuvre: &Manoeuvre,
    distribution: &Distribution,
    samples: &mut [Sample],
) -> ContactRun {
    let start = Instant::now();
    let n = model.n();
    let limits = vehicle.torque_limits();
    let traction = *distribution == Distribution::Traction;
    let mut solver = Traction::new(&limits);
    let mut terms = PlatformTerms::new(n);
    let mut run = ContactRun {
        contacts: Vec::with_capacity(samples.len()),
        minimum_norm: traction.then(MinimumNormRun::default),
        limits: limits.clone(),
        findings: Vec::new(),
        max_gap: 0.0,
        seconds: 0.0,
    };
    for s in samples.iter_mut() {
        let t = s.t;
        let psi = &s.angles[n..2 * n];
        let units = model.units_on_slope(
            psi,
            &manoeuvre.twist(t),
            &manoeuvre.twist_dot(t),
            &manoeuvre.ground,
            s.pose[2],
        );
        let note = |run: &mut ContactRun, finding| run.findings.push(Noted { t, finding });
        let Some(units) = units else {
            note(&mut run, Finding::Undetermined);
            let undetermined = Contact {
                f_long: f64::NAN,
                f_lat: f64::NAN,
                normal: f64::NAN,
                util: f64::INFINITY,
            };
            run.contacts.push(vec![undetermined; n]);
            if let Some(mn) = &mut run.minimum_norm {
                mn.splits.push(s.split.clone());
                mn.contacts.push(vec![undetermined; n]);
            }
            continue;
        };
        for (unit, u) in units.iter().enumerate() {
            if u.normal <= 0.0 {
                note(
                    &mut run,
                    Finding::LiftOff {
                        unit,
                        normal: u.normal,
                    },
                );
            }
        }
        if let Some(mn) = &mut run.minimum_norm {
            mn.splits.push(s.split.clone());
            mn.contacts.push(contacts(&units, &s.split));
            let split = match dynamics.platform_dynamics(psi, &manoeuvre.twist(t), &mut terms) {
                Ok(()) => solver.split(&units, &terms.q, &s.split),
                Err(_) => TractionSplit {
                    x: s.split.clone(),
                    outcome: Outcome::NotSolved,
                    gap: 0.0,
                    iterations: 0,
                },
            };
            run.max_gap = run.max_gap.max(split.gap.abs());
            match split.outcome {
                Outcome::Infeasible { motor, excess } => {
                    note(&mut run, Finding::Infeasible { motor, excess })
                }
                Outcome::NotSolved => note(&mut run, Finding::NotSolved),
                Outcome::Improved | Outcome::MinimumNorm => {}
            }
            s.split = split.x;
        } else {
            for f in exceedances(&s.split, &limits) {
                note(&mut run, f);
            }
        }
        run.contacts.push(contacts(&units, &s.split));
    }
    run.seconds = start.elapsed().as_secs_f64();
    run
}
