//! What kinetic theory and the contact solver say about a study
//! configuration before it runs: Enskog's collision frequency, the central
//! contact time that sets the fit window, and the cooling per collision at
//! the initial Maxwellian.

use crate::contact::{SolverOptions, solve};
use crate::rule::resolved::ResolvedRule;
use crate::scenario::Scenario;
use crate::theory::cooling::{Resolution, constant_cooling_per_collision};
use crate::theory::gas;
use crate::{Error, Result};

/// Enskog's collision frequency per particle ν = 4√π g2 n σ² √(T/m) (1/s)
/// of the scenario's gas at temperature `temperature` (J), with the
/// Carnahan–Starling g2 at its packing fraction (theory::gas).
pub fn enskog_frequency(scenario: &Scenario, temperature: f64) -> f64 {
    gas::enskog_collision_frequency(
        gas::carnahan_starling_g2(scenario.packing_fraction),
        scenario.number_density(),
        scenario.diameter(),
        temperature,
        scenario.mass(),
    )
}

/// Contact time τ_c (s) of a central collision (e = 0) of the scenario's
/// material at the thermal normal speed 2√(T0/m) (the rms of g·n over
/// Maxwellian collisions), from the contact solver (Eq. 8's end of
/// contact). None without a material.
pub fn central_contact_time(scenario: &Scenario, temperature: f64) -> Result<Option<f64>> {
    let Some(model) = &scenario.material else {
        return Ok(None);
    };
    let v = 2.0 * (temperature / scenario.mass()).sqrt();
    solve(
        &model.pair,
        &model.law,
        None,
        v,
        0.0,
        &SolverOptions::default(),
    )
    .map(|o| Some(o.contact_time))
    .map_err(|e| Error::internal(format!("central contact time at {v} m/s: {e}")))
}

/// −d ln T/dC at C = 0 for the Maxwellian of `temperature` (J) and `mass`
/// (kg): (1 − ε²)/3 for a constant ε, else the quadrature of
/// theory::cooling over the rule's outgoing velocities. None if a direct
/// solver call (outside the rule's table) fails.
pub fn cooling_per_collision(rule: &ResolvedRule, temperature: f64, mass: f64) -> Option<f64> {
    if let ResolvedRule::Constant { restitution, .. } = rule {
        return Some(constant_cooling_per_collision(*restitution));
    }
    let mut failed = false;
    let value = crate::theory::cooling::cooling_per_collision(
        |e, v| match rule.outgoing(e, v) {
            Ok(o) => o.velocity,
            Err(_) => {
                failed = true;
                [0.0, 0.0]
            }
        },
        temperature,
        mass,
        Resolution::default(),
    );
    (!failed).then_some(value)
}
