//! The run loop: pop the earliest particle event, tell what it is, run it;
//! samples and frames on their [`Schedule`]s, the stop flag and progress
//! through a [`Poller`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::Engine;
use crate::engine::collision_rule::CollisionRule;
use crate::engine::observer::{Counters, Observer};
use crate::engine::queue::Scheduler;
use crate::engine::state::NONE;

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

/// What the pair event of a particle is, told from the state of the two
/// particles when it is run (`Engine::pair_event`). "Collisions" in the
/// counters count [`PairEvent::Collision`] and [`PairEvent::Hold`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairEvent {
    /// Two spheres collide (instantaneous rules: constant ε, central).
    Collision,
    /// Two free spheres touch under a delayed rule and are held for τ*.
    Hold,
    /// The two members of a held pair are released at the end of the hold.
    Release,
    /// A sphere touches a member of a held pair (not its partner): the
    /// held pair(s) are released at once.
    Conflict,
}

/// `count` observations equally spaced over a run that ends at `stop`: the
/// first at the run's start, the last at its end; in collisions (rounded
/// up) or in simulated time, as the run ends. Samples and frames have one
/// each.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    stop: StopAt,
    start_collisions: u64,
    start_time: f64,
    count: usize,
    /// observations taken.
    taken: usize,
    /// when the next is due: at this collision count (runs on collisions;
    /// else never) or this time (s; runs on time; else never).
    due_collisions: u64,
    due_time: f64,
}

impl Schedule {
    /// `count` (0 = none, else ≥ 2) observations over a run from
    /// `start_collisions` and `start_time` (s) to `stop` (counted from
    /// there); the first is due at once.
    pub fn new(count: usize, stop: StopAt, start_collisions: u64, start_time: f64) -> Self {
        debug_assert!(count != 1);
        let mut schedule = Schedule {
            stop,
            start_collisions,
            start_time,
            count,
            taken: 0,
            due_collisions: u64::MAX,
            due_time: f64::INFINITY,
        };
        schedule.set_due();
        schedule
    }

    /// Whether observations are left.
    #[inline(always)]
    pub fn pending(&self) -> bool {
        self.taken < self.count
    }

    /// Whether the next observation is the last.
    #[inline(always)]
    pub fn next_is_last(&self) -> bool {
        self.taken + 1 == self.count
    }

    /// When the next observation is due on a run on time (s; +∞ when none
    /// is left or the run is on collisions).
    #[inline(always)]
    pub fn due_time(&self) -> f64 {
        self.due_time
    }

    /// Whether the next observation is due at `collisions` on a run on
    /// collisions (never on a run on time, nor when none is left).
    #[inline(always)]
    pub fn due_at(&self, collisions: u64) -> bool {
        collisions >= self.due_collisions
    }

    /// The next observation was taken.
    #[inline(always)]
    pub fn take(&mut self) {
        self.taken += 1;
        self.set_due();
    }

    /// The fraction of the run done at `collisions` and time `now` (s).
    pub fn fraction_done(&self, collisions: u64, now: f64) -> f64 {
        match self.stop {
            StopAt::Collisions(total) => {
                (collisions - self.start_collisions) as f64 / total.max(1) as f64
            }
            StopAt::Time(total) => (now - self.start_time) / total,
        }
    }

    /// Observation `taken` of `count`: collision count start + ⌈total k /
    /// (count − 1)⌉, or time start + total k / (count − 1) (the last exactly
    /// at the end).
    fn set_due(&mut self) {
        let (k, count) = (self.taken, self.count);
        self.due_collisions = u64::MAX;
        self.due_time = f64::INFINITY;
        if k >= count {
            return;
        }
        match self.stop {
            StopAt::Collisions(total) => {
                self.due_collisions = self.start_collisions
                    + (total as u128 * k as u128).div_ceil((count - 1) as u128) as u64;
            }
            StopAt::Time(total) => {
                self.due_time = if k == count - 1 {
                    self.start_time + total
                } else {
                    self.start_time + total * k as f64 / (count - 1) as f64
                };
            }
        }
    }
}

/// Polls the stop flag every 4 096 events and reports progress every
/// 65 536.
pub struct Poller<'a> {
    polls: u32,
    stop: Option<&'a AtomicBool>,
    progress: &'a mut dyn FnMut(f64),
}

impl<'a> Poller<'a> {
    pub fn new(stop: Option<&'a AtomicBool>, progress: &'a mut dyn FnMut(f64)) -> Self {
        Poller {
            polls: 0,
            stop,
            progress,
        }
    }

