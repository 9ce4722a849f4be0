//! The event loop: pop the earliest particle event, discard it if stale,
//! stream the particle(s) to it, execute it, re-predict.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::DVec3;

use super::cells::{CellGrid, OccupiedCells, lists, unpack};
use super::conflict::{MemberArc, member_touch_time};
use super::contact_grid::{ContactGrid, flag};
use super::observer::{CollisionEvent, CollisionWatcher, Counters, Observer, Snapshot};
use super::prediction::{interval_exit_time, pair_collision_time};
use super::queue::Scheduler;
use super::rule::CollisionRule;
use super::state::{NONE, Particles};
use crate::pages::PageVec;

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

/// A pair in contact under a delayed (geometric) rule, as seen by one
/// member (DESIGN.md §3). Both members keep a copy; `sign` is −1 for the
/// first (i) and +1 for the second (j), with n0 from i to j.
#[derive(Clone, Copy)]
struct Contact {
    /// the other member, NONE when not in contact.
    partner: u32,
    sign: f64,
    /// contact start t0 and release t0 + τ*, s.
    start: f64,
    release: f64,
    /// composite centre minus own position (own image), m.
    offset: DVec3,
    /// centre of this member's bounding sphere minus own position, m, and
    /// its radius, m (see [`member_bound`]).
    bound: DVec3,
    bound_radius: f64,
    /// the partner's bounding sphere (centre minus own position, m; radius,
    /// m) and whether the first member scans the coarse cells for both
    /// spheres (contact grid, when both are within its coarse reach; see
    /// `start_contact`).
    partner_bound: DVec3,
    partner_bound_radius: f64,
    single: bool,
    /// the fine cells (x, y, z from–to, unwrapped) where a free sphere can
    /// touch either member's bounding sphere during the contact (both
    /// spheres moving with the pair from t0 to the release); the first
    /// member scans them for free particles and they carry the reach
    /// flags of the contact grid.
    scan_box: [i32; 6],
    /// own velocity before the contact (for energy at sampling), m/s.
    incoming: DVec3,
    /// incoming and outgoing relative velocity g = v_j − v_i, m/s.
    g_in: DVec3,
    g_out: DVec3,
    /// collision frame and φ* (rad).
    n0: DVec3,
    t0: DVec3,
    rotation: f64,
}

const NO_CONTACT: Contact = Contact {
    partner: NONE,
    sign: 0.0,
    start: 0.0,
    release: 0.0,
    offset: DVec3::ZERO,
    bound: DVec3::ZERO,
    bound_radius: 0.0,
    partner_bound: DVec3::ZERO,
    partner_bound_radius: 0.0,
    single: false,
    scan_box: [0; 6],
    incoming: DVec3::ZERO,
    g_in: DVec3::ZERO,
    g_out: DVec3::ZERO,
    n0: DVec3::ZERO,
    t0: DVec3::ZERO,
    rotation: 0.0,
};

/// Time until centre distance `d` (`d_sq` = d²) with a composite (a pair
/// in contact): already inside = now, else [`pair_collision_time`].
#[inline]
fn composite_time(r: DVec3, g: DVec3, d_sq: f64) -> f64 {
    if r.length_squared() <= d_sq {
        0.0
    } else {
        pair_collision_time(r, g, d_sq)
    }
}

/// ⌊x⌋ for a cell coordinate |x| < 2³¹ (`f64::floor` is a libm call
/// without SSE4.1: ~55 instructions, six per contact start).
#[inline(always)]
fn floor_cell(x: f64) -> i32 {
    let t = x as i32;
    t - ((t as f64) > x) as i32
}

/// Call `visit(slot)` for every fine cell of a pair's box (`scan_box` of
/// [`Contact`]: x, y, z from–to, unwrapped) in a grid of `per_axis` cells
/// per axis (x fastest).
#[inline(always)]
pub(crate) fn for_box(per_axis: usize, scan_box: &[i32; 6], mut visit: impl FnMut(usize)) {
    let n = per_axis as i32;
    // a box spans at most `per_axis` cells from ≥ −per_axis: one fold each
    let wrap = |c: i32| {
        (if c < 0 {
            c + n
        } else if c >= n {
            c - n
        } else {
            c
        }) as usize
    };
    // One call site of `visit`, so that the compiler inlines it (with
    // two, for rows inside the grid and wrapped ones, the first member's
    // box scan was a call per cell: ~60 instructions per cell).
    // Along x a running wrapped index (a fold per cell cost ~12
    // instructions).
    let x_first = wrap(scan_box[0]);
    let x_cells = (scan_box[3] - scan_box[0] + 1).max(0);
    for z in scan_box[2]..=scan_box[5] {
        let z = wrap(z);
        for y in scan_box[1]..=scan_box[4] {
            let row = per_axis * (wrap(y) + per_axis * z);
            let mut x = x_first;
            for _ in 0..x_cells {
                visit(row + x);
                x += 1;
                if x == per_axis {
                    x = 0;
                }
            }
        }
    }
}

/// The bounding sphere of one member of a pair in contact (DESIGN.md §3,
/// conflict policy): every position the member can be released at, on the
/// arc of radius `a` (the member's distance from the centre of mass, m)
/// around the centre from n0 to n* (rotation `rotation` = φ*, rad), as a
/// sphere of the member's radius `radius` (m) lies inside it. Returns the
/// sphere's centre minus the centre of mass (`side` = ∓1 for the member
/// at c ∓ a n) and its radius, m.
///
/// For |φ*| ≤ π/2 the centre is the chord midpoint a (n0 + n*)/2 and the
/// radius R + a sin(|φ*|/2): the arc's ends are at exactly a sin(|φ*|/2)
/// from the midpoint and its middle at a (1 − cos(φ*/2)) ≤ a sin(|φ*|/2)
/// (for |φ*|/2 ≤ π/2), and the distance is largest at the ends. For
/// |φ*| > π/2 it is the composite sphere: centre c, radius a + R.
#[inline]
pub fn member_bound(
    n0: DVec3,
    n_star: DVec3,
    rotation: f64,
    a: f64,
    radius: f64,
    side: f64,
) -> (DVec3, f64) {
    if rotation.abs() <= std::f64::consts::FRAC_PI_2 {
        (
            side * a * 0.5 * (n0 + n_star),
            radius + a * (0.5 * rotation.abs()).sin(),
        )
    } else {
        (DVec3::ZERO, a + radius)
    }
}

