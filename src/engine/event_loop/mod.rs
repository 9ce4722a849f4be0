//! The event loop: pop the earliest particle event, discard it if stale,
//! stream the particle(s) to it, run it, re-predict.
//!
//! - this module: the engine's state, its construction and accessors;
//! - `run.rs`: the run loop, the [`PairEvent`]s it tells apart, the
//!   sample and frame [`Schedule`]s and the stop-and-progress [`Poller`];
//! - `sample.rs`: samples and frames (snapshots for observers);
//! - `flight.rs`: predictions, cell crossings and collisions of free
//!   particles (every rule; all there is under the instantaneous rules);
//! - `delayed/`: held pairs under a delayed (geometric) rule — the record
//!   and its bounds, scans against members, a hold's start, conflicts and
//!   releases (docs/geometric-rule.md).

mod delayed;
mod flight;
mod run;
mod sample;

use glam::DVec3;

use super::cells::{CellGrid, lists};
use super::collision_rule::CollisionRule;
use super::hold_grid::HoldGrid;
use super::observer::{CollisionWatcher, Counters};
use super::queue::Scheduler;
use super::state::{NONE, Particles};
use crate::observe::{Moments, VelocitySums, measure};
use crate::pages::PageVec;
pub use delayed::{DELAYED_CELL_EDGE, member_bound};
use delayed::{Hold, NO_HOLD, delayed_cells_per_axis};
pub use run::{PairEvent, Poller, RunPlan, RunReport, Schedule, StopAt, StopReason};

const NO_PARTNER: u32 = NONE;

/// Wrap a coordinate that is at most one box edge outside into `[0, L)`.
pub fn wrap(x: f64, box_edge: f64) -> f64 {
    let mut y = x;
    if y < 0.0 {
        y += box_edge;
    }
    if y >= box_edge {
        y -= box_edge;
    }
    if (0.0..box_edge).contains(&y) { y } else { 0.0 }
}

/// Fixed parameters of a hard-sphere system in a periodic cube.
#[derive(Clone, Copy, Debug)]
pub struct SystemGeometry {
    /// cube edge L, m.
    pub box_edge: f64,
    /// sphere diameter σ, m.
    pub diameter: f64,
    /// particle mass, kg.
    pub mass: f64,
}

/// Event-storm criterion: the run stops if one particle collides more than
/// `collisions` times within `window` seconds (inelastic collapse).
#[derive(Clone, Copy, Debug)]
pub struct StormCriterion {
    /// s; the scenario uses one initial mean free time 1/ν(T0).
    pub window: f64,
    /// collisions of one particle within the window; default 10⁴.
    pub collisions: u32,
}

/// The event bookkeeping of one particle, in one 64-byte record (one cache
/// line per touched particle instead of several arrays): its next event
/// — the best pair-event candidate (a collision, or under a delayed rule
/// a hold's start, a conflict or a release: [`PairEvent`], told when it is
/// run) and the cell crossing (absolute times, s; the queue key is the
/// earlier of the two) — the times it leaves its cell along each axis,
/// its collision counter (stale-event detection) and its event-storm
/// window.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Prediction {
    /// absolute time (s) of the pair event with `partner`.
    pair_time: f64,
    crossing_time: f64,
    /// absolute time (s) at which the particle leaves its cell's slab along
    /// x, y, z (free flight; +∞ at zero speed); `crossing_time` is their
    /// minimum. Kept so that a crossing knows its axis and the two other
    /// exit times without dividing again (every rule: each change of a
    /// particle's motion or cell stores them anew).
    exits: [f64; 3],
    partner: u32,
    partner_collisions: u32,
    /// collisions of this particle so far.
    collisions: u32,
    /// `collisions` when the storm window opened.
    storm_base: u32,
    /// s, when the storm window opened.
    storm_start: f64,
}

impl Prediction {
    /// Store the exit times along each axis (absolute, s) and their
    /// earliest as the crossing time.
    #[inline(always)]
    fn set_exits(&mut self, exits: [f64; 3]) {
        use crate::engine::prediction::earlier;
        self.exits = exits;
        self.crossing_time = earlier(earlier(exits[0], exits[1]), exits[2]);
    }
}

