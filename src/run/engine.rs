//! Running a scenario with the event engine and writing its outputs.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use glam::DVec3;
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::engine::{
    CentralRule, CollisionRule, ConstantRestitution, Engine, GeometricRule, RunPlan, StopAt,
    StopReason, StormCriterion, SystemGeometry,
};
use crate::observe::summary::{collisions_per_particle, per_second, pressure};
use crate::observe::{self, Summary, TimeSeries};
use crate::rule::resolved::{self, ResolvedRule};
use crate::scenario::{InitialState, Placement, RunLength, Scenario};
use crate::theory::gas;
use crate::{Error, Result};

/// Collisions of one particle within one initial mean free time that mark
/// an event storm (inelastic collapse). In a normal gas a particle collides
/// about once per mean free time; 10⁴ is far outside any fluctuation.
pub const STORM_COLLISIONS: u32 = 10_000;

/// The result of a run, ready to be written.
pub struct RunOutcome {
    pub summary: Summary,
    pub series: TimeSeries,
    /// final positions (wrapped into [0, L)³) and velocities.
    pub positions: Vec<DVec3>,
    pub velocities: Vec<DVec3>,
    pub stop: StopReason,
    /// initial mean free time 1/ν(T0) (Enskog), s: the storm window.
    pub mean_free_time: f64,
}

/// The initial particle state of a scenario (generated from its seed, or
/// the state file). A random placement that fails (not expected below
/// [`crate::scenario::initial::RANDOM_PLACEMENT_MAX`]) is an internal error.
pub fn initial_state(scenario: &Scenario) -> Result<(Vec<DVec3>, Vec<DVec3>)> {
    match &scenario.initial {
        InitialState::Generated { temperature } if scenario.placement == Placement::Random => {
            let mut rng = Pcg64::seed_from_u64(scenario.seed);
            let positions = super::placement::random_positions(
                scenario.particles,
                scenario.diameter(),
                scenario.box_edge,
                &mut rng,
            )
            .map_err(|e| Error::internal(format!("{}: initial.placement: {e}", scenario.file)))?;
            let velocities = super::placement::maxwellian_velocities(
                scenario.particles,
                scenario.mass(),
                *temperature,
                &mut rng,
            );
            Ok((positions, velocities))
        }
        InitialState::Generated { temperature } => {
            let mut rng = Pcg64::seed_from_u64(scenario.seed);
            Ok(super::placement::generate(
                scenario.particles,
                scenario.diameter(),
                scenario.box_edge,
                scenario.mass(),
                *temperature,
                &mut rng,
            ))
        }
        InitialState::File {
            positions,
            velocities,
            ..
        } => Ok((positions.clone(), velocities.clone())),
    }
}

