//! `[dem]`: how LAMMPS runs a DEM scene (docs/dem.md), and what of a
//! scenario DEM cannot do the same way.

use super::Scenario;
use super::document::Document;
use crate::Result;
use crate::rule::resolved::RuleSpec;

/// Default `[dem] steps_per_contact`: the timestep is the central contact
/// time at the thermal normal speed over this.
pub const DEFAULT_STEPS_PER_CONTACT: i64 = 200;
/// Allowed `[dem] steps_per_contact`.
pub const STEPS_PER_CONTACT_RANGE: (i64, i64) = (10, 1_000_000);
/// Keys of `[dem]`.
pub const DEM_KEYS: &[&str] = &["command", "steps_per_contact"];

/// The `[dem]` section: how LAMMPS is run and with what timestep.
#[derive(Clone, Debug, PartialEq)]
pub struct DemSettings {
    /// the command that runs LAMMPS, split on whitespace (`[dem] command`,
    /// default `lmp`), e.g. `mpirun -np 2 --allow-run-as-root lmp`; edgas
    /// appends `-in in.lammps ...`.
    pub command: Vec<String>,
    /// timestep = τ_c / steps_per_contact.
    pub steps_per_contact: u32,
}

impl Default for DemSettings {
    fn default() -> Self {
        DemSettings {
            command: vec!["lmp".into()],
            steps_per_contact: DEFAULT_STEPS_PER_CONTACT as u32,
        }
    }
}

/// What DEM cannot do the same way as the scenario asks: the key path and
/// why. None if LAMMPS can run the scenario's gas.
///
/// - no `[material]`: DEM integrates a force law, and a constant ε has no
///   force law (a dashpot with a constant ε has contact times, overlaps
///   and an ε(e) of its own: give the material instead);
/// - the TC model (`rule.tc > 0`): a hard-sphere device against inelastic
///   collapse; soft spheres do not collapse, and DEM has no equivalent;
/// - friction is refused by the scenario reader already (smooth spheres).
pub fn unsupported(scenario: &Scenario) -> Option<(&'static [&'static str], String)> {
    if scenario.material.is_none() {
        let why = match scenario.rule {
            RuleSpec::Constant {
                from_central: false,
                ..
            } => {
                "DEM needs a force law, and a constant-ε rule given as a number has none (any dashpot that gives this ε at e = 0 has its own ε(e), contact time and overlaps); add a [material] section (model = \"linear-dashpot\" or \"viscoelastic\")"
            }
            _ => {
                "DEM needs a force law: add a [material] section (model = \"linear-dashpot\" or \"viscoelastic\")"
            }
        };
        return Some((&["material"], why.to_string()));
    }
    if scenario.tc() > 0.0 {
        return Some((
            &["rule", "tc"],
            "the TC model is a hard-sphere device against inelastic collapse; soft spheres in DEM do not collapse and have no equivalent: allowed 0 here".to_string(),
        ));
    }
    None
}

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
