//! The event loop: pop the earliest particle event, discard it if stale,
//! stream the particle(s) to it, execute it, re-predict.
//!
//! - this module: the engine's state, its construction, the run loop,
//!   samples and frames;
//! - `flight.rs`: predictions, cell crossings and collisions of free
//!   particles (every rule; all there is under the constant rule);
//! - `delayed.rs`: pairs in contact under a delayed (geometric) rule —
//!   contact start, conflicts, release (docs/geometric-rule.md).

pub(crate) mod delayed;
mod flight;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::DVec3;

use super::cells::{CellGrid, lists};
use super::contact_grid::ContactGrid;
use super::observer::{CollisionWatcher, Counters, Observer, Snapshot};
use super::queue::Scheduler;
use super::rule::CollisionRule;
use super::state::{NONE, Particles};
use crate::observe::{Moments, VelocitySums, measure};
use crate::pages::PageVec;
use delayed::{Contact, NO_CONTACT, delayed_cells_per_axis};
pub use delayed::{DELAYED_CELL_EDGE, member_bound};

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

/// When a run ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopAt {
    /// After this many pair collisions in total.
    Collisions(u64),
    /// At this simulated time, s.
    Time(f64),
}

/// What to run: the end and the number of statistics samples (≥ 2,
/// including t = 0 and the final state), equally spaced in collisions or
/// time.
#[derive(Clone, Copy, Debug)]
pub struct RunPlan {
    pub stop: StopAt,
    pub samples: usize,
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopReason {
    /// The planned end was reached.
    Completed,
    /// A particle collided too often in too short a time (inelastic
    /// collapse); the state at the storm was sampled last.
    EventStorm {
        particle: usize,
        time: f64,
        collisions_in_window: u32,
    },
    /// The stop flag was raised; the state at that moment was sampled last.
    Interrupted,
}

/// The outcome of [`Engine::run`].
#[derive(Clone, Debug)]
pub struct RunReport {
    pub stop: StopReason,
    pub counters: Counters,
    /// simulated time at the end, s.
    pub final_time: f64,
    /// wall-clock seconds in the event loop, sampling excluded.
    pub loop_seconds: f64,
    /// wall-clock seconds spent synchronising and sampling.
    pub sample_seconds: f64,
}

/// Collision count at which observation `k` of `count` (≥ 2, equally
/// spaced over a run of `total` collisions from `start`, the first at the
/// start and the last at the end) falls, rounded up.
fn spaced_collisions(start: u64, total: u64, k: usize, count: usize) -> u64 {
    start + (total as u128 * k as u128).div_ceil((count - 1) as u128) as u64
}

/// Time (s) of observation `k` of `count` (≥ 2, equally spaced over a run
/// of `total` s from `start`); the last exactly at the end.
fn spaced_time(start: f64, total: f64, k: usize, count: usize) -> f64 {
    if k == count - 1 {
        start + total
    } else {
        start + total * k as f64 / (count - 1) as f64
    }
}

/// The event bookkeeping of one particle, in one 64-byte record (one cache
/// line per touched particle instead of several arrays): its next event
/// — best collision candidate and cell crossing (absolute times, s; the
/// queue key is the earlier of the two) — the times it leaves its cell
/// along each axis, its collision counter (stale-event detection) and its
/// event-storm window.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Prediction {
    collision_time: f64,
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
    /// pairs in contact (delayed rules only; empty otherwise).
    contacts: Vec<Contact>,
    /// the other member of each particle's pair in contact, NONE when free
    /// (delayed rules only; set by `start_contact`, cleared by `release`;
    /// `contacts[k]` means something only while it is set). Kept apart
    /// from the contact records (`delayed::CONTACT_BYTES` each): the free
    /// particles' scans and crossings test it once per candidate and per
    /// crossing, and in a record that test costs a cache line
    /// (BENCHMARKS.md, "Geometric rule", measured choices).
    contact_partner: Vec<u32>,
    /// the coarse grid of pairs in contact, when the cells are too small
    /// for member spheres (delayed rules with cells of edge < 2.5σ).
    contact_grid: Option<ContactGrid>,
    collision_watcher: Option<Box<dyn CollisionWatcher>>,
    /// position and velocity arrays of [`Engine::frame`] and of full
    /// samples, kept between them (fresh ones cost a page fault per 4 KB
    /// every time).
    frame_scratch: (Vec<DVec3>, Vec<DVec3>),
    /// running sums of the booked velocities (a pair in contact with its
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
pub fn check_geometry(geometry: &SystemGeometry, particles: usize) -> Result<usize, String> {
    CellGrid::cells_per_axis(geometry.box_edge, geometry.diameter, particles).ok_or_else(|| {
        let (edge, three) = crate::format::distinct(geometry.box_edge, 3.0 * geometry.diameter);
        format!(
            "the box edge {edge} m is less than 3 particle diameters ({three} m): the periodic cell grid needs at least 3 cells of edge ≥ σ per axis"
        )
    })
}

/// The queue the engine uses unless told otherwise (chosen by measurement:
/// BENCHMARKS.md, "Event engine", "Measured choices";
/// [`super::queue::BlockQueue`] is the fall-back).
pub type DefaultQueue = super::calendar::CalendarQueue;

impl<R: CollisionRule> Engine<R, DefaultQueue> {
    /// An engine for particles at `positions` (in `[0, L)³`, m) with
    /// `velocities` (m/s) at time 0 and collision `rule`. Fails with a
    /// message if the box is too small for the cell grid. Overlaps are not
    /// checked here (the scenario does that).
    pub fn new(
        positions: &[DVec3],
        velocities: &[DVec3],
        geometry: SystemGeometry,
        rule: R,
        storm: StormCriterion,
    ) -> Result<Self, String> {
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
    ) -> Result<Self, String> {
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
    ) -> Result<Self, String> {
        let n = positions.len();
        if positions.len() != velocities.len() {
            return Err("positions and velocities differ in number".into());
        }
        if per_axis < 3
            || geometry.box_edge / (per_axis as f64) < geometry.diameter
            || per_axis > super::cells::MAX_CELLS_PER_AXIS
        {
            return Err(format!(
                "{per_axis} cells per axis: cells need edge ≥ σ, 3 to 1024 per axis"
            ));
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
                    collision_time: f64::INFINITY,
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
            contacts: if R::DELAYED {
                vec![NO_CONTACT; n]
            } else {
                Vec::new()
            },
            contact_partner: if R::DELAYED {
                vec![NONE; n]
            } else {
                Vec::new()
            },
            contact_grid: None,
            collision_watcher: None,
            frame_scratch: (Vec::new(), Vec::new()),
            velocity_sums: Box::new(VelocitySums::from_velocities(velocities)),
            sums_state: (0.0, 0),
        };
        if R::DELAYED && engine.cells.width < DELAYED_CELL_EDGE * geometry.diameter {
            if !ContactGrid::fits(per_axis) {
                return Err(format!(
                    "{per_axis} cells per axis: the geometric rule needs cells of edge ≥ {DELAYED_CELL_EDGE} σ, or a multiple of 3 cells per axis (at least 9)"
                ));
            }
            engine.contact_grid = Some(ContactGrid::new(geometry.box_edge, per_axis, n));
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
        engine.queue.rebuild(|i| {
            predictions[i]
                .collision_time
                .min(predictions[i].crossing_time)
        });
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
    /// of pairs in contact on their release arcs, as sampled).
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

    /// The booked velocities, m/s: a member of a pair in contact under a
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
                if self.contact_partner[i] != NONE {
                    self.contacts[i].incoming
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

    /// Memory of the engine per particle, bytes (all per-particle arrays and
    /// the cell heads, by capacity).
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.particles.len().max(1) as f64;
        let own = self.predictions.bytes() + self.cells.bytes();
        self.particles.bytes_per_particle() as f64
            + self.queue.bytes_per_particle()
            + own as f64 / n
            + self.rule.bytes_per_particle() as f64
            + (std::mem::size_of::<Contact>() * self.contacts.capacity()) as f64 / n
            + (4 * self.contact_partner.capacity()) as f64 / n
            + self.contact_grid.as_ref().map_or(0, ContactGrid::bytes) as f64 / n
    }

    /// Run to the end of `plan`, handing a snapshot to every observer at each
    /// sample. `stop` (if given) is polled every few thousand events; when it
    /// is raised the run ends cleanly after a last sample. `progress` gets the
    /// fraction done now and then.
    pub fn run(
        &mut self,
        plan: &RunPlan,
        observers: &mut [&mut dyn Observer],
        stop: Option<&AtomicBool>,
        progress: &mut dyn FnMut(f64),
    ) -> crate::Result<RunReport> {
        self.run_with_frames(plan, 0, &mut [], observers, stop, progress)
    }

    /// [`Engine::run`] plus `frames` frame observations (0 = none, else at
    /// least 2: the start and the end included) on a schedule of their own,
    /// equally spaced like the samples (in collisions or in time). At a
    /// frame the `frame_observers` see positions computed at the frame time
    /// without touching the particle state, so frames do not change the run
    /// (its samples' moments are the same bits as without frames); the
    /// frame snapshot's `min_separation` is NaN (not computed). A frame and
    /// a sample due at the same time see the same positions. (A light
    /// sample at a frame's state could take `min_separation` from the
    /// frame's positions, cheaply next to writing the frame; it does not, so
    /// that the summary's `min_separation`, over the samples that took it,
    /// stays the same with and without frames.)
    pub fn run_with_frames(
        &mut self,
        plan: &RunPlan,
        frames: usize,
        frame_observers: &mut [&mut dyn Observer],
        observers: &mut [&mut dyn Observer],
        stop: Option<&AtomicBool>,
        progress: &mut dyn FnMut(f64),
    ) -> crate::Result<RunReport> {
        let frames = if frames == 0 { 0 } else { frames.max(2) };
        let samples = plan.samples.max(2);
        let start_collisions = self.counters.collisions;
        let start_time = self.now;
        let mut sample_seconds = 0.0;
        let loop_start = Instant::now();
        if frames > 0 {
            sample_seconds += self.frame(self.now, frame_observers)?;
        }
        // The first sample is light unless an observer wants the particles:
        // the initial state was checked for overlaps when it was made or
        // read, and the sums were just built from it.
        sample_seconds += self.sample(self.now, observers, false)?;
        let mut next_sample = 1usize;
        let mut next_frame = if frames > 0 { 1 } else { 0 };
        let frame_collisions = |k, total| spaced_collisions(start_collisions, total, k, frames);
        let frame_time = |k, total| spaced_time(start_time, total, k, frames);
        let sample_collisions = |k, total| spaced_collisions(start_collisions, total, k, samples);
        let sample_time = |k, total| spaced_time(start_time, total, k, samples);
        let mut reason = StopReason::Completed;
        let mut polls: u32 = 0;
        // Guard against runs that wait for collisions that never come
        // (parallel motion): far more events than crossings of the whole box.
        let mut events_without_collision: u64 = 0;
        let quiet_limit = 1_000_000 + 1000 * self.particles.len() as u64;
        'events: loop {
            polls = polls.wrapping_add(1);
            if polls & 0xFFF == 0 {
                if stop.is_some_and(|flag| flag.load(Ordering::Relaxed)) {
                    reason = StopReason::Interrupted;
                    sample_seconds += self.sample(self.now, observers, true)?;
                    break;
                }
                if polls & 0xFFFF == 0 {
                    progress(match plan.stop {
                        StopAt::Collisions(total) => {
                            (self.counters.collisions - start_collisions) as f64
                                / total.max(1) as f64
                        }
                        StopAt::Time(total) => (self.now - start_time) / total,
                    });
                }
            }
            // Samples due before the next event (time-planned runs), and the
            // end of a collision-planned run that asks for no collisions.
            // (The queue is looked at once per event: samples and frames do
            // not change it.)
            let next = self.queue.peek();
            match plan.stop {
                StopAt::Time(total) => {
                    let (t_next, _) = next.unwrap_or((f64::INFINITY, 0));
                    loop {
                        // Frames and samples in time order (a frame first
                        // when both are due at once).
                        let frame_due = if next_frame < frames {
                            frame_time(next_frame, total)
                        } else {
                            f64::INFINITY
                        };
                        let due = sample_time(next_sample, total);
                        if frame_due <= due && t_next >= frame_due {
                            sample_seconds += self.frame(frame_due, frame_observers)?;
                            next_frame += 1;
                            continue;
                        }
                        if t_next < due {
                            break;
                        }
                        let last = next_sample + 1 == samples;
                        sample_seconds += self.sample(due, observers, last)?;
                        next_sample += 1;
                        if next_sample == samples {
                            break 'events;
                        }
                    }
                }
                StopAt::Collisions(total) => {
                    if total == 0 || next.is_none_or(|(t, _)| !t.is_finite()) {
                        while next_frame < frames {
                            sample_seconds += self.frame(self.now, frame_observers)?;
                            next_frame += 1;
                        }
                        while next_sample < samples {
                            let last = next_sample + 1 == samples;
                            sample_seconds += self.sample(self.now, observers, last)?;
                            next_sample += 1;
                        }
                        break 'events;
                    }
                }
            }
            let Some((t, i)) = next else {
                break;
            };
            self.now = t;
            self.counters.events += 1;
            events_without_collision += 1;
            if events_without_collision > quiet_limit && matches!(plan.stop, StopAt::Collisions(_))
            {
                return Err(crate::Error::internal(format!(
                    "no collision in {events_without_collision} events at t = {} s: the collision target cannot be reached (are all particles moving together?)",
                    crate::format::significant(t, 6)
                )));
            }
            self.prefetch_upcoming();
            let prediction = self.predictions[i];
            if prediction.crossing_time <= prediction.collision_time {
                self.cross(i, t);
                continue;
            }
            let j = prediction.partner as usize;
            if self.predictions[j].collisions != prediction.partner_collisions {
                self.counters.stale += 1;
                self.particles.items[i].advance(t);
                self.predict(i, t);
                self.requeue(i);
                continue;
            }
            self.collide(i, j, t);
            events_without_collision = 0;
            if let Some((particle, count)) = self.storm_hit {
                reason = StopReason::EventStorm {
                    particle,
                    time: t,
                    collisions_in_window: count,
                };
                sample_seconds += self.sample(t, observers, true)?;
                break;
            }
            if let StopAt::Collisions(total) = plan.stop {
                while next_frame < frames
                    && self.counters.collisions >= frame_collisions(next_frame, total)
                {
                    sample_seconds += self.frame(t, frame_observers)?;
                    next_frame += 1;
                }
                while next_sample < samples
                    && self.counters.collisions >= sample_collisions(next_sample, total)
                {
                    let last = next_sample + 1 == samples;
                    sample_seconds += self.sample(t, observers, last)?;
                    next_sample += 1;
                }
                if next_sample == samples {
                    break;
                }
            }
        }
        // The running sums are rebuilt from scratch at the end (done
        // already when the last sample was full).
        if self.sums_state != (self.now, self.counters.events) {
            let start = Instant::now();
            self.rebuild_velocity_sums();
            sample_seconds += start.elapsed().as_secs_f64();
        }
        let total_seconds = loop_start.elapsed().as_secs_f64();
        Ok(RunReport {
            stop: reason,
            counters: self.counters.clone(),
            final_time: self.now,
            loop_seconds: (total_seconds - sample_seconds).max(0.0),
            sample_seconds,
        })
    }

    /// Hand observers a snapshot of the state at `t` (≥ every particle's
    /// own time; nothing to do without observers), without changing the
    /// particle state: positions are computed at `t`, so the number of
    /// samples does not change the run. The sample is full (particle
    /// arrays, `min_separation`, moments from scratch, the running sums
    /// rebuilt) when `edge` (the last sample of a run, or one where it
    /// stops early) or
    /// when an observer wants the particles, else light (O(1): the running
    /// sums' moments, no arrays; see [`Snapshot`]). Returns the wall-clock
    /// seconds it took. The arrays (48 bytes per particle) are kept
    /// between samples and frames.
    #[inline(never)]
    fn sample(
        &mut self,
        t: f64,
        observers: &mut [&mut dyn Observer],
        edge: bool,
    ) -> crate::Result<f64> {
        let start = Instant::now();
        self.now = t;
        if observers.is_empty() {
            return Ok(start.elapsed().as_secs_f64());
        }
        let n = self.particles.len();
        let running = self.moments();
        let full = edge || observers.iter().any(|o| o.wants_particles());
        if !full {
            let snapshot = Snapshot {
                time: t,
                full: false,
                particles: n,
                positions: &[],
                velocities: &[],
                moments: running,
                running_moments: running,
                mass: self.geometry.mass,
                diameter: self.geometry.diameter,
                box_edge: self.geometry.box_edge,
                counters: &self.counters,
                min_separation: f64::NAN,
            };
            for observer in observers.iter_mut() {
                observer.observe(&snapshot)?;
            }
            return Ok(start.elapsed().as_secs_f64());
        }
        let (mut positions, mut velocities) = std::mem::take(&mut self.frame_scratch);
        self.positions_into(t, &mut positions);
        self.booked_velocities_into(&mut velocities);
        let moments = measure(&velocities, self.geometry.mass);
        *self.velocity_sums = VelocitySums::from_velocities(&velocities);
        self.sums_state = (t, self.counters.events);
        let min_separation = self.min_separation_at(&positions);
        let snapshot = Snapshot {
            time: t,
            full: true,
            particles: n,
            positions: &positions,
            velocities: &velocities,
            moments,
            running_moments: running,
            mass: self.geometry.mass,
            diameter: self.geometry.diameter,
            box_edge: self.geometry.box_edge,
            counters: &self.counters,
            min_separation,
        };
        let observed = observers.iter_mut().try_for_each(|o| o.observe(&snapshot));
        self.frame_scratch = (positions, velocities);
        observed?;
        Ok(start.elapsed().as_secs_f64())
    }

    /// Positions at `t` (≥ every particle's own time, m; not wrapped) into
    /// `out` (cleared first), computed without changing the particle
    /// state; members of pairs in contact on their release arcs.
    fn positions_into(&self, t: f64, out: &mut Vec<DVec3>) {
        let items = &self.particles.items;
        out.clear();
        if R::DELAYED {
            out.extend(
                items
                    .iter()
                    .enumerate()
                    .map(|(i, p)| p.position_at(t) + self.arc_displacement(i, t)),
            );
        } else {
            out.extend(items.iter().map(|p| p.position_at(t)));
        }
    }

    /// Hand frame observers the positions at `t` (≥ every particle's own
    /// time), computed without changing the particle state. Returns the
    /// wall-clock seconds it took.
    #[inline(never)]
    fn frame(&mut self, t: f64, observers: &mut [&mut dyn Observer]) -> crate::Result<f64> {
        let start = Instant::now();
        if observers.is_empty() {
            return Ok(start.elapsed().as_secs_f64());
        }
        let (mut positions, mut velocities) = std::mem::take(&mut self.frame_scratch);
        self.positions_into(t, &mut positions);
        velocities.clear();
        velocities.extend(self.particles.items.iter().map(|p| p.velocity));
        let running = self.moments();
        let snapshot = Snapshot {
            time: t,
            full: true,
            particles: self.particles.len(),
            positions: &positions,
            velocities: &velocities,
            moments: running,
            running_moments: running,
            mass: self.geometry.mass,
            diameter: self.geometry.diameter,
            box_edge: self.geometry.box_edge,
            counters: &self.counters,
            min_separation: f64::NAN,
        };
        let observed = observers.iter_mut().try_for_each(|o| o.observe(&snapshot));
        self.frame_scratch = (positions, velocities);
        observed?;
        Ok(start.elapsed().as_secs_f64())
    }

    /// Smallest pair distance over σ, from `positions` (every particle's
    /// at one time, [`Engine::positions_into`]); +∞ for N < 2.
    fn min_separation_at(&self, positions: &[DVec3]) -> f64 {
        if R::DELAYED {
            self.min_separation_delayed(positions)
        } else {
            self.min_separation(positions)
        }
    }

    /// Smallest pair distance over σ (constant and central rules), from
    /// `positions` (every particle's at one time, m), +∞ for N < 2. The
    /// cell lists hold each particle in the cell it is in at any time
    /// before its next event.
    fn min_separation(&self, positions: &[DVec3]) -> f64 {
        let items = &self.particles.items;
        let mut min_sq = f64::INFINITY;
        for (i, p) in items.iter().enumerate() {
            let here = positions[i];
            self.cells.for_neighbourhood(p.cell, |slot, shift| {
                let mut k = self.cells.head(slot);
                while k != NONE {
                    if (k as usize) > i {
                        min_sq =
                            min_sq.min((positions[k as usize] + shift - here).length_squared());
                    }
                    k = items[k as usize].next;
                }
            });
        }
        min_sq.sqrt() / self.geometry.diameter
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
