//! Studies (docs/studies.md): every (grid point, rule, method, replica)
//! run of a study file, each single-threaded and deterministic from its
//! seed, spread over worker threads; a cooling estimator per run
//! ([`estimator`]) and means with standard errors per configuration
//! ([`aggregate`]).
//!
//! - [`prepare`]: every check before any run — the configurations'
//!   scenarios ([`crate::scenario::study`]), their rules (each distinct
//!   table built or loaded once), the fit window and the sample count.
//! - [`runs`]: one run, its folder, its hash and its resume.
//! - [`execute`]: all runs over `jobs` threads.
//! - [`report`]: study.json, study.csv, curves.csv and the printed table.

pub mod aggregate;
pub mod estimator;
pub mod execute;
pub mod report;
pub mod runs;
pub mod slurm;
pub mod theory;

use std::collections::HashMap;
use std::path::PathBuf;

pub use crate::format::round3;
use crate::rule::resolved::ResolvedRule;
use crate::scenario::study::{Configuration, PLACE_LENGTH, PLACE_SAMPLES, StudyPlan};
use crate::scenario::{self, RunLength, Scenario};
use crate::{Error, Result};

/// Fewest collisions per particle a run must be expected to have after
/// the fit window opens.
pub const MIN_COLLISIONS_IN_WINDOW: f64 = 0.5;
/// Fewest samples a fit window must hold.
pub const MIN_SAMPLES_IN_WINDOW: usize = 20;
/// Samples a study puts in the fit window when `run.samples` is not given.
pub const DEFAULT_SAMPLES_IN_WINDOW: usize = 200;

/// A configuration made ready to run: its rule resolved, its window and
/// theory computed.
pub struct Prepared {
    pub configuration: Configuration,
    pub rule: ResolvedRule,
    /// initial temperature T0, J.
    pub temperature: f64,
    /// Enskog collision frequency per particle at T0, 1/s.
    pub enskog_frequency: f64,
    /// contact time of a central collision at 2√(T0/m), s (None without
    /// a material).
    pub contact_time: Option<f64>,
    /// the fit window's start, s.
    pub t_skip: f64,
    /// statistics samples of each run.
    pub samples: usize,
    /// −d ln T/dC at C = 0 for the initial Maxwellian (None if a solver
    /// call outside the table failed).
    pub theory_zeta: Option<f64>,
}

impl Prepared {
    /// Theory's −d ln T/dt at t = 0, 1/s: ζ × ν(T0).
    pub fn theory_rate(&self) -> Option<f64> {
        self.theory_zeta.map(|z| z * self.enskog_frequency)
    }
}

/// A study ready to run: the plan and its configurations.
pub struct Study {
    pub plan: StudyPlan,
    pub prepared: Vec<Prepared>,
}

/// Read and check a study file and make every configuration ready: the
/// scenarios, the rules (`progress`: show table builds), the fit windows
/// (bad input if a window has fewer than [`MIN_COLLISIONS_IN_WINDOW`]
/// collisions per particle or [`MIN_SAMPLES_IN_WINDOW`] samples), and the
/// output folder. Nothing is run.
pub fn prepare(
    path: &std::path::Path,
    overrides: &[String],
    progress: Option<crate::rule::build::OnProgress>,
) -> Result<Study> {
    let plan = scenario::study::plan(path, overrides)?;
    // Every window first (cheap): bad input is found before any table is built.
    let windows = plan
        .configurations
        .iter()
        .map(|c| window(&plan, c))
        .collect::<Result<Vec<_>>>()?;
    let mut rules: HashMap<String, ResolvedRule> = HashMap::new();
    let mut prepared = Vec::with_capacity(plan.configurations.len());
    for (configuration, window) in plan.configurations.iter().zip(windows) {
        let s = &configuration.scenario;
        // Configurations that differ only in method share a rule.
        let key = format!(
            "{:?}|{:?}|{:e}|{:e}",
            s.rule,
            s.material,
            s.initial_temperature(),
            s.mass()
        );
        let rule = match rules.get(&key) {
            Some(rule) => rule.clone(),
            None => {
                let rule = crate::run::resolve_rule(s, progress)?;
                rules.insert(key, rule.clone());
                rule
            }
        };
        // DEM has no hard-sphere rule, so no theory of one.
        let theory_zeta = if s.method == scenario::Method::Dem {
            crate::dem::check_command(&s.dem)?;
            None
        } else {
            theory::cooling_per_collision(&rule, window.temperature, s.mass())
        };
        prepared.push(Prepared {
            configuration: configuration.clone(),
            rule,
            temperature: window.temperature,
            enskog_frequency: window.enskog_frequency,
            contact_time: window.contact_time,
            t_skip: window.t_skip,
            samples: window.samples,
            theory_zeta,
        });
    }
    crate::run::check_output(&plan.configurations[0].scenario)?;
    Ok(Study { plan, prepared })
}