/// Cell edge over σ above which a delayed rule needs no contact grid.
/// Equal masses: a member's bounding sphere (see [`member_bound`]) has its
/// centre at most (σ/2) sin(|φ*|/2) from the member and radius
/// σ/2 + (σ/2) sin(|φ*|/2) for |φ*| ≤ π/2, i.e. centre offset ≤ 0.354σ and
/// radius ≤ 0.854σ; else centre offset σ/2 and radius σ. Each member scans
/// with its own sphere, so a free sphere touching a member's sphere is at
/// most 0.354 + 0.854 + 0.5 = 1.707σ (composite case 0.5 + 1 + 0.5 = 2σ)
/// from that member, and two touching bounding spheres of different pairs
/// have their members at most 2(0.354 + 0.854) = 2.414σ apart (two
/// composites: the spheres are shared by both members, so the nearer
/// members count, ≤ √5 σ = 2.236σ apart; a composite against a member
/// sphere: nearer composite member ≤ √(2.207² + 0.5²) σ = 2.263σ). Below
/// it, the cells keep edge ≥ σ and pairs in contact are found through a
/// [`ContactGrid`] (cells per axis a multiple of 3, at least 9).
pub const DELAYED_CELL_EDGE: f64 = 2.5;

/// Cells per axis for a delayed rule: the fine cells of edge ≥ σ (rounded
/// down to a multiple of 3 for the contact grid) when there are at least 9,
/// else cells of edge ≥ [`DELAYED_CELL_EDGE`] σ without a contact grid.
fn delayed_cells_per_axis(geometry: &SystemGeometry, n: usize) -> Result<usize, String> {
    let fine = check_geometry(geometry, n)?;
    let width = geometry.box_edge / fine as f64;
    if width >= DELAYED_CELL_EDGE * geometry.diameter {
        return Ok(fine);
    }
    let split = fine - fine % super::contact_grid::BLOCK;
    if ContactGrid::fits(split) {
        return Ok(split);
    }
    check_geometry(
        &SystemGeometry {
            diameter: DELAYED_CELL_EDGE * geometry.diameter,
            ..*geometry
        },
        n,
    )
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
    /// the coarse grid of pairs in contact, when the cells are too small
    /// for member spheres (delayed rules with cells of edge < 2.5σ).
    contact_grid: Option<ContactGrid>,
    collision_watcher: Option<Box<dyn CollisionWatcher>>,
    /// position and velocity arrays of [`Engine::frame`], kept between
    /// frames (fresh ones cost a page fault per 4 KB every frame).
    frame_scratch: (Vec<DVec3>, Vec<DVec3>),
}

/// Why an engine cannot be built for a state (bad input, exit status 2).
pub fn check_geometry(geometry: &SystemGeometry, particles: usize) -> Result<usize, String> {
    CellGrid::cells_per_axis(geometry.box_edge, geometry.diameter, particles).ok_or_else(|| {
        format!(
            "the box edge {} m is less than 3 particle diameters ({} m): the periodic cell grid needs at least 3 cells of edge ≥ σ per axis",
            geometry.box_edge,
            3.0 * geometry.diameter
        )
    })
}