/// Event-driven engine for equal hard spheres in a periodic cube, generic
/// over the collision rule (monomorphised, no per-collision dispatch).
pub struct Engine<R: CollisionRule, Q: Scheduler = DefaultQueue> {
    particles: Particles,
    geometry: SystemGeometry,
    sigma_sq: f64,
    cells: CellGrid,
    /// one per particle (huge-page-advised memory where possible).
    predictions: PageVec<Prediction>,
    queue: Q,
    rule: R,
    storm: StormCriterion,
    storm_hit: Option<(usize, u32)>,
    counters: Counters,
    now: f64,
    collision_log: Option<Vec<(f64, u32, u32)>>,
    /// the hold record of each particle, meaningful while it is held
    /// (delayed rules only; empty otherwise).
    holds: Vec<Hold>,
    /// the other member of each particle's held pair, NONE when free
    /// (delayed rules only; set by `start_hold`, cleared by `release`;
    /// `holds[k]` means something only while it is set). Kept apart
    /// from the hold records (`delayed::hold::HOLD_BYTES` each): the free
    /// particles' scans and crossings test it once per candidate and per
    /// crossing, and in a record that test costs a cache line
    /// (BENCHMARKS.md, "Geometric rule", measured choices).
    held_with: Vec<u32>,
    /// the coarse grid of held pairs' members, when the cells are too
    /// small for member spheres (delayed rules with cells of edge < 2.5σ).
    hold_grid: Option<HoldGrid>,
    collision_watcher: Option<Box<dyn CollisionWatcher>>,
    /// position and velocity arrays of [`Engine::frame`] and of full
    /// samples, kept between them (fresh ones cost a page fault per 4 KB
    /// every time).
    frame_scratch: (Vec<DVec3>, Vec<DVec3>),
    /// running sums of the booked velocities (a held pair with its
    /// incoming ones), updated at every collision of free particles and
    /// every release; rebuilt from scratch at full samples and at the end
    /// of a run. (Boxed: 144 bytes more in the engine itself cost the
    /// event loop instructions, BENCHMARKS.md "Tried and not kept".)
    velocity_sums: Box<VelocitySums>,
    /// (time s, events) of the state at which `velocity_sums` were last
    /// rebuilt from scratch.
    sums_state: (f64, u64),
}

/// Why an engine cannot be built for a state (bad input, exit status 2).
pub fn check_geometry(geometry: &SystemGeometry, particles: usize) -> crate::Result<usize> {
    CellGrid::cells_per_axis(geometry.box_edge, geometry.diameter, particles).ok_or_else(|| {
        let (edge, three) = crate::format::distinct(geometry.box_edge, 3.0 * geometry.diameter);
        crate::Error::input(format!(
            "the box edge {edge} m is less than 3 particle diameters ({three} m): the periodic cell grid needs at least 3 cells of edge ≥ σ per axis"
        ))
    })
}

/// The queue the engine uses unless told otherwise (chosen by measurement:
/// BENCHMARKS.md, "Event engine", "Measured choices";
/// [`super::queue::BlockQueue`] is the fall-back).
pub type DefaultQueue = super::calendar::CalendarQueue;

impl<R: CollisionRule> Engine<R, DefaultQueue> {
    /// An engine for particles at `positions` (in `[0, L)³`, m) with
    /// `velocities` (m/s) at time 0 and collision `rule`. An input error
    /// ([`crate::Error::Input`]) if the box is too small for the cell grid. Overlaps are not
    /// checked here (the scenario does that).
    pub fn new(
        positions: &[DVec3],
        velocities: &[DVec3],
        geometry: SystemGeometry,
        rule: R,
        storm: StormCriterion,
    ) -> crate::Result<Self> {
        let n = positions.len();
        let per_axis = if R::DELAYED {
            delayed_cells_per_axis(&geometry, n)?
        } else {
            check_geometry(&geometry, n)?
        };
        Self::with_cells(positions, velocities, geometry, rule, storm, per_axis)
    }

    /// [`Engine::new`] with an explicit number of cells per axis (≥ 3, cell
    /// edge ≥ σ); for measuring the cell-size trade-off.
    pub fn with_cells(
        positions: &[DVec3],
        velocities: &[DVec3],
        geometry: SystemGeometry,
        rule: R,
        storm: StormCriterion,
        per_axis: usize,
    ) -> crate::Result<Self> {
        Self::build(positions, velocities, geometry, rule, storm, per_axis)
    }
}

