//! `[dem]`: how LAMMPS runs a DEM scene (docs/dem.md).

use super::document::Document;
use crate::Result;
use crate::dem::{DemSettings, STEPS_PER_CONTACT_RANGE};

/// `dem.command` (a non-empty string, split on whitespace; default `lmp`)
/// and `dem.steps_per_contact` (an integer in [`STEPS_PER_CONTACT_RANGE`],
/// default 200). Read, and ignored, by the other methods, so that a study
/// file can carry it.
pub fn dem(doc: &Document) -> Result<DemSettings> {
    let mut settings = DemSettings::default();
    if let Some(command) = doc.string(&["dem", "command"])? {
        let words: Vec<String> = command.split_whitespace().map(str::to_string).collect();
        if words.is_empty() {
            return Err(doc.error(
                &["dem", "command"],
                "must not be empty (the command that runs LAMMPS, e.g. \"lmp\" or \"mpirun -np 2 --allow-run-as-root lmp\")",
            ));
        }
        settings.command = words;
    }
    let (lo, hi) = STEPS_PER_CONTACT_RANGE;
    if let Some(n) = doc.integer(&["dem", "steps_per_contact"], lo, hi)? {
        settings.steps_per_contact = n as u32;
    }
    Ok(settings)
}