/// The queue the engine uses unless told otherwise (chosen by measurement:
/// BENCHMARKS.md "queue", "Engine pass, third session" and "Event queue,
/// fourth session"; [`super::queue::BlockQueue`] is the fall-back).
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
            contact_grid: None,
            collision_watcher: None,
            frame_scratch: (Vec::new(), Vec::new()),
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
    /// (its samples are the same bits as without frames); the snapshot's
    /// `min_separation` is NaN (not computed). A frame and a sample due at
    /// the same time see the same positions.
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
        sample_seconds += self.sample(self.now, observers)?;
        let mut next_sample = 1usize;
        let mut next_frame = if frames > 0 { 1 } else { 0 };
        let frame_collisions = |k: usize, total: u64| -> u64 {
            start_collisions + (total as u128 * k as u128).div_ceil((frames - 1) as u128) as u64
        };
        let frame_time = |k: usize, total: f64| -> f64 {
            if k == frames - 1 {
                start_time + total
            } else {
                start_time + total * k as f64 / (frames - 1) as f64
            }
        };
        let sample_collisions = |k: usize, total: u64| -> u64 {
            start_collisions + (total as u128 * k as u128).div_ceil((samples - 1) as u128) as u64
        };
        let sample_time = |k: usize, total: f64| -> f64 {
            if k == samples - 1 {
                start_time + total
            } else {
                start_time + total * k as f64 / (samples - 1) as f64
            }
        };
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
                    sample_seconds += self.sample(self.now, observers)?;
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
            match plan.stop {
                StopAt::Time(total) => {
                    let (t_next, _) = self.queue.peek().unwrap_or((f64::INFINITY, 0));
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
                        sample_seconds += self.sample(due, observers)?;
                        next_sample += 1;
                        if next_sample == samples {
                            break 'events;
                        }
                    }
                }
                StopAt::Collisions(total) => {
                    if total == 0 || self.queue.peek().is_none_or(|(t, _)| !t.is_finite()) {
                        while next_frame < frames {
                            sample_seconds += self.frame(self.now, frame_observers)?;
                            next_frame += 1;
                        }
                        while next_sample < samples {
                            sample_seconds += self.sample(self.now, observers)?;
                            next_sample += 1;
                        }
                        break 'events;
                    }
                }
            }
            let Some((t, i)) = self.queue.peek() else {
                break;
            };
            self.now = t;
            self.counters.events += 1;
            events_without_collision += 1;
            if events_without_collision > quiet_limit && matches!(plan.stop, StopAt::Collisions(_))
            {
                return Err(crate::Error::internal(format!(
                    "no collision in {events_without_collision} events at t = {t} s: the collision target cannot be reached (are all particles moving together?)"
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
                sample_seconds += self.sample(t, observers)?;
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
                    sample_seconds += self.sample(t, observers)?;
                    next_sample += 1;
                }
                if next_sample == samples {
                    break;
                }
            }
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

    /// Synchronise every particle at `t`, then hand observers a snapshot
    /// (nothing to do without observers). Returns the wall-clock seconds it
    /// took. The snapshot's position and velocity arrays (48 bytes per
    /// particle) exist only while observers look at them.
    fn sample(&mut self, t: f64, observers: &mut [&mut dyn Observer]) -> crate::Result<f64> {
        let start = Instant::now();
        self.now = t;
        if observers.is_empty() {
            return Ok(start.elapsed().as_secs_f64());
        }
        let n = self.particles.len();
        let (mut positions, mut velocities) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for p in self.particles.items.iter_mut() {
            p.advance(t);
        }
        for (i, p) in self.particles.items.iter().enumerate() {
            if R::DELAYED {
                positions.push(p.position + self.arc_displacement(i, t));
            } else {
                positions.push(p.position);
            }
            // Energy is booked at release: a pair in contact counts with its
            // incoming velocities (DESIGN.md §3).
            if R::DELAYED && self.contacts[i].partner != NONE {
                velocities.push(self.contacts[i].incoming);
            } else {
                velocities.push(p.velocity);
            }
        }
        let min_separation = if R::DELAYED {
            self.min_separation_delayed(t)
        } else {
            self.min_separation()
        };
        let snapshot = Snapshot {
            time: t,
            positions: &positions,
            velocities: &velocities,
            mass: self.geometry.mass,
            diameter: self.geometry.diameter,
            box_edge: self.geometry.box_edge,
            counters: &self.counters,
            min_separation,
        };
        for observer in observers.iter_mut() {
            observer.observe(&snapshot)?;
        }
        Ok(start.elapsed().as_secs_f64())
    }

    /// Hand frame observers the positions at `t` (≥ every particle's own
    /// time), computed without changing the particle state. Returns the
    /// wall-clock seconds it took.
    fn frame(&mut self, t: f64, observers: &mut [&mut dyn Observer]) -> crate::Result<f64> {
        let start = Instant::now();
        if observers.is_empty() {
            return Ok(start.elapsed().as_secs_f64());
        }
        let items = &self.particles.items;
        let (mut positions, mut velocities) = std::mem::take(&mut self.frame_scratch);
        positions.clear();
        if R::DELAYED {
            // members of pairs in contact on their release arcs, as sampled
            positions.extend(
                items
                    .iter()
                    .enumerate()
                    .map(|(i, p)| p.position_at(t) + self.arc_displacement(i, t)),
            );
        } else {
            positions.extend(items.iter().map(|p| p.position_at(t)));
        }
        velocities.clear();
        velocities.extend(items.iter().map(|p| p.velocity));
        let snapshot = Snapshot {
            time: t,
            positions: &positions,
            velocities: &velocities,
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

    /// Smallest pair distance over σ (particles synchronised), +∞ for N < 2.
    fn min_separation(&self) -> f64 {
        let items = &self.particles.items;
        let mut min_sq = f64::INFINITY;
        for (i, p) in items.iter().enumerate() {
            self.cells.for_neighbourhood(p.cell, |slot, shift| {
                let mut k = self.cells.head(slot);
                while k != NONE {
                    let q = &items[k as usize];
                    if (k as usize) > i {
                        min_sq = min_sq.min((q.position + shift - p.position).length_squared());
                    }
                    k = q.next;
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

    /// Where member `i` of a pair in contact stands at `t` (its state at
    /// `t`) on its release arc (DESIGN.md §3; where a conflict at `t` would
    /// release it), minus its rigidly moved position, m; zero when free.
    fn arc_displacement(&self, i: usize, t: f64) -> DVec3 {
        let c = &self.contacts[i];
        if c.partner == NONE || c.release <= c.start {
            return DVec3::ZERO;
        }
        let fraction = ((t - c.start) / (c.release - c.start)).clamp(0.0, 1.0);
        let (sin, cos) = (c.rotation * fraction).sin_cos();
        let n = c.n0 * cos + c.t0 * sin;
        c.sign * 0.5 * self.geometry.diameter * (n - c.n0)
    }

    /// [`Self::min_separation`] for delayed rules (particles synchronised
    /// at `t`): members of pairs in contact at their places on the release
    /// arc ([`Self::arc_displacement`], at most σ from their rigid
    /// positions, so a member's partners within σ are within 3σ of its
    /// rigid position).
    fn min_separation_delayed(&self, t: f64) -> f64 {
        let items = &self.particles.items;
        let in_contact = |k: usize| self.contacts[k].partner != NONE;
        let sigma = self.geometry.diameter;
        let radius = (3.0 * sigma / self.cells.width).ceil() as usize;
        let whole_box = 2 * radius + 1 > self.cells.per_axis;
        let mut min_sq = f64::INFINITY;
        for (i, p) in items.iter().enumerate() {
            if !in_contact(i) {
                self.cells.for_neighbourhood(p.cell, |slot, shift| {
                    let mut k = self.cells.head(slot);
                    while k != NONE {
                        let q = &items[k as usize];
                        if (k as usize) > i && !in_contact(k as usize) {
                            min_sq = min_sq.min((q.position + shift - p.position).length_squared());
                        }
                        k = q.next;
                    }
                });
                continue;
            }
            let here = p.position + self.arc_displacement(i, t);
            let mut visit = |k: usize, shift: DVec3| {
                // pairs of two members once (k > i), member–free pairs here
                if k != i && (k > i || !in_contact(k)) {
                    let there = items[k].position + self.arc_displacement(k, t) + shift;
                    min_sq = min_sq.min((there - here).length_squared());
                }
            };
            if whole_box {
                let l = self.geometry.box_edge;
                for (k, q) in items.iter().enumerate() {
                    // nearest image
                    let d = q.position - here;
                    visit(k, -(d / l).round() * l);
                }
            } else {
                self.cells.for_block(p.cell, radius, |slot, shift| {
                    let mut k = self.cells.head(slot);
                    while k != NONE {
                        visit(k as usize, shift);
                        k = items[k as usize].next;
                    }
                });
            }
        }
        min_sq.sqrt() / self.geometry.diameter
    }

    #[inline]
    fn requeue(&mut self, i: usize) {
        let p = &self.predictions[i];
        self.queue.update(i, p.collision_time.min(p.crossing_time));
    }

    /// Absolute times at which particle `i` (updated at `t`) leaves its
    /// cell's slab along each axis; their minimum is the time it leaves
    /// its cell.
    #[inline]
    fn exit_times(&self, i: usize, t: f64) -> [f64; 3] {
        let p = &self.particles.items[i];
        let c = unpack(p.cell);
        let (r, v) = (p.position, p.velocity);
        std::array::from_fn(|axis| {
            let (lower, upper) = self.cells.bounds(c[axis]);
            t + interval_exit_time(r[axis], v[axis], lower, upper)
        })
    }

    /// Earliest collision of particle `i` (updated at `t`) with the
    /// particles of the cell at head-array index `slot`, whose image is
    /// shifted by `shift`; improves (`best`, `partner`) in place.
    #[inline(always)]
    fn scan_cell(
        &self,
        i: usize,
        t: f64,
        slot: usize,
        shift: DVec3,
        best: &mut f64,
        partner: &mut u32,
    ) {
        self.scan_cell_skipping::<false>(i, t, slot, shift, best, partner)
    }

    /// [`Self::scan_cell`] for a free particle `i` when pairs in contact
    /// live in the contact grid: members are skipped (their conflicts with
    /// `i` are found through the contact grid, on their release arcs).
    #[inline(always)]
    fn scan_cell_free(
        &self,
        i: usize,
        t: f64,
        slot: usize,
        shift: DVec3,
        best: &mut f64,
        partner: &mut u32,
    ) {
        self.scan_cell_skipping::<true>(i, t, slot, shift, best, partner)
    }

    /// The scan of [`Self::scan_cell`]; with `SKIP_MEMBERS` members of
    /// pairs in contact are passed over ([`Self::scan_cell_free`]).
    #[inline(always)]
    fn scan_cell_skipping<const SKIP_MEMBERS: bool>(
        &self,
        i: usize,
        t: f64,
        slot: usize,
        shift: DVec3,
        best: &mut f64,
        partner: &mut u32,
    ) {
        let items = &self.particles.items;
        let me = &items[i];
        // the centre particle seen from the neighbour cell's image
        let (origin, vi) = (me.position - shift, me.velocity);
        let mut k = self.cells.head(slot);
        while k != NONE {
            // SAFETY: cell lists only hold particle indices < items.len().
            let q = unsafe { items.get_unchecked(k as usize) };
            if k as usize != i && !(SKIP_MEMBERS && self.contacts[k as usize].partner != NONE) {
                let r = q.position + q.velocity * (t - q.time) - origin;
                let dt = pair_collision_time(r, q.velocity - vi, self.sigma_sq);
                if dt < *best {
                    *best = dt;
                    *partner = k;
                }
            }
            k = q.next;
        }
    }

    /// The sphere that stands for particle `i` in delayed-rule predictions:
    /// its own when free, its member bounding sphere ([`member_bound`],
    /// DESIGN.md §3) when in contact. (Offset of the centre from the
    /// particle's position, m; radius, m.)
    #[inline(always)]
    fn prediction_sphere(&self, i: usize) -> (DVec3, f64) {
        let c = &self.contacts[i];
        if c.partner != NONE {
            (c.bound, c.bound_radius)
        } else {
            (DVec3::ZERO, 0.5 * self.geometry.diameter)
        }
    }

    /// Earliest conflict (s from `t`) of a free sphere with the member on
    /// `side` of the pair in contact whose record (either member's) is
    /// `contact` (DESIGN.md §3, conflict policy): vectors from the free
    /// sphere's centre at `t` to the member's bounding-sphere centre
    /// (`ball`, m; radius from `contact` by side) and to the pair's centre
    /// of mass (`centre`, m); `g` = pair velocity − free velocity, m/s. The
    /// bounding-sphere time ([`member_bound`]), refined within the contact
    /// by [`member_touch_time`] (the member moving on its release arc).
    #[inline(always)]
    fn free_member_time(
        &self,
        ball: DVec3,
        centre: DVec3,
        g: DVec3,
        contact: &Contact,
        side: f64,
        t: f64,
    ) -> f64 {
        let half = 0.5 * self.geometry.diameter;
        let ball_radius = if side == contact.sign {
            contact.bound_radius
        } else {
            contact.partner_bound_radius
        };
        let reach = ball_radius + half;
        let from = composite_time(ball, g, reach * reach);
        let window = contact.release - t;
        if from >= window {
            // after the release, when both members are predicted afresh
            return from;
        }
        let duration = contact.release - contact.start;
        let rate = contact.rotation / duration;
        let arc = MemberArc {
            n0: contact.n0,
            t0: contact.t0,
            side,
            radius: half,
            angle: rate * (t - contact.start),
            rate,
        };
        member_touch_time(-centre, -g, &arc, self.geometry.diameter, from, window)
    }

    /// [`Self::scan_cell`] for delayed rules: a member of a pair in contact
    /// is its bounding sphere ([`member_bound`], DESIGN.md §3).
    #[inline(always)]
    fn scan_cell_delayed(
        &self,
        i: usize,
        t: f64,
        slot: usize,
        shift: DVec3,
        best: &mut f64,
        partner: &mut u32,
    ) {
        let mut k = self.cells.head(slot);
        if k == NONE {
            // Most cells are empty in the dilute gases this path serves
            // (cells of edge ≥ 2.5σ): skip the set-up below.
            return;
        }
        let items = &self.particles.items;
        let me = &items[i];
        let mine = &self.contacts[i];
        let me_in = mine.partner != NONE;
        let (offset, my_radius) = self.prediction_sphere(i);
        let origin = me.position - shift + offset;
        let vi = me.velocity;
        while k != NONE {
            let q = &items[k as usize];
            if k as usize != i && !(me_in && k == mine.partner) {
                let theirs = &self.contacts[k as usize];
                let q_in = theirs.partner != NONE;
                let r = q.position + q.velocity * (t - q.time) - origin;
                let dt = if me_in && q_in {
                    // two pairs in contact: their bounding spheres
                    let d = my_radius + theirs.bound_radius;
                    composite_time(r + theirs.bound, q.velocity - vi, d * d)
                } else if q_in {
                    // free `i` against member `k` (vectors from `i`)
                    self.free_member_time(
                        r + theirs.bound,
                        r + theirs.offset,
                        q.velocity - vi,
                        theirs,
                        theirs.sign,
                        t,
                    )
                } else if me_in {
                    // member `i` against free `k` (vectors from `k`; `r`
                    // is from `i`'s bounding-sphere centre)
                    self.free_member_time(
                        -r,
                        mine.offset - mine.bound - r,
                        vi - q.velocity,
                        mine,
                        mine.sign,
                        t,
                    )
                } else {
                    pair_collision_time(r, q.velocity - vi, self.sigma_sq)
                };
                if dt < *best {
                    *best = dt;
                    *partner = k;
                }
            }
            k = q.next;
        }
    }

    /// Collision candidates of particle `i` (state at `t`) when pairs in
    /// contact live in the contact grid; improves (`best`, `partner`). A
    /// free particle scans the free particles of its 27 fine cells as under
    /// the constant rule and, when its cell is flagged as within reach of
    /// a member (contact_grid.rs), the members of the 27 coarse cells
    /// around it; the first member of a pair scans the free particles of
    /// the pair's box (`Contact::scan_box`) for both members' spheres
    /// (exact conflict times, [`member_touch_time`]), and a member scans
    /// the other members of the 27 coarse cells for its own bounding
    /// sphere ([`member_bound`]; the first for both when `single`). Both
    /// members are in the contact grid: a free sphere
    /// touching a member's sphere is at most 2σ from that member, two
    /// touching member spheres have their members at most 3σ apart, and
    /// coarse cells have edge ≥ 3σ.
    ///
    /// `flags`: the contact grid's reach flags, lent out when `i` is a
    /// first member ([`ContactGrid::take_flags`]; empty otherwise), which
    /// this scan flags for the pair's box.
    #[inline(always)]
    fn predict_with_contact_grid(
        &self,
        i: usize,
        t: f64,
        flags: &mut [f64],
        best: &mut f64,
        partner: &mut u32,
    ) {
        let Some(grid) = self.contact_grid.as_ref() else {
            return;
        };
        let cell = self.particles.items[i].cell;
        let contact = &self.contacts[i];
        if contact.partner != NONE {
            if contact.sign < 0.0 {
                // The first member scans the pair's box for free particles,
                // for both members' spheres.
                // Both bounding spheres lie in the sphere of radius `hull`
                // about the centre of mass (mirror images of each other): a
                // free sphere that does not reach it before the release
                // meets neither.
                let hull = (contact.bound - contact.offset).length() + contact.bound_radius;
                let hull_reach = hull + 0.5 * self.geometry.diameter;
                let hull_reach_sq = hull_reach * hull_reach;
                // The same pass flags the box for free particles until the
                // release (reach flags, contact_grid.rs; again at a rescan).
                let until = contact.release;
                for_box(self.cells.per_axis, &contact.scan_box, |slot| {
                    flag(flags, slot, until);
                    self.scan_free_for_composite(i, t, slot, hull_reach_sq, best, partner)
                });
            } else if contact.single {
                // The first member also scans for both spheres in the
                // contact grid; this one keeps only the release.
                return;
            }
        } else {
            self.cells.for_neighbourhood(cell, |slot, shift| {
                self.scan_cell_free(i, t, slot, shift, best, partner)
            });
            if !grid.near(self.cells.slot(cell), t) {
                // no member within reach (reach flags, contact_grid.rs)
                return;
            }
        }
        grid.grid
            .for_neighbourhood(ContactGrid::coarse_cell(cell), |slot, shift| {
                self.scan_composites(grid, i, t, slot, shift, best, partner)
            });
    }

    /// Earliest conflict of first member `i` of a pair in contact, or of
    /// its partner, with the free particles of fine cell `slot` (nearest
    /// image; DESIGN.md §3, conflict policy); `hull_reach_sq` (m²) is the
    /// squared touch distance of a free sphere with the sphere about the
    /// centre of mass that holds both members' bounding spheres.
    #[inline(always)]
    fn scan_free_for_composite(
        &self,
        i: usize,
        t: f64,
        slot: usize,
        hull_reach_sq: f64,
        best: &mut f64,
        partner: &mut u32,
    ) {
        let mut k = self.cells.head(slot);
        if k == NONE {
            return;
        }
        let items = &self.particles.items;
        let contact = &self.contacts[i];
        let me = &items[i];
        let vi = me.velocity;
        let l = self.geometry.box_edge;
        let half_box = 0.5 * l;
        let window = contact.release - t;
        while k != NONE {
            let q = &items[k as usize];
            // members (i and its partner among them) are found as composites
            if self.contacts[k as usize].partner == NONE {
                let d = q.position + q.velocity * (t - q.time) - me.position;
                // from the free sphere (nearest image: positions lie within
                // a cell of [0, L), so one fold per axis) to i's sphere,
                // its partner's, and the centre of mass
                let fold = |x: f64| {
                    if x > half_box {
                        x - l
                    } else if x < -half_box {
                        x + l
                    } else {
                        x
                    }
                };
                let d = DVec3::new(fold(d.x), fold(d.y), fold(d.z));
                let g = vi - q.velocity;
                if composite_time(contact.offset - d, g, hull_reach_sq) >= window {
                    k = q.next;
                    continue;
                }
                let own = self.free_member_time(
                    contact.bound - d,
                    contact.offset - d,
                    g,
                    contact,
                    contact.sign,
                    t,
                );
                let other = self.free_member_time(
                    contact.partner_bound - d,
                    contact.offset - d,
                    g,
                    contact,
                    -contact.sign,
                    t,
                );
                let dt = own.min(other);
                if dt < *best {
                    *best = dt;
                    *partner = k;
                }
            }
            k = q.next;
        }
    }

    /// Earliest touch of particle `i` (state at `t`; free, or a member
    /// seen as its bounding sphere) with the bounding spheres of the
    /// members in coarse cell `slot` of `grid` (image shifted by `shift`):
    /// centre distance = the sum of the two radii.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn scan_composites(
        &self,
        grid: &ContactGrid,
        i: usize,
        t: f64,
        slot: usize,
        shift: DVec3,
        best: &mut f64,
        partner: &mut u32,
    ) {
        let mut k = grid.grid.head(slot);
        if k == NONE {
            return;
        }
        let items = &self.particles.items;
        let me = &items[i];
        let mine = &self.contacts[i];
        let me_in = mine.partner != NONE;
        let (offset, my_radius) = self.prediction_sphere(i);
        let origin = me.position - shift + offset;
        let vi = me.velocity;
        // the partner's sphere too when this first member scans for both
        let both = me_in && mine.single;
        let origin2 = me.position - shift + mine.partner_bound;
        while k != NONE {
            if k as usize != i && k != mine.partner {
                let q = &items[k as usize];
                let theirs = &self.contacts[k as usize];
                let now = q.position + q.velocity * (t - q.time);
                let g = q.velocity - vi;
                if !me_in {
                    // free `i` against member `k` (vectors from `i`)
                    let dt = self.free_member_time(
                        now + theirs.bound - origin,
                        now + theirs.offset - origin,
                        g,
                        theirs,
                        theirs.sign,
                        t,
                    );
                    if dt < *best {
                        *best = dt;
                        *partner = k;
                    }
                    k = grid.next(k);
                    continue;
                }
                let now = now + theirs.bound;
                let reach = my_radius + theirs.bound_radius;
                let mut dt = composite_time(now - origin, g, reach * reach);
                if both {
                    let reach2 = mine.partner_bound_radius + theirs.bound_radius;
                    dt = dt.min(composite_time(now - origin2, g, reach2 * reach2));
                }
                if dt < *best {
                    *best = dt;
                    *partner = k;
                }
            }
            k = grid.next(k);
        }
    }

    /// Full prediction for particle `i`, whose state is at `t`.
    fn predict(&mut self, i: usize, t: f64) {
        let mut best = f64::INFINITY;
        let mut partner = NO_PARTNER;
        if R::DELAYED {
            if let Some(grid) = self.contact_grid.as_mut() {
                let c = &self.contacts[i];
                let first = c.partner != NONE && c.sign < 0.0;
                let mut flags = if first { grid.take_flags() } else { Vec::new() };
                self.predict_with_contact_grid(i, t, &mut flags, &mut best, &mut partner);
                if first && let Some(grid) = self.contact_grid.as_mut() {
                    grid.put_flags(flags);
                }
            } else {
                self.cells
                    .for_neighbourhood(self.particles.items[i].cell, |slot, shift| {
                        self.scan_cell_delayed(i, t, slot, shift, &mut best, &mut partner)
                    });
            }
            // A member's release is its event unless a conflict comes first.
            let c = &self.contacts[i];
            if c.partner != NONE && c.release - t <= best {
                best = (c.release - t).max(0.0);
                partner = c.partner;
            }
        } else {
            self.cells
                .for_neighbourhood(self.particles.items[i].cell, |slot, shift| {
                    self.scan_cell(i, t, slot, shift, &mut best, &mut partner)
                });
        }
        let partner_collisions = if partner == NO_PARTNER {
            0
        } else {
            self.predictions[partner as usize].collisions
        };
        let exits = self.exit_times(i, t);
        let p = &mut self.predictions[i];
        p.collision_time = t + best;
        p.partner = partner;
        p.partner_collisions = partner_collisions;
        p.exits = exits;
        p.crossing_time = exits[0].min(exits[1]).min(exits[2]);
    }

    /// Particle `i` leaves its cell at `t`.
    fn cross(&mut self, i: usize, t: f64) {
        self.counters.crossings += 1;
        let box_edge = self.geometry.box_edge;
        let p = &mut self.particles.items[i];
        p.advance(t);
        let old_cell = p.cell;
        let mut c = unpack(old_cell);
        let (r, v) = (p.position, p.velocity);
        // The stored exit times (every change of a particle's motion or
        // cell re-predicts them): the crossed axis is the first whose exit
        // time is the crossing time (the event being run).
        let mut exits = self.predictions[i].exits;
        let axis = if exits[0] <= exits[1].min(exits[2]) {
            0
        } else if exits[1] <= exits[2] {
            1
        } else {
            2
        };
        let n = self.cells.per_axis;
        let sign: isize = if v[axis] > 0.0 { 1 } else { -1 };
        let mut position = r;
        if sign > 0 {
            if c[axis] + 1 == n {
                c[axis] = 0;
                position[axis] -= box_edge;
            } else {
                c[axis] += 1;
            }
        } else if c[axis] == 0 {
            c[axis] = n - 1;
            position[axis] += box_edge;
        } else {
            c[axis] -= 1;
        }
        lists::remove(&mut self.cells, &mut self.particles, i);
        let p = &mut self.particles.items[i];
        p.position = position;
        p.cell = super::cells::pack(c);
        let new_cell = p.cell;
        lists::insert(&mut self.cells, &mut self.particles, i);
        let coarse_changed =
            ContactGrid::coarse_cell(old_cell) != ContactGrid::coarse_cell(new_cell);
        if R::DELAYED
            && self.contacts[i].partner != NONE
            && let Some(grid) = self.contact_grid.as_mut()
        {
            // A member of a pair in contact: move it in the contact grid.
            // Its box and the reach flags hold for the whole contact, so
            // only a new coarse cell (other pairs' members in reach, see
            // `predict_with_contact_grid`) calls for a new prediction.
            if coarse_changed {
                grid.remove(i, old_cell);
                grid.insert(i, new_cell);
                self.predict(i, t);
            } else {
                let exits = self.exit_times(i, t);
                self.predictions[i].exits = exits;
                self.predictions[i].crossing_time = exits[0].min(exits[1]).min(exits[2]);
            }
            self.requeue(i);
            return;
        }

        let old = self.predictions[i];
        // The old prediction holds if it had no partner (nothing within
        // reach) or its partner has not collided since.
        let candidate_valid = old.partner == NO_PARTNER
            || self.predictions[old.partner as usize].collisions == old.partner_collisions;
        if candidate_valid {
            // The old candidate still holds; only the newly adjacent layer
            // of 9 cells can offer an earlier collision.
            let mut best = f64::INFINITY;
            let mut partner = NO_PARTNER;
            if R::DELAYED
                && let Some(grid) = self.contact_grid.as_ref()
            {
                // A free particle: the new fine layer as under the constant
                // rule (free particles only), and the members if in reach.
                self.cells
                    .for_new_layer(new_cell, axis, sign, |slot, shift| {
                        self.scan_cell_free(i, t, slot, shift, &mut best, &mut partner)
                    });
                if grid.near(self.cells.slot(new_cell), t) {
                    // A member may have come within reach since the last
                    // scan (reach flags, contact_grid.rs): all 27 coarse cells.
                    grid.grid.for_neighbourhood(
                        ContactGrid::coarse_cell(new_cell),
                        |slot, shift| {
                            self.scan_composites(grid, i, t, slot, shift, &mut best, &mut partner)
                        },
                    );
                }
            } else if R::DELAYED {
                // Only occupied cells cost a call of the (not inlined) scan
                // (with the early return above: −18% instructions per
                // collision at φ = 0.001, tools/bench-geometric-ir.sh).
                let mut layer = OccupiedCells::<9>::new();
                self.cells
                    .for_new_layer(new_cell, axis, sign, |slot, shift| {
                        layer.push(&self.cells, slot, shift)
                    });
                for &(slot, shift) in layer.as_slice() {
                    self.scan_cell_delayed(i, t, slot, shift, &mut best, &mut partner);
                }
            } else {
                self.cells
                    .for_new_layer(new_cell, axis, sign, |slot, shift| {
                        self.scan_cell(i, t, slot, shift, &mut best, &mut partner)
                    });
            }
            if t + best < old.collision_time {
                self.predictions[i].collision_time = t + best;
                self.predictions[i].partner = partner;
                self.predictions[i].partner_collisions =
                    self.predictions[partner as usize].collisions;
            }
            // Only the crossed axis has new bounds; the other two exit
            // times are unchanged (same velocity and bounds; absolute).
            let (lower, upper) = self.cells.bounds(c[axis]);
            exits[axis] = t + interval_exit_time(position[axis], v[axis], lower, upper);
            self.predictions[i].exits = exits;
            self.predictions[i].crossing_time = exits[0].min(exits[1]).min(exits[2]);
        } else {
            self.predict(i, t);
        }
        self.requeue(i);
    }

    /// Particles `i` and `j` collide at `t`.
    fn collide(&mut self, i: usize, j: usize, t: f64) {
        if R::DELAYED {
            self.collide_delayed(i, j, t);
            return;
        }
        let items = &mut self.particles.items;
        items[i].advance(t);
        items[j].advance(t);
        let shift = self.cells.adjacent_shift(items[i].cell, items[j].cell);
        let r = items[j].position + shift - items[i].position;
        let distance = r.length();
        let normal = r / distance;
        let g = items[j].velocity - items[i].velocity;
        let normal_speed = -g.dot(normal);
        let (restitution, tc_elastic) = self.rule.restitution(i, j, t, normal_speed);
        // g' = g − (1 + ε)(g·n) n; equal masses share the change equally.
        let dv: DVec3 = normal * (0.5 * (1.0 + restitution) * normal_speed);
        items[j].velocity += dv;
        items[i].velocity -= dv;
        let mass = self.geometry.mass;
        let counters = &mut self.counters;
        counters.collisions += 1;
        let energy_lost =
            0.25 * mass * (1.0 - restitution * restitution) * normal_speed * normal_speed;
        counters.energy_dissipated += energy_lost;
        counters.virial += mass * distance * 0.5 * (1.0 + restitution) * normal_speed;
        counters.tc_collisions += tc_elastic as u64;
        let g_sq = g.length_squared();
        let e_sq = if g_sq > 0.0 {
            (1.0 - normal_speed * normal_speed / g_sq).max(0.0)
        } else {
            0.0
        };
        let bin = ((e_sq.sqrt() * 20.0) as usize).min(19);
        counters.eccentricity_histogram[bin] += 1;
        if let Some(log) = self.collision_log.as_mut() {
            log.push((t, i as u32, j as u32));
        }
        if let Some(watcher) = self.collision_watcher.as_mut()
            && watcher.offer()
        {
            watcher.record(&CollisionEvent {
                time: t,
                eccentricity: e_sq.sqrt(),
                impact_speed: g_sq.sqrt(),
                restitution,
                tc_elastic,
                energy_lost,
            });
        }
        self.after_pair_event(i, j, t);
    }

    /// After a collision or a contact start of `i` and `j` at `t`: their
    /// collision counters move on (so queued events of theirs go stale), the
    /// event-storm window counts them, and both are re-predicted and queued.
    #[inline(always)]
    fn after_pair_event(&mut self, i: usize, j: usize, t: f64) {
        for k in [i, j] {
            self.predictions[k].collisions = self.predictions[k].collisions.wrapping_add(1);
        }
        self.watch_storm(i, t);
        self.watch_storm(j, t);
        self.predict(i, t);
        self.predict(j, t);
        self.requeue(i);
        self.requeue(j);
    }

    /// A delayed-rule event between `i` and `j` at `t`: the release of a
    /// pair in contact, a conflict (a third particle touches a composite),
    /// or the start of a contact.
    fn collide_delayed(&mut self, i: usize, j: usize, t: f64) {
        let pi = self.contacts[i].partner;
        let pj = self.contacts[j].partner;
        if pi == j as u32 {
            self.release(i, t, false);
            for k in [i, j] {
                self.predict(k, t);
                self.requeue(k);
            }
            return;
        }
        if pi != NONE || pj != NONE {
            // Conflict: release the composite(s) at once; the third particle
            // goes on unchanged. When that is `j` (the partner of `i`'s
            // event), its trajectory did not change, so its own prediction
            // still holds (or goes stale, as the released pair moved on):
            // it is not re-predicted; the released members predict
            // against it.
            self.counters.conflicts += 1;
            let mut touched = [
                i,
                if pj == NONE { usize::MAX } else { j },
                usize::MAX,
                usize::MAX,
            ];
            if pi != NONE {
                self.release(i, t, true);
                touched[2] = pi as usize;
            }
            if pj != NONE {
                self.release(j, t, true);
                touched[3] = pj as usize;
            }
            for k in touched {
                if k != usize::MAX {
                    self.particles.items[k].advance(t);
                    self.predict(k, t);
                    self.requeue(k);
                }
            }
            return;
        }
        self.start_contact(i, j, t);
    }

    /// Free particles `i` and `j` touch at `t`: they become a composite
    /// moving with the centre-of-mass velocity until t + τ*.
    fn start_contact(&mut self, i: usize, j: usize, t: f64) {
        let items = &mut self.particles.items;
        items[i].advance(t);
        items[j].advance(t);
        let shift = self.cells.adjacent_shift(items[i].cell, items[j].cell);
        let r = items[j].position + shift - items[i].position;
        let distance = r.length();
        let n0 = r / distance;
        let (vi, vj) = (items[i].velocity, items[j].velocity);
        let g = vj - vi;
        let v = g.length();
        let gt = g - n0 * g.dot(n0);
        let gt_len = gt.length();
        let e = if v > 0.0 {
            (gt_len / v).min(1.0 - f64::EPSILON)
        } else {
            0.0
        };
        let t0 = if gt_len > 0.0 {
            gt / gt_len
        } else {
            n0.any_orthonormal_vector()
        };
        let out = self.rule.contact(e, v);
        let g_out = (n0 * out.velocity[0] + t0 * out.velocity[1]) * v;
        let centre_velocity = 0.5 * (vi + vj);
        let common = Contact {
            partner: NONE,
            sign: 0.0,
            start: t,
            release: t + out.release_time,
            offset: DVec3::ZERO,
            incoming: DVec3::ZERO,
            g_in: g,
            g_out,
            n0,
            t0,
            rotation: out.release_normal[1].atan2(out.release_normal[0]),
            ..NO_CONTACT
        };
        // Release positions: c ∓ (σ/2) n(f) (equal masses, see `release`).
        let (sin, cos) = common.rotation.sin_cos();
        let n_star = n0 * cos + t0 * sin;
        let half = 0.5 * self.geometry.diameter;
        let bound = |side: f64| member_bound(n0, n_star, common.rotation, half, half, side);
        let ((bound_i, radius_i), (bound_j, radius_j)) = (bound(-1.0), bound(1.0));
        let (offset_i, offset_j) = (0.5 * distance * n0, -0.5 * distance * n0);
        let (own_i, own_j) = (offset_i + bound_i, offset_j + bound_j);
        // The first member scans the pair's box for free particles (both
        // spheres), and the coarse cells for other pairs' members for both
        // spheres when another pair's sphere (at most 1.5σ from its member)
        // touching either lies within 3 fine cells (one coarse cell) of
        // it; else each member scans the coarse cells for its own sphere.
        let partner_of_i = distance * n0 + own_j;
        let reach = (own_i.length() + radius_i).max(partner_of_i.length() + radius_j);
        let width = self.cells.width;
        let single = self.contact_grid.is_some() && reach + 3.0 * half <= 3.0 * width;
        // The pair's box (see `Contact::scan_box`): both spheres, dilated by
        // a free sphere's radius, from t0 to the release (moving with the
        // centre of mass), in cells of the first member's image.
        let motion = centre_velocity * out.release_time;
        let mut scan_box = [0i32; 6];
        let n = self.cells.per_axis as i32;
        for axis in 0..3 {
            let p = items[i].position[axis];
            let spheres = [(own_i[axis], radius_i), (partner_of_i[axis], radius_j)];
            let lo = spheres
                .iter()
                .map(|&(c, r)| p + c + motion[axis].min(0.0) - r - half)
                .fold(f64::INFINITY, f64::min);
            let hi = spheres
                .iter()
                .map(|&(c, r)| p + c + motion[axis].max(0.0) + r + half)
                .fold(f64::NEG_INFINITY, f64::max);
            // a rounding margin of 1e-9 cell; at most all cells once (then
            // lo ≥ −n and hi < 2n, as `for_box` needs: the spheres are
            // within 3σ of the member, which lies in [0, L))
            let (lo, hi) = (floor_cell(lo / width - 1e-9), floor_cell(hi / width + 1e-9));
            let (lo, hi) = if hi - lo + 1 >= n {
                (0, n - 1)
            } else {
                (lo, hi)
            };
            scan_box[axis] = lo;
            scan_box[axis + 3] = hi;
        }
        self.contacts[i] = Contact {
            partner: j as u32,
            sign: -1.0,
            offset: offset_i,
            bound: own_i,
            bound_radius: radius_i,
            partner_bound: partner_of_i,
            partner_bound_radius: radius_j,
            single,
            scan_box,
            incoming: vi,
            ..common
        };
        self.contacts[j] = Contact {
            partner: i as u32,
            sign: 1.0,
            offset: offset_j,
            bound: own_j,
            bound_radius: radius_j,
            partner_bound: -distance * n0 + own_i,
            partner_bound_radius: radius_i,
            single,
            scan_box,
            incoming: vj,
            ..common
        };
        items[i].velocity = centre_velocity;
        items[j].velocity = centre_velocity;
        let (cell_i, cell_j) = (items[i].cell, items[j].cell);
        if let Some(grid) = self.contact_grid.as_mut() {
            // both members, each its own bounding sphere (see predict_with_contact_grid)
            grid.insert(i, cell_i);
            grid.insert(j, cell_j);
            // (the first member's prediction flags the box, see
            // predict_with_contact_grid)
        }
        let counters = &mut self.counters;
        counters.collisions += 1;
        counters.contacts += 1;
        counters.table_misses += out.table_miss as u64;
        let bin = ((e * 20.0) as usize).min(19);
        counters.eccentricity_histogram[bin] += 1;
        if let Some(log) = self.collision_log.as_mut() {
            log.push((t, i as u32, j as u32));
        }
        if let Some(watcher) = self.collision_watcher.as_mut()
            && watcher.offer()
        {
            // The rule's outcome as at a normal release (e < 1, so c > 0):
            // ε_n^HS = g*·n0 / (−g·n0) (Eq. 1), ΔE = m (v² − |g*|²) / 4.
            let [gn, gt] = out.velocity;
            watcher.record(&CollisionEvent {
                time: t,
                eccentricity: e,
                impact_speed: v,
                restitution: gn / (1.0 - e * e).sqrt(),
                tc_elastic: false,
                energy_lost: 0.25 * self.geometry.mass * v * v * (1.0 - gn * gn - gt * gt),
            });
        }
        self.after_pair_event(i, j, t);
    }

    /// Release the pair of member `i` at `t`: at separation σ along n*
    /// (or, after a conflict, along the axis turned by the elapsed fraction
    /// of φ*, with the normal part of g* mirrored if it would approach along
    /// that axis: |g*|, momentum and pair angular momentum unchanged) around
    /// the untouched centre of mass, with g*. Books the energy change.
    /// The caller re-predicts.
    fn release(&mut self, i: usize, t: f64, conflict: bool) {
        let p = self.contacts[i].partner as usize;
        let (first, second) = if self.contacts[i].sign < 0.0 {
            (i, p)
        } else {
            (p, i)
        };
        // (the fields needed, not a copy of the whole record)
        let Contact {
            start,
            release,
            rotation,
            n0,
            t0,
            g_in,
            g_out,
            ..
        } = self.contacts[first];
        let fraction = if conflict && release > start {
            ((t - start) / (release - start)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let (sin, cos) = (rotation * fraction).sin_cos();
        let n = n0 * cos + t0 * sin;
        let mut g = g_out;
        if conflict {
            let gn = g.dot(n);
            if gn < 0.0 {
                g -= 2.0 * gn * n;
            }
        }
        let half = 0.5 * self.geometry.diameter;
        let box_edge = self.geometry.box_edge;
        for (k, sign) in [(first, -1.0), (second, 1.0)] {
            let offset = self.contacts[k].offset;
            let item = &mut self.particles.items[k];
            item.advance(t);
            let centre_velocity = item.velocity;
            let r = item.position + offset + sign * half * n;
            item.velocity = centre_velocity + sign * 0.5 * g;
            let old_cell = item.cell;
            if let Some(grid) = self.contact_grid.as_mut() {
                // (the box's reach flags lapse by themselves at the planned
                // release, contact_grid.rs)
                grid.remove(k, old_cell);
            }
            let wrapped = DVec3::new(
                wrap(r.x, box_edge),
                wrap(r.y, box_edge),
                wrap(r.z, box_edge),
            );
            let new_cell = self.cells.cell_of(wrapped);
            item.position = wrapped;
            if new_cell != old_cell {
                // (mostly the same cell: the member moves by ≤ σ/2 |n − n0|)
                lists::remove(&mut self.cells, &mut self.particles, k);
                self.particles.items[k].cell = new_cell;
                lists::insert(&mut self.cells, &mut self.particles, k);
            }
            // every reader of a contact record asks `partner` first
            self.contacts[k].partner = NONE;
            self.predictions[k].collisions = self.predictions[k].collisions.wrapping_add(1);
        }
        let mass = self.geometry.mass;
        let counters = &mut self.counters;
        counters.energy_dissipated += 0.25 * mass * (g_in.length_squared() - g.length_squared());
        counters.virial += 0.5 * mass * self.geometry.diameter * n0.dot(g - g_in);
    }

    /// Count particle `i`'s collisions within the storm window.
    #[inline]
    fn watch_storm(&mut self, i: usize, t: f64) {
        let p = &mut self.predictions[i];
        if t - p.storm_start > self.storm.window {
            p.storm_start = t;
            p.storm_base = p.collisions;
        } else {
            let count = p.collisions.wrapping_sub(p.storm_base);
            if count > self.storm.collisions && self.storm_hit.is_none() {
                self.storm_hit = Some((i, count));
            }
        }
    }
}
