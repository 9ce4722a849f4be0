//! What `edgas compare` measures in one run, from plain numbers.

use crate::observe::Row;
use crate::rule::resolved::ResolvedRule;
use crate::theory::cooling::{Resolution, constant_cooling_per_collision, cooling_per_collision};

/// Measured cooling per collision (issue 6 item 6): the kinetic energy
/// lost by the first collisions up to the first sample with at least N/10
/// collisions, divided by (their number × 3 T0). Returns the value and the
/// number of collisions used; None if no sample reaches N/10 collisions.
pub fn measured_cooling_per_collision(rows: &[Row], particles: usize) -> Option<(f64, u64)> {
    let first = rows.first()?;
    let needed = (particles as u64).div_ceil(10).max(1);
    let row = rows.iter().find(|r| r.collisions >= needed)?;
    let collisions = row.collisions - first.collisions;
    let lost = first.kinetic_energy - row.kinetic_energy;
    Some((
        lost / (collisions as f64 * 3.0 * first.temperature),
        collisions,
    ))
}

/// −d ln T/dC at the initial Maxwellian (theory::cooling): the closed form
/// (1 − ε²)/3 for a constant ε, the quadrature otherwise. None if a
/// fallback solver call fails.
pub fn theory_cooling_per_collision(
    rule: &ResolvedRule,
    temperature: f64,
    mass: f64,
) -> Option<f64> {
    if let ResolvedRule::Constant { restitution, .. } = rule {
        return Some(constant_cooling_per_collision(*restitution));
    }
    let mut failed = false;
    let value = cooling_per_collision(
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