/// A configuration's fit window and sample count.
struct Window {
    temperature: f64,
    enskog_frequency: f64,
    contact_time: Option<f64>,
    t_skip: f64,
    samples: usize,
}

/// The fit window of `configuration`: bad input if it holds fewer than
/// [`MIN_COLLISIONS_IN_WINDOW`] collisions per particle or
/// [`MIN_SAMPLES_IN_WINDOW`] samples.
fn window(plan: &StudyPlan, configuration: &Configuration) -> Result<Window> {
    let s = &configuration.scenario;
    let temperature = s.initial_temperature();
    let enskog_frequency = theory::enskog_frequency(s, temperature);
    let contact_time = theory::central_contact_time(s, temperature)?;
    let t_skip = plan.skip_contact_times * contact_time.unwrap_or(0.0);
    // Messages name the key's place, then the configuration.
    let label = scenario::study::configuration_label(
        &plan.grid,
        configuration.point,
        &plan.points[configuration.point],
        configuration.rule_index,
        &configuration.rule_kind,
        configuration.method.name(),
    );
    let at = |place: usize| format!("{} ({label})", configuration.places[place]);
    let skip_c = enskog_frequency * t_skip;
    // Collisions per particle expected after t_skip (Enskog at T0: the
    // gas cools, so this is an upper bound), and the fraction of the
    // run's sampling span inside the window.
    let (after, fraction) = match s.length {
        RunLength::CollisionsPerParticle(c) => ((c - skip_c).max(0.0), (1.0 - skip_c / c).max(0.0)),
        RunLength::Time(t) => (
            (enskog_frequency * (t - t_skip)).max(0.0),
            (1.0 - t_skip / t).max(0.0),
        ),
    };
    let window = format!(
        "the fit window opens at t_skip = {} × τ_c = {} s (C ≈ {})",
        round3(plan.skip_contact_times),
        round3(t_skip),
        round3(skip_c)
    );
    if after < MIN_COLLISIONS_IN_WINDOW {
        let advice = match s.length {
            RunLength::CollisionsPerParticle(_) => format!(
                "run.collisions_per_particle ≥ {}",
                round3(skip_c + MIN_COLLISIONS_IN_WINDOW)
            ),
            RunLength::Time(_) => format!(
                "run.time ≥ {} s",
                round3(t_skip + MIN_COLLISIONS_IN_WINDOW / enskog_frequency)
            ),
        };
        return Err(Error::input(format!(
            "{}: {window}, and the run leaves about {} collisions per particle after it (allowed ≥ {MIN_COLLISIONS_IN_WINDOW}): use {advice}, or a smaller study.fit.skip_contact_times",
            at(PLACE_LENGTH),
            round3(after)
        )));
    }
    let samples = if configuration.samples_given {
        s.samples
    } else {
        let wanted = (DEFAULT_SAMPLES_IN_WINDOW as f64 / fraction).ceil() as usize + 1;
        wanted.clamp(DEFAULT_SAMPLES_IN_WINDOW + 1, 100_000)
    };
    let in_window = ((samples - 1) as f64 * fraction).floor() as usize;
    if in_window < MIN_SAMPLES_IN_WINDOW {
        return Err(Error::input(format!(
            "{}: {window}; run.samples = {samples} puts about {in_window} samples after it (allowed ≥ {MIN_SAMPLES_IN_WINDOW}): use run.samples ≥ {}",
            at(PLACE_SAMPLES),
            (MIN_SAMPLES_IN_WINDOW as f64 / fraction).ceil() as usize + 1
        )));
    }
    Ok(Window {
        temperature,
        enskog_frequency,
        contact_time,
        t_skip,
        samples,
    })
}

/// One run of a study: a configuration's scenario with the replica's seed,
/// the study's sample count and the run's own folder.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// index into [`Study::prepared`].
    pub configuration: usize,
    pub replica: usize,
    /// `scene.seed + replica`.
    pub seed: u64,
    pub scenario: Scenario,
    /// the run's fully resolved scenario (TOML), as written into its folder.
    pub text: String,
    /// FNV-1a 64 of `text` less `output.dir`, and the program version (hex).
    pub hash: String,
    /// `<output.dir>/runs/<configuration>/replica-<r>`.
    pub folder: PathBuf,
}

impl Study {
    /// Every run, configuration-major, replicas in order.
    pub fn runs(&self) -> Result<Vec<RunSpec>> {
        let mut out = Vec::new();
        for (c, p) in self.prepared.iter().enumerate() {
            for replica in 0..self.plan.replicas {
                out.push(runs::spec(&self.plan, c, p, replica)?);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn messages_round_to_three_digits() {
        assert_eq!(super::round3(0.6000000000000001), "0.6");
        assert_eq!(super::round3(0.016_987), "0.017");
        assert_eq!(super::round3(1234.7), "1235");
        assert_eq!(super::round3(2.0), "2");
    }
}
