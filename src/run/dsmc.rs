//! Running a scenario with the DSMC sampler (`scene.kind = "dsmc"`) and
//! writing its outputs: the same CSV as the engine, the same summary keys
//! less those without meaning in a homogeneous gas of velocities only
//! ([`ABSENT_KEYS`]).

use std::time::Instant;

use glam::DVec3;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

use crate::dsmc::kernel::constant_outgoing;
use crate::dsmc::{Dsmc, DsmcGeometry, DsmcRule};
use crate::observe::summary::{collisions_per_particle, per_second};
use crate::observe::{self, Summary, TimeSeries};
use crate::rule::resolved::{ResolvedRule, rule_echo};
use crate::scenario::{InitialState, RunLength, Scenario};
use crate::theory::gas;
use crate::{Error, Result};

/// Summary keys that a DSMC run does not report: there are no positions
/// (`min_separation`), no events, cell crossings or stale predictions, and
/// no TC model (refused for DSMC). `pressure` is left out too: DSMC
/// samples collisions, not the collisional momentum transfer across
/// distance σ, and a number computed from the Enskog formula would be
/// theory, not a measurement.
pub const ABSENT_KEYS: &[&str] = &[
    "min_separation",
    "pressure",
    "events",
    "cell_crossings",
    "stale_events",
    "tc_collisions",
];

/// A DSMC run's results.
pub struct DsmcOutcome {
    pub summary: Summary,
    pub series: TimeSeries,
    /// candidate pairs drawn (accepted ones are `summary.collisions`).
    pub candidates: u64,
    /// collisions outside the rule table (direct solver calls).
    pub table_misses: u64,
}

/// A [`ResolvedRule`] as a [`DsmcRule`]: counts table misses and keeps the
/// first failure of a fallback solver call (the collision is then left
/// unchanged and the run reports the error when the current stretch ends).
pub struct ResolvedDsmcRule<'a> {
    pub rule: &'a ResolvedRule,
    pub table_misses: u64,
    pub error: Option<Error>,
}

impl DsmcRule for ResolvedDsmcRule<'_> {
    #[inline]
    fn outgoing(&mut self, e: f64, v: f64) -> [f64; 2] {
        match self.rule.outgoing(e, v) {
            Ok(o) => {
                self.table_misses += u64::from(o.table_miss);
                o.velocity
            }
            Err(err) => {
                if self.error.is_none() {
                    self.error = Some(err);
                }
                [-(1.0 - e * e).max(0.0).sqrt(), e]
            }
        }
    }
}

/// Run a validated DSMC scenario with its resolved `rule` (the constant
/// rule gets a specialised inner loop).
pub fn simulate_dsmc_with_rule(
    scenario: &Scenario,
    rule: &ResolvedRule,
    progress: &mut dyn FnMut(f64),
) -> Result<DsmcOutcome> {
    let mut outcome = if let ResolvedRule::Constant { restitution, .. } = rule {
        let eps = *restitution;
        let mut map = |e: f64, _v: f64| constant_outgoing(eps, e);
        simulate_dsmc(scenario, &mut map, &mut |_| None, progress)?
    } else {
        let mut map = ResolvedDsmcRule {
            rule,
            table_misses: 0,
            error: None,
        };
        let mut outcome = simulate_dsmc(scenario, &mut map, &mut |m| m.error.take(), progress)?;
        outcome.table_misses = map.table_misses;
        outcome.summary.table_misses = Some(map.table_misses);
        outcome
    };
    outcome.summary.rule = rule_echo(rule);
    outcome.summary.material = scenario
        .material
        .as_ref()
        .map(crate::rule::resolved::material_echo);
    Ok(outcome)
}

impl DsmcOutcome {
    /// `summary.json` text: [`Summary`] without [`ABSENT_KEYS`], plus
    /// `method` = "dsmc", `candidate_pairs` and `table_misses`.
    pub fn summary_json(&self) -> String {
        let mut value = serde_json::to_value(&self.summary).expect("a summary serialises");
        let object = value.as_object_mut().expect("a summary is an object");
        for key in ABSENT_KEYS {
            object.remove(*key);
        }
        object.insert("method".into(), "dsmc".into());
        object.insert("candidate_pairs".into(), self.candidates.into());
        object.insert("table_misses".into(), self.table_misses.into());
        serde_json::to_string_pretty(&value).expect("JSON value serialises") + "\n"
    }
}

/// Initial velocities of a DSMC scene: Maxwellian with zero momentum and
/// exactly the scenario's temperature (from its seed), or the state file's.
pub fn initial_velocities(scenario: &Scenario) -> Vec<DVec3> {
    match &scenario.initial {
        InitialState::Generated { temperature } => {
            let mut rng = Pcg64::seed_from_u64(scenario.seed);
            let n = scenario.particles;
            let mut v: Vec<DVec3> = (0..n)
                .map(|_| {
                    DVec3::new(
                        StandardNormal.sample(&mut rng),
                        StandardNormal.sample(&mut rng),
                        StandardNormal.sample(&mut rng),
                    )
                })
                .collect();
            let mean = v.iter().copied().sum::<DVec3>() / n as f64;
            let mut c2 = 0.0;
            for x in &mut v {
                *x -= mean;
                c2 += x.length_squared();
            }
            if n > 1 && c2 > 0.0 {
                let scale = (3.0 * temperature * n as f64 / (scenario.mass() * c2)).sqrt();
                for x in &mut v {
                    *x *= scale;
                }
            }
            v
        }
        InitialState::File { velocities, .. } => velocities.clone(),
    }
}