    /// Count an event; now and then tell whether the stop flag is raised,
    /// or else hand `progress` the `fraction` done.
    #[inline(always)]
    pub fn stop_raised(&mut self, fraction: impl FnOnce() -> f64) -> bool {
        self.polls = self.polls.wrapping_add(1);
        if self.polls & 0xFFF != 0 {
            return false;
        }
        if self.stop.is_some_and(|flag| flag.load(Ordering::Relaxed)) {
            return true;
        }
        if self.polls & 0xFFFF == 0 {
            (self.progress)(fraction());
        }
        false
    }
}

/// A run's observers and when they look: samples (statistics) and frames
/// (positions only), each on its own [`Schedule`].
struct Observations<'o, 'a, 'f> {
    samples: Schedule,
    frames: Schedule,
    observers: &'o mut [&'a mut dyn Observer],
    frame_observers: &'o mut [&'f mut dyn Observer],
    /// wall-clock seconds spent on them.
    seconds: f64,
}

/// Guard against runs on collisions that wait for collisions that never
/// come (parallel motion): far more events than crossings of the whole
/// box.
struct QuietGuard {
    /// events since the last pair event.
    events: u64,
    /// the most allowed (never reached on a run on time).
    limit: u64,
}

impl QuietGuard {
    /// The guard of a run of `particles` to `stop`: 10⁶ + 1000 N events on
    /// a run on collisions.
    fn new(particles: usize, stop: StopAt) -> Self {
        let limit = match stop {
            StopAt::Collisions(_) => 1_000_000 + 1000 * particles as u64,
            StopAt::Time(_) => u64::MAX,
        };
        QuietGuard { events: 0, limit }
    }

    /// Count an event at `t` (s); fails past the limit.
    #[inline(always)]
    fn count(&mut self, t: f64) -> crate::Result<()> {
        self.events += 1;
        if self.events > self.limit {
            return Err(crate::Error::internal(format!(
                "no collision in {} events at t = {} s: the collision target cannot be reached (are all particles moving together?)",
                self.events,
                crate::format::significant(t, 6)
            )));
        }
        Ok(())
    }
}

