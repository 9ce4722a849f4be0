//! The event engine's set-ups: a lattice gas of unit spheres with defaults
//! ([`UnitGas`]), the event-storm criteria the tests use, runs without
//! observers, and the geometric rule's coarse tables with their solver
//! fallback.

use std::sync::Arc;
use std::time::Duration;

use edgas::contact::{NormalLaw, Pair, SolverOptions};
use edgas::engine::cells::CellGrid;
use edgas::engine::queue::Scheduler;
use edgas::engine::{
    CollisionRule, ConstantRestitution, Engine, GeometricRule, Observer, RunPlan, RunReport,
    StopAt, StormCriterion, SystemGeometry,
};
use edgas::rule::resolved::Fallback;
use edgas::rule::{BuildOptions, RuleTable, build};
use glam::DVec3;

/// No event-storm stop: no particle reaches u32::MAX collisions in a
/// window of 1 s.
pub const NO_STORM: StormCriterion = StormCriterion {
    window: 1.0,
    collisions: u32::MAX,
};

/// The documented criterion's count: an event storm is more than 10⁴
/// collisions of one particle within `window` (s).
pub fn storm(window: f64) -> StormCriterion {
    StormCriterion {
        window,
        collisions: 10_000,
    }
}

/// A gas of `n` unit spheres (σ = 1 m, m = 1 kg, T = 1 J) on lattice sites
/// at packing fraction `phi` (`edgas::run::placement::unit_sphere_gas`),
/// and the engine that runs it. Defaults: seed 1, no event-storm stop
/// ([`NO_STORM`]), the engine's own cells, no melting.
#[derive(Clone, Copy, Debug)]
pub struct UnitGas {
    /// The number of spheres.
    pub n: usize,
    /// The packing fraction.
    pub phi: f64,
    seed: u64,
    storm: StormCriterion,
    cells: Option<usize>,
    melt: u64,
}

impl UnitGas {
    /// `n` spheres at `phi`, with the defaults.
    pub fn new(n: usize, phi: f64) -> Self {
        UnitGas {
            n,
            phi,
            seed: 1,
            storm: NO_STORM,
            cells: None,
            melt: 0,
        }
    }

    /// The seed of the placement and the velocities.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The event-storm criterion of the engine.
    pub fn storm(mut self, storm: StormCriterion) -> Self {
        self.storm = storm;
        self
    }

    /// `per_axis` cells per axis instead of the engine's own choice.
    pub fn cells(mut self, per_axis: usize) -> Self {
        self.cells = Some(per_axis);
        self
    }

    /// Melt the lattice before the engine is handed over: `per_particle`
    /// collisions per particle (`per_particle × n / 2` in all) run by the
    /// engine itself, under its own rule, with 2 samples.
    pub fn melted(mut self, per_particle: u64) -> Self {
        self.melt = per_particle;
        self
    }

    /// The lattice state: geometry, positions and velocities.
    pub fn lattice(&self) -> (SystemGeometry, Vec<DVec3>, Vec<DVec3>) {
        edgas::run::placement::unit_sphere_gas(self.n, self.phi, self.seed)
    }

    /// The engine of this gas under `rule`, melted if asked for.
    pub fn engine<R: CollisionRule>(&self, rule: R) -> Engine<R> {
        let (geometry, positions, velocities) = self.lattice();
        let mut engine = match self.cells {
            None => Engine::new(&positions, &velocities, geometry, rule, self.storm),
            Some(k) => Engine::with_cells(&positions, &velocities, geometry, rule, self.storm, k),
        }
        .unwrap();
        self.melt(&mut engine);
        engine
    }

    /// [`UnitGas::engine`] with the scheduler `Q` (cells: as asked for, or
    /// `CellGrid::cells_per_axis`, the grid of a rule without delayed
    /// releases).
    pub fn engine_on<R: CollisionRule, Q: Scheduler>(&self, rule: R) -> Engine<R, Q> {
        let (geometry, positions, velocities) = self.lattice();
        let per_axis = self.cells.unwrap_or_else(|| {
            CellGrid::cells_per_axis(geometry.box_edge, geometry.diameter, self.n).unwrap()
        });
        let mut engine = Engine::<R, Q>::build(
            &positions,
            &velocities,
            geometry,
            rule,
            self.storm,
            per_axis,
        )
        .unwrap();
        self.melt(&mut engine);
        engine
    }

    /// The engine of this gas under the elastic constant rule (ε = 1, no
    /// TC model).
    pub fn elastic(&self) -> Engine<ConstantRestitution> {
        self.engine(ConstantRestitution::new(1.0, 0.0, self.n))
    }

    /// The state (geometry, positions, velocities) after the melting: the
    /// lattice, melted by the elastic engine; for an engine of another
    /// rule that starts from a melted gas.
    pub fn melted_state(&self) -> (SystemGeometry, Vec<DVec3>, Vec<DVec3>) {
        let geometry = self.lattice().0;
        let engine = self.elastic();
        (geometry, engine.positions(), engine.velocities())
    }

    fn melt<R: CollisionRule, Q: Scheduler>(&self, engine: &mut Engine<R, Q>) {
        if self.melt > 0 {
            run(engine, StopAt::Collisions(self.melt * self.n as u64 / 2), 2);
        }
    }
}

/// Run `engine` until `stop` with `samples` samples, no observers, no stop
/// flag: its report.
pub fn run<R: CollisionRule, Q: Scheduler>(
    engine: &mut Engine<R, Q>,
    stop: StopAt,
    samples: usize,
) -> RunReport {
    run_observed(engine, stop, samples, &mut [])
}

/// [`run`] with `observers`.
pub fn run_observed<R: CollisionRule, Q: Scheduler>(
    engine: &mut Engine<R, Q>,
    stop: StopAt,
    samples: usize,
    observers: &mut [&mut dyn Observer],
) -> RunReport {
    let plan = RunPlan { stop, samples };
    engine.run(&plan, observers, None, &mut |_| {}).unwrap()
}

/// The event loop's time (`RunReport::loop_seconds`, sampling excluded) of
/// `iterations` runs of `collisions` each, 2 samples per run: a
/// benchmark's measurement.
pub fn loop_time<R: CollisionRule, Q: Scheduler>(
    engine: &mut Engine<R, Q>,
    collisions: u64,
    iterations: u64,
) -> Duration {
    let mut seconds = 0.0;
    for _ in 0..iterations {
        seconds += run(engine, StopAt::Collisions(collisions), 2).loop_seconds;
    }
    Duration::from_secs_f64(seconds)
}

/// The contact solver as the fallback of a geometric rule for `law` and
/// `pair`: default solver options, the low-speed limit below the table.
pub fn fallback(pair: Pair, law: NormalLaw) -> Fallback {
    Fallback {
        pair,
        law,
        options: SolverOptions::default(),
        use_low_speed_limit: true,
    }
}

/// A coarse table of `law` for `pair`: a fixed 6 × 6 nodes per binade over
/// `speeds` (m/s), its accuracy not what the callers test.
pub fn coarse_table(pair: &Pair, law: &NormalLaw, speeds: (f64, f64)) -> RuleTable {
    let mut options = BuildOptions::new(speeds.0, speeds.1);
    options.resolution = Some((6, 6));
    build(pair, law, &options, None).unwrap()
}

/// The geometric rule of [`coarse_table`] with the solver [`fallback`].
pub fn coarse_rule(pair: Pair, law: NormalLaw, speeds: (f64, f64)) -> GeometricRule {
    let table = Arc::new(coarse_table(&pair, &law, speeds));
    GeometricRule::new(table, fallback(pair, law))
}
