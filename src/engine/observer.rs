//! What the event loop hands to observers at every statistics sample.

use glam::DVec3;

/// A read-only view of the system at one sampling time. All positions are
/// at `time`; SI units.
///
/// A *full* sample carries the particle arrays; a *light* one (a sample
/// that no observer needs them for, [`Observer::wants_particles`]) has
/// empty `positions` and `velocities`, NaN `min_separation`, and its
/// `moments` come from the engine's running velocity sums
/// ([`crate::observe::VelocitySums`]): it costs O(1), not O(N). The first
/// and the last sample of a run are always full.
pub struct Snapshot<'a> {
    /// s since the start of the run.
    pub time: f64,
    /// whether `positions` and `velocities` hold the N particles' (a full
    /// sample or a frame) or are empty (a light sample).
    pub full: bool,
    /// number of particles N.
    pub particles: usize,
    /// m, in the box `[0, L)³` up to rounding (empty at a light sample).
    pub positions: &'a [DVec3],
    /// m/s (empty at a light sample). At a sample these are the booked
    /// velocities: a held pair under a delayed rule counts with its
    /// incoming velocities (docs/geometric-rule.md); a frame shows the velocities
    /// the particles move with.
    pub velocities: &'a [DVec3],
    /// moments of the booked velocities at `time` (J, J, 1, 1; see
    /// [`crate::observe::Moments`]): [`crate::observe::measure`] of
    /// `velocities` at a full sample, the running sums' at a light sample
    /// and at a frame.
    pub moments: crate::observe::Moments,
    /// the moments of the engine's running velocity sums as they stood at
    /// this sample, before a full sample rebuilt them from scratch (equal to
    /// `moments` at a light sample): their difference from `moments` at a
    /// full sample is the sums' round-off drift.
    pub running_moments: crate::observe::Moments,
    /// particle mass, kg.
    pub mass: f64,
    /// sphere diameter σ = l, m.
    pub diameter: f64,
    /// cube edge L, m.
    pub box_edge: f64,
    /// collisions, events, energy sums so far.
    pub counters: &'a Counters,
    /// smallest pair distance over σ at this time (NaN where not taken: at
    /// a light sample and at a frame).
    pub min_separation: f64,
}

/// Running totals of the event loop.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    /// pair collisions executed.
    pub collisions: u64,
    /// events popped from the queue (collisions, cell crossings, stale).
    pub events: u64,
    /// cell crossings.
    pub crossings: u64,
    /// stale predictions discarded (partner collided meanwhile).
    pub stale: u64,
    /// kinetic energy dissipated, summed over collisions, J.
    pub energy_dissipated: f64,
    /// collisional virial Σ r_ij·Δp_j over collisions, J·s (= kg m²/s).
    pub virial: f64,
    /// collisions made elastic by the TC model.
    pub tc_collisions: u64,
    /// collisions by eccentricity e = |g_t|/|g|, 20 equal bins on [0, 1).
    pub eccentricity_histogram: [u64; 20],
    /// geometric rule: contacts begun (= collisions), conflicts with a
    /// third particle, direct solver calls outside the table.
    pub contacts: u64,
    pub conflicts: u64,
    pub table_misses: u64,
}

/// Receives a snapshot at every statistics sample (t = 0, …, final).
pub trait Observer {
    /// Look at the system; an error ends the run.
    fn observe(&mut self, snapshot: &Snapshot) -> crate::Result<()>;

    /// Whether this observer needs the particle arrays (positions,
    /// velocities) and `min_separation` at every sample. When no
    /// observer of a run does, its samples before the last are light (see
    /// [`Snapshot`]). Frames always carry the arrays.
    fn wants_particles(&self) -> bool {
        true
    }
}

/// One executed pair collision, as a [`CollisionWatcher`] sees it. SI units.
/// Under a delayed (geometric) rule it is reported when the hold starts,
/// with the rule's outcome for an undisturbed release at t + τ*; a conflict
/// that releases the pair early can change the energy booked then.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionEvent {
    /// s (the hold's start under a delayed rule).
    pub time: f64,
    /// impact eccentricity e = |g_t| / |g| ∈ [0, 1] (seed paper, Eq. 13).
    pub eccentricity: f64,
    /// impact speed |g|, m/s.
    pub impact_speed: f64,
    /// normal restitution along the initial normal, ε = g′·n0 / (−g·n0)
    /// (Eq. 1; ε_n^HS of Eq. 11 under the geometric rule).
    pub restitution: f64,
    /// whether the TC model made the collision elastic.
    pub tc_elastic: bool,
    /// kinetic energy lost, J: m (|g|² − |g′|²) / 4 for equal masses m
    /// (= m (1 − ε²) v_n² / 4 for an instantaneous rule).
    pub energy_lost: f64,
}

/// Looks at collisions as they happen (e.g. to sample some into a log).
/// [`CollisionWatcher::offer`] is called at every collision and must be
/// cheap; [`CollisionWatcher::record`] only when `offer` said yes.
pub trait CollisionWatcher {
    /// Whether the collision about to be reported is wanted.
    fn offer(&mut self) -> bool;
    /// The collision `offer` accepted.
    fn record(&mut self, event: &CollisionEvent);
    /// The watcher as `Any`, to recover its concrete type after the run.
    fn into_any(self: Box<Self>) -> Box<dyn std::any::Any>;
}