impl<R: CollisionRule, Q: Scheduler> Engine<R, Q> {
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
        let loop_start = Instant::now();
        let (collisions, now) = (self.counters.collisions, self.now);
        let frames = if frames == 0 { 0 } else { frames.max(2) };
        let mut out = Observations {
            samples: Schedule::new(plan.samples.max(2), plan.stop, collisions, now),
            frames: Schedule::new(frames, plan.stop, collisions, now),
            observers,
            frame_observers,
            seconds: 0.0,
        };
        let mut poller = Poller::new(stop, progress);
        let mut quiet = QuietGuard::new(self.particles.len(), plan.stop);
        self.observe_start(&mut out)?;
        let reason = loop {
            let fraction = || {
                out.samples
                    .fraction_done(self.counters.collisions, self.now)
            };
            if poller.stop_raised(fraction) {
                self.observe_last(&mut out, self.now)?;
                break StopReason::Interrupted;
            }
            // (the queue is looked at once per event: observations do not
            // change it)
            let next = self.queue.peek();
            if self.observe_before(&mut out, next)? {
                break StopReason::Completed;
            }
            let Some((t, i)) = next else {
                break StopReason::Completed;
            };
            self.now = t;
            self.counters.events += 1;
            quiet.count(t)?;
            if !self.run_event(i, t) {
                continue;
            }
            quiet.events = 0;
            if let Some((particle, count)) = self.storm_hit {
                self.observe_last(&mut out, t)?;
                break StopReason::EventStorm {
                    particle,
                    time: t,
                    collisions_in_window: count,
                };
            }
            if self.observe_after_pair_event(&mut out, t)? {
                break StopReason::Completed;
            }
        };
        self.finish_run(reason, loop_start, out.seconds)
    }

    /// Run the event of particle `i` at `t`: a cell crossing, a stale pair
    /// event (re-predicted) or a pair event (told by [`Self::pair_event`]).
    /// Returns whether it was a pair event.
    #[inline(always)]
    fn run_event(&mut self, i: usize, t: f64) -> bool {
        self.prefetch_upcoming();
        let prediction = self.predictions[i];
        if prediction.crossing_time <= prediction.pair_time {
            self.cross(i, t);
            return false;
        }
        let j = prediction.partner as usize;
        if self.predictions[j].collisions != prediction.partner_collisions {
            self.counters.stale += 1;
            self.particles.items[i].advance(t);
            self.predict(i, t);
            self.requeue(i);
            return false;
        }
        match self.pair_event(i, j) {
            PairEvent::Collision => self.collide(i, j, t),
            PairEvent::Hold => self.start_hold(i, j, t),
            PairEvent::Release => self.release_pair(i, j, t),
            PairEvent::Conflict => self.conflict(i, j, t),
        }
        true
    }

    /// What the (current) pair event of `i` with partner `j` is: under an
    /// instantaneous rule a collision; under a delayed rule the release of
    /// their held pair, a conflict when either is held (with another), or
    /// else the start of a hold.
    #[inline(always)]
    pub(super) fn pair_event(&self, i: usize, j: usize) -> PairEvent {
        if !R::DELAYED {
            return PairEvent::Collision;
        }
        let (with_i, with_j) = (self.held_with[i], self.held_with[j]);
        if with_i == j as u32 {
            PairEvent::Release
        } else if with_i != NONE || with_j != NONE {
            PairEvent::Conflict
        } else {
            PairEvent::Hold
        }
    }

    /// The first frame (if any) and the first sample, at the run's start.
    /// The sample is light unless an observer wants the particles: the
    /// initial state was checked for overlaps when it was made or read,
    /// and the sums were just built from it.
    fn observe_start(&mut self, out: &mut Observations) -> crate::Result<()> {
        if out.frames.pending() {
            out.seconds += self.frame(self.now, out.frame_observers)?;
            out.frames.take();
        }
        out.seconds += self.sample(self.now, out.observers, false)?;
        out.samples.take();
        Ok(())
    }

    /// The last sample, full, at `t` (a stop or an event storm).
    fn observe_last(&mut self, out: &mut Observations, t: f64) -> crate::Result<()> {
        out.seconds += self.sample(t, out.observers, true)?;
        Ok(())
    }

    /// Before the event `next` (time, particle; `None`: the queue is
    /// empty): on a run on time, the frames and samples due before it, in
    /// time order (a frame first when both are due at once); on a run on
    /// collisions, all that are left when no collision can come (none
    /// planned, or no event left). Returns whether the run is complete.
    #[inline(always)]
    fn observe_before(
        &mut self,
        out: &mut Observations,
        next: Option<(f64, usize)>,
    ) -> crate::Result<bool> {
        match out.samples.stop {
            StopAt::Time(_) => {
                let (t_next, _) = next.unwrap_or((f64::INFINITY, 0));
                loop {
                    let (frame_due, due) = (out.frames.due_time(), out.samples.due_time());
                    if frame_due <= due && t_next >= frame_due {
                        out.seconds += self.frame(frame_due, out.frame_observers)?;
                        out.frames.take();
                        continue;
                    }
                    if t_next < due {
                        return Ok(false);
                    }
                    let last = out.samples.next_is_last();
                    out.seconds += self.sample(due, out.observers, last)?;
                    out.samples.take();
                    if !out.samples.pending() {
                        return Ok(true);
                    }
                }
            }
            StopAt::Collisions(total) => {
                if total == 0 || next.is_none_or(|(t, _)| !t.is_finite()) {
                    while out.frames.pending() {
                        out.seconds += self.frame(self.now, out.frame_observers)?;
                        out.frames.take();
                    }
                    while out.samples.pending() {
                        let last = out.samples.next_is_last();
                        out.seconds += self.sample(self.now, out.observers, last)?;
                        out.samples.take();
                    }
                    return Ok(true);
                }
                Ok(false)
            }
        }
    }

    /// After a pair event at `t`, on a run on collisions: the frames, then
    /// the samples, due at the collision count. Returns whether the run is
    /// complete.
    #[inline(always)]
    fn observe_after_pair_event(&mut self, out: &mut Observations, t: f64) -> crate::Result<bool> {
        if let StopAt::Time(_) = out.samples.stop {
            return Ok(false);
        }
        while out.frames.due_at(self.counters.collisions) {
            out.seconds += self.frame(t, out.frame_observers)?;
            out.frames.take();
        }
        while out.samples.due_at(self.counters.collisions) {
            let last = out.samples.next_is_last();
            out.seconds += self.sample(t, out.observers, last)?;
            out.samples.take();
        }
        Ok(!out.samples.pending())
    }

    /// The report of a run that ended for `reason`, the running sums
    /// rebuilt from scratch (done already when the last sample was full).
    fn finish_run(
        &mut self,
        reason: StopReason,
        loop_start: Instant,
        mut sample_seconds: f64,
    ) -> crate::Result<RunReport> {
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
}
