//! The MCAP log of a scenario run (`output.mcap`): opening it before the
//! run, its time scale, metadata and attachments (README, "MCAP trajectory
//! logs").
//!
//! Time scale: [`LogOptions::for_run`] needs the planned duration. A run
//! that stops at a simulated time knows it; one that stops on
//! `collisions_per_particle` gets an estimate from Haff's law per collision
//! ([`gas::haff_time_of_collisions`], a2 of van Noije–Ernst, the Enskog
//! collision frequency at T0). The estimate only sets the power of ten of
//! the log time: frames of such a run are scheduled on collision counts,
//! like its statistics samples, so they do not depend on it, and a run that
//! lasts longer than estimated (TC model, clustering) still logs every
//! record; its log times fail only beyond 2^32 s of log time, at least 42
//! times the estimate (see [`crate::observe::mcap_time`]).

use crate::engine::CollisionWatcher;
use crate::observe::mcap_log::{LogOptions, McapLog, RunMetadata, Topic};
use crate::observe::mcap_records::CollisionRecord;
use crate::observe::mcap_run::{CollisionSampling, RunLog, fnv1a_hex};
use crate::rule::resolved::RuleSpec;
use crate::scenario::{InitialState, RunLength, Scenario};
use crate::theory::gas;
use crate::{Result, observe};

/// Longest planned duration handed to the time scale, s (a run far past
/// any physical cooling, e.g. ε = 0 and C = 10^9).
pub const MAX_PLANNED_DURATION: f64 = 1e40;

/// Added to the run's seed to seed the collision sampler.
pub const COLLISION_SAMPLER_SEED_OFFSET: u64 = 0x6d63_6170; // "mcap"

/// The open log of a run and what the engine needs to feed it.
pub struct RunLogging {
    /// the log and its observers.
    pub log: RunLog,
    /// `/spheres` frames over the run (0 when `/spheres` is not recorded).
    pub frames: usize,
    collisions_sampled: usize,
}

impl RunLogging {
    /// Create the scenario's log (none without `output.mcap`) and write its
    /// metadata, the scenario as run, `rule_table_provenance` (the JSON
    /// provenance of a rule table, when the rule uses one: the hook for
    /// table rules) and the box. Call after validation and
    /// [`super::check_output`], before any work: an unwritable path is an
    /// input error (exit status 2).
    pub fn open(scenario: &Scenario, rule_table_provenance: Option<&str>) -> Result<Option<Self>> {
        let Some(output) = &scenario.mcap else {
            return Ok(None);
        };
        let records = output.frames.max(scenario.samples) as u64;
        let mut options = LogOptions::for_run(planned_duration(scenario), records)?;
        options.topics = if output.collisions_sampled == 0 {
            output.topics.without(Topic::Collisions)
        } else {
            output.topics
        };
        let log = McapLog::create(&output.path, &options)?;
        let mut log = RunLog::new(log, scenario.radius, scenario.tc() > 0.0);
        if matches!(scenario.rule, RuleSpec::Geometric { .. }) {
            log = log.with_contact_conflicts();
        }
        let rule = rule_description(scenario);
        let material = format!(
            "radius={:?} m density={:?} kg/m^3 (no [material] section)",
            scenario.radius, scenario.density
        );
        log.write_preamble(
            &RunMetadata {
                program_version: env!("CARGO_PKG_VERSION"),
                scenario_hash: &fnv1a_hex(scenario.text_as_run.as_bytes()),
                seed: scenario.seed,
                rule: &rule,
                material: &material,
            },
            &scenario.text_as_run,
            rule_table_provenance,
            scenario.box_edge,
        )?;
        Ok(Some(RunLogging {
            log,
            frames: if options.topics.contains(Topic::Spheres) {
                output.frames
            } else {
                0
            },
            collisions_sampled: output.collisions_sampled,
        }))
    }

    /// The collision sampler for the engine (none when nothing is sampled,
    /// so the engine pays one branch per collision).
    pub fn collision_sampling(&self, scenario: &Scenario) -> Option<CollisionSampling> {
        (self.collisions_sampled > 0).then(|| {
            CollisionSampling::new(
                self.collisions_sampled,
                scenario.seed.wrapping_add(COLLISION_SAMPLER_SEED_OFFSET),
                scenario.rule.kind(),
            )
        })
    }

    /// Write the sampled collisions and close the log (marked interrupted
    /// after a signal).
    pub fn finish(self, collisions: Vec<CollisionRecord>, interrupted: bool) -> Result<()> {
        self.log.finish(collisions, interrupted)
    }
}

/// The records of the engine's collision watcher, if it was ours.
pub fn sampled_collisions(watcher: Option<Box<dyn CollisionWatcher>>) -> Vec<CollisionRecord> {
    watcher
        .and_then(|w| w.into_any().downcast::<CollisionSampling>().ok())
        .map(|sampling| sampling.into_records())
        .unwrap_or_default()
}

/// The rule as the metadata names it, e.g. `constant eps=0.9 tc=0`.
pub fn rule_description(scenario: &Scenario) -> String {
    match scenario.rule {
        RuleSpec::Constant {
            restitution,
            tc,
            from_central: false,
        } => format!("constant eps={restitution:?} tc={tc:?}"),
        _ => format!("{} tc={:?}", scenario.rule.kind(), scenario.tc()),
    }
}

/// The run's duration (s): `run.time`, or for a run on
/// `collisions_per_particle` the Haff estimate (module documentation);
/// one initial mean free time for C = 0, 1 s for a gas that cannot collide.
pub fn planned_duration(scenario: &Scenario) -> f64 {
    let c = match scenario.length {
        RunLength::Time(t) => return t,
        RunLength::CollisionsPerParticle(c) => c,
    };
    let mass = scenario.mass();
    let t0 = match &scenario.initial {
        InitialState::Generated { temperature } => *temperature,
        InitialState::File { velocities, .. } => observe::measure(velocities, mass).temperature,
    };
    let g2 = gas::carnahan_starling_g2(scenario.packing_fraction);
    let nu0 = gas::enskog_collision_frequency(
        g2,
        scenario.number_density(),
        scenario.diameter(),
        t0,
        mass,
    );
    if !(nu0.is_finite() && nu0 > 0.0) {
        return 1.0;
    }
    let a2 = gas::van_noije_ernst_a2(scenario.nominal_restitution());
    let estimate = if c > 0.0 {
        gas::haff_time_of_collisions(c, scenario.nominal_restitution(), a2, nu0)
    } else {
        1.0 / nu0
    };
    if estimate.is_finite() && estimate > 0.0 {
        estimate.min(MAX_PLANNED_DURATION)
    } else {
        MAX_PLANNED_DURATION
    }
}