/// The rate geometry of a scenario: σ, m, V and the Carnahan–Starling g2
/// at its packing fraction (Enskog time scale, theory::gas).
pub fn geometry(scenario: &Scenario) -> DsmcGeometry {
    DsmcGeometry {
        sigma: scenario.diameter(),
        mass: scenario.mass(),
        volume: scenario.box_edge.powi(3),
        g2: gas::carnahan_starling_g2(scenario.packing_fraction),
    }
}

/// Run a validated DSMC scenario under `rule`; the sampler's seed is
/// derived from the scenario seed (the initial velocities use the seed
/// itself). `failure` is asked after each stretch between samples whether
/// the rule failed (then the run ends with that error). `progress`
/// receives the fraction done.
pub fn simulate_dsmc<R: DsmcRule>(
    scenario: &Scenario,
    rule: &mut R,
    failure: &mut dyn FnMut(&mut R) -> Option<Error>,
    progress: &mut dyn FnMut(f64),
) -> Result<DsmcOutcome> {
    let wall = Instant::now();
    let velocities = initial_velocities(scenario);
    let n = velocities.len();
    let mass = scenario.mass();
    let mut dsmc = Dsmc::new(
        &velocities,
        geometry(scenario),
        scenario.seed ^ 0x9e37_79b9_7f4a_7c15,
    );
    drop(velocities);
    let samples = scenario.samples.max(2);
    let mut series = TimeSeries::default();
    let mut sample_seconds = 0.0;
    let take = |dsmc: &Dsmc, series: &mut TimeSeries| {
        let start = Instant::now();
        let moments = observe::measure(&dsmc.velocities(), mass);
        series.push(dsmc.time, moments, dsmc.counters.collisions, n, f64::NAN);
        start.elapsed().as_secs_f64()
    };
    sample_seconds += take(&dsmc, &mut series);
    let loop_start = Instant::now();
    for k in 1..samples {
        match scenario.length {
            RunLength::CollisionsPerParticle(c) => {
                let total = RunLength::collisions(c, n);
                let target = (total as u128 * k as u128).div_ceil((samples - 1) as u128) as u64;
                dsmc.advance(rule, target, f64::INFINITY);
            }
            RunLength::Time(t) => {
                let due = if k == samples - 1 {
                    t
                } else {
                    t * k as f64 / (samples - 1) as f64
                };
                dsmc.advance(rule, u64::MAX, due);
            }
        }
        if let Some(err) = failure(rule) {
            return Err(err);
        }
        sample_seconds += take(&dsmc, &mut series);
        progress(k as f64 / (samples - 1) as f64);
    }
    let loop_seconds = (loop_start.elapsed().as_secs_f64() - sample_seconds).max(0.0);
    let wall_seconds = wall.elapsed().as_secs_f64();
    let first = *series
        .rows
        .first()
        .ok_or_else(|| Error::internal("DSMC run produced no samples"))?;
    let last = *series.rows.last().expect("non-empty");
    let counters = dsmc.counters;
    let summary = Summary {
        collisions: counters.collisions,
        collisions_per_particle: collisions_per_particle(counters.collisions, n),
        simulated_time: dsmc.time,
        wall_seconds,
        collisions_per_second: per_second(counters.collisions, loop_seconds),
        temperature_initial: first.temperature,
        temperature_final: last.temperature,
        kinetic_energy_initial: first.kinetic_energy,
        kinetic_energy_final: last.kinetic_energy,
        energy_dissipated: counters.energy_dissipated,
        momentum_error: last.momentum_error,
        a2: last.a2,
        eccentricity_histogram: counters.eccentricity_histogram.to_vec(),
        bytes_per_particle: dsmc.bytes_per_particle(),
        // DSMC collisions are instantaneous: no contacts, no conflicts, no
        // positions (no smallest separation, no collisional pressure).
        ..Summary::of_scene(
            n,
            scenario.box_edge,
            scenario.packing_fraction,
            scenario.seed,
        )
    };
    Ok(DsmcOutcome {
        summary,
        series,
        candidates: counters.candidates,
        table_misses: 0,
    })
}

/// Write `timeseries.csv` and `summary.json`, each atomically.
pub fn write_dsmc_outputs(scenario: &Scenario, outcome: &DsmcOutcome) -> Result<()> {
    let dir = &scenario.output_dir;
    observe::write_atomically(
        &dir.join("timeseries.csv"),
        outcome.series.to_csv().as_bytes(),
    )?;
    observe::write_atomically(&dir.join("summary.json"), outcome.summary_json().as_bytes())
}