impl<R: CollisionRule, Q: Scheduler> Engine<R, Q> {
    /// [`Engine::with_cells`] with any queue `Q` (for measuring queues).
    pub fn build(
        positions: &[DVec3],
        velocities: &[DVec3],
        geometry: SystemGeometry,
        rule: R,
        storm: StormCriterion,
        per_axis: usize,
    ) -> crate::Result<Self> {
        let n = positions.len();
        if positions.len() != velocities.len() {
            return Err(crate::Error::input(format!(
                "{} positions but {} velocities: give one of each per particle",
                positions.len(),
                velocities.len()
            )));
        }
        if per_axis < 3
            || geometry.box_edge / (per_axis as f64) < geometry.diameter
            || per_axis > super::cells::MAX_CELLS_PER_AXIS
        {
            return Err(crate::Error::input(format!(
                "{per_axis} cells per axis: cells need edge ≥ σ, 3 to 1024 per axis"
            )));
        }
        let cells = CellGrid::new(geometry.box_edge, per_axis);
        let mut engine = Engine {
            // Where cells hold at most one particle on average (edge σ; all
            // but the small boxes of delayed rules, whose cells are ≥ 2.5σ),
            // removal walks the short lists instead of reading back links.
            particles: if n > per_axis.pow(3) {
                Particles::new(positions, velocities)
            } else {
                Particles::without_back_links(positions, velocities)
            },
            geometry,
            sigma_sq: geometry.diameter * geometry.diameter,
            cells,
            predictions: PageVec::filled(
                n,
                Prediction {
                    pair_time: f64::INFINITY,
                    crossing_time: f64::INFINITY,
                    exits: [f64::INFINITY; 3],
                    partner: NO_PARTNER,
                    partner_collisions: 0,
                    collisions: 0,
                    storm_base: 0,
                    storm_start: 0.0,
                },
            ),
            queue: Q::with_particles(n),
            rule,
            storm,
            storm_hit: None,
            counters: Counters::default(),
            now: 0.0,
            collision_log: None,
            holds: if R::DELAYED {
                vec![NO_HOLD; n]
            } else {
                Vec::new()
            },
            held_with: if R::DELAYED {
                vec![NONE; n]
            } else {
                Vec::new()
            },
            hold_grid: None,
            collision_watcher: None,
            frame_scratch: (Vec::new(), Vec::new()),
            velocity_sums: Box::new(VelocitySums::from_velocities(velocities)),
            sums_state: (0.0, 0),
        };
        if R::DELAYED && engine.cells.width < DELAYED_CELL_EDGE * geometry.diameter {
            if !HoldGrid::fits(per_axis) {
                return Err(crate::Error::input(format!(
                    "{per_axis} cells per axis: the geometric rule needs cells of edge ≥ {DELAYED_CELL_EDGE} σ, or a multiple of 3 cells per axis (at least 9)"
                )));
            }
            engine.hold_grid = Some(HoldGrid::new(geometry.box_edge, per_axis, n));
        }
        for i in 0..n {
            engine.particles.items[i].cell =
                engine.cells.cell_of(engine.particles.items[i].position);
            lists::insert(&mut engine.cells, &mut engine.particles, i);
        }
        for i in 0..n {
            engine.predict(i, 0.0);
        }
        let predictions = &engine.predictions;
        engine
            .queue
            .rebuild(|i| predictions[i].pair_time.min(predictions[i].crossing_time));
        Ok(engine)
    }

    /// Record every collision (time, i, j) from now on (tests, diagnostics).
    pub fn record_collisions(&mut self) {
        self.collision_log = Some(Vec::new());
    }

    /// The recorded collisions, if recording was switched on.
    pub fn collision_log(&self) -> Option<&[(f64, u32, u32)]> {
        self.collision_log.as_deref()
    }

    /// Show every collision from now on to `watcher` (one branch per
    /// collision when there is none).
    pub fn watch_collisions(&mut self, watcher: Box<dyn CollisionWatcher>) {
        self.collision_watcher = Some(watcher);
    }

    /// Take the collision watcher back (e.g. after the run).
    pub fn take_collision_watcher(&mut self) -> Option<Box<dyn CollisionWatcher>> {
        self.collision_watcher.take()
    }