/// Run a validated scenario (its rule resolved first, see
/// [`super::resolve_rule`]). `stop` ends the run cleanly when raised;
/// `progress` receives the fraction done.
pub fn simulate(
    scenario: &Scenario,
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutcome> {
    let rule = super::resolve_rule(scenario, None)?;
    simulate_with_rule(scenario, &rule, stop, progress)
}

/// Run a validated scenario with its resolved `rule`.
pub fn simulate_with_rule(
    scenario: &Scenario,
    rule: &ResolvedRule,
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutcome> {
    simulate_logged(scenario, rule, None, stop, progress).map(|(outcome, _)| outcome)
}

/// [`simulate_with_rule`] writing an MCAP log as it goes (see
/// [`super::logging::RunLogging`]); returns the sampled collisions too
/// (empty without a log), for [`crate::observe::mcap_run::RunLog::finish`].
pub fn simulate_logged(
    scenario: &Scenario,
    rule: &ResolvedRule,
    logging: Option<&super::logging::RunLogging>,
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<(
    RunOutcome,
    Vec<crate::observe::mcap_records::CollisionRecord>,
)> {
    let n = scenario.particles;
    match rule {
        ResolvedRule::Constant { restitution, tc } => run_engine(
            scenario,
            rule,
            ConstantRestitution::new(*restitution, *tc, n),
            logging,
            stop,
            progress,
        ),
        ResolvedRule::Central { curve, tc } => run_engine(
            scenario,
            rule,
            CentralRule::new(curve.clone(), *tc, n),
            logging,
            stop,
            progress,
        ),
        ResolvedRule::Geometric { table, fallback } => run_engine(
            scenario,
            rule,
            GeometricRule::new(table.clone(), fallback.clone()),
            logging,
            stop,
            progress,
        ),
        ResolvedRule::NormalOnly { .. } => Err(Error::input(format!(
            "{}: rule.kind: {}",
            scenario.file,
            crate::scenario::rule_section::NORMAL_ONLY_IN_ENGINE
        ))),
    }
}

fn run_engine<R: CollisionRule>(
    scenario: &Scenario,
    resolved_rule: &ResolvedRule,
    rule: R,
    logging: Option<&super::logging::RunLogging>,
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(f64),
) -> Result<(
    RunOutcome,
    Vec<crate::observe::mcap_records::CollisionRecord>,
)> {
    let wall = Instant::now();
    let (positions, velocities) = initial_state(scenario)?;
    let n = positions.len();
    let mass = scenario.mass();
    let sigma = scenario.diameter();
    let t0 = observe::measure(&velocities, mass).temperature;
    let g2 = gas::carnahan_starling_g2(scenario.packing_fraction);
    let nu0 = gas::enskog_collision_frequency(g2, scenario.number_density(), sigma, t0, mass);
    let mean_free_time = if nu0 > 0.0 { 1.0 / nu0 } else { f64::INFINITY };
    let geometry = SystemGeometry {
        box_edge: scenario.box_edge,
        diameter: sigma,
        mass,
    };
    let storm = StormCriterion {
        window: mean_free_time,
        collisions: STORM_COLLISIONS,
    };
    let mut engine = Engine::new(&positions, &velocities, geometry, rule, storm)?;
    drop((positions, velocities)); // the engine holds its own copy
    let plan = RunPlan {
        stop: match scenario.length {
            RunLength::CollisionsPerParticle(c) => StopAt::Collisions(RunLength::collisions(c, n)),
            RunLength::Time(t) => StopAt::Time(t),
        },
        samples: scenario.samples,
    };
    // light samples: O(1) each between the full first and last
    let mut series = TimeSeries::light();
    let report = match logging {
        None => engine.run(&plan, &mut [&mut series], stop, progress)?,
        Some(logging) => {
            if let Some(sampling) = logging.collision_sampling(scenario) {
                engine.watch_collisions(Box::new(sampling));
            }
            let (mut frames, mut stats) = (logging.log.frames(), logging.log.stats());
            engine.run_with_frames(
                &plan,
                logging.frames,
                &mut [&mut frames],
                &mut [&mut series, &mut stats],
                stop,
                progress,
            )?
        }
    };
    let collisions = super::logging::sampled_collisions(engine.take_collision_watcher());
    if let Some(e) = engine.rule().failure() {
        return Err(Error::internal(format!("collision rule: {e}")));
    }
    let wall_seconds = wall.elapsed().as_secs_f64();

    let first = *series
        .rows
        .first()
        .ok_or_else(|| Error::internal("run produced no samples"))?;
    let last = *series.rows.last().expect("non-empty");
    let mean_temperature =
        series.rows.iter().map(|r| r.temperature).sum::<f64>() / series.rows.len() as f64;
    let volume = scenario.box_edge.powi(3);
    let duration = report.final_time;
    let counters = &report.counters;
    let summary = Summary {
        stop_reason: match report.stop {
            StopReason::Completed => "completed",
            StopReason::EventStorm { .. } => "event_storm",
            StopReason::Interrupted => "interrupted",
        }
        .to_string(),
        collisions: counters.collisions,
        collisions_per_particle: collisions_per_particle(counters.collisions, n),
        events: counters.events,
        cell_crossings: counters.crossings,
        stale_events: counters.stale,
        simulated_time: duration,
        wall_seconds,
        collisions_per_second: per_second(counters.collisions, report.loop_seconds),
        temperature_initial: first.temperature,
        temperature_final: last.temperature,
        kinetic_energy_initial: first.kinetic_energy,
        kinetic_energy_final: last.kinetic_energy,
        energy_dissipated: counters.energy_dissipated,
        momentum_error: last.momentum_error,
        // over the samples that took it (the full ones; NaN at light ones)
        min_separation: series
            .rows
            .iter()
            .map(|r| r.min_separation)
            .filter(|s| !s.is_nan())
            .fold(f64::INFINITY, f64::min),
        pressure: pressure(n, mean_temperature, counters.virial, duration, volume),
        a2: last.a2,
        tc_collisions: counters.tc_collisions,
        eccentricity_histogram: counters.eccentricity_histogram.to_vec(),
        bytes_per_particle: engine.bytes_per_particle(),
        contacts: R::DELAYED.then_some(counters.contacts),
        conflicts: R::DELAYED.then_some(counters.conflicts),
        conflict_fraction: R::DELAYED.then(|| {
            if counters.contacts > 0 {
                counters.conflicts as f64 / counters.contacts as f64
            } else {
                0.0
            }
        }),
        table_misses: R::DELAYED.then_some(counters.table_misses),
        rule: resolved::rule_echo(resolved_rule),
        material: scenario.material.as_ref().map(resolved::material_echo),
        ..Summary::of_scene(
            n,
            scenario.box_edge,
            scenario.packing_fraction,
            scenario.seed,
        )
    };
    let positions = engine.positions();
    Ok((
        RunOutcome {
            summary,
            series,
            positions,
            velocities: engine.velocities(),
            stop: report.stop,
            mean_free_time,
        },
        collisions,
    ))
}

/// Write `timeseries.csv`, `summary.json` and (if asked) the final state,
/// each atomically.
pub fn write_outputs(scenario: &Scenario, outcome: &RunOutcome) -> Result<()> {
    let dir = &scenario.output_dir;
    observe::write_atomically(
        &dir.join("timeseries.csv"),
        outcome.series.to_csv().as_bytes(),
    )?;
    observe::write_atomically(
        &dir.join("summary.json"),
        outcome.summary.to_json().as_bytes(),
    )?;
    if let Some(path) = &scenario.final_state {
        observe::write_atomically(
            path,
            observe::write_state_csv(&outcome.positions, &outcome.velocities).as_bytes(),
        )?;
    }
    Ok(())
}
