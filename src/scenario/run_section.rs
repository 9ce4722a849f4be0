//! `[run]`: when the run stops and how many statistics samples it takes.

use super::document::Document;
use super::{InitialState, RunLength};
use crate::Result;

/// `run.collisions_per_particle` C in [0, 1e9] or `run.time` (s, > 0), one
/// of the two. C > 0 is refused when no collision can happen (fewer than 2
/// `particles`, or a state whose particles all move together).
pub fn length(doc: &Document, particles: usize, initial: &InitialState) -> Result<RunLength> {
    let cpp = doc.number(
        &["run", "collisions_per_particle"],
        |x| (0.0..=1e9).contains(&x),
        "[0, 1e9]",
    )?;
    let time = doc.number(&["run", "time"], |x| x > 0.0, "(0, ∞) s")?;
    let length = match (cpp, time) {
        (Some(_), Some(_)) => {
            return Err(doc.error(
                &["run", "time"],
                "give either run.time or run.collisions_per_particle, not both",
            ));
        }
        (None, None) => {
            return Err(doc.error(
                &["run"],
                "missing key: run.collisions_per_particle [0, 1e9] or run.time (s, > 0)",
            ));
        }
        (Some(c), None) => RunLength::CollisionsPerParticle(c),
        (None, Some(t)) => RunLength::Time(t),
    };
    if let RunLength::CollisionsPerParticle(c) = length
        && c > 0.0
    {
        let no_collisions = particles < 2
            || match initial {
                InitialState::File { velocities, .. } => {
                    crate::observe::measure(velocities, 1.0).temperature == 0.0
                }
                InitialState::Generated { .. } => false,
            };
        if no_collisions {
            return Err(doc.error(
                &["run", "collisions_per_particle"],
                "no collision can happen (fewer than 2 particles, or all moving together): allowed 0 here, or use run.time",
            ));
        }
    }
    Ok(length)
}

/// `run.samples`: an integer in [2, 10⁶], default 100 (t = 0 and the end
/// included).
pub fn samples(doc: &Document) -> Result<usize> {
    Ok(doc
        .integer(&["run", "samples"], 2, 1_000_000)?
        .unwrap_or(100) as usize)
}