    /// Positions at the current time, wrapped into `[0, L)³`, m (members
    /// of held pairs on their release arcs, as sampled).
    pub fn positions(&self) -> Vec<DVec3> {
        let l = self.geometry.box_edge;
        self.particles
            .items
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mut r = p.position_at(self.now);
                if R::DELAYED {
                    r += self.arc_displacement(i, self.now);
                }
                DVec3::new(wrap(r.x, l), wrap(r.y, l), wrap(r.z, l))
            })
            .collect()
    }

    /// Velocities, m/s.
    pub fn velocities(&self) -> Vec<DVec3> {
        self.particles.items.iter().map(|p| p.velocity).collect()
    }

    /// The booked velocities, m/s: a member of a held pair under a
    /// delayed rule with its incoming velocity (energy is booked at the
    /// release, docs/geometric-rule.md), every other particle with its own. What
    /// the statistics measure.
    pub fn booked_velocities(&self) -> Vec<DVec3> {
        let mut out = Vec::with_capacity(self.particles.len());
        self.booked_velocities_into(&mut out);
        out
    }

    /// [`Engine::booked_velocities`] into `out` (cleared first).
    fn booked_velocities_into(&self, out: &mut Vec<DVec3>) {
        out.clear();
        if R::DELAYED {
            out.extend(self.particles.items.iter().enumerate().map(|(i, p)| {
                if self.held_with[i] != NONE {
                    self.holds[i].incoming
                } else {
                    p.velocity
                }
            }));
        } else {
            out.extend(self.particles.items.iter().map(|p| p.velocity));
        }
    }

    /// The moments of the booked velocities from the running sums, O(1)
    /// (what a light sample reports; J, J, 1, 1).
    pub fn moments(&self) -> Moments {
        self.velocity_sums.moments(self.geometry.mass)
    }

    /// The moments of the booked velocities from scratch,
    /// [`crate::observe::measure`] of [`Engine::booked_velocities`], O(N)
    /// (what a full sample reports). Leaves the running sums as they are.
    pub fn moments_from_scratch(&self) -> Moments {
        measure(&self.booked_velocities(), self.geometry.mass)
    }

    /// The running sums of the booked velocities.
    pub fn velocity_sums(&self) -> &VelocitySums {
        &self.velocity_sums
    }

    /// Rebuild the running sums from scratch (O(N); full samples and the
    /// end of a run do it), discarding their round-off drift.
    pub fn rebuild_velocity_sums(&mut self) {
        let mut velocities = std::mem::take(&mut self.frame_scratch.1);
        self.booked_velocities_into(&mut velocities);
        *self.velocity_sums = VelocitySums::from_velocities(&velocities);
        self.sums_state = (self.now, self.counters.events);
        self.frame_scratch.1 = velocities;
    }

    /// Number of cells per axis of the grid.
    pub fn cells_per_axis(&self) -> usize {
        self.cells.per_axis
    }

    /// The collision rule.
    pub fn rule(&self) -> &R {
        &self.rule
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.now
    }

    /// Whether the particle records and the predictions sit on
    /// huge-page-advised memory ([`crate::pages`]: large N, Linux).
    pub fn huge_page_advised(&self) -> bool {
        self.particles.items.huge_page_advised() && self.predictions.huge_page_advised()
    }

    /// Memory of the engine per particle, bytes (all per-particle arrays and
    /// the cell heads, by capacity).
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.particles.len().max(1) as f64;
        let own = self.predictions.bytes() + self.cells.bytes();
        self.particles.bytes_per_particle() as f64
            + self.queue.bytes_per_particle()
            + own as f64 / n
            + self.rule.bytes_per_particle() as f64
            + (std::mem::size_of::<Hold>() * self.holds.capacity()) as f64 / n
            + (4 * self.held_with.capacity()) as f64 / n
            + self.hold_grid.as_ref().map_or(0, HoldGrid::bytes) as f64 / n
    }

    /// Ask the memory system for the records and predictions of the
    /// particles likely to hold the next events (the root's children in the
    /// queue), so that their cache misses overlap this event's work.
    #[inline(always)]
    fn prefetch_upcoming(&self) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let items = self.particles.items.as_ptr();
            let predictions = self.predictions.as_ptr();
            self.queue.upcoming(|k| {
                // SAFETY: k < N (a particle id from the queue); prefetching
                // never faults and only reads the address.
                #[allow(unused_unsafe)]
                unsafe {
                    _mm_prefetch(items.add(k) as *const i8, _MM_HINT_T0);
                    _mm_prefetch(predictions.add(k) as *const i8, _MM_HINT_T0);
                }
            });
        }
    }

    /// Count particle `i`'s collisions within the storm window.
    #[inline]
    fn watch_storm(&mut self, i: usize, t: f64) {
        let p = &mut self.predictions[i];
        // (selects, not a branch: whether the window has passed is a coin
        // flip when a particle collides about once per window)
        let reopen = t - p.storm_start > self.storm.window;
        let count = p.collisions.wrapping_sub(p.storm_base);
        p.storm_start = std::hint::select_unpredictable(reopen, t, p.storm_start);
        p.storm_base = std::hint::select_unpredictable(reopen, p.collisions, p.storm_base);
        if !reopen && count > self.storm.collisions && self.storm_hit.is_none() {
            self.storm_hit = Some((i, count));
        }
    }
}
